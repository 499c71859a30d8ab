//! `chain-sim continue`: a finished run continued to a later end is the
//! run made to that end in one go, sample for sample and bit for bit, for
//! one chain and ensembles, conservative, damped, driven and under
//! gravity, on the exact and the avx2 kernels; bad continuations are one
//! line each and write nothing.

use chain_io::{FrameScalars, TrajectoryReader};
use chain_testkit::{Tool, WorkDir};

/// Every frame of a trajectory: (t, member, x, v, per-frame values).
type Frames = Vec<(f64, u32, Vec<f64>, Vec<f64>, FrameScalars)>;

fn frames(path: &str) -> Frames {
    let mut out = Vec::new();
    TrajectoryReader::open(path)
        .unwrap()
        .for_each_frame(true, true, |f| {
            out.push((
                f.t_us,
                f.member,
                f.x_mm.to_vec(),
                f.v_mm_per_us.to_vec(),
                f.scalars,
            ));
            Ok(())
        })
        .unwrap();
    out
}

/// `chain-sim run preset:PRESET --t-end-us T -q -o OUT`, which must succeed.
fn run_preset(preset: &str, t_end: &str, out: &str) {
    let system = format!("preset:{preset}");
    Tool::Sim
        .run(&["run", &system, "--t-end-us", t_end, "-q", "-o", out])
        .ok();
}

#[test]
fn a_continued_run_is_the_run_made_in_one_go_bit_for_bit() {
    let dir = WorkDir::new();
    let cases: [(&str, &[&str]); 5] = [
        ("steel-n38-dw-19", &["--exact"]),
        ("steel-n38-dw-19", &["--members", "5"]),
        ("damped-n38-e0.95", &["--exact"]),
        ("driven-n38-f1n-1khz", &["--members", "3"]),
        ("gravity-column-n38", &["--members", "2", "--exact"]),
    ];
    for (i, (preset, extra)) in cases.iter().enumerate() {
        let (short, cont, one) = (
            dir.str(&format!("short{i}.parquet")),
            dir.str(&format!("cont{i}.parquet")),
            dir.str(&format!("one{i}.parquet")),
        );
        let system = format!("preset:{preset}");
        let run = |t_end: &str, out: &str| {
            let mut args = vec!["run", &system, "--t-end-us", t_end, "-q", "-o", out];
            args.extend_from_slice(extra);
            Tool::Sim.run(&args).ok();
        };
        run("1500", &short);
        run("3000", &one);
        let before = std::fs::read(&short).unwrap();
        Tool::Sim
            .run(&["continue", &short, "--t-end-us", "3000", "-q", "-o", &cont])
            .ok();
        assert!(
            std::fs::read(&short).unwrap() == before,
            "the input changed"
        );
        let (a, b) = (frames(&cont), frames(&one));
        assert_eq!(a.len(), b.len(), "{preset} {extra:?}");
        for (fa, fb) in a.iter().zip(&b) {
            assert_eq!(fa.0.to_bits(), fb.0.to_bits(), "{preset} {extra:?}: t");
            assert_eq!(fa.1, fb.1, "{preset} {extra:?}: member");
            assert_eq!(fa.2, fb.2, "{preset} {extra:?}: x at {}", fa.0);
            assert_eq!(fa.3, fb.3, "{preset} {extra:?}: v at {}", fa.0);
            assert_eq!(
                fa.4, fb.4,
                "{preset} {extra:?}: per-frame values at {}",
                fa.0
            );
        }
        let record = |p: &str| TrajectoryReader::open(p).unwrap().run().clone();
        let (ra, rb) = (record(&cont), record(&one));
        assert_eq!(ra.summary.steps, rb.summary.steps, "{preset}");
        assert_eq!(ra.summary.final_energy, rb.summary.final_energy, "{preset}");
        assert_eq!(
            [
                ra.summary.wall_impulse_left_mg_mm_per_us,
                ra.summary.wall_impulse_right_mg_mm_per_us
            ],
            [
                rb.summary.wall_impulse_left_mg_mm_per_us,
                rb.summary.wall_impulse_right_mg_mm_per_us
            ],
            "{preset}"
        );
        assert_eq!(ra.initial_energy, rb.initial_energy, "{preset}");
        // The same engine and kernel (the continuation asks for the
        // input's kernel by name, so its reason says so).
        let engine = |r: &chain_io::RunRecord| {
            r.engine
                .as_ref()
                .map(|e| (e.name.clone(), e.kernel.clone()))
        };
        assert_eq!(engine(&ra), engine(&rb), "{preset}");
    }
}

#[test]
fn bad_continuations_are_one_line_and_write_nothing() {
    let dir = WorkDir::new();
    let short = dir.str("short.parquet");
    run_preset("steel-n38-dw-19", "500", &short);
    let (out, none) = (dir.str("out.parquet"), dir.str("none.parquet"));
    let cases: [(Vec<&str>, &[&str]); 4] = [
        (
            vec!["continue", &short, "--t-end-us", "500", "-o", &out],
            &["not after the run's end, 500 µs"],
        ),
        (
            vec!["continue", &short, "--t-end-us", "200", "-o", &out],
            &["not after the run's end"],
        ),
        (
            vec!["continue", &short, "--t-end-us", "900", "-o", &short],
            &["short.parquet"],
        ),
        (
            vec!["continue", &none, "--t-end-us", "900", "-o", &out],
            &["none.parquet"],
        ),
    ];
    for (args, needles) in cases {
        Tool::Sim.run(&args).one_line_error(Tool::Sim, needles);
        assert!(
            !dir.path("out.parquet").exists(),
            "{args:?} wrote its output"
        );
    }
    assert_eq!(frames(&short).len(), 51, "the input is whole");
}

/// A config of the N = 38 chain with soft walls starting from `state`
/// (JSON), no kicks, `t_end_us` long, at the time step `dt`.
fn from_state(state: &str, t_end: f64, dt: f64) -> String {
    format!(
        r#"{{"grains": [{{"count": 38, "radius_mm": 6.0, "material": "stainless-steel"}}],
            "walls": {{"left": {{"d_w": 19.0}}, "right": {{"d_w": 19.0}}}},
            "initial_state": {state}, "dt_us": {dt:?}, "t_end_us": {t_end}, "sample_every_us": 10.0}}"#
    )
}

#[test]
fn a_run_from_a_files_state_goes_on_as_the_file_did_bit_for_bit() {
    let dir = WorkDir::new();
    let a = dir.str("a.parquet");
    Tool::Sim
        .run(&[
            "run",
            "preset:steel-n38-dw-19",
            "--t-end-us",
            "2000",
            "--exact",
            "-q",
            "-o",
            &a,
        ])
        .ok();
    let dt = TrajectoryReader::open(&a).unwrap().run().time_step.dt_us;
    let cfg = dir.path("b.json");
    let state = format!(r#"{{"from": {a:?}, "at_us": 1000.0}}"#);
    std::fs::write(&cfg, from_state(&state, 1000.0, dt)).unwrap();
    let b = dir.str("b.parquet");
    Tool::Sim
        .run(&["run", cfg.to_str().unwrap(), "--exact", "-q", "-o", &b])
        .ok();
    let (fa, fb) = (frames(&a), frames(&b));
    let later: Vec<_> = fa.iter().filter(|f| f.0 >= 1000.0).collect();
    assert_eq!(later.len(), fb.len());
    for (x, y) in later.iter().zip(&fb) {
        assert_eq!(x.2, y.2, "x at {} µs", y.0);
        assert_eq!(x.3, y.3, "v at {} µs", y.0);
    }
    // An ensemble's perturbations act on top of the state, member 0 is it.
    let e = dir.str("e.parquet");
    Tool::Sim
        .run(&[
            "run",
            cfg.to_str().unwrap(),
            "--exact",
            "--members",
            "3",
            "-q",
            "-o",
            &e,
        ])
        .ok();
    let fe = frames(&e);
    assert_eq!(fe[0].3, fb[0].3, "member 0 starts from the state");
    assert_ne!(fe[1].3, fb[0].3, "member 1 is perturbed");
    // "last" is the file's last sample.
    let last = format!(r#"{{"from": {a:?}, "at_us": "last"}}"#);
    std::fs::write(&cfg, from_state(&last, 100.0, dt)).unwrap();
    Tool::Sim
        .run(&["run", cfg.to_str().unwrap(), "--exact", "-q", "-o", &b])
        .ok();
    assert_eq!(frames(&b)[0].3, fa.last().unwrap().3);
}

#[test]
fn bad_initial_states_are_one_line_and_write_nothing() {
    let dir = WorkDir::new();
    let a = dir.str("a.parquet");
    run_preset("steel-n38-dw-19", "500", &a);
    let short = dir.str("short.parquet");
    run_preset("sweep-steel-n010", "100", &short);
    let teflon = dir.str("teflon.parquet");
    run_preset("homogeneous-n38-teflon", "100", &teflon);
    let series = dir.str("series.parquet");
    Tool::Sim
        .run(&[
            "run",
            "preset:steel-n38-dw-19",
            "--t-end-us",
            "100",
            "--energies-only",
            "-q",
            "-o",
            &series,
        ])
        .ok();
    let thermal = r#""thermal": {"kinetic_energy_mg_mm2_per_us2": 1e-3, "seed": 1},"#;
    let cases: [(String, &str, &[&str]); 8] = [
        (
            format!(r#"{{"from": {series:?}, "at_us": 0.0}}"#),
            "",
            &[
                "initial_state.from",
                "an energy series, not a trajectory",
                "an initial state reads the grains",
            ],
        ),
        (
            format!(r#"{{"from": {teflon:?}, "at_us": 0.0}}"#),
            "",
            &["initial_state.from", "grain 1 weighs", "another chain"],
        ),
        (
            format!(r#"{{"from": {a:?}, "at_us": 505.0}}"#),
            "",
            &["initial_state.at_us", "no sample"],
        ),
        (
            format!(r#"{{"from": {a:?}, "at_us": "first"}}"#),
            "",
            &["initial_state", "\"last\""],
        ),
        (
            format!(r#"{{"from": {a:?}, "at_us": 0.0, "member": 2}}"#),
            "",
            &["initial_state.member", "no member 2"],
        ),
        (
            format!(r#"{{"from": {short:?}, "at_us": 0.0}}"#),
            "",
            &["initial_state.from", "10 grains, the config 38"],
        ),
        (
            format!(r#"{{"from": {:?}, "at_us": 0.0}}"#, dir.str("none.parquet")),
            "",
            &["initial_state.from", "none.parquet"],
        ),
        (
            format!(r#"{{"from": {a:?}, "at_us": 0.0}}"#),
            thermal,
            &["initial_state", "not both"],
        ),
    ];
    let cfg = dir.path("c.json");
    for (state, extra, needles) in cases {
        let json =
            from_state(&state, 100.0, 0.01).replacen("\"dt_us\"", &format!("{extra} \"dt_us\""), 1);
        std::fs::write(&cfg, json).unwrap();
        let out = dir.str("out.parquet");
        Tool::Sim
            .run(&["run", cfg.to_str().unwrap(), "-q", "-o", &out])
            .one_line_error(Tool::Sim, needles);
        assert!(!dir.path("out.parquet").exists());
    }
}
