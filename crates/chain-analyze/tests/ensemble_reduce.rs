//! The reduction over members (`chain-analyze ensemble`) through the real
//! binaries: against hand-computed means, standard deviations and standard
//! errors, with multi-column keys of several types, and every way its input
//! can be wrong.

mod common;

use std::path::Path;

use arrow_array::RecordBatch;
use chain_io::tables::{self, ensemble};
use chain_io::{ANALYSIS_RESULT_KEY, OutputTarget, RunRecord, TableWriter, derived_properties};
use chain_testkit::{Tool, WorkDir, shell};
use common::*;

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
    dir.write("chain.json", ENSEMBLE_CHAIN);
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
    dir.write("chain.json", ENSEMBLE_CHAIN);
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
