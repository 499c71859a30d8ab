//! Inputs that can panic, hang or plan absurd runs in a careless parser:
//! each is one clear error line, within seconds, and leaves nothing
//! behind.

use chain_testkit::{Tool, WorkDir};

const STEEL: &str = r#"{"grains": [{"count": 38, "radius_mm": 6.0, "material": "stainless-steel"}],
 "walls": {"left": {"d_w": 19.0}, "right": {"d_w": 19.0}},
 "kicks": [{"grain": 1, "v_mm_per_us": 9.899e-5}],
 "dt_us": "auto", "t_end_us": 1000.0, "sample_every_us": 10.0}"#;

/// Runs `chain-sim run CONFIG -o out.parquet EXTRA…` in `dir` (with a
/// deadline) and expects one error line holding `needles`, and no files
/// but the inputs.
fn refused(dir: &WorkDir, config: &str, extra: &[&str], needles: &[&str]) {
    let before = dir.files();
    let out = dir.str("out.parquet");
    let mut args = vec!["run", config, "-o", out.as_str()];
    args.extend_from_slice(extra);
    Tool::Sim
        .run_within(20.0, &args)
        .one_line_error(Tool::Sim, needles);
    assert_eq!(dir.files(), before, "{config} {extra:?} left files");
    let mut check = vec!["check", config];
    check.extend(extra.iter().filter(|a| a.starts_with("--members")));
    let ran = Tool::Sim.run_within(20.0, &["check", config]);
    assert_ne!(
        ran.code(),
        Some(101),
        "check panicked on {config}: {}",
        ran.stderr()
    );
}

fn with(dir: &WorkDir, name: &str, text: &str) -> String {
    dir.write(name, text).to_str().unwrap().to_owned()
}

#[test]
fn trailing_text_and_non_objects_are_refused() {
    let dir = WorkDir::new();
    let t = with(&dir, "t.json", &format!("{STEEL} x"));
    refused(
        &dir,
        &t,
        &[],
        &["t.json", "malformed JSON", "trailing characters"],
    );
    let a = with(&dir, "a.json", "[1, 2, 3]");
    refused(&dir, &a, &[], &["expected a JSON object", "an array"]);
    // An array-form config with an override (serde's sequence form).
    refused(
        &dir,
        &a,
        &["--t-end-us", "100"],
        &["expected a JSON object"],
    );
    let s = with(&dir, "s.json", "\"steel\"");
    refused(&dir, &s, &[], &["expected a JSON object", "a string"]);
}

#[test]
fn degenerate_time_steps_are_refused_before_the_first_step() {
    let dir = WorkDir::new();
    let cases = [
        (STEEL.replace("9.899e-5", "1e-300"), "collision time"),
        (STEEL.replace("\"left\": {\"d_w\": 19.0}", "\"left\": {\"d_w\": 5e-324}"), "prefactor"),
        (STEEL.replace("\"left\": {\"d_w\": 19.0}", "\"left\": {\"d_w\": 1e-300}"), "steps per sample"),
        (
            STEEL.replace(
                "\"material\": \"stainless-steel\"",
                "\"material\": {\"youngs_gpa\": 1e308, \"poisson\": 0.3, \"density_mg_per_mm3\": 1e-308}",
            ),
            "",
        ),
        (STEEL.replace("9.899e-5", "1e30"), "at most 1 mm/µs"),
    ];
    for (i, (text, needle)) in cases.iter().enumerate() {
        let p = with(&dir, &format!("d{i}.json"), text);
        let needles: Vec<&str> = [format!("d{i}.json").as_str(), needle]
            .into_iter()
            .filter(|n| !n.is_empty())
            .map(|n| Box::leak(n.to_owned().into_boxed_str()) as &str)
            .collect();
        refused(&dir, &p, &[], &needles);
    }
}

#[test]
fn absurd_sizes_are_refused_unless_asked_for() {
    let dir = WorkDir::new();
    let c = with(&dir, "c.json", STEEL);
    // 3.8·10^12 rows: refused with the plan in the message.
    refused(
        &dir,
        &c,
        &["--t-end-us", "1e11", "--sample-every-us", "1"],
        &["refused before the first step", "rows", "--allow-large"],
    );
    // Two segments of 10^8 grains: the limit is on the total.
    let big = STEEL.replace(
        "[{\"count\": 38, \"radius_mm\": 6.0, \"material\": \"stainless-steel\"}]",
        "[{\"count\": 100000000, \"radius_mm\": 6.0, \"material\": \"stainless-steel\"}, {\"count\": 100000000, \"radius_mm\": 6.0, \"material\": \"stainless-steel\"}]",
    );
    let b = with(&dir, "b.json", &big);
    refused(&dir, &b, &[], &["grains[0].count", "20000000 in all"]);
    let split = STEEL.replace(
        "[{\"count\": 38, \"radius_mm\": 6.0, \"material\": \"stainless-steel\"}]",
        "[{\"count\": 15000000, \"radius_mm\": 6.0, \"material\": \"stainless-steel\"}, {\"count\": 15000000, \"radius_mm\": 6.0, \"material\": \"stainless-steel\"}]",
    );
    let s = with(&dir, "split.json", &split);
    refused(&dir, &s, &[], &["grains[1].count", "20000000 in all"]);
}

#[test]
fn endless_inputs_are_cut_off() {
    let dir = WorkDir::new();
    refused(&dir, "/dev/zero", &[], &["/dev/zero", "longer than 16 MiB"]);
    refused(&dir, dir.root().to_str().unwrap(), &[], &["is a folder"]);
}

#[test]
fn negative_numbers_are_values_not_options() {
    let dir = WorkDir::new();
    let c = with(&dir, "c.json", STEEL);
    refused(
        &dir,
        &c,
        &["--t-end-us", "-1"],
        &["t_end_us", "must be a number > 0"],
    );
    refused(
        &dir,
        &c,
        &["--t-end-us", "-1e-3"],
        &["t_end_us", "must be a number > 0"],
    );
    refused(
        &dir,
        &c,
        &["--dt-us", "-1e-5"],
        &["dt_us", "must be a number > 0"],
    );
}

/// A large chain (10^6 grains) is one small record: metadata that scales.
#[test]
fn the_run_record_stays_small_for_a_million_grains() {
    let dir = WorkDir::new();
    let big = STEEL
        .replace("\"count\": 38", "\"count\": 1000000")
        .replace(
            "\"t_end_us\": 1000.0, \"sample_every_us\": 10.0",
            "\"t_end_us\": 0.2, \"sample_every_us\": 0.1",
        );
    let c = with(&dir, "m.json", &big);
    let out = dir.str("m.parquet");
    Tool::Sim
        .run_within(120.0, &["run", &c, "-q", "-o", &out])
        .ok();
    let r = chain_io::TableReader::open(&out).unwrap();
    let run = &r.metadata()["chain.run"];
    assert!(
        run.len() < 10_000,
        "chain.run is {} bytes for 10^6 grains",
        run.len()
    );
    let record = r.run_record().unwrap();
    assert_eq!(record.masses_mg().len(), 1_000_000);
    assert_eq!((record.grains.len(), record.contacts.len()), (1, 3));
}

/// Issue 19, 14: kicks on one grain add up past the 1 mm/µs cap (1000
/// kicks of 1.0: overlaps 119× the radius), and one kick at the cap
/// against a wall overlaps 14× the radius: both refused, with the rule in
/// the message; a kick whose overlap is a third of the radius warns.
#[test]
fn kicks_that_break_the_contact_law_are_refused() {
    let dir = WorkDir::new();
    let kicks = vec![r#"{"grain": 1, "v_mm_per_us": 1.0}"#; 1000].join(", ");
    let many = STEEL.replace(r#"{"grain": 1, "v_mm_per_us": 9.899e-5}"#, &kicks);
    let m = with(&dir, "many.json", &many);
    refused(
        &dir,
        &m,
        &[],
        &[
            "kicks[1].v_mm_per_us",
            "add up to 2 mm/µs",
            "at most 1 mm/µs",
        ],
    );
    let one = with(&dir, "one.json", &STEEL.replace("9.899e-5", "1.0"));
    refused(
        &dir,
        &one,
        &[],
        &["kicks", "δ_max", "14× the radius", "the left wall"],
    );
    // Opposite kicks on one grain cancel: the sum is what counts.
    let both = STEEL.replace(
        r#"{"grain": 1, "v_mm_per_us": 9.899e-5}"#,
        r#"{"grain": 1, "v_mm_per_us": 1.0}, {"grain": 1, "v_mm_per_us": -0.9999}"#,
    );
    let b = with(&dir, "both.json", &both);
    let ran = Tool::Sim.run_within(20.0, &["check", &b]).ok();
    assert!(!ran.stdout().contains("Hertz's law"), "{}", ran.stdout());
    // A third of the radius: a warning, and the run.
    let soft = with(&dir, "soft.json", &STEEL.replace("9.899e-5", "0.01"));
    let out = dir.str("soft.parquet");
    let ran = Tool::Sim
        .run_within(60.0, &["run", &soft, "-q", "-o", &out])
        .ok();
    assert!(
        ran.stderr().contains("warning") && ran.stderr().contains("0.36× the radius"),
        "{}",
        ran.stderr()
    );
    let note = Tool::Sim.run_within(20.0, &["check", &soft]).ok().stdout();
    assert!(note.contains("Hertz's law assumes overlaps"), "{note}");
}

/// Memory is part of "refuse before you spend": N = 10⁶ × `--members
/// 4096` (`run`) and N = 2·10⁷ × 4096 (`check`), which need ≈ 630 GB and
/// ≈ 12 TB, past any test machine, are one line at once, before anything
/// is allocated, and leave nothing (no `.NAME.tmp-PID`).
#[test]
fn runs_past_the_memory_available_are_refused_before_anything_is_allocated() {
    let dir = WorkDir::new();
    let million = with(
        &dir,
        "million.json",
        &STEEL.replace("\"count\": 38", "\"count\": 1000000"),
    );
    let started = std::time::Instant::now();
    refused(
        &dir,
        &million,
        &["--members", "4096"],
        &[
            "refused before the first step",
            "of memory",
            "4096 members × 1000000 grains",
            "available",
            "--allow-large",
        ],
    );
    let huge = with(
        &dir,
        "huge.json",
        &STEEL
            .replace("\"count\": 38", "\"count\": 20000000")
            .replace(
                "\"dt_us\": \"auto\"",
                "\"ensemble\": {\"members\": 4096}, \"dt_us\": \"auto\"",
            ),
    );
    refused(&dir, &huge, &[], &["of memory", "available"]);
    Tool::Sim
        .run_within(20.0, &["check", &huge])
        .one_line_error(
            Tool::Sim,
            &["huge.json", "building it takes", "chain-sim plan"],
        );
    assert!(
        started.elapsed().as_secs_f64() < 20.0,
        "the refusals took {:?}",
        started.elapsed()
    );
    // The plan line says what a run holds.
    let plan = Tool::Sim
        .run_within(20.0, &["check", &with(&dir, "c.json", STEEL)])
        .ok()
        .stdout();
    let v: serde_json::Value = serde_json::from_str(&plan).unwrap();
    assert!(
        v["cost"]["plan"].as_str().unwrap().contains("of memory"),
        "{plan}"
    );
    assert!(v["cost"]["memory_bytes_estimate"].as_u64().unwrap() > 16 << 20);
}
