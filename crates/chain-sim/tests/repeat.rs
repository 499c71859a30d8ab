//! `{"repeat": R, "grains": [...]}` entries of a config (`segments.rs`):
//! the same chain, records and trajectory as the segments written out, and
//! a run record of O(period) records for a periodic chain.

use chain_io::RunRecord;
use chain_sim::{Chain, RunConfig, Simulation};

const STEEL6: &str = r#"{"count": 1, "radius_mm": 6.0, "material": "stainless-steel"}"#;
const STEEL4: &str = r#"{"count": 2, "radius_mm": 4.0, "material": "stainless-steel"}"#;
/// A soft grain whose contact to the right follows F = k δ^2.
const RUBBER3: &str = r#"{"count": 1, "radius_mm": 3.0, "material": "rubber-hard", "exponent": 2.0, "stiffness": 50.0}"#;

fn config(grains: &str) -> String {
    format!(
        r#"{{"grains": {grains}, "walls": {{"left": {{"material": "stainless-steel"}}, "right": {{"d_w": 19.0}}}},
            "kicks": [{{"grain": 1, "v_mm_per_us": 9.899e-5}}], "t_end_us": 60.0, "sample_every_us": 2.0}}"#
    )
}

/// The same chain twice: a head segment, a pattern of three segments
/// repeated `r` times, a tail segment; as a repeat and written out.
fn both(r: usize) -> (String, String) {
    let pattern = [STEEL6, STEEL4, RUBBER3].join(", ");
    let repeat = format!("[{STEEL4}, {{\"repeat\": {r}, \"grains\": [{pattern}]}}, {STEEL6}]");
    let written: Vec<&str> = std::iter::once(STEEL4)
        .chain(std::iter::repeat_n([STEEL6, STEEL4, RUBBER3], r).flatten())
        .chain([STEEL6])
        .collect();
    (
        config(&repeat),
        config(&format!("[{}]", written.join(", "))),
    )
}

fn parse(text: &str) -> RunConfig {
    RunConfig::from_json(text, "test.json").unwrap()
}

fn record(sim: &Simulation, config: &RunConfig, text: &str) -> RunRecord {
    sim.record(config, serde_json::from_str(text).unwrap(), "test.json")
}

#[test]
fn a_repeat_builds_the_chain_of_its_segments_written_out() {
    let (repeat, written) = both(7);
    let (a, b) = (parse(&repeat), parse(&written));
    assert_eq!(a.grains.len(), 3);
    assert_eq!(b.grains.len(), 2 + 7 * 3);
    let (ca, cb) = (
        Chain::from_config(&a, "a").unwrap(),
        Chain::from_config(&b, "b").unwrap(),
    );
    assert_eq!(ca.len(), 2 + 7 * 4 + 1);
    assert_eq!(ca.masses(), cb.masses());
    assert_eq!(ca.prefactors(), cb.prefactors());
    assert_eq!(ca.grains, cb.grains);
    assert_eq!(ca.contacts, cb.contacts);
    assert_eq!(ca.v0, cb.v0);
    let (pa, pb) = (ca.physics(), cb.physics());
    for k in 0..=ca.len() {
        assert_eq!(pa.law(k), pb.law(k), "contact {k}");
    }
    // A repeat of one is its list.
    let once = parse(&config(&format!(
        "[{{\"repeat\": 1, \"grains\": [{STEEL6}, {STEEL4}]}}]"
    )));
    let plain = parse(&config(&format!("[{STEEL6}, {STEEL4}]")));
    let (c1, c2) = (
        Chain::from_config(&once, "1").unwrap(),
        Chain::from_config(&plain, "2").unwrap(),
    );
    assert_eq!(
        (c1.masses(), c1.prefactors()),
        (c2.masses(), c2.prefactors())
    );
}

#[test]
fn a_repeat_runs_the_trajectory_of_its_segments_written_out_bit_for_bit() {
    let (repeat, written) = both(4);
    let (a, b) = (parse(&repeat), parse(&written));
    let mut sa = Simulation::new(&a, "a").unwrap();
    let mut sb = Simulation::new(&b, "b").unwrap();
    let n = Chain::from_config(&a, "a").unwrap().len();
    let (mut xa, mut va, mut xb, mut vb) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut samples = 0;
    loop {
        sa.member_x(0, &mut xa);
        sa.member_v(0, &mut va);
        sb.member_x(0, &mut xb);
        sb.member_v(0, &mut vb);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            (bits(&xa), bits(&va)),
            (bits(&xb), bits(&vb)),
            "sample {samples}"
        );
        samples += 1;
        if !sa.has_next() {
            break;
        }
        sa.advance_to_next_sample("a").unwrap();
        sb.advance_to_next_sample("b").unwrap();
    }
    assert!(!sb.has_next() && samples == 31);
    assert!(xa.iter().any(|&x| x != 0.0), "the kick moved the chain");
    // The records agree but for the config as given.
    let (mut ra, rb) = (record(&sa, &a, &repeat), record(&sb, &b, &written));
    assert_ne!(ra.config, rb.config);
    ra.config = rb.config.clone();
    assert_eq!(ra, rb);
}

#[test]
fn a_periodic_chain_has_a_record_of_its_period() {
    // 2 + 3·10⁴·4 + 1 grains: the head run (two 4 mm grains), a block of
    // four strided grain records (the pattern is 6, 4, 4, 3 mm), the tail.
    let (repeat, _) = both(30_000);
    let c = parse(&repeat);
    let sim = Simulation::new(&c, "test.json").unwrap();
    let run = record(&sim, &c, &repeat);
    let text = run.to_metadata().1;
    assert!(text.len() < 20_000, "{} bytes", text.len());
    let back = RunRecord::from_json(&text).unwrap();
    assert_eq!(back.grain_count, 2 + 120_000 + 1);
    let layout: Vec<_> = back
        .grains
        .iter()
        .map(|g| (g.grain, g.count, g.stride))
        .collect();
    assert_eq!(
        layout,
        [
            (1, 2, 1),
            (3, 30_000, 4),
            (4, 30_000, 4),
            (5, 30_000, 4),
            (6, 30_000, 4),
            (120_003, 1, 1)
        ]
    );
    assert!(back.contacts.len() <= 12, "{:?}", back.contacts.len());
    let chain = Chain::from_config(&c, "test.json").unwrap();
    assert_eq!(back.masses_mg(), chain.masses());
    assert_eq!(back.prefactors(), chain.prefactors());
    let physics = chain.physics();
    let recorded = back.chain();
    for k in [0, 1, 2, 3, 4, 5, 6, 7, 60_001, 120_002, 120_003] {
        assert_eq!(recorded.law(k), physics.law(k), "contact {k}");
    }
}

#[test]
fn bad_repeats_are_one_line_naming_the_field() {
    for (grains, field, problem) in [
        (
            format!("[{{\"repeat\": -1, \"grains\": [{STEEL6}]}}]"),
            "grains[0].repeat",
            "must be a whole number ≥ 1",
        ),
        (
            format!(
                "[{STEEL6}, {{\"repeat\": 2, \"grains\": [{STEEL6}, {{\"count\": 0, \"radius_mm\": 1.0, \"material\": \"stainless-steel\"}}]}}]"
            ),
            "grains[1].grains[1].count",
            "must be ≥ 1, got 0",
        ),
        (
            format!(
                "[{{\"repeat\": 2, \"grains\": [{STEEL6}, {{\"count\": 1, \"radius_mm\": \"x\", \"material\": \"stainless-steel\"}}]}}]"
            ),
            "grains[0].grains[1].radius_mm",
            "invalid type",
        ),
        (
            r#"[{"repeat": 2, "grains": [{"count": 1, "radius_mm": 1.0, "material": "unobtainium"}]}]"#.to_owned(),
            "grains[0].grains[0].material",
            "unobtainium",
        ),
        (
            r#"[{"repeat": 2, "grains": [{"count": 1, "radius_mm": 1.0, "material": "stainless-steel", "exponent": 2.0}]}]"#.to_owned(),
            "grains[0].grains[0].stiffness",
            "needs a stiffness",
        ),
        (
            format!("[{{\"repeat\": 9007199254740993, \"grains\": [{STEEL6}]}}]"),
            "grains[0].repeat",
            "this tool handles up to 20000000",
        ),
        (
            "[{\"repeat\": 2, \"grains\": {}}]".to_owned(),
            "grains[0].grains",
            "invalid type: map, expected a sequence",
        ),
    ] {
        let text = config(&grains);
        let err = RunConfig::from_json(&text, "test.json")
            .and_then(|c| Chain::from_config(&c, "test.json"))
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with(&format!("test.json: {field}: ")) && err.contains(problem),
            "{grains}: {err}"
        );
        assert!(!err.contains('\n') && err.chars().count() <= 200, "{err}");
    }
}
