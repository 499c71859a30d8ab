//! The run description's JSON Schema (`chain-sim schema`) against the
//! parser it is derived from: every preset and every committed preset file
//! is valid; what the parser refuses for its shape (an unknown key at any
//! depth, a wrong type, a value outside an enumeration) the schema refuses
//! too; the hand-written parts (`dt_us`, `at_us`, the drives) match the
//! types they describe.

use chain_sim::RunConfig;
use chain_sim::{presets, schema};
use chain_testkit::{Tool, repo_root};
use serde_json::{Value, json};

fn validator() -> jsonschema::Validator {
    jsonschema::validator_for(&schema::run_description())
        .expect("the schema is a valid JSON Schema")
}

fn errors(v: &jsonschema::Validator, config: &Value) -> Vec<String> {
    v.iter_errors(config)
        .map(|e| format!("{}: {e}", e.instance_path()))
        .collect()
}

#[test]
fn every_preset_is_valid() {
    let v = validator();
    let mut bad = Vec::new();
    for p in presets::all() {
        let config: Value = serde_json::from_str(&p.json()).unwrap();
        for e in errors(&v, &config) {
            bad.push(format!("preset {}: {e}", p.name));
        }
    }
    assert!(presets::all().len() > 20, "the presets are listed");
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn every_committed_preset_file_is_valid() {
    let v = validator();
    let dir = repo_root().join("pipelines/presets");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "json") {
            let config: Value =
                serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
            let e = errors(&v, &config);
            assert!(e.is_empty(), "{}: {}", path.display(), e.join("; "));
            n += 1;
        }
    }
    assert_eq!(n, presets::all().len());
}

#[test]
fn the_command_prints_the_schema() {
    let out = Tool::Sim.run(&["schema"]).ok().stdout();
    let printed: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(printed, schema::run_description());
    assert_eq!(
        printed["$schema"],
        "https://json-schema.org/draft/2020-12/schema"
    );
    assert_eq!(printed["additionalProperties"], false);
    let required: Vec<&str> = printed["required"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_str().unwrap())
        .collect();
    assert_eq!(required, ["grains", "walls", "t_end_us", "sample_every_us"]);
    assert_eq!(printed["properties"]["dt_us"]["default"], "auto");
}

fn base() -> Value {
    json!({
        "grains": [{"count": 3, "radius_mm": 6.0, "material": "stainless-steel"}],
        "walls": {"left": {"material": "rubber-hard"}, "right": {"d_w": 19.0}},
        "kicks": [{"grain": 1, "v_mm_per_us": 1e-4}],
        "t_end_us": 100.0,
        "sample_every_us": 10.0
    })
}

/// `base()` with the value at JSON pointer `at` (its parent existing) set.
fn with(at: &str, value: Value) -> Value {
    let mut config = base();
    let (parent, key) = at.rsplit_once('/').unwrap();
    let slot = config.pointer_mut(parent).unwrap();
    match slot {
        Value::Object(m) => {
            m.insert(key.to_owned(), value);
        }
        Value::Array(a) => a[key.parse::<usize>().unwrap()] = value,
        _ => panic!("{at}: no parent"),
    }
    config
}

fn parses(config: &Value) -> bool {
    RunConfig::from_json(&config.to_string(), "test.json").is_ok()
}

#[test]
fn schema_and_parser_agree_on_shapes() {
    let v = validator();
    let accepted = [
        base(),
        with("/dt_us", json!("auto")),
        with("/dt_us", json!(1e-5)),
        with(
            "/grains/0/material",
            json!({"youngs_gpa": 193.0, "poisson": 0.3, "density_mg_per_mm3": 8.0}),
        ),
        with(
            "/grains/0",
            json!({"repeat": 2, "grains": [{"count": 1, "radius_mm": 6.0, "material": "pvc"}]}),
        ),
        with("/walls/left", json!({"free": true})),
        with("/ensemble", json!({"members": 4})),
        with(
            "/damping",
            json!({"model": "viscoelastic", "restitution": 0.9}),
        ),
        with("/gravity_mm_per_us2", Value::Null),
        with("/$schema", json!("./run.schema.json")),
        with(
            "/grains/0/disorder",
            json!({"of": "mass", "distribution": "lognormal", "width": 0.1, "seed": 1}),
        ),
        with(
            "/initial_state",
            json!({"from": "a.parquet", "at_us": "last"}),
        ),
        with(
            "/drives",
            json!([{"target": "left-wall", "velocity": {"sine": {"amplitude": 1e-4, "frequency_hz": 1000}}, "to_us": 50}]),
        ),
    ];
    for config in &accepted {
        assert!(
            errors(&v, config).is_empty(),
            "schema refuses {config}: {:?}",
            errors(&v, config)
        );
        // Parsed, not yet run: `initial_state` names a file read later.
        assert!(parses(config), "parser refuses {config}");
    }
    let refused = [
        with("/colour", json!("blue")),
        with("/grains/0/colour", json!("blue")),
        with("/walls/left/colour", json!("blue")),
        with("/kicks/0/colour", json!(1)),
        with(
            "/grains/0/material",
            json!({"youngs_gpa": 1.0, "poisson": 0.3, "density_mg_per_mm3": 1.0, "x": 1}),
        ),
        with("/grains/0/material", json!(7)),
        with("/grains/0/count", json!("three")),
        with("/grains/0", json!({"repeat": 2, "grains": [], "extra": 1})),
        with("/dt_us", json!("fast")),
        with("/t_end_us", json!("long")),
        with("/ensemble", json!({"members": 4, "size": 2})),
        with("/damping", json!({"model": "coulomb", "gamma": 1.0})),
        with(
            "/grains/0/disorder",
            json!({"of": "colour", "distribution": "normal", "width": 0.1, "seed": 1}),
        ),
        with(
            "/initial_state",
            json!({"from": "a.parquet", "at_us": "first"}),
        ),
        with(
            "/drives",
            json!([{"target": "left-wall", "frozen": true, "colour": 1}]),
        ),
        with(
            "/drives",
            json!([{"target": "left-wall", "velocity": {"sine": {"amplitude": 1, "hz": 1}}}]),
        ),
    ];
    for config in &refused {
        assert!(!errors(&v, config).is_empty(), "schema takes {config}");
        let parsed = RunConfig::from_json(&config.to_string(), "test.json");
        // The parser refuses the shape itself, or (drives, enumerations)
        // when it checks the values: either way the config does not run.
        let checked =
            parsed.and_then(|c| chain_sim::Chain::from_config(&c, "test.json").map(|_| ()));
        assert!(checked.is_err(), "parser takes {config}");
    }
    let missing = {
        let mut c = base();
        c.as_object_mut().unwrap().remove("walls");
        c
    };
    assert!(!errors(&v, &missing).is_empty() && !parses(&missing));
}

/// The schema's property names of the `$defs` entry `name`.
fn properties(schema: &Value, name: &str) -> Vec<String> {
    let mut keys: Vec<String> = schema["$defs"][name]["properties"]
        .as_object()
        .unwrap_or_else(|| panic!("no $defs/{name}"))
        .keys()
        .cloned()
        .collect();
    keys.sort();
    keys
}

fn keys(v: &Value) -> Vec<String> {
    let mut keys: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
    keys.sort();
    keys
}

#[test]
fn the_drive_mirror_has_the_records_fields() {
    // A drive with every field given, through chain-io's own type: its
    // keys are the fields the record serialises.
    let full = json!({
        "target": 3,
        "displacement": {"sine": {"amplitude": 1e-4, "frequency_hz": 100.0, "phase": 0.5}, "poly": [0.0, 1.0]},
        "velocity": {"poly": [1e-5]},
        "frozen": true,
        "from_us": 1.0,
        "to_us": 2.0
    });
    let record: chain_io::DriveRecord = serde_json::from_value(full.clone()).unwrap();
    let back = serde_json::to_value(&record).unwrap();
    let s = schema::run_description();
    assert_eq!(properties(&s, "Drive"), keys(&back));
    assert_eq!(properties(&s, "Motion"), keys(&back["displacement"]));
    assert_eq!(properties(&s, "Sine"), keys(&back["displacement"]["sine"]));
    let v = validator();
    assert!(errors(&v, &with("/drives", json!([full]))).is_empty());
}

#[test]
fn a_schema_key_is_read_past_and_not_recorded() {
    let config = with("/$schema", json!("./run.schema.json"));
    let parsed = RunConfig::from_json(&config.to_string(), "test.json").unwrap();
    assert_eq!(parsed.schema.as_deref(), Some("./run.schema.json"));
    let back = serde_json::to_value(&parsed).unwrap();
    assert!(back.get("$schema").is_none(), "{back}");
    assert_eq!(
        schema::run_description()["properties"]["$schema"]["type"],
        json!(["string", "null"])
    );
}
