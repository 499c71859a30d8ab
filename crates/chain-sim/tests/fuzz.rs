//! Fuzzing chain-sim's input surface, the run description, in process
//! through the library: each case loads a mutated config (and command-line
//! overrides), plans it, and runs it when the plan is small. Bad input must
//! be an error of one short line, never a panic or a hang; a run that is
//! accepted writes its file and leaves no temporary.
//!
//! * `fuzz_run_description_json`: real configs (a 3-grain chain, an
//!   ensemble, a preset of each family) edited as JSON values: extremes,
//!   nulls, wrong types, removed keys, arrays cut or grown.
//! * `fuzz_run_description_bytes`: the same configs' text, byte-mutated.
//! * `fuzz_run_overrides`: the command-line overrides (`--t-end-us`,
//!   `--sample-every-us`, `--dt-us`, `--members`, `--seed`,
//!   `--perturbation`) with extreme values on a valid config.
//!
//! `make fuzz` runs 10 000 cases per surface (CHAIN_FUZZ_CASES).

use std::sync::OnceLock;
use std::time::Duration;

use chain_io::OutputTarget;
use chain_sim::{Overrides, RunOptions, Simulation, load_config};
use chain_testkit::WorkDir;
use chain_testkit::fuzz::{self, proptest};
use proptest::prelude::*;

const DEADLINE: Duration = Duration::from_secs(20);
/// Plans past this many grains are only loaded and planned, not built.
const MOST_GRAINS_BUILT: i64 = 10_000;
/// Plans up to this many grain-steps are run to the end.
const MOST_GRAIN_STEPS_RUN: u64 = 2_000_000;
/// A one-line error stays readable (clipped echoes, no debug dumps).
const LONGEST_ERROR: usize = 600;

fn seeds() -> &'static [String] {
    static SEEDS: OnceLock<Vec<String>> = OnceLock::new();
    SEEDS.get_or_init(|| {
        let small = r#"{"grains": [{"count": 3, "radius_mm": 6.0, "material": "stainless-steel"}],
            "walls": {"left": {"d_w": 19.0}, "right": {"d_w": 19.0}},
            "kicks": [{"grain": 1, "v_mm_per_us": 0.01}],
            "dt_us": "auto", "t_end_us": 400.0, "sample_every_us": 4.0}"#;
        let ensemble = r#"{"grains": [{"count": 2, "radius_mm": 6.0, "material": "pvc"},
                       {"count": 2, "radius_mm": 3.0,
                        "material": {"young_gpa": 1.0, "poisson": 0.4, "density_g_per_cm3": 1.2}}],
            "walls": {"left": {"d_w": 0.5}, "right": {"d_w": 75.0}},
            "kicks": [{"grain": 4, "v_mm_per_us": -0.02}],
            "dt_us": 0.001, "t_end_us": 100.0, "sample_every_us": 10.0,
            "ensemble": {"members": 3, "seed": 7, "perturbation": 1e-8}}"#;
        let mut seeds = vec![small.to_owned(), ensemble.to_owned()];
        for name in ["steel-n38-dw-19", "toy-n39-3-rubber", "homogeneous-n38-pvc"] {
            let preset = chain_sim::presets::get(name).expect("a preset");
            seeds.push(preset.json());
        }
        seeds
    })
}

/// Loads, plans and (when small) runs one config; checks what came out.
fn exercise(text: Vec<u8>, overrides: Overrides) {
    let dir = WorkDir::new();
    let config = dir.path("c.json");
    std::fs::write(&config, &text).expect("write the config");
    let out = dir.path("o.parquet");
    let outcome = attempt(&config.display().to_string(), &overrides, &out);
    match outcome {
        Ok(ran) => {
            if ran {
                assert!(out.is_file(), "an accepted run wrote no file");
            }
        }
        Err(message) => {
            assert!(!message.contains('\n'), "a multi-line error: {message}");
            assert!(
                message.chars().count() <= LONGEST_ERROR,
                "an error of {} characters: {}…",
                message.chars().count(),
                message.chars().take(200).collect::<String>()
            );
            assert!(!message.contains("Some("), "a Rust debug value: {message}");
            assert!(!out.exists(), "a refused run left its output");
        }
    }
    // Nothing but the config and (maybe) the finished output: no temporaries.
    for name in dir.files() {
        assert!(
            name == "c.json" || name == "o.parquet",
            "left behind: {name}"
        );
    }
}

/// Ok(true) when it ran, Ok(false) when it was only planned.
fn attempt(config: &str, overrides: &Overrides, out: &std::path::Path) -> Result<bool, String> {
    let loaded = load_config(config, overrides).map_err(|e| e.to_string())?;
    let grains: i64 = loaded
        .config
        .grains
        .iter()
        .map(|s| s.count.max(0))
        .fold(0i64, i64::saturating_add);
    if grains > MOST_GRAINS_BUILT {
        return Ok(false);
    }
    let sim = Simulation::new(&loaded.config, &loaded.source).map_err(|e| e.to_string())?;
    let cost = sim.cost();
    if cost.grain_steps > MOST_GRAIN_STEPS_RUN {
        return Ok(false);
    }
    let options = RunOptions {
        progress: false,
        ..RunOptions::default()
    };
    let target = OutputTarget::parse(&out.display().to_string());
    chain_sim::run(
        &loaded.config,
        loaded.as_given,
        &loaded.source,
        &target,
        &options,
    )
    .map(|_| true)
    .map_err(|e| e.to_string())
}

fn nasty_number() -> impl Strategy<Value = Option<f64>> {
    prop_oneof![
        Just(None),
        Just(Some(0.0)),
        Just(Some(-1.0)),
        Just(Some(5e-324)),
        Just(Some(1e-300)),
        Just(Some(1e308)),
        Just(Some(f64::NAN)),
        Just(Some(f64::INFINITY)),
        (1e-3f64..1e3).prop_map(Some),
    ]
}

proptest! {
    #![proptest_config(fuzz::config())]

    #[test]
    fn fuzz_run_description_json(seed in 0usize..5, edits in fuzz::json_edits(4)) {
        let mut doc: serde_json::Value =
            serde_json::from_str(&seeds()[seed]).expect("seed configs are JSON");
        for edit in &edits {
            fuzz::apply_edit(&mut doc, edit);
        }
        let text = serde_json::to_vec(&doc).expect("JSON");
        fuzz::within(DEADLINE, move || exercise(text, Overrides::default()));
    }

    #[test]
    fn fuzz_run_description_bytes(seed in 0usize..5, edits in fuzz::mutations(2048, 4)) {
        let text = fuzz::mutate(seeds()[seed].as_bytes(), &edits);
        fuzz::within(DEADLINE, move || exercise(text, Overrides::default()));
    }

    #[test]
    fn fuzz_run_overrides(
        seed in 0usize..2,
        t_end_us in nasty_number(),
        sample_every_us in nasty_number(),
        dt in prop_oneof![Just(None), Just(Some("auto".to_owned())),
                          nasty_number().prop_map(|x| x.map(|x| x.to_string()))],
        members in prop_oneof![Just(None), Just(Some(0i64)), Just(Some(-3)),
                               Just(Some(1)), Just(Some(9)), Just(Some(1 << 40))],
        ensemble_seed in proptest::option::of(any::<u64>()),
        perturbation in nasty_number(),
    ) {
        let overrides = Overrides {
            t_end_us,
            sample_every_us,
            dt_us: dt,
            members,
            seed: ensemble_seed,
            perturbation,
        };
        let text = seeds()[seed].clone().into_bytes();
        fuzz::within(DEADLINE, move || exercise(text, overrides));
    }
}

/// A case the fuzzer found (CI, stop 14): a step of 1e308 µs blows the state
/// up, and the message printed t and dt with `{}` — 309 digits each.
#[test]
fn a_huge_step_is_refused_in_one_short_line() {
    let overrides = Overrides {
        t_end_us: Some(1e308),
        sample_every_us: Some(1e308),
        dt_us: Some(1e308.to_string()),
        members: Some(1),
        ..Overrides::default()
    };
    let dir = WorkDir::new();
    let config = dir.path("c.json");
    std::fs::write(&config, &seeds()[0]).expect("write the config");
    let out = dir.path("o.parquet");
    let message = attempt(&config.display().to_string(), &overrides, &out)
        .expect_err("a step of 1e308 µs cannot run");
    assert!(message.contains("no longer finite"), "{message}");
    assert!(message.chars().count() <= LONGEST_ERROR, "{message}");
    exercise(seeds()[0].clone().into_bytes(), overrides);
}
