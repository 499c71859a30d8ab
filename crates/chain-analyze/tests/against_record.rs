//! The trajectory reader checks the data against its `chain.run` record,
//! with no checksum to lean on (the files here are rewritten by the plain
//! parquet writer, as another program would): the count and grid of sample
//! times, every x and v finite whether an analysis reads it or not, the
//! recorded E(0) against the first sample, and the record's own values.
//!
//! `fuzz_data_against_record` tampers with one of these at random; every
//! tampered file must be refused with one short line naming it.

use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

use arrow_array::{ArrayRef, Float64Array, RecordBatch, UInt32Array};
use arrow_schema::{DataType, Field, Schema};
use chain_io::{OutputTarget, RUN_KEY, TableReader, TableWriter, TrajectoryReader};
use chain_testkit::fuzz::{self, proptest};
use chain_testkit::{Tool, WorkDir};
use proptest::prelude::*;
use serde_json::Value;

/// A real chain-sim trajectory (N = 3, 16 samples every 4 µs), its rows
/// as one batch and its record.
struct Seed {
    dir: WorkDir,
    schema: Arc<Schema>,
    batches: Vec<RecordBatch>,
    run: Value,
}

const N: usize = 3;
const SAMPLES: usize = 16;

fn seed() -> &'static Seed {
    static SEED: OnceLock<Seed> = OnceLock::new();
    SEED.get_or_init(|| {
        let dir = WorkDir::new();
        dir.write(
            "c.json",
            r#"{"grains": [{"count": 3, "radius_mm": 6.0, "material": "stainless-steel"}],
                "walls": {"left": {"d_w": 19.0}, "right": {"d_w": 19.0}},
                "kicks": [{"grain": 1, "v_mm_per_us": 0.01}],
                "dt_us": "auto", "t_end_us": 60.0, "sample_every_us": 4.0}"#,
        );
        Tool::Sim
            .run_in(dir.root(), &["run", "c.json", "-q", "-o", "t.parquet"])
            .ok();
        let reader = TableReader::open(dir.str("t.parquet").as_str()).unwrap();
        let run: Value = serde_json::from_str(&reader.metadata()[RUN_KEY]).unwrap();
        let schema = Arc::new(
            reader
                .schema()
                .as_ref()
                .clone()
                .with_metadata(std::collections::HashMap::<String, String>::new()),
        );
        let names: Vec<String> = schema.fields().iter().map(|f| f.name().clone()).collect();
        let cols: Vec<&str> = names.iter().map(String::as_str).collect();
        let batches: Vec<RecordBatch> = reader
            .batches(&cols, 1 << 16)
            .unwrap()
            .map(|b| b.unwrap())
            .collect();
        assert_eq!(
            batches.iter().map(|b| b.num_rows()).sum::<usize>(),
            N * SAMPLES
        );
        Seed {
            dir,
            schema,
            batches,
            run,
        }
    })
}

/// The seed's columns as vectors, to edit.
#[derive(Clone)]
struct Rows {
    t: Vec<f64>,
    grain: Vec<u32>,
    x: Vec<Option<f64>>,
    v: Vec<f64>,
}

fn rows() -> Rows {
    let mut r = Rows {
        t: Vec::new(),
        grain: Vec::new(),
        x: Vec::new(),
        v: Vec::new(),
    };
    for b in &seed().batches {
        let f = |i: usize| {
            b.column(i)
                .as_any()
                .downcast_ref::<Float64Array>()
                .unwrap()
                .values()
                .to_vec()
        };
        let g = b.column(1).as_any().downcast_ref::<UInt32Array>().unwrap();
        r.t.extend(f(0));
        r.grain.extend(g.values().iter().copied());
        r.x.extend(f(2).into_iter().map(Some));
        r.v.extend(f(3));
    }
    r
}

impl Rows {
    /// Removes sample `s` (its N rows).
    fn drop_sample(&mut self, s: usize) {
        let r = s * N..(s + 1) * N;
        self.t.drain(r.clone());
        self.grain.drain(r.clone());
        self.x.drain(r.clone());
        self.v.drain(r);
    }
}

/// `rows` under the record `run`, written by the plain parquet writer (no
/// checksum record), into a fresh file of the seed's folder.
fn file(tag: &str, rows: &Rows, run: &Value) -> PathBuf {
    static COUNT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = COUNT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let path = seed().dir.path(&format!("{tag}-{n}.parquet"));
    let nullable = rows.x.iter().any(Option::is_none);
    let schema = Arc::new(Schema::new(vec![
        Field::new("t_us", DataType::Float64, false),
        Field::new("grain", DataType::UInt32, false),
        Field::new("x_mm", DataType::Float64, nullable),
        Field::new("v_mm_per_us", DataType::Float64, false),
    ]));
    assert_eq!(schema.fields().len(), seed().schema.fields().len());
    let cols: Vec<ArrayRef> = vec![
        Arc::new(Float64Array::from(rows.t.clone())),
        Arc::new(UInt32Array::from(rows.grain.clone())),
        Arc::new(Float64Array::from(rows.x.clone())),
        Arc::new(Float64Array::from(rows.v.clone())),
    ];
    let batch = RecordBatch::try_new(schema.clone(), cols).unwrap();
    let out = std::fs::File::create(&path).unwrap();
    let mut w =
        parquet::arrow::ArrowWriter::try_new(out, schema, Some(chain_io::writer_properties(8)))
            .unwrap();
    w.write(&batch).unwrap();
    w.append_key_value_metadata(parquet::file::metadata::KeyValue::new(
        RUN_KEY.to_owned(),
        run.to_string(),
    ));
    w.close().unwrap();
    path
}

/// Opens and streams `path` reading only the velocities (as vmax does);
/// the error line, if any.
fn read_error(path: &std::path::Path) -> Option<String> {
    let r = TrajectoryReader::open(path.to_str().unwrap())
        .and_then(|r| r.for_each_frame(false, true, |_| Ok(())));
    r.err().map(|e| e.to_string())
}

#[track_caller]
fn refused(path: &std::path::Path, needles: &[&str]) {
    let err = read_error(path).unwrap_or_else(|| panic!("{} was accepted", path.display()));
    assert!(err.len() <= 200 && !err.contains('\n'), "{err}");
    assert!(err.contains(path.to_str().unwrap()), "{err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` not in: {err}");
    }
}

fn run_with(edit: impl FnOnce(&mut Value)) -> Value {
    let mut run = seed().run.clone();
    edit(&mut run);
    run
}

/// The rewritten seed itself reads: what the other tests change is what
/// they refuse.
#[test]
fn the_untampered_rewrite_reads() {
    let p = file("ok", &rows(), &seed().run);
    assert_eq!(read_error(&p), None);
    let r = TrajectoryReader::open(p.to_str().unwrap()).unwrap();
    assert_eq!(r.samples(), SAMPLES as u64);
}

#[test]
fn a_missing_sample_is_refused() {
    let mut r = rows();
    r.drop_sample(5);
    // Also when the record's count is made to agree: the grid is off.
    let run = run_with(|j| j["summary"]["samples"] = (SAMPLES as u64 - 1).into());
    refused(&file("gap", &r, &seed().run), &["15 samples", "records 16"]);
    refused(
        &file("gap", &r, &run),
        &["row 15", "t_us = 24 at sample 5, expected 20"],
    );
}

#[test]
fn a_file_cut_at_a_frame_boundary_is_refused() {
    let mut r = rows();
    r.drop_sample(SAMPLES - 1);
    refused(
        &file("cut", &r, &seed().run),
        &[
            "holds 15 samples",
            "summary.samples records 16",
            "truncated",
        ],
    );
}

#[test]
fn times_off_the_record_grid_are_refused() {
    let mut r = rows();
    for t in &mut r.t[7 * N..8 * N] {
        *t += 0.5;
    }
    refused(&file("t", &r, &seed().run), &["row 21", "sample 7"]);
    let run = run_with(|j| j["sample_every_us"] = 8.0.into());
    refused(
        &file("dt", &rows(), &run),
        &["sample 1", "sample_every_us = 8"],
    );
}

#[test]
fn an_initial_energy_unlike_the_first_sample_is_refused() {
    let run = run_with(|j| {
        let e = &mut j["initial_energy"];
        for k in ["kinetic", "total"] {
            let key = format!("{k}_mg_mm2_per_us2");
            e[&key] = (e[&key].as_f64().unwrap() * 10.0).into();
        }
    });
    refused(&file("e0", &rows(), &run), &["row 0", "initial energy"]);
}

#[test]
fn record_values_out_of_range_are_refused() {
    for (edit, needle) in [
        (
            Box::new(|j: &mut Value| j["kicks"][0]["v_mm_per_us"] = 1e200.into())
                as Box<dyn Fn(&mut Value)>,
            "kicks: grain 1: v_mm_per_us 1e200",
        ),
        (
            Box::new(|j: &mut Value| j["kicks"][0]["grain"] = 4.into()),
            "grain 4 is not one of grains 1..3",
        ),
        (
            Box::new(|j: &mut Value| j["clock"]["factor"] = 0.0.into()),
            "clock: factor 0",
        ),
        (
            Box::new(|j: &mut Value| j["clock"]["factor"] = 1.5.into()),
            "is not (ρD/ρD_ref)^(2/5)",
        ),
        (
            Box::new(|j: &mut Value| j["initial_energy"]["total_mg_mm2_per_us2"] = (-1.0).into()),
            "initial_energy: total -1",
        ),
    ] {
        refused(
            &file("rec", &rows(), &run_with(edit)),
            &["chain.run", needle],
        );
    }
}

/// The kick and the clock through the command line: ke-density with
/// --normalize kick refuses a kick past the cap, rather than writing all
/// zeros and exiting 0.
#[test]
fn ke_density_refuses_a_kick_past_the_cap() {
    let p = file(
        "kick",
        &rows(),
        &run_with(|j| j["kicks"][0]["v_mm_per_us"] = 1e200.into()),
    );
    let out = seed().dir.path("ked.parquet");
    Tool::Analyze
        .run(&[
            "ke-density",
            p.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--normalize",
            "kick",
        ])
        .one_line_error(Tool::Analyze, &["kicks", "1e200"]);
    assert!(!out.exists());
}

#[test]
fn non_finite_values_in_a_column_not_read_are_refused() {
    for (bad, shown) in [
        (Some(f64::NAN), "x_mm = NaN"),
        (Some(f64::INFINITY), "x_mm = inf"),
        (None, "null"),
    ] {
        let mut r = rows();
        r.x[3 * N + 1] = bad;
        refused(&file("x", &r, &seed().run), &[shown]);
    }
}

/// `chain-analyze ensemble` refused NaN in a statistic column only by
/// writing NaN means.
#[test]
fn the_ensemble_reduction_refuses_non_finite_statistics() {
    let dir = WorkDir::new();
    let path = dir.path("vm.parquet");
    let schema = Arc::new(Schema::new(vec![
        Field::new("t_us", DataType::Float64, false),
        Field::new("member", DataType::UInt32, false),
        Field::new("vmax_mm_per_us", DataType::Float64, false),
    ]));
    let cols: Vec<ArrayRef> = vec![
        Arc::new(Float64Array::from(vec![0.0, 0.0, 1.0, 1.0])),
        Arc::new(UInt32Array::from(vec![0, 1, 0, 1])),
        Arc::new(Float64Array::from(vec![1.0, 2.0, f64::NAN, 3.0])),
    ];
    let mut w = TableWriter::create(
        &OutputTarget::File(path.clone()),
        schema.clone(),
        chain_io::derived_properties(),
    )
    .unwrap();
    w.write(&RecordBatch::try_new(schema, cols).unwrap())
        .unwrap();
    w.finish(vec![]).unwrap();
    let out = dir.path("mean.parquet");
    Tool::Analyze
        .run(&[
            "ensemble",
            path.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .one_line_error(
            Tool::Analyze,
            &[
                "vm.parquet",
                "vmax_mm_per_us",
                "row 2: NaN is not a finite number",
            ],
        );
    assert!(!out.exists());
}

/// `--v-max 1e308` gave NaN/inf bin edges; `--bins 4294967295` asked for
/// 34 GB.
#[test]
fn velocities_options_that_cannot_make_finite_bins_are_refused() {
    let p = file("vel", &rows(), &seed().run);
    let out = seed().dir.path("vel-out.parquet");
    let (t, o) = (p.to_str().unwrap(), out.to_str().unwrap());
    for (extra, needles) in [
        (["--v-max", "1e308"], ["--v-max", "1e308"]),
        (["--v-max", "1e-310"], ["1e-310", "finite width"]),
        (
            ["--bins", "4294967295"],
            ["--bins", "expected 1 to 1048576"],
        ),
    ] {
        let mut args = vec!["velocities", t, "-o", o];
        args.extend(extra);
        Tool::Analyze
            .run(&args)
            .one_line_error(Tool::Analyze, &needles);
        assert!(!out.exists());
    }
    Tool::Analyze
        .run(&["velocities", t, "-o", o, "--v-max", "1e300"])
        .ok();
}

/// One tampering of the data or of its record.
#[derive(Debug, Clone)]
enum Tamper {
    DropSample(usize),
    DropTail(usize),
    ShiftTime(usize, f64),
    ScaleInterval(f64),
    Count(u64),
    ScaleEnergy(f64),
    Value {
        row: usize,
        v: bool,
        value: Option<f64>,
    },
    Kick(f64),
    Clock(f64),
}

fn tamper() -> impl Strategy<Value = Tamper> {
    let factor = prop_oneof![
        (1e-6..1.0f64).prop_map(|e| 1.0 + e),
        (1e-6..0.999f64).prop_map(|e| 1.0 - e),
        Just(10.0),
        Just(0.0),
    ];
    let bad = prop_oneof![
        Just(Some(f64::NAN)),
        Just(Some(f64::INFINITY)),
        Just(Some(f64::NEG_INFINITY)),
        Just(None),
    ];
    prop_oneof![
        (0..SAMPLES).prop_map(Tamper::DropSample),
        (1..SAMPLES).prop_map(Tamper::DropTail),
        (
            0..SAMPLES,
            prop_oneof![(1e-6..100.0f64), (-100.0..-1e-6f64)]
        )
            .prop_map(|(s, d)| Tamper::ShiftTime(s, d)),
        factor.clone().prop_map(Tamper::ScaleInterval),
        (0..1000u64)
            .prop_filter("another count", |c| *c != SAMPLES as u64)
            .prop_map(Tamper::Count),
        factor.prop_map(Tamper::ScaleEnergy),
        (0..N * SAMPLES, any::<bool>(), bad).prop_map(|(row, v, value)| Tamper::Value {
            row,
            v,
            value
        }),
        prop_oneof![Just(1e200), Just(-1.5), (1.0001..1e300f64)].prop_map(Tamper::Kick),
        prop_oneof![Just(0.0), Just(-1.0), Just(1e-300), (1.001..1e3f64)].prop_map(Tamper::Clock),
    ]
}

fn apply(t: &Tamper) -> (Rows, Value) {
    let mut r = rows();
    let mut run = seed().run.clone();
    match *t {
        Tamper::DropSample(s) => r.drop_sample(s),
        Tamper::DropTail(k) => {
            for _ in 0..k {
                r.drop_sample(r.t.len() / N - 1);
            }
        }
        Tamper::ShiftTime(s, d) => r.t[s * N..(s + 1) * N].iter_mut().for_each(|t| *t += d),
        Tamper::ScaleInterval(f) => {
            let s = run["sample_every_us"].as_f64().unwrap();
            run["sample_every_us"] = (s * f).into();
        }
        Tamper::Count(c) => run["summary"]["samples"] = c.into(),
        Tamper::ScaleEnergy(f) => {
            let e = &mut run["initial_energy"]["total_mg_mm2_per_us2"];
            *e = (e.as_f64().unwrap() * f).into();
        }
        Tamper::Value { row, v, value } => {
            if v {
                r.v[row] = value.unwrap_or(f64::NAN);
            } else {
                r.x[row] = value;
            }
        }
        Tamper::Kick(k) => run["kicks"][0]["v_mm_per_us"] = k.into(),
        Tamper::Clock(c) => {
            let f = run["clock"]["factor"].as_f64().unwrap();
            run["clock"]["factor"] = (f * c).into();
        }
    }
    (r, run)
}

fn cases() -> u32 {
    fuzz::cases()
}

proptest! {
    #![proptest_config(fuzz::config())]

    /// Surface "data-against-record tampering": one change to a valid
    /// trajectory or to its record, with no checksum; the reader must
    /// refuse it with one short line naming the file.
    #[test]
    fn fuzz_data_against_record(t in tamper()) {
        let _ = cases();
        let (r, run) = apply(&t);
        let p = file("fuzz", &r, &run);
        let err = read_error(&p);
        std::fs::remove_file(&p).ok();
        let err = err.unwrap_or_else(|| panic!("accepted after {t:?}"));
        prop_assert!(err.len() <= 200 && !err.contains('\n'), "{err}");
        prop_assert!(err.contains("fuzz-"), "{err}");
    }
}
