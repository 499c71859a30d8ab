//! docs/analyses.md is the human description of the analysis tables; this
//! checks it against the code: every table of `chain_io::tables` has a
//! section whose column table lists the contract's columns with their
//! types, in order, and every result field an analysis writes is in the
//! section's result table (and nothing else is) — for one member and for an
//! ensemble (its extra fields, what it pools) — and the reduction's section
//! lists its naming rule and result fields.

mod common;

use std::collections::{BTreeMap, BTreeSet};

use chain_analyze::Contacts;
use chain_analyze::Energy;
use chain_analyze::Fluctuation;
use chain_analyze::Impulse;
use chain_analyze::Lyapunov;
use chain_analyze::Spectrum;
use chain_analyze::Vmax;
use chain_analyze::Walls;
use chain_analyze::{Analysis, Context, RangeSpec, run_in_memory};
use chain_analyze::{Ergodicity, ErgodicityOptions};
use chain_analyze::{KeDensity, Normalize};
use chain_analyze::{Scale, Velocities};
use chain_analyze::{SummaryOptions, summarize};
use chain_analyze::{Transmission, TransmissionOptions};
use chain_analyze::{Waves, WavesOptions, radii};
use chain_io::{Frame, RunRecord, TrajectoryReader, tables};
use chain_testkit::repo_root;
use chain_testkit::synthetic::{Sample, kick, run};

/// What one `## NAME …` section of the page documents.
#[derive(Debug, Default)]
struct Section {
    /// `| column | type | meaning |` rows: (name, type).
    columns: Vec<(String, String)>,
    /// The names in the first cell of `| result | meaning |` rows.
    results: BTreeSet<String>,
    /// `| pooled | meaning |`: the fields of an ensemble's `pooled` object.
    pooled: BTreeSet<String>,
    /// `| pooled result | meaning |`: result fields of a pooled histogram.
    pooled_results: BTreeSet<String>,
    /// `| ensemble result | meaning |`: the fields every ensemble adds.
    ensemble_results: BTreeSet<String>,
}

/// The cells of a Markdown table row (`\|` is a literal bar).
fn cells(line: &str) -> Vec<String> {
    line.replace("\\|", "\u{1}")
        .trim()
        .trim_matches('|')
        .split('|')
        .map(|c| c.trim().replace('\u{1}', "|"))
        .collect()
}

/// `` `a_{left,right}_b`, `c` `` → a_left_b, a_right_b, c.
fn names(cell: &str) -> Vec<String> {
    let mut out = Vec::new();
    for quoted in cell.split('`').skip(1).step_by(2) {
        match (quoted.find('{'), quoted.find('}')) {
            (Some(open), Some(close)) => {
                for alt in quoted[open + 1..close].split(',') {
                    out.push(format!("{}{alt}{}", &quoted[..open], &quoted[close + 1..]));
                }
            }
            _ => out.push(quoted.to_owned()),
        }
    }
    out
}

fn sections() -> BTreeMap<String, Section> {
    let text = std::fs::read_to_string(repo_root().join("docs/analyses.md")).unwrap();
    let mut out: BTreeMap<String, Section> = BTreeMap::new();
    let mut current: Option<String> = None;
    // Which table a `|` line belongs to: its header's first cell.
    let mut table: Option<String> = None;
    for line in text.lines() {
        if let Some(h) = line.strip_prefix("## ") {
            current = h.split_whitespace().next().map(str::to_owned);
            table = None;
            continue;
        }
        if !line.starts_with('|') {
            table = None;
            continue;
        }
        let row = cells(line);
        if row[0].starts_with("---") {
            continue;
        }
        let Some(head) = &table else {
            table = Some(row[0].clone());
            continue;
        };
        let Some(name) = &current else { continue };
        let section = out.entry(name.clone()).or_default();
        match head.as_str() {
            "column" => {
                let col = names(&row[0]);
                assert_eq!(col.len(), 1, "one column per row: {line}");
                section.columns.push((col[0].clone(), row[1].clone()));
            }
            "result" => section.results.extend(names(&row[0])),
            "pooled" => section.pooled.extend(names(&row[0])),
            "pooled result" => section.pooled_results.extend(names(&row[0])),
            "ensemble result" => section.ensemble_results.extend(names(&row[0])),
            _ => {}
        }
    }
    out
}

#[test]
fn every_table_is_documented_with_its_contract() {
    let docs = sections();
    for spec in tables::ALL {
        let section = docs
            .get(spec.name)
            .unwrap_or_else(|| panic!("docs/analyses.md has no section `## {}`", spec.name));
        let want: Vec<(String, String)> = spec
            .columns
            .iter()
            .map(|c| (c.name.to_owned(), c.ty.doc_name().to_owned()))
            .collect();
        assert_eq!(
            section.columns, want,
            "docs/analyses.md, `## {}`: the column table differs from chain_io::tables",
            spec.name
        );
    }
    // The reduction's columns follow a rule, documented as such.
    let rule: Vec<(String, String)> = tables::ensemble::COLUMN_RULE
        .iter()
        .map(|(n, t, _)| (n.to_string(), t.to_string()))
        .collect();
    assert_eq!(
        docs[tables::ensemble::NAME].columns,
        rule,
        "docs/analyses.md, `## ensemble`: the column rule differs from chain_io::tables::ensemble"
    );
    for (name, section) in &docs {
        assert!(
            section.columns.is_empty()
                || tables::ALL.iter().any(|s| s.name == name)
                || name == tables::ensemble::NAME,
            "docs/analyses.md documents columns of `{name}`, which is no table of chain_io::tables"
        );
    }
}

/// Three grains between walls, kicked, 41 samples 1 µs apart: every
/// analysis has something in every range.
fn chain() -> (RunRecord, Vec<Sample>) {
    let mut r = run(&[1.0, 2.0, 1.0], &[3.0, 5.0, 5.0, 3.0], 1.0, 40.0, None);
    kick(&mut r, 1, 0.5);
    let samples = (0..=40)
        .map(|i| {
            let w = 0.3 * i as f64;
            let x = vec![-0.01 * w.cos(), 0.01 * w.sin(), 0.01 * w.cos()];
            let v = vec![0.3 * w.sin(), 0.3 * w.cos(), -0.3 * w.sin()];
            (i as f64, x, v)
        })
        .collect();
    (r, samples)
}

/// `waves` on [`chain`] (three grains: no margin), the radii from its record.
fn new_waves(ctx: &Context) -> Waves {
    let opts = WavesOptions {
        margin: 0,
        ..Default::default()
    };
    Waves::new(ctx, &radii(&chain().0), opts).unwrap()
}

/// `transmission` on [`chain`] (masses 1, 2, 1: two changes, so the
/// interface is named).
fn new_transmission(ctx: &Context) -> Transmission {
    let opts = TransmissionOptions {
        interface: Some(1),
        ..Default::default()
    };
    Transmission::new(ctx, &chain().0, opts).unwrap()
}

/// `lyapunov` (of an ensemble only: [`ensemble_chain`], whose member 1 is
/// 1 % off member 0 from the start: the fit runs to d = 1).
fn new_lyapunov(ctx: &Context) -> Lyapunov {
    Lyapunov::new(ctx, 0.0, 1.0).unwrap()
}

/// The context of [`ensemble_chain`].
fn ensemble_ctx() -> Context {
    let (r, samples) = ensemble_chain();
    Context::new("docs", &r, samples.len() as u64)
}

/// The keys of the result object `analysis` writes for [`chain`].
fn result_keys<A: Analysis>(make: impl FnOnce(&Context) -> A) -> BTreeSet<String> {
    let (r, samples) = chain();
    let ctx = Context::new("docs", &r, samples.len() as u64);
    let mut analysis = make(&ctx);
    let frames = samples.iter().enumerate().map(|(i, (t, x, v))| Frame {
        index: i as u64,
        t_us: *t,
        member: 0,
        slot: 0,
        x_mm: x,
        v_mm_per_us: v,
        scalars: Default::default(),
        energies: None,
    });
    let (_, results) = run_in_memory(&mut analysis, frames).unwrap();
    match serde_json::to_value(&results).unwrap() {
        serde_json::Value::Object(map) => map.keys().cloned().collect(),
        other => panic!("a result object, not {other}"),
    }
}

#[test]
fn every_result_field_written_is_documented() {
    let whole = |c: &Context| RangeSpec::Whole.resolve(c).unwrap();
    let written: Vec<(&str, BTreeSet<String>)> = vec![
        ("energy", result_keys(Energy::new)),
        (
            "ke-density",
            result_keys(|c| KeDensity::new(c, Normalize::Kick, 1).unwrap()),
        ),
        ("vmax", result_keys(|_| Vmax::new())),
        (
            "fluctuation",
            result_keys(|c| Fluctuation::new(c, 10.0).unwrap()),
        ),
        (
            "velocities",
            result_keys(|c| Velocities::new(c, whole(c), 5, Scale::Mass, None).unwrap()),
        ),
        ("contacts", result_keys(|c| Contacts::new(c, whole(c)))),
        (
            "forces",
            result_keys(|c| chain_analyze::Forces::new(c, whole(c), vec![0, 3]).unwrap()),
        ),
        ("impulse", result_keys(|c| Impulse::new(c, whole(c)))),
        (
            "spectrum",
            result_keys(|c| Spectrum::new(c, 2, whole(c), 0.0).unwrap()),
        ),
        (
            "walls",
            result_keys(|c| Walls::new(c, Some(tables::walls::Wall::Right))),
        ),
        (
            "ergodicity",
            result_keys(|c| Ergodicity::new(c, ErgodicityOptions::default()).unwrap()),
        ),
        ("waves", result_keys(new_waves)),
        ("lyapunov", keys(&ensemble_result(new_lyapunov))),
        ("transmission", result_keys(new_transmission)),
    ];
    let docs = sections();
    assert_eq!(
        written.iter().map(|(n, _)| *n).collect::<Vec<_>>(),
        tables::ALL.iter().map(|s| s.name).collect::<Vec<_>>(),
        "every table's analysis is checked"
    );
    for (name, keys) in written {
        assert_eq!(
            docs[name].results, keys,
            "docs/analyses.md, `## {name}`: the result table differs from what the analysis writes"
        );
    }

    // The summary: its top-level fields.
    let dir = chain_testkit::WorkDir::new();
    let path = dir.path("t.parquet");
    let (r, samples) = chain();
    chain_testkit::synthetic::write_trajectory(&path, &r, &samples);
    let reader = TrajectoryReader::open(path.to_str().unwrap()).unwrap();
    let report = summarize(reader, &SummaryOptions::default()).unwrap();
    let keys: BTreeSet<String> = match report.to_value() {
        serde_json::Value::Object(map) => map.keys().cloned().collect(),
        other => panic!("an object, not {other}"),
    };
    assert_eq!(
        docs["summary"].results, keys,
        "docs/analyses.md, `## summary`: the field table differs from what summary prints"
    );
}

/// [`chain`] as an ensemble of two members (member 1 slightly faster).
fn ensemble_chain() -> (RunRecord, Vec<common::EnsembleSample>) {
    let (mut r, samples) = chain();
    common::make_ensemble(&mut r, &[0, 1], 2, 1e-8);
    let samples = samples
        .into_iter()
        .map(|(t, x, v)| {
            let v1: Vec<f64> = v.iter().map(|v| v * 1.01).collect();
            (t, vec![(x.clone(), v), (x, v1)])
        })
        .collect();
    (r, samples)
}

/// The result object `analysis` writes for [`ensemble_chain`].
fn ensemble_result<A: Analysis>(make: impl FnOnce(&Context) -> A) -> serde_json::Value {
    let (r, samples) = ensemble_chain();
    let ctx = Context::new("docs", &r, samples.len() as u64);
    let mut analysis = make(&ctx);
    let ids = [0, 1];
    let (_, results) =
        run_in_memory(&mut analysis, common::ensemble_frames(&ids, &samples)).unwrap();
    serde_json::to_value(&results).unwrap()
}

fn keys(v: &serde_json::Value) -> BTreeSet<String> {
    match v {
        serde_json::Value::Object(map) => map.keys().cloned().collect(),
        other => panic!("an object, not {other}"),
    }
}

#[test]
fn ensemble_results_are_documented() {
    let docs = sections();
    let extra = &docs["Ensembles:"].ensemble_results;
    assert_eq!(
        extra,
        &["members", "per_member", "across_members", "pooled"]
            .map(String::from)
            .into(),
        "docs/analyses.md, `## Ensembles`: the fields an ensemble adds"
    );
    let whole = |c: &Context| RangeSpec::Whole.resolve(c).unwrap();
    let written: Vec<(&str, serde_json::Value)> = vec![
        ("energy", ensemble_result(Energy::new)),
        (
            "ke-density",
            ensemble_result(|c| KeDensity::new(c, Normalize::Kick, 1).unwrap()),
        ),
        ("vmax", ensemble_result(|_| Vmax::new())),
        (
            "fluctuation",
            ensemble_result(|c| Fluctuation::new(c, 10.0).unwrap()),
        ),
        (
            "velocities",
            ensemble_result(|c| {
                Velocities::new(c, whole(c), 5, Scale::Mass, None)
                    .unwrap()
                    .per_member(true)
            }),
        ),
        ("contacts", ensemble_result(|c| Contacts::new(c, whole(c)))),
        ("impulse", ensemble_result(|c| Impulse::new(c, whole(c)))),
        (
            "spectrum",
            ensemble_result(|c| Spectrum::new(c, 2, whole(c), 0.0).unwrap()),
        ),
        (
            "walls",
            ensemble_result(|c| Walls::new(c, Some(tables::walls::Wall::Right))),
        ),
        (
            "ergodicity",
            ensemble_result(|c| Ergodicity::new(c, ErgodicityOptions::default()).unwrap()),
        ),
        ("waves", ensemble_result(new_waves)),
        ("transmission", ensemble_result(new_transmission)),
    ];
    for (name, result) in written {
        let section = &docs[name];
        let mut want = section.results.clone();
        want.extend(["members", "per_member", "across_members"].map(String::from));
        if !section.pooled.is_empty() {
            want.insert("pooled".into());
            assert_eq!(
                keys(&result["pooled"]),
                section.pooled,
                "docs/analyses.md, `## {name}`: the pooled table differs from what it pools"
            );
        }
        assert_eq!(
            keys(&result),
            want,
            "docs/analyses.md, `## {name}`: an ensemble's result fields"
        );
        // Every member's own object has the one-member fields.
        for m in result["per_member"].as_array().unwrap() {
            let mut own = section.results.clone();
            own.insert("member".into());
            assert_eq!(keys(m), own, "`## {name}`: a per_member entry");
        }
    }
    pooled_histogram_results_are_documented(&docs);
    ensemble_summary_is_documented(&docs, extra);
    reduction_results_are_documented(&docs);
}

/// The default pooled histogram: the one-member fields and pooled ones.
fn pooled_histogram_results_are_documented(docs: &BTreeMap<String, Section>) {
    let whole = |c: &Context| RangeSpec::Whole.resolve(c).unwrap();
    let pooled = ensemble_result(|c| Velocities::new(c, whole(c), 5, Scale::Mass, None).unwrap());
    let mut want = docs["velocities"].results.clone();
    want.extend(docs["velocities"].pooled_results.iter().cloned());
    assert_eq!(
        keys(&pooled),
        want,
        "`## velocities`: a pooled histogram's result"
    );
}

/// The summary of an ensemble: the summary's fields and those an ensemble adds.
fn ensemble_summary_is_documented(docs: &BTreeMap<String, Section>, extra: &BTreeSet<String>) {
    let dir = chain_testkit::WorkDir::new();
    let path = dir.path("e.parquet");
    let (r, samples) = ensemble_chain();
    common::write_ensemble(&path, &r, &samples);
    let reader = TrajectoryReader::open(path.to_str().unwrap()).unwrap();
    let report = summarize(reader, &SummaryOptions::default()).unwrap();
    let mut want = docs["summary"].results.clone();
    want.extend(extra.iter().cloned());
    assert_eq!(
        keys(&report.to_value()),
        want,
        "`## summary` of an ensemble"
    );
}

/// The reduction's own result object.
fn reduction_results_are_documented(docs: &BTreeMap<String, Section>) {
    let results = tables::ensemble::Results {
        input_stage: None,
        members: 2,
        member_ids: vec![0, 1],
        keys: 1,
        key_columns: vec![],
        statistics: vec![],
        skipped: vec![],
    };
    assert_eq!(
        keys(&serde_json::to_value(&results).unwrap()),
        docs[tables::ensemble::NAME].results,
        "docs/analyses.md, `## ensemble`: the result table"
    );
}

#[test]
fn the_parser_reads_cells_and_brace_lists() {
    assert_eq!(
        cells("| `a` | f64 | x \\| y |"),
        vec!["`a`", "f64", "x | y"]
    );
    assert_eq!(
        names("`from_us`, `f_{left,right}_mm`"),
        vec!["from_us", "f_left_mm", "f_right_mm"]
    );
}

/// The table "Columns each analysis needs" (section `## many`) says what
/// every analysis' `needs()` declares: `yes`, `no`, or `without E(0)` (x
/// only when some member's reference energy comes from its first sample),
/// checked with E(0) recorded and without.
#[test]
fn the_columns_each_analysis_needs_are_documented() {
    let text = std::fs::read_to_string(repo_root().join("docs/analyses.md")).unwrap();
    let start = text
        .find("| analysis | x | v |")
        .expect("docs/analyses.md has the table `| analysis | x | v |`");
    let documented: BTreeMap<String, (String, String)> = text[start..]
        .lines()
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            let c = cells(l);
            (names(&c[0])[0].clone(), (c[1].clone(), c[2].clone()))
        })
        .collect();
    // Every analysis' needs with E(0) recorded and without.
    let needs = |ctx: &Context| -> Vec<(&'static str, chain_analyze::Needs)> {
        let whole = RangeSpec::Whole.resolve(ctx).unwrap();
        vec![
            ("energy", Analysis::needs(&Energy::new(ctx))),
            (
                "ke-density",
                Analysis::needs(&KeDensity::new(ctx, Normalize::Total, 1).unwrap()),
            ),
            ("vmax", Analysis::needs(&Vmax::new())),
            (
                "fluctuation",
                Analysis::needs(&Fluctuation::new(ctx, 10.0).unwrap()),
            ),
            (
                "velocities",
                Analysis::needs(&Velocities::new(ctx, whole, 5, Scale::Mass, None).unwrap()),
            ),
            ("contacts", Analysis::needs(&Contacts::new(ctx, whole))),
            (
                "forces",
                Analysis::needs(&chain_analyze::Forces::new(ctx, whole, vec![0]).unwrap()),
            ),
            ("impulse", Analysis::needs(&Impulse::new(ctx, whole))),
            (
                "spectrum",
                Analysis::needs(&Spectrum::new(ctx, 2, whole, 0.0).unwrap()),
            ),
            ("walls", Analysis::needs(&Walls::new(ctx, None))),
            (
                "ergodicity",
                Analysis::needs(&Ergodicity::new(ctx, ErgodicityOptions::default()).unwrap()),
            ),
            ("waves", Analysis::needs(&new_waves(ctx))),
            // An ensemble's analysis: its own context.
            ("lyapunov", Analysis::needs(&new_lyapunov(&ensemble_ctx()))),
            ("transmission", Analysis::needs(&new_transmission(ctx))),
        ]
    };
    // chain() records no E(0); the same run with one.
    let (unrecorded, samples) = chain();
    let mut recorded = unrecorded.clone();
    recorded.initial_energy.total_mg_mm2_per_us2 = 1.0;
    let with = Context::new("docs", &recorded, samples.len() as u64);
    let without = Context::new("docs", &unrecorded, samples.len() as u64);
    assert!(!with.needs_first_sample_energy() && without.needs_first_sample_energy());
    let cell = |a: bool, b: bool| match (a, b) {
        (true, true) => "yes",
        (false, false) => "no",
        (false, true) => "without E(0)",
        (true, false) => "only with E(0)",
    };
    let mut seen = Vec::new();
    for ((name, w), (_, wo)) in needs(&with).into_iter().zip(needs(&without)) {
        let (x, v) = documented
            .get(name)
            .unwrap_or_else(|| panic!("docs/analyses.md: no row for `{name}` in the needs table"));
        // The cell's first words; what follows in parentheses is a note.
        let x = x.split(" (").next().unwrap();
        assert_eq!(
            (x, v.as_str()),
            (cell(w.x, wo.x), cell(w.v, wo.v)),
            "docs/analyses.md, the columns `{name}` needs"
        );
        seen.push(name);
    }
    assert_eq!(
        seen,
        tables::ALL.iter().map(|s| s.name).collect::<Vec<_>>(),
        "every table's analysis is checked"
    );
    assert_eq!(
        documented.len(),
        seen.len(),
        "a row for an analysis that is not one"
    );
}
