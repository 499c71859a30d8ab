//! The presets: built by the generator (`chain_sim::presets::generate`),
//! committed as `pipelines/presets/*.json`. The two must be the same set
//! of files with the same values, and the generated configs must be the
//! systems of the paper on their clocks.

use std::collections::BTreeMap;

use chain_sim::presets::{self, generate};
use chain_sim::{Chain, RunConfig};
use chain_testkit::repo_root;

/// Every committed file is what the generator builds (as JSON values:
/// formatting aside), and there is no file without a preset or preset
/// without a file. After a change to the generator:
/// `chain-sim presets --write-to pipelines/presets`.
#[test]
fn the_generator_reproduces_every_committed_preset() {
    let dir = repo_root().join("pipelines/presets");
    let mut committed = BTreeMap::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|x| x == "json") {
            let name = path.file_stem().unwrap().to_string_lossy().into_owned();
            let text = std::fs::read_to_string(&path).unwrap();
            let value: serde_json::Value =
                serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            committed.insert(name, value);
        }
    }
    let generated: BTreeMap<String, serde_json::Value> = presets::all()
        .iter()
        .map(|p| {
            (
                p.name.clone(),
                serde_json::from_str(&p.json()).expect("generated JSON parses"),
            )
        })
        .collect();
    let missing: Vec<_> = generated
        .keys()
        .filter(|k| !committed.contains_key(*k))
        .collect();
    let extra: Vec<_> = committed
        .keys()
        .filter(|k| !generated.contains_key(*k))
        .collect();
    assert!(
        missing.is_empty() && extra.is_empty(),
        "files missing: {missing:?}; files without a preset: {extra:?} \
         (run `chain-sim presets --write-to pipelines/presets`)"
    );
    for (name, value) in &generated {
        assert_eq!(
            &committed[name], value,
            "pipelines/presets/{name}.json differs from the generator \
             (run `chain-sim presets --write-to pipelines/presets`)"
        );
    }
    assert_eq!(generated.len(), 48);
}

/// The families of `presets::study`, the next study's physics.
const STUDY: [&str; 6] = [
    "precompressed-",
    "damped-",
    "gravity-column-",
    "power-law-",
    "interface-",
    "driven-",
];

/// Every preset parses as a config and builds a chain; the names say what
/// the configs hold.
#[test]
fn names_match_the_systems() {
    for preset in presets::all() {
        let config = RunConfig::from_json(&preset.json(), &preset.name).unwrap();
        assert_eq!(config, preset.config, "{}: JSON round trip", preset.name);
        let chain = Chain::from_config(&config, &preset.name).unwrap();
        let n = chain.len();
        let name = preset.name.as_str();
        if let Some(d) = name.strip_prefix("steel-n38-dw-") {
            assert_eq!(n, 38);
            let d: f64 = d.parse().unwrap();
            assert_eq!(chain.contact(0).d_mm_us2_per_mg, Some(d), "{name}");
            assert_eq!(chain.contact(n).d_mm_us2_per_mg, Some(d), "{name}");
        } else if let Some(n_text) = name.strip_prefix("sweep-dw19-n") {
            assert_eq!(n, n_text.parse::<usize>().unwrap());
            assert_eq!(chain.contact(n).d_mm_us2_per_mg, Some(generate::RUBBER_D_W));
        } else if let Some(n_text) = name.strip_prefix("sweep-steel-n") {
            assert_eq!(n, n_text.parse::<usize>().unwrap());
            assert_eq!(
                chain.contact(0).d_mm_us2_per_mg,
                chain.contact(1).d_mm_us2_per_mg
            );
        } else if let Some(slug) = name.strip_prefix("homogeneous-n38-") {
            assert_eq!(n, 38);
            assert!(
                chain
                    .materials
                    .iter()
                    .all(|m| m.slug.as_deref() == Some(slug))
            );
            // Walls of the grains' material: D_w = D_g.
            assert_eq!(
                chain.contact(0).d_mm_us2_per_mg,
                chain.contact(1).d_mm_us2_per_mg
            );
        } else if name.starts_with("toy-") {
            let soft: u32 = chain
                .grains
                .iter()
                .zip(&chain.materials)
                .filter(|(_, m)| m.slug.as_deref() == Some("rubber-hard"))
                .map(|(g, _)| g.count)
                .sum();
            assert_eq!(n, 36 + soft as usize, "{name}");
            assert_eq!(chain.v0[0], generate::KICK_MM_PER_US);
            assert_eq!(chain.v0[n - 1], -generate::KICK_MM_PER_US);
        } else if let Some(what) = STUDY.iter().find(|f| name.starts_with(*f)) {
            assert_eq!(n, 38, "{name}");
            let physics = chain.physics();
            match *what {
                "precompressed-" => assert!(chain.loads.precompression.is_some()),
                "damped-" => assert!(!physics.is_conservative()),
                "gravity-column-" => assert!(physics.gravity() > 0.0),
                "power-law-" => assert!((0..=n).all(|k| physics.law(k).exponent == 2.5)),
                "driven-" => {
                    assert!(chain.loads.precompression.is_some());
                    assert_eq!(physics.drives().len(), 1);
                    assert_eq!(physics.drives()[0].slot, 0, "{name}: the left wall");
                    assert!(chain.v0.iter().all(|v| *v == 0.0), "{name}: not kicked");
                    continue;
                }
                _ => {
                    assert_eq!(
                        physics.law(19).exponent,
                        1.5,
                        "{name}: the interface is Hertz"
                    );
                    assert_eq!(physics.law(20).exponent, 2.5, "{name}");
                }
            }
        } else {
            panic!("{name}: a preset of no known family");
        }
        assert_eq!(
            chain.v0[0],
            generate::KICK_MM_PER_US,
            "{name}: grain 1 is kicked with v0"
        );
    }
}

/// The run length and sampling of every homogeneous preset are the steel
/// ones times its clock factor (the record `chain.run.clock` carries and
/// `chain-sim clock` prints), to the 10 significant digits the files keep:
/// the same number of samples for every material.
#[test]
fn homogeneous_presets_run_on_their_clock() {
    let mut seen = 0;
    for preset in presets::all() {
        let chain = Chain::from_config(&preset.config, &preset.name).unwrap();
        if STUDY.iter().any(|f| preset.name.starts_with(f)) {
            continue;
        }
        let Some(clock) = chain.clock() else {
            assert!(preset.name.starts_with("toy-"), "{}", preset.name);
            continue;
        };
        let c = &preset.config;
        for (got, steel) in [
            (c.t_end_us, generate::STEEL_T_END_US),
            (c.sample_every_us, generate::STEEL_SAMPLE_EVERY_US),
        ] {
            // Rounding to 10 significant digits moves a value by ≤ 5e-10.
            let rel = got / (steel * clock.factor) - 1.0;
            assert!(
                rel.abs() <= 5e-10,
                "{}: {got} vs {steel} × {}",
                preset.name,
                clock.factor
            );
        }
        assert_eq!(
            (c.t_end_us / c.sample_every_us).round(),
            generate::STEEL_T_END_US / generate::STEEL_SAMPLE_EVERY_US,
            "{}",
            preset.name
        );
        if preset.name.starts_with("homogeneous-") {
            seen += 1;
        } else {
            assert_eq!(clock.factor, 1.0, "{}: steel grains", preset.name);
        }
    }
    assert_eq!(seen, chain_sim::materials::table().len());
}
