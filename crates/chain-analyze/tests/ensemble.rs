//! Ensembles through the real binaries: every analysis of an ensemble file,
//! member by member, against the same members rerun alone
//! (`chain-sim run --only-member M`), bit for bit; pooling; the reduction
//! (`chain-analyze ensemble`) against hand-computed means, standard
//! deviations and standard errors, and every way its input can be wrong.

mod common;

use std::path::Path;

use arrow_array::{Array, Float64Array, RecordBatch, UInt32Array, UInt64Array};
use chain_io::tables::{self, ensemble};
use chain_io::{ANALYSIS_RESULT_KEY, OutputTarget, RunRecord, TableWriter, derived_properties};
use chain_testkit::{Tool, WorkDir, shell};
use common::*;
use serde_json::Value;

/// Eight steel grains between soft walls, kicked: contacts with the walls
/// within the run, so every analysis has something to measure.
const CHAIN: &str = r#"{
  "grains": [{"count": 8, "radius_mm": 6.0, "material": "stainless-steel"}],
  "walls": {"left": {"d_w": 19.0}, "right": {"d_w": 19.0}},
  "kicks": [{"grain": 1, "v_mm_per_us": 9.899e-5}],
  "dt_us": "auto",
  "t_end_us": 4000.0,
  "sample_every_us": 2.0
}"#;

const K: u32 = 4;

/// The analyses compared, with their options (`OUT` replaced by the output).
const ANALYSES: &[(&str, &[&str])] = &[
    ("vmax", &[]),
    ("energy", &[]),
    ("fluctuation", &["--tau-us", "50"]),
    ("contacts", &["--from-us", "1000"]),
    ("impulse", &["--from-us", "1000"]),
    ("ke-density", &["--stride", "7"]),
    ("ke-density", &["--normalize", "kick"]),
    (
        "velocities",
        &["--per-member", "--v-max", "2e-4", "--bins", "21"],
    ),
    ("spectrum", &["--grain", "3", "--cut-hz", "0"]),
];

/// Every column of a table as raw bits (u64 for every type), by name.
fn bits(t: &Table) -> Vec<(String, Vec<u64>)> {
    t.columns
        .iter()
        .map(|name| {
            let mut out = Vec::new();
            for b in &t.batches {
                let c = b.column_by_name(name).unwrap();
                if let Some(a) = c.as_any().downcast_ref::<Float64Array>() {
                    out.extend(a.values().iter().map(|v| v.to_bits()));
                } else if let Some(a) = c.as_any().downcast_ref::<UInt32Array>() {
                    out.extend(a.values().iter().map(|&v| v as u64));
                } else if let Some(a) = c.as_any().downcast_ref::<UInt64Array>() {
                    out.extend(a.values().iter().copied());
                } else {
                    panic!("{name}: type {}", c.data_type());
                }
            }
            (name.clone(), out)
        })
        .collect()
}

/// The rows of member `m` of a table (every column, as bits).
fn member_rows(t: &Table, m: u32) -> Vec<(String, Vec<u64>)> {
    let all = bits(t);
    let members = &all.iter().find(|(n, _)| n == "member").unwrap().1;
    all.iter()
        .map(|(n, v)| {
            let kept = v
                .iter()
                .zip(members)
                .filter(|(_, mm)| **mm == m as u64)
                .map(|(x, _)| *x)
                .collect();
            (n.clone(), kept)
        })
        .collect()
}

/// A result object without its `member` (a `per_member` entry).
fn without_member(v: &Value) -> Value {
    let mut v = v.clone();
    v.as_object_mut().unwrap().remove("member");
    v
}

fn analyze(dir: &WorkDir, input: &str, analysis: &str, opts: &[&str], out: &str) -> Table {
    let mut args = vec![analysis, input, "-o", out];
    args.extend(opts);
    Tool::Analyze.run_in(dir.root(), &args).ok();
    read_table(&dir.path(out))
}

/// The acceptance test of the ensemble side of chain-analyze: each member of
/// an ensemble file analyses exactly as its run alone.
#[test]
fn every_analysis_of_an_ensemble_equals_its_members_run_alone() {
    let dir = WorkDir::new();
    dir.write("chain.json", CHAIN);
    simulate_ensemble_and_members(&dir);
    let run = chain_io::TrajectoryReader::open(dir.path("ens.parquet").to_str().unwrap())
        .unwrap()
        .run()
        .clone();
    let record = run.ensemble.clone().unwrap();
    let kick = 0.5 * run.masses_mg()[0] * 9.899e-5 * 9.899e-5;
    for (i, (analysis, opts)) in ANALYSES.iter().enumerate() {
        let e = analyze(
            &dir,
            "ens.parquet",
            analysis,
            opts,
            &format!("a{i}-ens.parquet"),
        );
        check_ensemble_shape(&e, analysis);
        let result = e.result();
        let per_member = result["per_member"].as_array().unwrap();
        // Each member is measured against its own record.
        check_against_records(analysis, opts, per_member, &record, kick);
        // The members differ: their E(0) by ε, their trajectories by chaos.
        if *analysis == "vmax" {
            assert_ne!(member_rows(&e, 0)[2].1, member_rows(&e, 1)[2].1);
        }
        check_members_alone(&dir, &e, per_member, i, analysis, opts);
    }
    summary_members_are_their_runs_alone(&dir);
}

/// The ensemble `ens.parquet` of K members and each member alone
/// (`m{m}.parquet`); member m's rows of the ensemble are its run alone's.
fn simulate_ensemble_and_members(dir: &WorkDir) {
    let k = K.to_string();
    let sim = |extra: &[&str], out: &str| {
        let mut args = vec![
            "run",
            "chain.json",
            "--exact",
            "-q",
            "--members",
            &k,
            "--seed",
            "3",
        ];
        args.extend(extra);
        args.extend(["-o", out]);
        Tool::Sim.run_in(dir.root(), &args).ok();
    };
    sim(&[], "ens.parquet");
    for m in 0..K {
        sim(&["--only-member", &m.to_string()], &format!("m{m}.parquet"));
    }
    // The simulator's side: member m's rows are its run alone.
    let ens = read_table(&dir.path("ens.parquet"));
    for m in 0..K {
        let alone = read_table(&dir.path(&format!("m{m}.parquet")));
        assert_eq!(
            member_rows(&ens, m),
            bits(&alone),
            "trajectory of member {m}"
        );
    }
}

/// K members' rows, sorted by key then member, and an ensemble result.
fn check_ensemble_shape(e: &Table, analysis: &str) {
    let members = member_rows(e, 0)[0].1.len();
    assert!(members > 0, "{analysis}: rows of member 0");
    assert_eq!(
        e.rows(),
        members * K as usize,
        "{analysis}: K members' rows"
    );
    // Sorted by key, then member: the member column cycles 0..K.
    let member_col = e.u32("member");
    let key_rows = e.rows() / K as usize;
    let cycle: Vec<u32> = (0..key_rows).flat_map(|_| 0..K).collect();
    assert_eq!(member_col, cycle, "{analysis}: rows by key, then member");
    let result = e.result();
    assert_eq!(result["members"], K, "{analysis}: {result}");
}

/// The per-member results that come from the run record: each member's own.
fn check_against_records(
    analysis: &str,
    opts: &[&str],
    per_member: &[Value],
    record: &chain_io::EnsembleRecord,
    kick: f64,
) {
    for (m, rec) in per_member.iter().zip(&record.per_member) {
        let f = |key: &str| m[key].as_f64().unwrap();
        match (analysis, opts.first()) {
            ("energy", _) => {
                assert_eq!(f("e_ref_mg_mm2_per_us2"), rec.initial_energy_mg_mm2_per_us2);
                assert_eq!(f("reported_max_rel_energy_error"), rec.max_rel_energy_error);
            }
            ("impulse", _) => {
                assert_eq!(
                    f("reported_impulse_left_mg_mm_per_us"),
                    rec.wall_impulse_left_mg_mm_per_us
                );
                assert_eq!(
                    f("reported_impulse_right_mg_mm_per_us"),
                    rec.wall_impulse_right_mg_mm_per_us
                );
            }
            ("ke-density", Some(&"--normalize")) => {
                let want = if rec.member == 0 {
                    kick
                } else {
                    kick * (1.0 + record.perturbation)
                };
                assert_close(f("normalizing_energy_mg_mm2_per_us2"), want, 1e-15);
            }
            _ => {}
        }
    }
}

/// Every member's rows and result in the ensemble table `e` (of analysis
/// number `i`) are its run alone's, bit for bit.
fn check_members_alone(
    dir: &WorkDir,
    e: &Table,
    per_member: &[Value],
    i: usize,
    analysis: &str,
    opts: &[&str],
) {
    for m in 0..K {
        let alone = analyze(
            dir,
            &format!("m{m}.parquet"),
            analysis,
            opts,
            &format!("a{i}-m{m}.parquet"),
        );
        assert_eq!(
            member_rows(e, m),
            bits(&alone),
            "{analysis} {opts:?}: the rows of member {m}"
        );
        assert_eq!(per_member[m as usize]["member"], m);
        assert_eq!(
            without_member(&per_member[m as usize]),
            alone.result(),
            "{analysis} {opts:?}: the results of member {m}"
        );
    }
}

/// summary: each member's object is its run alone's.
fn summary_members_are_their_runs_alone(dir: &WorkDir) {
    let s: Value = serde_json::from_str(
        &Tool::Analyze
            .run_in(dir.root(), &["summary", "ens.parquet", "--from-us", "1000"])
            .ok()
            .stdout(),
    )
    .unwrap();
    assert_eq!(s["members"], K);
    for m in 0..K {
        let alone: Value = serde_json::from_str(
            &Tool::Analyze
                .run_in(
                    dir.root(),
                    &["summary", &format!("m{m}.parquet"), "--from-us", "1000"],
                )
                .ok()
                .stdout(),
        )
        .unwrap();
        let own = without_member(&s["per_member"][m as usize]);
        for (key, value) in own.as_object().unwrap() {
            assert_eq!(&alone[key], value, "summary of member {m}: {key}");
        }
    }
}

/// The ensemble object: means in the one-member fields, each member's own,
/// the spread of every number; the pooled statistics are those of all the
/// members' samples together.
#[test]
fn ensemble_results_pool_and_average_the_members() {
    let dir = WorkDir::new();
    dir.write("chain.json", CHAIN);
    shell(
        dir.root(),
        "chain-sim run chain.json --exact -q --members 4 --seed 3 -o ens.parquet && \
         for m in 0 1 2 3; do \
           chain-sim run chain.json --exact -q --members 4 --seed 3 --only-member $m \
             -o m$m.parquet; \
           chain-analyze velocities m$m.parquet --v-max 2e-4 --bins 21 -o v$m.parquet; \
           chain-analyze contacts m$m.parquet --from-us 1000 -o c$m.parquet; \
         done && \
         chain-analyze velocities ens.parquet --v-max 2e-4 --bins 21 -o v.parquet && \
         chain-analyze contacts ens.parquet --from-us 1000 -o c.parquet && \
         chain-analyze fluctuation ens.parquet --tau-us 50 -o f.parquet",
    )
    .ok();

    pooled_velocities_sum_the_members(&dir);
    pooled_contacts_are_every_member_sample(&dir);
    pooled_fluctuation_is_every_window(&dir);
}

/// velocities, pooled by default: the counts are the members' summed.
fn pooled_velocities_sum_the_members(dir: &WorkDir) {
    let v = read_table(&dir.path("v.parquet"));
    v.assert_contract(&tables::velocities::SPEC);
    assert!(
        v.u32("member")
            .iter()
            .all(|&m| m == tables::velocities::POOLED)
    );
    let singles: Vec<Table> = (0..4)
        .map(|m| read_table(&dir.path(&format!("v{m}.parquet"))))
        .collect();
    let summed: Vec<u64> = (0..21)
        .map(|i| singles.iter().map(|t| t.u64("count")[i]).sum())
        .collect();
    assert_eq!(v.u64("count"), summed);
    let r: tables::velocities::Results = v.results();
    assert_eq!(r.pooled_members, Some(4));
    let values: u64 = singles
        .iter()
        .map(|t| t.results::<tables::velocities::Results>().values)
        .sum();
    assert_eq!(r.values, values);
    let density = v.f64("density_per_mm_per_us");
    let w = 2.0 * 2e-4 / 21.0;
    assert_close(
        density.iter().sum::<f64>() * w,
        1.0 - r.outside as f64 / values as f64,
        1e-12,
    );
}

/// contacts: the pooled moments over every member-sample.
fn pooled_contacts_are_every_member_sample(dir: &WorkDir) {
    let c = read_table(&dir.path("c.parquet"));
    let stored: tables::contacts::Stored = c.results();
    let e = stored.ensemble().expect("the ensemble form");
    let pooled = e.pooled.expect("pooled statistics");
    let gg: Vec<f64> = (0..4)
        .flat_map(|m| {
            let t = read_table(&dir.path(&format!("c{m}.parquet")));
            let times = t.f64("t_us");
            t.u32("grain_grain")
                .into_iter()
                .zip(times)
                .filter(|(_, t)| *t >= 1000.0 - 1e-9)
                .map(|(g, _)| g as f64)
                .collect::<Vec<_>>()
        })
        .collect();
    let n = gg.len() as f64;
    let mean = gg.iter().sum::<f64>() / n;
    let std = (gg.iter().map(|g| (g - mean) * (g - mean)).sum::<f64>() / n).sqrt();
    assert_eq!(pooled.samples, gg.len() as u64);
    assert_close(pooled.grain_grain_mean, mean, 1e-12);
    assert_close(pooled.grain_grain_std, std, 1e-9);
    // The mean object and its spread, by hand.
    let means: Vec<f64> = e
        .per_member
        .iter()
        .map(|m| m.results.grain_grain_mean)
        .collect();
    let mean_of_means = means.iter().sum::<f64>() / 4.0;
    assert_close(e.mean.grain_grain_mean, mean_of_means, 1e-15);
    let sd = (means
        .iter()
        .map(|x| (x - mean_of_means) * (x - mean_of_means))
        .sum::<f64>()
        / 3.0)
        .sqrt();
    let s = e.across_members["grain_grain_mean"];
    assert_close(s.std.unwrap(), sd, 1e-12);
    assert_close(s.sem.unwrap(), sd / 2.0, 1e-12);
    assert_eq!(s.n, 4);
    // Counts the members share are exact, with no spread.
    assert_eq!(e.mean.samples, e.per_member[0].results.samples);
    assert_eq!(e.across_members["samples"].std, Some(0.0));
}

/// fluctuation: the pooled RMS of σ_K over every window of every member.
fn pooled_fluctuation_is_every_window(dir: &WorkDir) {
    let f = read_table(&dir.path("f.parquet"));
    let sigma = f.f64("sigma_k");
    let rms = (sigma.iter().map(|s| s * s).sum::<f64>() / sigma.len() as f64).sqrt();
    let stored: tables::fluctuation::Stored = f.results();
    let e = stored.ensemble().unwrap();
    let pooled = e.pooled.unwrap();
    assert_eq!(pooled.windows, sigma.len() as u64);
    assert_eq!((pooled.members, e.members), (4, 4));
    assert_close(pooled.sigma_k_rms.unwrap(), rms, 1e-12);
    // The JSON pointer of the figure pipelines reads the ensemble mean.
    let kappa: Vec<f64> = e
        .per_member
        .iter()
        .map(|m| m.results.kappa_final.unwrap())
        .collect();
    assert_close(
        f.result()["kappa_final"].as_f64().unwrap(),
        kappa.iter().sum::<f64>() / 4.0,
        1e-15,
    );
}

// ---------------------------------------------------------------------------
// The reduction.

/// A vmax-shaped per-member table: (t, member, v, grain) rows written as
/// given, with `run` (if any) as its chain.run.
fn vmax_table(path: &Path, rows: &[(f64, u32, f64, u32)], run: Option<&RunRecord>) {
    let mut buf = tables::vmax::Rows::default();
    for &(t_us, member, vmax_mm_per_us, grain) in rows {
        buf.push(tables::vmax::Row {
            t_us,
            member,
            vmax_mm_per_us,
            grain,
        });
    }
    let batch = buf.take_batch().unwrap();
    write(path, &batch, run);
}

fn write(path: &Path, batch: &RecordBatch, run: Option<&RunRecord>) {
    let mut w = TableWriter::create(
        &OutputTarget::File(path.to_path_buf()),
        batch.schema(),
        derived_properties(),
    )
    .unwrap();
    w.write(batch).unwrap();
    let mut meta: Vec<(String, String)> = run.map(|r| r.to_metadata()).into_iter().collect();
    meta.push((ANALYSIS_RESULT_KEY.into(), "{}".into()));
    w.finish(meta).unwrap();
}

/// A run record of an ensemble of `k` members (3 grains).
fn ensemble_record(k: u32) -> RunRecord {
    let mut r = chain_testkit::synthetic::run(&[1.0; 3], &[1.0; 4], 1.0, 2.0, Some(1.0));
    let ids: Vec<u32> = (0..k).collect();
    make_ensemble(&mut r, &ids, k, 1e-8);
    r
}

#[test]
fn the_reduction_gives_the_hand_computed_mean_std_and_sem() {
    let dir = WorkDir::new();
    let input = dir.path("vmax.parquet");
    // Three members at three times; member values 1, 2, 4 at t = 0:
    // mean 7/3, std sqrt(7/3) (ddof 1), sem sqrt(7)/3. Grain 5 throughout:
    // exactly 5, spread 0.
    let rows = [
        (0.0, 0, 1.0, 5),
        (0.0, 1, 2.0, 5),
        (0.0, 2, 4.0, 5),
        (10.0, 0, 3.0, 5),
        (10.0, 1, 3.0, 5),
        (10.0, 2, 3.0, 5),
        (20.0, 0, -1.0, 1),
        (20.0, 1, 0.0, 2),
        (20.0, 2, 1.0, 3),
    ];
    vmax_table(&input, &rows, Some(&ensemble_record(3)));
    Tool::Analyze
        .run_in(
            dir.root(),
            &["ensemble", "vmax.parquet", "-o", "mean.parquet"],
        )
        .ok();
    let t = read_table(&dir.path("mean.parquet"));
    assert_eq!(
        t.columns,
        [
            "t_us",
            "members",
            "vmax_mm_per_us_mean",
            "vmax_mm_per_us_std",
            "vmax_mm_per_us_sem",
            "grain_mean",
            "grain_std",
            "grain_sem"
        ]
    );
    let out = ensemble::output_columns(&tables::vmax::SPEC.schema()).unwrap();
    assert_eq!(t.schema.fields(), out.schema.fields());
    assert_eq!(t.f64("t_us"), [0.0, 10.0, 20.0]);
    assert_eq!(t.u32("members"), [3, 3, 3]);
    let (mean, std, sem) = (
        t.f64("vmax_mm_per_us_mean"),
        t.f64("vmax_mm_per_us_std"),
        t.f64("vmax_mm_per_us_sem"),
    );
    assert_close(mean[0], 7.0 / 3.0, 1e-15);
    assert_close(std[0], (7.0f64 / 3.0).sqrt(), 1e-15);
    assert_close(sem[0], 7.0f64.sqrt() / 3.0, 1e-15);
    assert_eq!((mean[1], std[1], sem[1]), (3.0, 0.0, 0.0));
    assert_eq!((mean[2], std[2]), (0.0, 1.0));
    assert_close(sem[2], 1.0 / 3.0f64.sqrt(), 1e-15);
    assert_eq!(t.f64("grain_mean"), [5.0, 5.0, 2.0]);
    assert_eq!(t.f64("grain_std"), [0.0, 0.0, 1.0]);
    // Provenance: the input's run and result carried, this stage appended,
    // the reduction's own result.
    let stages: Vec<chain_io::StageRecord> =
        serde_json::from_str(&t.metadata[chain_io::STAGES_KEY]).unwrap();
    assert_eq!(stages.last().unwrap().stage, "ensemble");
    assert_eq!(t.metadata[ANALYSIS_RESULT_KEY], "{}");
    let r: ensemble::Results = serde_json::from_str(&t.metadata[ensemble::RESULT_KEY]).unwrap();
    assert_eq!((r.members, r.keys), (3, 3));
    assert_eq!(r.member_ids, [0, 1, 2]);
    assert_eq!(r.key_columns, ["t_us"]);
    assert_eq!(r.statistics, ["vmax_mm_per_us", "grain"]);

    // Without a run record the first key's members are the ensemble's; in a
    // pipe, both sides.
    vmax_table(&dir.path("bare.parquet"), &rows, None);
    shell(
        dir.root(),
        "cat bare.parquet | chain-analyze ensemble - -o - > bare-mean.parquet",
    )
    .ok();
    let b = read_table(&dir.path("bare-mean.parquet"));
    assert_eq!(b.f64("vmax_mm_per_us_mean"), mean);
}

/// A table keyed by several columns of several types (fluctuation's
/// window, t_start_us, t_end_us), straight from the analysis.
#[test]
fn the_reduction_keeps_multi_column_keys_with_their_types() {
    let dir = WorkDir::new();
    dir.write("chain.json", CHAIN);
    shell(
        dir.root(),
        "chain-sim run chain.json --exact -q --members 3 -o - \
           | chain-analyze fluctuation - --tau-us 100 -o f.parquet && \
         chain-analyze ensemble f.parquet -o fm.parquet",
    )
    .ok();
    let f = read_table(&dir.path("f.parquet"));
    let m = read_table(&dir.path("fm.parquet"));
    let names: Vec<&str> = m.columns.iter().map(String::as_str).collect();
    assert_eq!(&names[..4], ["window", "t_start_us", "t_end_us", "members"]);
    assert_eq!(m.u64("window"), (1..=40).collect::<Vec<u64>>());
    assert_eq!(m.rows() * 3, f.rows());
    // Each row's mean of κ by hand from the member rows.
    let kappa = f.f64("kappa");
    for (i, got) in m.f64("kappa_mean").iter().enumerate() {
        let want = (kappa[3 * i] + kappa[3 * i + 1] + kappa[3 * i + 2]) / 3.0;
        assert_close(*got, want, 1e-15);
    }
    // The window's sample count agrees across members: exact, no spread.
    assert!(m.f64("samples_std").iter().all(|&s| s == 0.0));
    // /kappa_final still reads the ensemble mean on the reduced table.
    assert_eq!(m.result()["kappa_final"], f.result()["kappa_final"]);
}

/// A bad table: its name, rows, run record and what the error must say.
type BadCase = (
    &'static str,
    Vec<(f64, u32, f64, u32)>,
    Option<RunRecord>,
    Vec<&'static str>,
);

/// Every way the reduction's input can be wrong: one line naming the row,
/// exit 1, no output and no litter.
#[test]
fn bad_tables_are_refused_with_the_row_and_no_output() {
    let run3 = ensemble_record(3);
    let ok = |t: f64| [(t, 0, 1.0, 1), (t, 1, 2.0, 1), (t, 2, 3.0, 1)];
    let mut cases: Vec<BadCase> = Vec::new();
    // A member missing in the middle of the table.
    let mut rows: Vec<_> = ok(0.0).into();
    rows.extend([(10.0, 0, 1.0, 1), (10.0, 2, 1.0, 1)]);
    rows.extend(ok(20.0));
    cases.push((
        "missing",
        rows,
        Some(run3.clone()),
        vec!["row 4", "expected member 1", "found member 2", "t_us = 10"],
    ));
    // A member missing at the last key.
    let mut rows: Vec<_> = ok(0.0).into();
    rows.extend([(10.0, 0, 1.0, 1), (10.0, 1, 1.0, 1)]);
    cases.push((
        "truncated",
        rows,
        Some(run3.clone()),
        vec![
            "row 3",
            "2 of the 3 members",
            "member 2 missing",
            "truncated",
        ],
    ));
    // Members out of order.
    let mut rows: Vec<_> = ok(0.0).into();
    rows.extend([(10.0, 1, 1.0, 1), (10.0, 0, 1.0, 1), (10.0, 2, 1.0, 1)]);
    cases.push((
        "order",
        rows,
        Some(run3.clone()),
        vec!["row 3", "expected member 0", "found member 1"],
    ));
    // A member twice.
    let mut rows: Vec<_> = ok(0.0).into();
    rows.extend([(10.0, 0, 1.0, 1), (10.0, 0, 1.0, 1)]);
    cases.push((
        "twice",
        rows,
        Some(run3.clone()),
        vec!["row 4", "member 0 twice", "t_us = 10"],
    ));
    // A member the ensemble does not have.
    let mut rows: Vec<_> = ok(0.0).into();
    rows.extend([(10.0, 0, 1.0, 1), (10.0, 1, 1.0, 1), (10.0, 7, 1.0, 1)]);
    cases.push((
        "stranger",
        rows,
        Some(run3.clone()),
        vec!["row 5", "member 7", "not one of the table's 3 members"],
    ));
    // Unequal member counts without a run record: the first key has 2.
    let rows = vec![
        (0.0, 0, 1.0, 1),
        (0.0, 1, 1.0, 1),
        (10.0, 0, 1.0, 1),
        (10.0, 1, 1.0, 1),
        (10.0, 2, 1.0, 1),
    ];
    cases.push((
        "unequal",
        rows,
        None,
        vec!["row 4", "member 2", "already holds all 2 members"],
    ));
    // Keys out of order.
    let mut rows: Vec<_> = ok(0.0).into();
    rows.extend(ok(20.0));
    rows.extend(ok(10.0));
    cases.push((
        "keys",
        rows,
        Some(run3.clone()),
        vec!["row 6", "t_us = 10", "does not come after", "t_us = 20"],
    ));
    // One member: nothing to reduce.
    let rows = vec![(0.0, 0, 1.0, 1), (10.0, 0, 1.0, 1)];
    cases.push(("one", rows, None, vec!["row 0", "one member", "2 or more"]));

    for (name, rows, run, needles) in cases {
        let dir = WorkDir::new();
        vmax_table(&dir.path("in.parquet"), &rows, run.as_ref());
        let ran =
            Tool::Analyze.run_in(dir.root(), &["ensemble", "in.parquet", "-o", "out.parquet"]);
        let mut needles = needles;
        needles.push("in.parquet");
        ran.one_line_error(Tool::Analyze, &needles);
        assert_eq!(dir.files(), ["in.parquet"], "{name}: no output, no litter");
    }

    // A trajectory (no member column), a pooled histogram, a missing file.
    let dir = WorkDir::new();
    dir.write("chain.json", CHAIN);
    shell(
        dir.root(),
        "chain-sim run chain.json -q --t-end-us 200 -o plain.parquet && \
         chain-analyze vmax plain.parquet -o vmax-plain.parquet && \
         chain-sim run chain.json -q --t-end-us 200 --members 2 -o ens.parquet && \
         chain-analyze velocities ens.parquet -o vel.parquet",
    )
    .ok();
    let before = dir.files();
    for (input, needles) in [
        ("plain.parquet", vec!["plain.parquet", "no `member` column"]),
        (
            "vmax-plain.parquet",
            vec!["vmax-plain.parquet", "one member (0)"],
        ),
        (
            "vel.parquet",
            vec!["vel.parquet", "pooled over 2 members", "--per-member"],
        ),
        ("nothing.parquet", vec!["nothing.parquet"]),
    ] {
        Tool::Analyze
            .run_in(dir.root(), &["ensemble", input, "-o", "out.parquet"])
            .one_line_error(Tool::Analyze, &needles);
        assert_eq!(dir.files(), before, "{input}: no output");
    }
    // Nothing reaches a pipe either.
    let ran = shell(
        dir.root(),
        "chain-analyze ensemble vmax-plain.parquet -o - | wc -c",
    );
    assert_eq!(ran.stdout().trim(), "0");
}
