//! Ensembles through the command line: member 0 is the plain run, a member
//! rerun alone is its rows of the whole ensemble, the perturbation is what
//! the record says, and bad ensemble settings are one clear error line.

use chain_io::TrajectoryReader;
use chain_sim::integrator::velocity_verlet::split::{
    SPLIT_MIN_GRAIN_STEPS, SPLIT_MIN_GRAINS_AVX512,
};
use chain_testkit::{Tool, WorkDir};

/// Every frame of a trajectory: (member, t, x, v).
fn frames(path: &std::path::Path) -> Vec<(u32, f64, Vec<f64>, Vec<f64>)> {
    let r = TrajectoryReader::open(path.to_str().unwrap()).unwrap();
    let mut out = Vec::new();
    r.for_each_frame(true, true, |f| {
        out.push((f.member, f.t_us, f.x_mm.to_vec(), f.v_mm_per_us.to_vec()));
        Ok(())
    })
    .unwrap();
    out
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn run(dir: &WorkDir, extra: &[&str], out: &str) {
    let mut args = vec![
        "run",
        "preset:steel-n38-dw-19",
        "--t-end-us",
        "5000",
        "-q",
        "-o",
    ];
    let out = dir.str(out);
    args.push(&out);
    args.extend_from_slice(extra);
    Tool::Sim.run(&args).ok();
}

/// On both kernels: member 0 of an ensemble is bit-identical to the run
/// without an ensemble; member m rerun alone (the single-chain kernel) is
/// bit-identical to member m of the whole ensemble (the lanes kernel).
#[test]
fn members_are_bit_identical_to_their_single_runs() {
    for kernel in [&[][..], &["--exact"][..]] {
        let dir = WorkDir::new();
        run(&dir, kernel, "plain.parquet");
        let mut e = vec!["--members", "11", "--seed", "7"];
        e.extend_from_slice(kernel);
        run(&dir, &e, "ens.parquet");
        let mut one = e.clone();
        one.extend_from_slice(&["--only-member", "9"]);
        run(&dir, &one, "m9.parquet");

        let plain = frames(&dir.path("plain.parquet"));
        let ens = frames(&dir.path("ens.parquet"));
        let m9 = frames(&dir.path("m9.parquet"));
        assert_eq!(ens.len(), 11 * plain.len());
        let member = |m: u32| ens.iter().filter(move |f| f.0 == m);
        for (a, b) in member(0).zip(&plain) {
            assert_eq!((a.1, bits(&a.2), bits(&a.3)), (b.1, bits(&b.2), bits(&b.3)));
        }
        assert_eq!(m9.len(), plain.len());
        for (a, b) in member(9).zip(&m9) {
            assert_eq!(b.0, 9, "a member rerun alone keeps its member number");
            assert_eq!((a.1, bits(&a.2), bits(&a.3)), (b.1, bits(&b.2), bits(&b.3)));
        }
        // The members differ (the perturbation acts) and member 0's
        // record is the plain run's.
        assert!(member(3).zip(member(0)).any(|(a, b)| a.3 != b.3));
        let r = |p: &str| {
            TrajectoryReader::open(dir.str(p).as_str())
                .unwrap()
                .run()
                .clone()
        };
        let (plain_run, ens_run, m9_run) = (r("plain.parquet"), r("ens.parquet"), r("m9.parquet"));
        assert_eq!(ens_run.summary, plain_run.summary);
        assert_eq!(ens_run.kernel, plain_run.kernel);
        let e = ens_run.ensemble.as_ref().unwrap();
        assert_eq!((e.members, e.seed, e.only.clone()), (11, 7, None));
        let m = m9_run.ensemble.as_ref().unwrap();
        assert_eq!(m.only, Some(vec![9]));
        assert_eq!(m.per_member[0], e.per_member[9]);
    }
}

/// Each member's initial energy is (1 + ε) E_kick (the perturbation has
/// energy ε E_kick and is orthogonal to the kick), member 0's E_kick.
#[test]
fn member_energies_are_one_plus_epsilon() {
    let dir = WorkDir::new();
    run(
        &dir,
        &["--members", "5", "--perturbation", "1e-4"],
        "e.parquet",
    );
    let r = TrajectoryReader::open(dir.str("e.parquet").as_str()).unwrap();
    let run = r.run();
    let e0 = run.initial_energy.total_mg_mm2_per_us2;
    let e = run.ensemble.as_ref().unwrap();
    assert_eq!(e.perturbation, 1e-4);
    assert_eq!(e.per_member[0].initial_energy_mg_mm2_per_us2, e0);
    for m in &e.per_member[1..] {
        let rel = m.initial_energy_mg_mm2_per_us2 / e0 - 1.0;
        assert!(
            (rel / 1e-4 - 1.0).abs() < 1e-9,
            "member {}: {rel}",
            m.member
        );
    }
}

#[test]
fn bad_ensemble_settings_are_one_line() {
    let dir = WorkDir::new();
    let out = dir.str("x.parquet");
    let base = [
        "run",
        "preset:steel-n38-dw-19",
        "--t-end-us",
        "100",
        "-o",
        out.as_str(),
    ];
    let cases: &[(&[&str], &[&str])] = &[
        (&["--members", "0"], &["ensemble.members", "1..=4096"]),
        (&["--members", "-3"], &["ensemble.members"]),
        (&["--members", "4097"], &["ensemble.members", "4097"]),
        (
            &["--members", "4", "--perturbation", "-1e-8"],
            &["ensemble.perturbation", "in 0..=1", "-1e-8"],
        ),
        (
            &["--members", "4", "--perturbation", "1e308"],
            &["ensemble.perturbation", "in 0..=1", "1e308"],
        ),
        (
            &["--members", "4", "--perturbation", "inf"],
            &["ensemble.perturbation"],
        ),
        (
            &["--members", "4", "--only-member", "4"],
            &["--only-member(s) 4", "0..4"],
        ),
        (
            &["--members", "4", "--only-members", "2-7"],
            &["--only-member(s) 2-7", "0..4"],
        ),
        (&["--only-member", "1"], &["--only-member", "no ensemble"]),
        (&["--seed", "3"], &["--members"]),
    ];
    for (extra, needles) in cases {
        let mut args = base.to_vec();
        args.extend_from_slice(extra);
        Tool::Sim.run(&args).one_line_error(Tool::Sim, needles);
        assert!(dir.files().is_empty(), "{extra:?} left {:?}", dir.files());
    }
    // A seed that is not a u64 is clap's (exit 2) on the command line and
    // the config's field in a file.
    let mut args = base.to_vec();
    args.extend_from_slice(&["--members", "2", "--seed", "-1"]);
    assert_eq!(Tool::Sim.run(&args).code(), Some(2));
    let cfg = dir.write(
        "c.json",
        r#"{"grains": [{"count": 3, "radius_mm": 6.0, "material": "stainless-steel"}],
            "walls": {"left": {"d_w": 19.0}, "right": {"d_w": 19.0}},
            "kicks": [{"grain": 1, "v_mm_per_us": 1e-4}], "t_end_us": 10.0, "sample_every_us": 1.0,
            "ensemble": {"members": 2, "seed": 1.5}}"#,
    );
    Tool::Sim
        .run(&["run", cfg.to_str().unwrap(), "-o", &out])
        .one_line_error(Tool::Sim, &["ensemble.seed", "u64"]);
    let cfg = dir.write(
        "d.json",
        r#"{"grains": [{"count": 3, "radius_mm": 6.0, "material": "stainless-steel"}],
            "walls": {"left": {"d_w": 19.0}, "right": {"d_w": 19.0}},
            "kicks": [{"grain": 1, "v_mm_per_us": 1e-4}], "t_end_us": 10.0, "sample_every_us": 1.0,
            "ensemble": {"members": 2, "sede": 1}}"#,
    );
    Tool::Sim
        .run(&["run", cfg.to_str().unwrap(), "-o", &out])
        .one_line_error(Tool::Sim, &["unknown field `sede`"]);
}

/// A long single chain (4·10⁴ grains, every one kicked ±v₀ in turn, so
/// that the contacts between the threads' ranges work) splits its grains
/// over the threads, on the exact kernel and on the fastest (the AVX-512
/// kernel's minimum), and the file is the same byte for byte on one, two
/// and three.
#[test]
fn a_long_chain_on_threads_gives_the_same_file_byte_for_byte() {
    let dir = WorkDir::new();
    let n = SPLIT_MIN_GRAINS_AVX512;
    let kicks: Vec<String> = (1..=n)
        .map(|i| {
            let v = if i % 2 == 1 { 1e-4 } else { -1e-4 };
            format!(r#"{{"grain": {i}, "v_mm_per_us": {v}}}"#)
        })
        .collect();
    let cfg = dir.write(
        "long.json",
        &format!(
            r#"{{"grains": [{{"count": {n}, "radius_mm": 6.0, "material": "stainless-steel"}}],
            "walls": {{"left": {{"d_w": 19.0}}, "right": {{"d_w": 19.0}}}},
            "kicks": [{}], "t_end_us": 30.0, "sample_every_us": 10.0}}"#,
            kicks.join(", ")
        ),
    );
    for kernel in ["exact", "fastest"] {
        for t in ["1", "2", "3"] {
            let out = dir.str(&format!("{kernel}-t{t}.parquet"));
            let args = [
                "run",
                cfg.to_str().unwrap(),
                "--kernel",
                kernel,
                "--threads",
                t,
                "-o",
                &out,
            ];
            Tool::Sim.run(&args).ok();
        }
        let one = std::fs::read(dir.path(&format!("{kernel}-t1.parquet"))).unwrap();
        assert!(one.len() > 100_000, "{} bytes", one.len());
        // Its blocks (a sample interval each) are long enough to split.
        let path = dir.str(&format!("{kernel}-t1.parquet"));
        let run = TrajectoryReader::open(path.as_str()).unwrap().run().clone();
        assert!(
            u64::from(run.grain_count) * run.steps_per_sample >= SPLIT_MIN_GRAIN_STEPS,
            "{} steps a sample",
            run.steps_per_sample
        );
        for t in ["2", "3"] {
            let other = std::fs::read(dir.path(&format!("{kernel}-t{t}.parquet"))).unwrap();
            assert!(other == one, "{kernel}, --threads {t} wrote another file");
        }
    }
}

/// The threads that run an ensemble's groups change nothing: the files
/// are the same byte for byte (24 members: three groups on one, two and
/// three threads). `--threads 0` is refused in one line.
#[test]
fn threads_give_the_same_file_byte_for_byte() {
    let dir = WorkDir::new();
    for t in ["1", "2", "3"] {
        run(
            &dir,
            &["--members", "24", "--threads", t],
            &format!("t{t}.parquet"),
        );
    }
    let one = std::fs::read(dir.path("t1.parquet")).unwrap();
    assert!(one.len() > 100_000, "{} bytes", one.len());
    for t in ["2", "3"] {
        let other = std::fs::read(dir.path(&format!("t{t}.parquet"))).unwrap();
        assert!(other == one, "--threads {t} wrote another file");
    }
    let out = dir.str("z.parquet");
    let args = [
        "run",
        "preset:steel-n38-dw-19",
        "--members",
        "8",
        "--threads",
        "0",
        "-o",
        out.as_str(),
    ];
    let ran = Tool::Sim.run(&args);
    ran.one_line_error(Tool::Sim, &["--threads", "0"]);
    assert_eq!(ran.code(), Some(2));
    assert!(!dir.path("z.parquet").exists());
}
