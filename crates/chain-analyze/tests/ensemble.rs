//! Ensembles through the real binaries: every analysis of an ensemble file,
//! member by member, against the same members rerun alone
//! (`chain-sim run --only-member M`), bit for bit; and pooling. The
//! reduction over members (`chain-analyze ensemble`) is tested in
//! `ensemble_reduce.rs`.

mod common;

use arrow_array::{Array, Float64Array, UInt32Array, UInt64Array};
use chain_io::tables;
use chain_testkit::{Tool, WorkDir, shell};
use common::*;
use serde_json::Value;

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
    dir.write("chain.json", ENSEMBLE_CHAIN);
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
    dir.write("chain.json", ENSEMBLE_CHAIN);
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
