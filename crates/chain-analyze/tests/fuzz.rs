//! Fuzzing every Parquet input surface of chain-analyze, in-process through
//! the library (each case runs every analysis and the summary on one file,
//! with a deadline): bad input must be an error, never a panic or a hang.
//!
//! * `fuzz_trajectory_bytes`: byte mutations of a real chain-sim file
//!   (N = 3), with and without its checksum record (without it, damaged
//!   data reaches the analyses instead of being refused at the end).
//! * `fuzz_trajectory_run_record`: the `chain.run` record mutated as JSON
//!   (values replaced by extremes, nulls, wrong types; keys dropped; arrays
//!   cut or grown) and as text, in a trajectory that is otherwise valid.
//! * `fuzz_trajectory_columns`: the four columns with random types,
//!   nullability, nulls, values (NaN, ±inf, huge, negative), row counts
//!   (0 included), missing or extra columns, under a valid `chain.run`.
//!
//! `make fuzz` runs 10 000 cases per surface (CHAIN_FUZZ_CASES).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::Duration;

use arrow_array::{
    ArrayRef, BooleanArray, Float32Array, Float64Array, Int32Array, Int64Array, RecordBatch,
    StringArray, UInt32Array,
};
use arrow_schema::{DataType, Field, Schema};
use chain_analyze::Contacts;
use chain_analyze::Energy;
use chain_analyze::Fluctuation;
use chain_analyze::Impulse;
use chain_analyze::KeDensity;
use chain_analyze::Spectrum;
use chain_analyze::Vmax;
use chain_analyze::{Analysis, Context, RangeSpec, run_to_table};
use chain_analyze::{Ergodicity, ErgodicityOptions as Options};
use chain_analyze::{Scale, Velocities};
use chain_analyze::{SummaryOptions, summarize};
use chain_analyze::{Walls, far_wall};
use chain_io::tables::ke_density::Normalize;
use chain_io::{OutputTarget, RUN_KEY, TableReader, TrajectoryReader};
use chain_testkit::fuzz::{self, proptest};
use chain_testkit::{Tool, WorkDir};
use proptest::prelude::*;

const DEADLINE: Duration = Duration::from_secs(20);

/// The seed: a real 3-grain trajectory from chain-sim, its bytes, its
/// `chain.run`, and the same file without the checksum record.
struct Seed {
    _dir: WorkDir,
    checked: Vec<u8>,
    unchecked: Vec<u8>,
    run_json: String,
    schema: Arc<Schema>,
    batches: Vec<RecordBatch>,
}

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
        let checked = std::fs::read(dir.path("t.parquet")).unwrap();
        let reader = TableReader::open(dir.str("t.parquet").as_str()).unwrap();
        let run_json = reader.metadata()[RUN_KEY].clone();
        // The same table through the plain parquet writer: no checksum.
        let schema = reader.schema().clone();
        let names: Vec<String> = schema.fields().iter().map(|f| f.name().clone()).collect();
        let cols: Vec<&str> = names.iter().map(String::as_str).collect();
        let batches: Vec<RecordBatch> = reader
            .batches(&cols, 1 << 16)
            .unwrap()
            .map(|b| b.unwrap())
            .collect();
        let mut unchecked = Vec::new();
        let schema = Arc::new(
            schema
                .as_ref()
                .clone()
                .with_metadata(std::collections::HashMap::<String, String>::new()),
        );
        let mut w = parquet_writer(&mut unchecked, schema.clone());
        for b in &batches {
            w.write(b).unwrap();
        }
        w.append_key_value_metadata(parquet::file::metadata::KeyValue::new(
            RUN_KEY.to_owned(),
            run_json.clone(),
        ));
        w.close().unwrap();
        Seed {
            _dir: dir,
            checked,
            unchecked,
            run_json,
            schema,
            batches,
        }
    })
}

fn parquet_writer(
    out: &mut Vec<u8>,
    schema: Arc<Schema>,
) -> parquet::arrow::ArrowWriter<&mut Vec<u8>> {
    let props = chain_io::writer_properties(8);
    parquet::arrow::ArrowWriter::try_new(out, schema, Some(props)).unwrap()
}

/// A table of `batches` with `run_json` as `chain.run`, written by the
/// plain parquet writer (no checksum record, no fsync), so that what the
/// case varies reaches the readers' checks and the analyses.
fn plain_file(tag: &str, schema: Arc<Schema>, batches: &[RecordBatch], run_json: &str) -> PathBuf {
    let mut bytes = Vec::new();
    let mut w = parquet_writer(&mut bytes, schema);
    for b in batches {
        w.write(b).unwrap();
    }
    w.append_key_value_metadata(parquet::file::metadata::KeyValue::new(
        RUN_KEY.to_owned(),
        run_json.to_owned(),
    ));
    w.close().unwrap();
    write_bytes(tag, &bytes)
}

/// A fresh file name in the fuzz folder.
fn case_path(tag: &str) -> PathBuf {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    static N: AtomicU64 = AtomicU64::new(0);
    let dir = DIR.get_or_init(|| tempfile::tempdir().unwrap());
    let n = N.fetch_add(1, Ordering::Relaxed);
    dir.path().join(format!("{tag}-{n}.parquet"))
}

/// Runs every analysis and the summary on `path`; errors are fine, a
/// panic or a hang fails the case. Removes what it wrote.
fn analyse_all(path: PathBuf) {
    fuzz::within(DEADLINE, move || {
        let arg = path.to_str().unwrap().to_owned();
        // Written in place, no temporary and no fsync: 10^4 cases stay fast.
        let target = OutputTarget::File(PathBuf::from("/dev/null"));
        type Build = fn(&Context, &chain_io::RunRecord) -> chain_analyze::Result<Box<dyn Dyn>>;
        let builds: [Build; 12] = [
            |c, _| Ok(Box::new(Energy::new(c))),
            |c, _| Ok(Box::new(KeDensity::new(c, Normalize::Total, 1)?)),
            |c, _| Ok(Box::new(KeDensity::new(c, Normalize::Kick, 2)?)),
            |_, _| Ok(Box::new(Vmax::new())),
            |c, _| Ok(Box::new(Fluctuation::new(c, 10.0)?)),
            |c, _| {
                let range = RangeSpec::LastFraction(0.5).resolve(c)?;
                Ok(Box::new(Velocities::new(c, range, 9, Scale::Mass, None)?))
            },
            |c, _| Ok(Box::new(Contacts::new(c, RangeSpec::Whole.resolve(c)?))),
            |c, _| Ok(Box::new(Impulse::new(c, RangeSpec::Whole.resolve(c)?))),
            |c, _| {
                let range = RangeSpec::Between {
                    from_us: Some(0.0),
                    to_us: Some(40.0),
                }
                .resolve(c)?;
                Ok(Box::new(Spectrum::new(c, 2, range, 0.0)?))
            },
            |c, _| {
                let range = RangeSpec::Whole.resolve(c)?;
                Ok(Box::new(Spectrum::new(c, 1, range, 1e3)?))
            },
            |c, r| Ok(Box::new(Walls::new(c, far_wall(r)))),
            |c, _| Ok(Box::new(Ergodicity::new(c, Options::default())?)),
        ];
        for build in builds {
            let Ok(reader) = TrajectoryReader::open(&arg) else {
                break;
            };
            let run = reader.run().clone();
            let ctx = Context::new(&arg, &run, reader.samples());
            if let Ok(mut analysis) = build(&ctx, &run) {
                let _ = analysis.run(reader, &target);
            }
        }
        if let Ok(reader) = TrajectoryReader::open(&arg) {
            let opts = SummaryOptions {
                tau_us: 10.0,
                range: RangeSpec::LastFraction(0.1),
            };
            let _ = summarize(reader, &opts);
        }
        let _ = std::fs::remove_file(&path);
    });
}

/// Any analysis, boxed.
trait Dyn {
    fn run(&mut self, reader: TrajectoryReader, target: &OutputTarget)
    -> chain_analyze::Result<()>;
}

impl<A: Analysis> Dyn for A {
    fn run(
        &mut self,
        reader: TrajectoryReader,
        target: &OutputTarget,
    ) -> chain_analyze::Result<()> {
        run_to_table(reader, self, target).map(|_| ())
    }
}

fn write_bytes(tag: &str, bytes: &[u8]) -> PathBuf {
    let path = case_path(tag);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// A valid trajectory of the seed's run with `run_json` as its record.
fn with_run_record(run_json: &str) -> PathBuf {
    let seed = seed();
    plain_file("run", seed.schema.clone(), &seed.batches, run_json)
}

/// A column of `rows` values of a random type, nullability and content.
#[derive(Debug, Clone)]
struct ColumnPlan {
    kind: u8,
    nullable: bool,
    values: Vec<Option<f64>>,
}

fn special() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        Just(-0.0),
        Just(1e308),
        Just(-1e308),
        Just(5e-324),
        Just(4294967296.0),
        Just(-1.0),
        (0u32..6).prop_map(f64::from),
        -1e3..1e3f64,
    ]
}

fn column_plan(rows: usize) -> impl Strategy<Value = ColumnPlan> {
    (
        0u8..8,
        any::<bool>(),
        proptest::collection::vec(proptest::option::weighted(0.9, special()), rows),
    )
        .prop_map(|(kind, nullable, values)| ColumnPlan {
            kind,
            nullable,
            values,
        })
}

fn build_array(plan: &ColumnPlan) -> (DataType, ArrayRef) {
    let v = |f: &dyn Fn(f64) -> Option<f64>| -> Vec<Option<f64>> {
        plan.values
            .iter()
            .map(|x| {
                if plan.nullable {
                    x.and_then(f)
                } else {
                    Some(x.and_then(f).unwrap_or(0.0))
                }
            })
            .collect()
    };
    let id = |x: f64| Some(x);
    match plan.kind {
        0 => (DataType::Float64, Arc::new(Float64Array::from(v(&id)))),
        1 => (
            DataType::Float32,
            Arc::new(Float32Array::from(
                v(&id)
                    .into_iter()
                    .map(|x| x.map(|x| x as f32))
                    .collect::<Vec<_>>(),
            )),
        ),
        2 => (
            DataType::UInt32,
            Arc::new(UInt32Array::from(
                v(&id)
                    .into_iter()
                    .map(|x| x.map(|x| x as u32))
                    .collect::<Vec<_>>(),
            )),
        ),
        3 => (
            DataType::Int64,
            Arc::new(Int64Array::from(
                v(&id)
                    .into_iter()
                    .map(|x| x.map(|x| x as i64))
                    .collect::<Vec<_>>(),
            )),
        ),
        4 => (
            DataType::Int32,
            Arc::new(Int32Array::from(
                v(&id)
                    .into_iter()
                    .map(|x| x.map(|x| x as i32))
                    .collect::<Vec<_>>(),
            )),
        ),
        5 => (
            DataType::Utf8,
            Arc::new(StringArray::from(
                v(&id)
                    .into_iter()
                    .map(|x| x.map(|x| x.to_string()))
                    .collect::<Vec<_>>(),
            )),
        ),
        6 => (
            DataType::Boolean,
            Arc::new(BooleanArray::from(
                v(&id)
                    .into_iter()
                    .map(|x| x.map(|x| x > 0.0))
                    .collect::<Vec<_>>(),
            )),
        ),
        // The expected type with plausible values: sorted times, cycling
        // grains (so that the analyses run past the reader's checks).
        _ => (DataType::Float64, Arc::new(Float64Array::from(v(&id)))),
    }
}

#[derive(Debug, Clone)]
struct TablePlan {
    columns: Vec<(usize, ColumnPlan)>,
    plausible: bool,
    clean: bool,
    extra: bool,
}

fn table_plan() -> impl Strategy<Value = TablePlan> {
    // Whole samples of 3 grains in most cases, any count in some.
    prop_oneof![3 => (0usize..9).prop_map(|k| 3 * k), 1 => 0usize..25].prop_flat_map(|rows| {
        (
            proptest::collection::vec((0usize..6, column_plan(rows)), 1..6),
            any::<bool>(),
            proptest::bool::weighted(0.8),
            any::<bool>(),
        )
            .prop_map(|(columns, plausible, clean, extra)| TablePlan {
                columns,
                plausible,
                clean,
                extra,
            })
    })
}

const NAMES: [&str; 6] = ["t_us", "grain", "x_mm", "v_mm_per_us", "t_us", "member"];

fn write_plan(plan: &TablePlan) -> PathBuf {
    let rows = plan.columns[0].1.values.len();
    let mut fields = Vec::new();
    let mut cols: Vec<ArrayRef> = Vec::new();
    let mut seen = Vec::new();
    for (slot, c) in &plan.columns {
        let name = NAMES[*slot];
        if seen.contains(&name) {
            continue;
        }
        seen.push(name);
        let (t, a) = if plan.plausible {
            // Right types, plausible layout (3 grains per sample), the
            // plan's values in x and v only.
            match name {
                "t_us" => (
                    DataType::Float64,
                    Arc::new(Float64Array::from(
                        (0..rows).map(|i| (i / 3) as f64 * 4.0).collect::<Vec<_>>(),
                    )) as ArrayRef,
                ),
                "grain" => (
                    DataType::UInt32,
                    Arc::new(UInt32Array::from(
                        (0..rows).map(|i| (i % 3) as u32 + 1).collect::<Vec<_>>(),
                    )) as ArrayRef,
                ),
                // Finite, non-null values (extremes included) in most
                // cases, so that the analyses run on them.
                _ if plan.clean => build_array(&ColumnPlan {
                    kind: 0,
                    nullable: false,
                    values: c
                        .values
                        .iter()
                        .map(|x| x.filter(|x| x.is_finite()).or(Some(0.5)))
                        .collect(),
                }),
                _ => build_array(&ColumnPlan {
                    kind: 0,
                    ..c.clone()
                }),
            }
        } else {
            build_array(c)
        };
        fields.push(Field::new(name, t, true));
        cols.push(a);
    }
    if plan.extra {
        fields.push(Field::new("extra", DataType::Float64, true));
        cols.push(Arc::new(Float64Array::from(vec![1.0; rows])));
    }
    let schema = Arc::new(Schema::new(fields));
    let batch = RecordBatch::try_new(schema.clone(), cols).unwrap();
    plain_file("cols", schema, &[batch], &seed().run_json)
}

proptest! {
    #![proptest_config(fuzz::config())]

    #[test]
    fn fuzz_trajectory_bytes(
        checked in any::<bool>(),
        mutations in fuzz::mutations(6000, 4),
    ) {
        let seed = seed();
        let base = if checked { &seed.checked } else { &seed.unchecked };
        analyse_all(write_bytes("bytes", &fuzz::mutate(base, &mutations)));
    }

    #[test]
    fn fuzz_trajectory_run_record(
        edits in fuzz::json_edits(3),
        text_mutations in proptest::option::weighted(0.2, fuzz::mutations(3000, 2)),
    ) {
        let seed = seed();
        let mut doc: serde_json::Value = serde_json::from_str(&seed.run_json).unwrap();
        for e in &edits {
            fuzz::apply_edit(&mut doc, e);
        }
        let mut text = doc.to_string();
        if let Some(m) = text_mutations {
            text = String::from_utf8_lossy(&fuzz::mutate(text.as_bytes(), &m)).into_owned();
        }
        analyse_all(with_run_record(&text));
    }

    #[test]
    fn fuzz_trajectory_columns(plan in table_plan()) {
        analyse_all(write_plan(&plan));
    }
}

/// Everything a reader gets from a trajectory: the run record and every
/// sample; `None` when the file is refused.
/// One sample as read: t, x, v.
type Sample = (f64, Vec<f64>, Vec<f64>);

fn decoded(path: &Path) -> Option<(String, Vec<Sample>)> {
    let reader = TrajectoryReader::open(path.to_str().unwrap()).ok()?;
    let run = serde_json::to_string(reader.run()).unwrap();
    let mut frames = Vec::new();
    reader
        .for_each_frame(true, true, |f| {
            frames.push((f.t_us, f.x_mm.to_vec(), f.v_mm_per_us.to_vec()));
            Ok(())
        })
        .ok()?;
    Some((run, frames))
}

/// Single bit flips at random places of a real trajectory: with the
/// checksum, none is accepted with changed data (each is refused or
/// decodes to the same record and samples). Prints the counts, with and
/// without the checksum, for the record.
#[test]
fn bit_flips_are_refused_or_harmless() {
    let seed = seed();
    let mut state = 0x9e3779b97f4a7c15u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let mut counts = Vec::new();
    for (label, bytes) in [
        ("checksum", &seed.checked),
        ("no checksum", &seed.unchecked),
    ] {
        let path = write_bytes("flip-ref", bytes);
        let want = decoded(&path).expect("the seed reads");
        let (mut refused, mut same, mut changed) = (0, 0, 0);
        let flips = 400;
        for _ in 0..flips {
            let r = next();
            let mut b = bytes.clone();
            let at = (r % b.len() as u64) as usize;
            b[at] ^= 1 << ((r >> 32) % 8);
            let p = write_bytes("flip", &b);
            match decoded(&p) {
                None => refused += 1,
                Some(got) if got == want => same += 1,
                Some(_) => changed += 1,
            }
            let _ = std::fs::remove_file(&p);
        }
        eprintln!(
            "{label}: {flips} single-bit flips of a {}-byte trajectory: {refused} refused, {same} read unchanged, {changed} accepted with changed data",
            bytes.len()
        );
        counts.push(changed);
    }
    assert_eq!(
        counts[0], 0,
        "a damaged file was accepted with changed data"
    );
}

/// The seed itself analyses cleanly (so the fuzz cases start from a file
/// that reaches every analysis).
#[test]
fn the_seed_is_valid() {
    let seed = seed();
    for bytes in [&seed.checked, &seed.unchecked] {
        let path = write_bytes("seed", bytes);
        let reader = TrajectoryReader::open(path.to_str().unwrap()).unwrap();
        assert_eq!(reader.grains(), 3);
        let run = reader.run().clone();
        let ctx = Context::new("seed", &run, reader.samples());
        let out = OutputTarget::File(PathBuf::from("/dev/null"));
        run_to_table(reader, &mut Energy::new(&ctx), &out).unwrap();
    }
    let _ = Path::new("");
}
