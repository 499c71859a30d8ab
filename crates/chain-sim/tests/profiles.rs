//! Profiles along a segment (`chain_sim::taper_radius`): a taper's radii are
//! R_1·q^{i−1} exactly in the record; a tapered segment, a segment with
//! intruders and a `mass_mg` equal to ρ·(4/3)πR³ each integrate bit for bit
//! as the same chain spelled out grain by grain.

use chain_sim::{RunConfig, Simulation};

const WALLS: &str = r#""walls": {"left": {"material": "stainless-steel"}, "right": {"d_w": 19.0}},
    "kicks": [{"grain": 1, "v_mm_per_us": 1e-4}], "t_end_us": 300.0, "sample_every_us": 5.0"#;

fn sim(grains: &str) -> Simulation {
    let cfg =
        RunConfig::from_json(&format!(r#"{{"grains": [{grains}], {WALLS}}}"#), "test").unwrap();
    Simulation::new(&cfg, "test").unwrap()
}

/// The final x and v of member 0, after the whole run.
fn end_state(mut s: Simulation) -> (Vec<f64>, Vec<f64>) {
    while s.has_next() {
        s.advance_to_next_sample("test").unwrap();
    }
    let n = s.chain.len();
    let (mut x, mut v) = (vec![0.0; n], vec![0.0; n]);
    s.member_x(0, &mut x);
    s.member_v(0, &mut v);
    (x, v)
}

fn steel(count: usize, radius: f64, extra: &str) -> String {
    format!(
        r#"{{"count": {count}, "radius_mm": {radius:?}, "material": "stainless-steel"{extra}}}"#
    )
}

#[test]
fn a_taper_is_its_grains_spelled_out() {
    let q: f64 = 0.93;
    let tapered = sim(&steel(12, 6.0, r#", "taper": {"ratio": 0.93}"#));
    let record = tapered.chain.grains.clone();
    let radii: Vec<f64> = record
        .iter()
        .flat_map(|g| std::iter::repeat_n(g.radius_mm, g.count as usize))
        .collect();
    let exact: Vec<f64> = (0..12)
        .map(|i| chain_sim::taper_radius(6.0, q, i))
        .collect();
    assert_eq!(radii, exact);
    for (i, r) in radii.iter().enumerate() {
        let closed = 6.0 * q.powf(i as f64);
        assert!((r / closed - 1.0).abs() < 1e-15, "{i}: {r} vs {closed}");
    }
    let spelled: Vec<String> = exact.iter().map(|r| steel(1, *r, "")).collect();
    let spelled = sim(&spelled.join(", "));
    assert_eq!(end_state(tapered), end_state(spelled));
}

#[test]
fn intruders_are_the_segment_split_where_they_sit() {
    let with = sim(&steel(
        8,
        4.0,
        r#", "intruders": [{"grain": 3, "mass_mg": 50.0}, {"grain": 6, "radius_mm": 6.0}]"#,
    ));
    let masses = with.chain.physics().masses().to_vec();
    assert_eq!(masses[2], 50.0);
    assert!(masses[5] > masses[0] * 3.0, "the R = 6 intruder is heavier");
    let spelled = sim(&[
        steel(2, 4.0, ""),
        steel(1, 4.0, r#", "mass_mg": 50.0"#),
        steel(2, 4.0, ""),
        steel(1, 6.0, ""),
        steel(2, 4.0, ""),
    ]
    .join(", "));
    assert_eq!(end_state(with), end_state(spelled));
}

#[test]
fn a_mass_given_as_the_density_gives_is_the_same_chain() {
    let plain = sim(&steel(6, 6.0, ""));
    let m = plain.chain.physics().masses()[0];
    let given = sim(&steel(6, 6.0, &format!(r#", "mass_mg": {m:?}"#)));
    assert_eq!(
        given.chain.physics().masses(),
        plain.chain.physics().masses()
    );
    assert_eq!(end_state(plain), end_state(given));
}

/// A disordered chain is rerun from its record alone: the config as the
/// record keeps it (serialised) draws the same radii and masses, bit for
/// bit; another seed draws others.
#[test]
fn seeded_disorder_reruns_from_its_record() {
    let config = |seed: u64| {
        let grains = steel(
            10,
            6.0,
            &format!(
                r#", "disorder": {{"of": "mass", "distribution": "normal", "width": 0.1, "seed": {seed}}}"#
            ),
        );
        RunConfig::from_json(&format!(r#"{{"grains": [{grains}], {WALLS}}}"#), "test").unwrap()
    };
    let first = Simulation::new(&config(5), "test").unwrap();
    let masses = first.chain.physics().masses().to_vec();
    let kept = serde_json::to_string(&config(5)).unwrap();
    let again = Simulation::new(&RunConfig::from_json(&kept, "record").unwrap(), "record").unwrap();
    assert_eq!(again.chain.physics().masses(), &masses[..]);
    assert_eq!(again.chain.grains, first.chain.grains);
    let other = Simulation::new(&config(6), "test").unwrap();
    assert_ne!(other.chain.physics().masses(), &masses[..]);
    assert!(masses.windows(2).all(|w| w[0] != w[1]));
}
