//! Fuzzing every Parquet input surface of chain-fit, in-process through
//! the library: each case runs every model (and `collect`, with value
//! specs reading the provenance) on one table, with a deadline. Bad input
//! must be an error, never a panic or a hang.
//!
//! * `fuzz_fit_table_bytes`: byte mutations of real tables (vmax,
//!   velocities, impulse, fluctuation from chain-analyze; a sweep table
//!   and a collect table from chain-fit), with and without their checksum.
//! * `fuzz_fit_table_metadata`: `chain.run`, `chain.stages` and
//!   `chain.analyze.result` of those tables edited as JSON (and as text).
//! * `fuzz_fit_table_columns`: the fitted columns with random types,
//!   nullability, nulls and values (NaN, ±inf, 0, negative, huge), random
//!   row counts (0 included), under real metadata.
//! * `fuzz_collect_fit_json`: a real erfc result as `collect` reads it,
//!   its embedded run record (now and then the whole document) edited as
//!   JSON — values replaced (nulls, wrong types, NaN and inf as strings,
//!   huge numbers), members removed, arrays emptied, cut or grown — with x
//!   read from the record (`rho-dw`, `n`, `dw`, `d`, `rho-d`, `clock`,
//!   `run:/grain_count`), 1 case in 50 through the whole `collect`. Each
//!   case is a point (a table) or one short error line naming the file.
//!
//! `make fuzz` runs 10 000 cases per surface (CHAIN_FUZZ_CASES).

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::Duration;

use arrow_array::{
    ArrayRef, BooleanArray, Float32Array, Float64Array, Int64Array, RecordBatch, StringArray,
    UInt32Array,
};
use arrow_schema::{DataType, Field, Schema};
use chain_fit::FitJob;
use chain_fit::collect::{Collect, PointSpec};
use chain_fit::models::ModelChoice;
use chain_fit::models::maxwell::MaxwellOptions;
use chain_fit::models::powerlaw::Space;
use chain_io::pick::{Source, ValueSpec};
use chain_io::{ANALYSIS_RESULT_KEY, RUN_KEY, STAGES_KEY, TableReader};
use chain_testkit::fuzz::{self, proptest};
use chain_testkit::{WorkDir, shell};
use proptest::prelude::*;

const DEADLINE: Duration = Duration::from_secs(20);

/// One seed table: its bytes as written, the same without the checksum
/// record, its columns and metadata.
struct SeedTable {
    checked: Vec<u8>,
    unchecked: Vec<u8>,
    batches: Vec<RecordBatch>,
    schema: Arc<Schema>,
    metadata: Vec<(String, String)>,
}

fn seeds() -> &'static [SeedTable] {
    static SEEDS: OnceLock<Vec<SeedTable>> = OnceLock::new();
    SEEDS.get_or_init(|| {
        let dir = WorkDir::new();
        dir.write(
            "c.json",
            r#"{"grains": [{"count": 3, "radius_mm": 6.0, "material": "stainless-steel"}],
                "walls": {"left": {"d_w": 19.0}, "right": {"d_w": 19.0}},
                "kicks": [{"grain": 1, "v_mm_per_us": 0.01}],
                "dt_us": "auto", "t_end_us": 400.0, "sample_every_us": 4.0}"#,
        );
        shell(
            dir.root(),
            "chain-sim run c.json -q -o t.parquet && \
             chain-analyze vmax t.parquet -o vmax.parquet && \
             chain-analyze velocities t.parquet --bins 9 -o vel.parquet && \
             chain-analyze impulse t.parquet -o imp.parquet && \
             chain-analyze fluctuation t.parquet --tau-us 20 -o fl.parquet && \
             cp vmax.parquet vmax2.parquet && \
             { chain-fit erfc vmax.parquet vmax2.parquet --max-iters 50 -o sweep.parquet || test $? = 3; } && \
             chain-fit collect --x n --y /kappa_final fl.parquet fl.parquet -o col.parquet",
        )
        .ok();
        ["vmax", "vel", "imp", "fl", "sweep", "col"]
            .iter()
            .map(|name| {
                let path = dir.path(&format!("{name}.parquet"));
                let checked = std::fs::read(&path).unwrap();
                let reader = TableReader::open(path.to_str().unwrap()).unwrap();
                let metadata: Vec<(String, String)> = reader
                    .metadata()
                    .iter()
                    .filter(|(k, _)| k.as_str() != "ARROW:schema")
                    .map(|(k, v)| (k.clone(), v.clone()))
                    .collect();
                let schema = Arc::new(reader.schema().as_ref().clone().with_metadata(std::collections::HashMap::<String, String>::new()));
                let names: Vec<String> = schema.fields().iter().map(|f| f.name().clone()).collect();
                let cols: Vec<&str> = names.iter().map(String::as_str).collect();
                let batches: Vec<RecordBatch> = reader
                    .batches(&cols, 1 << 16)
                    .unwrap()
                    .map(|b| b.unwrap())
                    .collect();
                let unchecked = plain(schema.clone(), &batches, &metadata);
                SeedTable {
                    checked,
                    unchecked,
                    batches,
                    schema,
                    metadata,
                }
            })
            .collect()
    })
}

/// A fresh file name in the fuzz folder.
fn case_path(tag: &str) -> PathBuf {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    static N: AtomicU64 = AtomicU64::new(0);
    let dir = DIR.get_or_init(|| tempfile::tempdir().unwrap());
    let n = N.fetch_add(1, Ordering::Relaxed);
    dir.path().join(format!("{tag}-{n}.parquet"))
}

fn job(model: ModelChoice, input: &str, output: &str) -> FitJob {
    FitJob {
        model,
        inputs: vec![input.to_owned()],
        output: output.to_owned(),
        x: None,
        y: None,
        range: None,
        conditions: Vec::new(),
        envelope: None,
        group_by: None,
        sweep: false,
        curve: None,
        max_iters: 40,
        err: None,
    }
}

/// Every model, a few option sets, and collect on `path`; errors are
/// fine, a panic or a hang fails the case.
fn fit_all(path: PathBuf) {
    fit_some(path, usize::MAX);
}

/// As [`fit_all`], with only the first `most` fits (and collect): the
/// metadata surface needs the readers and one fit of each kind, not every
/// option set on valid data.
fn fit_some(path: PathBuf, most: usize) {
    fuzz::within(DEADLINE, move || {
        let input = path.to_str().unwrap().to_owned();
        let json = path.with_extension("json").to_str().unwrap().to_owned();
        let table = path
            .with_extension("out.parquet")
            .to_str()
            .unwrap()
            .to_owned();
        let curve = path
            .with_extension("curve.parquet")
            .to_str()
            .unwrap()
            .to_owned();
        let maxwell = |zero_mean| {
            ModelChoice::Maxwell(MaxwellOptions {
                zero_mean,
                mass_mg: None,
                grains: None,
                mean_kinetic: None,
            })
        };
        let mut jobs = vec![
            job(ModelChoice::Erfc, &input, &json),
            job(ModelChoice::PowerLaw { space: Space::Log }, &input, &json),
            job(ModelChoice::Line, &input, &json),
            job(ModelChoice::Quadratic { space: Space::Log }, &input, &json),
            job(maxwell(false), &input, &json),
            job(maxwell(true), &input, &json),
        ];
        // The collect and sweep tables' columns, with a selection.
        for (x, y) in [
            ("x", "y"),
            ("rho_d_w_us2_per_mm2", "sigma_us"),
            ("t_us", "vmax_mm_per_us"),
        ] {
            for model in [
                ModelChoice::PowerLaw {
                    space: Space::Linear,
                },
                ModelChoice::Quadratic { space: Space::Log },
                ModelChoice::Line,
            ] {
                let mut j = job(model, &input, &json);
                j.x = Some(x.into());
                j.y = Some(y.into());
                j.conditions = vec!["converged=true".into()];
                jobs.push(j);
            }
        }
        let mut envelope = job(ModelChoice::Erfc, &input, &json);
        envelope.envelope = Some(20.0);
        envelope.range = Some("0:300".into());
        envelope.curve = Some(curve.clone());
        jobs.push(envelope);
        let mut grouped = job(ModelChoice::Line, &input, &table);
        grouped.x = Some("t_us".into());
        grouped.y = Some("vmax_mm_per_us".into());
        grouped.group_by = Some("grain".into());
        jobs.push(grouped);
        let mut sweep = job(ModelChoice::Erfc, &input, &table);
        sweep.inputs.push(input.clone());
        jobs.insert(0, sweep);
        for j in jobs.into_iter().take(most) {
            let _ = j.run();
        }
        for (x, y) in [
            ("n", "/kappa_final"),
            ("rho-dw", "run:/grain_count"),
            ("clock", "abs:/tau_us"),
        ] {
            let _ = Collect::new(vec![input.clone()], x, Some(y), &table).run();
        }
        let _ = std::fs::remove_file(&path);
    });
}

/// A table written by the plain parquet writer (no checksum record, no
/// fsync), so that what the case varies reaches the readers and the fits.
fn write_table(
    schema: Arc<Schema>,
    batches: &[RecordBatch],
    metadata: Vec<(String, String)>,
) -> PathBuf {
    let path = case_path("t");
    std::fs::write(&path, plain(schema, batches, &metadata)).unwrap();
    path
}

fn plain(schema: Arc<Schema>, batches: &[RecordBatch], metadata: &[(String, String)]) -> Vec<u8> {
    let mut bytes = Vec::new();
    let mut w = parquet::arrow::ArrowWriter::try_new(
        &mut bytes,
        schema,
        Some(chain_io::writer_properties(16)),
    )
    .unwrap();
    for b in batches {
        w.write(b).unwrap();
    }
    for (k, v) in metadata {
        w.append_key_value_metadata(parquet::file::metadata::KeyValue::new(k.clone(), v.clone()));
    }
    w.close().unwrap();
    bytes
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
        Just(-1.0),
        Just(1.0),
        -1e3..1e3f64,
        1e-3..1e3f64,
    ]
}

#[derive(Debug, Clone)]
struct ColumnPlan {
    kind: u8,
    nullable: bool,
    values: Vec<Option<f64>>,
}

fn column_plan(rows: usize) -> impl Strategy<Value = ColumnPlan> {
    (
        0u8..7,
        any::<bool>(),
        proptest::collection::vec(proptest::option::weighted(0.9, special()), rows),
    )
        .prop_map(|(kind, nullable, values)| ColumnPlan {
            kind,
            nullable,
            values,
        })
}

fn build_array(plan: &ColumnPlan) -> ArrayRef {
    let v: Vec<Option<f64>> = plan
        .values
        .iter()
        .map(|x| {
            if plan.nullable {
                *x
            } else {
                Some(x.unwrap_or(0.0))
            }
        })
        .collect();
    match plan.kind {
        0 | 6 => Arc::new(Float64Array::from(v)),
        1 => Arc::new(Float32Array::from(
            v.into_iter()
                .map(|x| x.map(|x| x as f32))
                .collect::<Vec<_>>(),
        )),
        2 => Arc::new(UInt32Array::from(
            v.into_iter()
                .map(|x| x.map(|x| x as u32))
                .collect::<Vec<_>>(),
        )),
        3 => Arc::new(Int64Array::from(
            v.into_iter()
                .map(|x| x.map(|x| x as i64))
                .collect::<Vec<_>>(),
        )),
        4 => Arc::new(StringArray::from(
            v.into_iter()
                .map(|x| x.map(|x| x.to_string()))
                .collect::<Vec<_>>(),
        )),
        _ => Arc::new(BooleanArray::from(
            v.into_iter()
                .map(|x| x.map(|x| x > 0.0))
                .collect::<Vec<_>>(),
        )),
    }
}

/// The columns every model and option set above reads.
const NAMES: [&str; 12] = [
    "t_us",
    "vmax_mm_per_us",
    "v_mid_mm_per_us",
    "density_per_mm_per_us",
    "impulse_left_mg_mm_per_us",
    "t_end_us",
    "kappa",
    "x",
    "y",
    "converged",
    "grain",
    "mass_ref_mg",
];

proptest! {
    #![proptest_config(fuzz::config())]

    #[test]
    fn fuzz_fit_table_bytes(
        which in 0usize..6,
        checked in any::<bool>(),
        mutations in fuzz::mutations(4000, 4),
    ) {
        let seed = &seeds()[which];
        let base = if checked { &seed.checked } else { &seed.unchecked };
        let path = case_path("bytes");
        std::fs::write(&path, fuzz::mutate(base, &mutations)).unwrap();
        fit_all(path);
    }

    #[test]
    fn fuzz_fit_table_metadata(
        which in 0usize..6,
        key in prop_oneof![Just(RUN_KEY), Just(STAGES_KEY), Just(ANALYSIS_RESULT_KEY)],
        edits in fuzz::json_edits(3),
        text_mutations in proptest::option::weighted(0.2, fuzz::mutations(3000, 2)),
    ) {
        let seed = &seeds()[which];
        let mut metadata = seed.metadata.clone();
        for (k, v) in &mut metadata {
            if k == key {
                let mut doc: serde_json::Value = serde_json::from_str(v).unwrap();
                for e in &edits {
                    fuzz::apply_edit(&mut doc, e);
                }
                let mut text = doc.to_string();
                if let Some(m) = &text_mutations {
                    text = String::from_utf8_lossy(&fuzz::mutate(text.as_bytes(), m)).into_owned();
                }
                *v = text;
            }
        }
        fit_some(write_table(seed.schema.clone(), &seed.batches, metadata), 7);
    }

    #[test]
    fn fuzz_fit_table_columns(
        which in 0usize..6,
        pair in 0usize..PAIRS.len(),
        clean in proptest::bool::weighted(0.7),
        plan in (0usize..40).prop_flat_map(|rows| {
            (
                column_plan(rows),
                column_plan(rows),
                proptest::collection::vec((0usize..NAMES.len(), column_plan(rows)), 0..4),
            )
        }),
    ) {
        let seed = &seeds()[which];
        let (x_plan, y_plan, others) = plan;
        let (x, y) = PAIRS[pair];
        let mut fields = Vec::new();
        let mut cols: Vec<ArrayRef> = Vec::new();
        // The pair a model reads: numbers, finite and non-null when clean
        // (extremes, zeros and negatives included), else anything.
        let mut planned = vec![(x, x_plan), (y, y_plan)];
        planned.extend(others.into_iter().map(|(slot, c)| (NAMES[slot], c)));
        for (i, (name, mut c)) in planned.into_iter().enumerate() {
            if fields.iter().any(|f: &Field| f.name() == name) {
                continue;
            }
            if clean && i < 2 {
                c.kind = 0;
                c.nullable = false;
                c.values = c.values.iter().map(|v| v.filter(|v| v.is_finite()).or(Some(1.0))).collect();
            }
            let a = build_array(&c);
            fields.push(Field::new(name, a.data_type().clone(), true));
            cols.push(a);
        }
        let schema = Arc::new(Schema::new(fields));
        let batch = RecordBatch::try_new(schema.clone(), cols).unwrap();
        fit_all(write_table(schema, &[batch], seed.metadata.clone()));
    }
}

/// A real erfc result (of the vmax seed), as JSON text.
fn fit_json() -> &'static str {
    static JSON: OnceLock<String> = OnceLock::new();
    JSON.get_or_init(|| {
        let input = case_path("fit-seed");
        std::fs::write(&input, &seeds()[0].checked).unwrap();
        let out = input.with_extension("json");
        job(
            ModelChoice::Erfc,
            input.to_str().unwrap(),
            out.to_str().unwrap(),
        )
        .run()
        .unwrap();
        std::fs::read_to_string(&out).unwrap()
    })
}

/// The value specs a point reads from a file's run record.
const RUN_SPECS: [&str; 7] = [
    "rho-dw",
    "n",
    "dw",
    "d",
    "rho-d",
    "clock",
    "run:/grain_count",
];

proptest! {
    #![proptest_config(fuzz::config())]

    #[test]
    fn fuzz_collect_fit_json(
        spec in 0..RUN_SPECS.len(),
        edits in fuzz::record_edits(),
        whole in proptest::bool::weighted(0.1),
        write in proptest::bool::weighted(0.02),
    ) {
        let mut doc: serde_json::Value = serde_json::from_str(fit_json()).unwrap();
        let target = if whole {
            &mut doc
        } else {
            doc.pointer_mut("/provenance/run").unwrap()
        };
        for e in &edits {
            fuzz::apply_edit(target, e);
        }
        let input = case_path("fit").with_extension("json");
        std::fs::write(&input, serde_json::to_vec(&doc).unwrap()).unwrap();
        let output = input.with_extension("parquet");
        fuzz::within(DEADLINE, move || {
            let y = "/parameters/sigma_us/value";
            // The reading of every case (the file, its run record, the
            // point); 1 in 50 the whole collect, which also writes the table
            // (its cost is the disk's).
            let r = if write {
                Collect::new(
                    vec![input.to_str().unwrap().to_owned()],
                    RUN_SPECS[spec],
                    Some(y),
                    output.to_str().unwrap(),
                )
                .run()
                .map(|_| ())
            } else {
                let spec = PointSpec {
                    x: ValueSpec::parse(RUN_SPECS[spec]).unwrap(),
                    y: ValueSpec::parse(y).unwrap(),
                    err: None,
                };
                Source::open(&input)
                    .map_err(chain_fit::Error::from)
                    .and_then(|src| spec.point(&src, None))
                    .map(|_| ())
            };
            if let Err(e) = r {
                let msg = e.to_string();
                assert!(!msg.contains('\n') && msg.chars().count() <= 600, "{msg:?}");
                assert!(!msg.contains("Some("), "{msg}");
                assert!(msg.contains(input.to_str().unwrap()), "names no file: {msg}");
            }
            let _ = std::fs::remove_file(&input);
            let _ = std::fs::remove_file(&output);
        });
    }
}

/// The (x, y) columns the models read by default and in the jobs above.
const PAIRS: [(&str, &str); 6] = [
    ("t_us", "vmax_mm_per_us"),
    ("v_mid_mm_per_us", "density_per_mm_per_us"),
    ("t_us", "impulse_left_mg_mm_per_us"),
    ("t_end_us", "kappa"),
    ("x", "y"),
    ("rho_d_w_us2_per_mm2", "sigma_us"),
];

/// The seeds fit cleanly, so the fuzz cases start from tables that reach
/// the models.
#[test]
fn the_seeds_are_valid() {
    let seeds = seeds();
    let vmax = case_path("seed");
    std::fs::write(&vmax, &seeds[0].checked).unwrap();
    let out = vmax.with_extension("json");
    let _ = std::fs::remove_file(&out);
    let done = job(
        ModelChoice::Erfc,
        vmax.to_str().unwrap(),
        out.to_str().unwrap(),
    )
    .run()
    .unwrap();
    let _ = done;
    assert!(out.exists());
    for s in seeds {
        assert!(!s.batches.is_empty());
    }
    // The analysis tables carry the run (sweep and collect tables carry
    // their inputs' records elsewhere).
    for s in &seeds[..4] {
        assert!(s.metadata.iter().any(|(k, _)| k == RUN_KEY));
    }
    let _ = DataType::Null;
}
