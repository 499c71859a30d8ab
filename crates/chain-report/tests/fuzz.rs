//! Fuzz targets, one per input surface of chain-report, in process through
//! the library (`plot::render_svg`: read, lay out and draw a figure as SVG
//! without writing it; the page's `discover`, `measure` and `render`):
//!
//! | target | surface | inputs |
//! |---|---|---|
//! | `fuzz_fit_run_record` | the run record a fit JSON embeds | real `chain-fit` results, `provenance.run` (now and then the whole document) edited as JSON: values replaced (nulls, wrong types, NaN and inf as strings, huge numbers), members removed, arrays emptied, cut or grown; each case a point of `scatter` and `means` whose x is read from the record (rho-dw, n, dw, d, rho-d, clock, run:/grain_count), a `fit:` overlay and the page's fit table |
//! | `fuzz_fit_json` | the fit JSON chain-report reads | real `chain-fit` results (erfc, powerlaw, maxwell), bytes mutated or one value replaced; each case drawn as a `fit:` overlay, as a point of `scatter` (y, err: value specs into it) and through the page's fit table |
//! | `fuzz_table_bytes` | the analysis tables, as files | small tables of every kind the report draws, written with the table contracts, bytes mutated |
//! | `fuzz_table_values` | the tables' numbers | one cell replaced by an edge value (±inf, NaN, ±1e308, 5e-324, 0, …) |
//! | `fuzz_table_metadata` | the tables' metadata | `chain.run`, `chain.analyze.result` or `chain.stages` mutated (bytes or one JSON value) |
//! | `fuzz_paper_values` | `data/paper-values.json` as the page reads it | the shipped file, bytes mutated or one value replaced, measured against real tables and fits |
//!
//! Each case runs under `fuzz::within` with a deadline (a hang fails it),
//! must not panic, and must end in a figure (or page) or an error that is
//! one short line without `Some(`. `CHAIN_FUZZ_CASES` sets the cases per
//! target (`make fuzz`: 10 000); each target prints its cases, how many drew
//! and its time (`-- --nocapture`).

mod common;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use arrow_array::{Array, ArrayRef, Float64Array, RecordBatch, UInt32Array, UInt64Array};
use chain_io::TableReader;
use chain_report::draw::heat::ColorMapName;
use chain_report::page::{PageOptions, discover, measure, render};
use chain_report::plot::heatmap::HeatmapPlot;
use chain_report::plot::lines::{LineOptions, Lines};
use chain_report::plot::points::{PointOptions, Points};
use chain_report::plot::{FigureOptions, render_svg};
use chain_testkit::fuzz::{self, Mutation};
use chain_testkit::{WorkDir, repo_root};
use common::*;
use proptest::prelude::*;
use proptest::test_runner::TestRunner;
use serde_json::Value;

use chain_testkit::fuzz::proptest;

/// The longest a case may take (they take milliseconds).
const DEADLINE: Duration = Duration::from_secs(20);

/// Small figures: the key points and ranges are what is fuzzed, not pixels.
fn options(out: &Path) -> FigureOptions {
    let mut o = FigureOptions::new(out);
    o.panel_size = (240, 180);
    o
}

/// What every outcome must be: a figure, or one short error line.
#[track_caller]
fn check<T, E: std::fmt::Display>(what: &str, r: Result<T, E>) -> bool {
    match r {
        Ok(_) => true,
        Err(e) => {
            let line = chain_report::one_line(&e.to_string());
            let msg = e.to_string();
            assert!(!msg.contains('\n'), "{what}: a multi-line error: {msg:?}");
            assert!(
                msg.chars().count() <= 600,
                "{what}: {} chars: {line}",
                msg.len()
            );
            assert!(!msg.contains("Some("), "{what}: {msg}");
            assert!(!msg.trim().is_empty(), "{what}: an empty error");
            false
        }
    }
}

/// Counts of a target's cases.
#[derive(Default)]
struct Tally {
    cases: AtomicUsize,
    drawn: AtomicUsize,
}

impl Tally {
    fn report(&self, name: &str, started: Instant) {
        eprintln!(
            "{name}: {} cases, {} drew, {:.1} s",
            self.cases.load(Ordering::Relaxed),
            self.drawn.load(Ordering::Relaxed),
            started.elapsed().as_secs_f64()
        );
    }
}

/// `CHAIN_FUZZ_SURVEY=1`: instead of stopping at the first failing case
/// (and shrinking it), count the failures by kind and go on, to see the
/// kinds of a surface at once. Stops after 3 hangs
/// (each leaves a thread spinning).
fn survey() -> bool {
    std::env::var("CHAIN_FUZZ_SURVEY").is_ok_and(|v| v == "1")
}

/// Runs `strategy`'s cases through `case`, each in its own folder under
/// `dir` (removed after it), under [`DEADLINE`].
fn run_cases<S, F>(name: &str, dir: &WorkDir, strategy: S, case: F)
where
    S: Strategy,
    S::Value: Send + std::fmt::Debug + 'static,
    F: Fn(S::Value, &Path) -> bool + Send + Sync + 'static,
{
    let started = Instant::now();
    let tally = Arc::new(Tally::default());
    let case = Arc::new(case);
    let n = AtomicUsize::new(0);
    let survey = survey();
    let deadline = if survey {
        Duration::from_secs(5)
    } else {
        DEADLINE
    };
    let failures = std::sync::Mutex::new(std::collections::BTreeMap::<String, usize>::new());
    let hangs = AtomicUsize::new(0);
    if survey {
        std::panic::set_hook(Box::new(|_| {}));
    }
    let mut config = fuzz::config();
    if survey {
        config.max_shrink_iters = 0;
    }
    let mut runner = TestRunner::new(config);
    let result = runner.run(&strategy, |input| {
        if hangs.load(Ordering::Relaxed) >= 3 {
            return Ok(());
        }
        let folder = dir.path(&format!("case{}", n.fetch_add(1, Ordering::Relaxed)));
        std::fs::create_dir_all(&folder).unwrap();
        let (case, tally, f) = (case.clone(), tally.clone(), folder.clone());
        let shown = format!("{input:?}");
        let run = move || {
            fuzz::within(deadline, move || {
                let drew = case(input, &f);
                tally.cases.fetch_add(1, Ordering::Relaxed);
                tally.drawn.fetch_add(usize::from(drew), Ordering::Relaxed);
            })
        };
        if survey {
            if let Err(e) = std::panic::catch_unwind(std::panic::AssertUnwindSafe(run)) {
                let msg = e.downcast_ref::<String>().cloned().unwrap_or_default();
                if msg.contains("a hang") {
                    hangs.fetch_add(1, Ordering::Relaxed);
                }
                // The kind: the message up to its first digit-free 60 chars.
                let kind: String = msg
                    .chars()
                    .filter(|c| !c.is_ascii_digit())
                    .take(110)
                    .collect();
                let mut f = failures.lock().unwrap();
                let count = f.entry(kind.clone()).or_default();
                if *count == 0 {
                    eprintln!(
                        "{name}: new failure: {kind}\n    input: {}",
                        chain_io::clip(&shown)
                    );
                }
                *count += 1;
            }
        } else {
            run();
        }
        let _ = std::fs::remove_dir_all(&folder);
        Ok(())
    });
    tally.report(name, started);
    if survey {
        let _ = std::panic::take_hook();
        let f = failures.lock().unwrap();
        eprintln!(
            "{name}: survey: {} failing cases of {} kinds, {} hangs",
            f.values().sum::<usize>(),
            f.len(),
            hangs.load(Ordering::Relaxed)
        );
        for (k, c) in f.iter() {
            eprintln!("  {c:6}  {k}");
        }
    }
    if let Err(e) = result {
        panic!("{name}: {e}");
    }
}

/// Edge numbers for cells and JSON values.
const EDGES: [f64; 18] = [
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::NAN,
    0.0,
    -0.0,
    1e308,
    -1e308,
    f64::MAX,
    5e-324,
    f64::MIN_POSITIVE,
    1e-300,
    1e300,
    -1.0,
    1e-12,
    1.0 + 1e-15,
    4_294_967_297.0,
    9_007_199_254_740_993.0,
    1e15,
];

/// A replacement for one JSON value.
fn json_edge(k: usize) -> Value {
    let numbers = EDGES.iter().filter(|v| v.is_finite());
    let mut all: Vec<Value> = numbers.map(|&v| serde_json::json!(v)).collect();
    all.extend([
        Value::Null,
        Value::Bool(true),
        serde_json::json!(""),
        serde_json::json!("x".repeat(5000)),
        serde_json::json!([]),
        serde_json::json!({}),
        serde_json::json!(u64::MAX),
        serde_json::json!(-1),
        serde_json::json!([1.0, 2.0]),
        serde_json::json!("javascript:alert(1)"),
        serde_json::json!("<script>alert(1)</script>"),
    ]);
    all[k % all.len()].clone()
}

/// Every leaf (and every object member) of `v`, depth first, as a JSON
/// pointer.
fn pointers(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let p = format!("{at}/{}", k.replace('~', "~0").replace('/', "~1"));
                out.push(p.clone());
                pointers(x, p, out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                pointers(x, format!("{at}/{i}"), out);
            }
        }
        _ => out.push(at),
    }
}

/// A mutation of a JSON text: bytes, or one value replaced (or removed).
#[derive(Debug, Clone)]
enum JsonMutation {
    Bytes(Vec<Mutation>),
    Value {
        at: usize,
        edge: usize,
        remove: bool,
    },
}

fn json_mutation(size: usize) -> impl Strategy<Value = JsonMutation> {
    prop_oneof![
        fuzz::mutations(size, 4).prop_map(JsonMutation::Bytes),
        (
            any::<usize>(),
            any::<usize>(),
            proptest::bool::weighted(0.15)
        )
            .prop_map(|(at, edge, remove)| JsonMutation::Value { at, edge, remove }),
    ]
}

fn apply_json(text: &str, m: &JsonMutation) -> Vec<u8> {
    match m {
        JsonMutation::Bytes(ms) => fuzz::mutate(text.as_bytes(), ms),
        JsonMutation::Value { at, edge, remove } => {
            let mut doc: Value = serde_json::from_str(text).expect("valid JSON");
            let mut ps = Vec::new();
            pointers(&doc, String::new(), &mut ps);
            if ps.is_empty() {
                return text.as_bytes().to_vec();
            }
            let p = &ps[at % ps.len()];
            if *remove {
                let (parent, key) = p.rsplit_once('/').expect("a pointer");
                if let Some(Value::Object(m)) = doc.pointer_mut(parent) {
                    m.remove(&key.replace("~1", "/").replace("~0", "~"));
                }
            } else if let Some(slot) = doc.pointer_mut(p) {
                *slot = json_edge(*edge);
            }
            serde_json::to_vec_pretty(&doc).expect("serialises")
        }
    }
}

// ---------------------------------------------------------------- fits

/// Real chain-fit results (the binary writes them once per target): the
/// model, the JSON, the first parameter's name.
fn fit_fixtures(dir: &WorkDir) -> Vec<(String, String, String)> {
    let v = dir.path("vmax.parquet");
    vmax_table(&v, "steel-dw19", 19.0, 20_000.0, 5_000.0, 400);
    let vel = dir.path("vel.parquet");
    velocities_table(&vel, "steel-dw19", 2e-5);
    let xy = dir.path("xy.parquet");
    let xs: Vec<f64> = [0.05, 0.5, 5.0, 10.0, 19.0, 30.0, 75.0].to_vec();
    let ys: Vec<f64> = xs.iter().map(|x| 1e-6 * x.powf(0.6)).collect();
    chain_testkit::synthetic::write_f64_table(&xy, &[("x", xs), ("y", ys)], vec![]);
    let mut out = Vec::new();
    for (model, input, args) in [
        ("erfc", &v, &[][..]),
        ("powerlaw", &xy, &["--x", "x", "--y", "y"][..]),
        ("maxwell", &vel, &["--zero-mean"][..]),
    ] {
        let p = dir.path(&format!("{model}.json"));
        let r = fit(model, input, args, &p);
        let first = r.parameter_order[0].clone();
        out.push((
            model.to_owned(),
            std::fs::read_to_string(&p).unwrap(),
            first,
        ));
    }
    out
}

#[test]
fn fuzz_fit_json() {
    let dir = WorkDir::new();
    let fits = Arc::new(fit_fixtures(&dir));
    let table = dir.path("vmax.parquet");
    let size = fits.iter().map(|f| f.1.len()).max().unwrap();
    let strategy = (0..fits.len(), json_mutation(size));
    run_cases("fuzz_fit_json", &dir, strategy, move |(k, m), folder| {
        let bytes = apply_json(&fits[k].1, &m);
        let file = folder.join(format!("{}.json", fits[k].0));
        std::fs::write(&file, &bytes).unwrap();
        let f = file.display().to_string();
        let out = folder.join("fig");
        // A fit: overlay over a vmax table.
        let series = Lines {
            kind: chain_report::plot::series::Series,
            options: LineOptions::default(),
        };
        let items = [table.display().to_string(), format!("fit:{f}")];
        let mut drew = check("fit: overlay", render_svg(&series, &items, &options(&out)));
        // Points of a scatter: value specs into the fit (a statistic, the
        // first parameter ± its error), the fit drawn over them.
        let scatter = Points {
            kind: chain_report::plot::scatter::Scatter,
            options: PointOptions {
                x: "/statistics/n_points".into(),
                y: Some("/statistics/r_squared".into()),
                err: Some("/statistics/residual_std".into()),
                ..PointOptions::default()
            },
        };
        let p = &fits[k].2;
        let items = [
            f.clone(),
            "series:parameter".into(),
            format!("y:/parameters/{p}/value"),
            format!("err:/parameters/{p}/stderr"),
            f.clone(),
            format!("fit:{f}"),
        ];
        drew &= check(
            "scatter point",
            render_svg(&scatter, &items, &options(&out)),
        );
        // The page's table of every fit result.
        let found = discover::find_fits(folder);
        drew &= check("the page's fit table", found.as_ref().map(|_| ()));
        if let Ok(found) = found {
            let opts = PageOptions::new(folder, folder.join("index.html"));
            let html = render::page(&opts, None, &[], &found, &[]);
            assert!(!html.contains("<script"), "an unescaped script in the page");
        }
        drew
    });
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

#[test]
fn fuzz_fit_run_record() {
    let dir = WorkDir::new();
    // The fits of analysis tables (erfc, maxwell) embed their run record;
    // the power law of a bare x–y table has none.
    let fits: Vec<_> = fit_fixtures(&dir)
        .into_iter()
        .filter(|f| {
            let doc: Value = serde_json::from_str(&f.1).unwrap();
            doc["provenance"]["run"].is_object()
        })
        .collect();
    assert_eq!(fits.len(), 2, "erfc and maxwell carry a run record");
    let fits = Arc::new(fits);
    let strategy = (
        0..fits.len(),
        0..RUN_SPECS.len(),
        fuzz::record_edits(),
        proptest::bool::weighted(0.1),
    );
    run_cases(
        "fuzz_fit_run_record",
        &dir,
        strategy,
        move |(k, spec, edits, whole), folder| {
            let mut doc: Value = serde_json::from_str(&fits[k].1).unwrap();
            // Mostly the run record; now and then the whole document.
            let target = if whole {
                &mut doc
            } else {
                doc.pointer_mut("/provenance/run").unwrap()
            };
            for e in &edits {
                fuzz::apply_edit(target, e);
            }
            let file = folder.join(format!("{}.json", fits[k].0));
            std::fs::write(&file, serde_json::to_vec(&doc).unwrap()).unwrap();
            let f = file.display().to_string();
            let out = folder.join("fig");
            let p = &fits[k].2;
            let x = RUN_SPECS[spec];
            let items = [f.clone(), format!("fit:{f}")];
            let point = PointOptions {
                x: x.into(),
                y: Some(format!("/parameters/{p}/value")),
                err: Some(format!("/parameters/{p}/stderr")),
                ..PointOptions::default()
            };
            let scatter = Points {
                kind: chain_report::plot::scatter::Scatter,
                options: point.clone(),
            };
            let mut drew = check("scatter", render_svg(&scatter, &items, &options(&out)));
            // The same point on means' axes, where the record read (where it
            // did not, means reads it through the same value spec).
            if drew {
                let means = Points {
                    kind: chain_report::plot::means::Means,
                    options: point,
                };
                drew &= check("means", render_svg(&means, &items[..1], &options(&out)));
            }
            let found = discover::find_fits(folder);
            drew &= check("the page's fit table", found.as_ref().map(|_| ()));
            if let Ok(found) = found {
                let opts = PageOptions::new(folder, folder.join("index.html"));
                let html = render::page(&opts, None, &[], &found, &[]);
                assert!(
                    !html.chars().any(|c| c.is_control() && c != '\n'),
                    "a control character in the page"
                );
            }
            drew
        },
    );
}

// ---------------------------------------------------------------- tables

/// The kinds of table the report draws, and how.
const KINDS: [&str; 8] = [
    "heatmap", "series", "kappa", "spectrum", "hist", "scatter", "means", "table",
];

/// A small valid table of each kind, written with the contracts.
fn table_fixtures(dir: &WorkDir) -> Vec<PathBuf> {
    KINDS
        .iter()
        .map(|kind| {
            let p = dir.path(&format!("{kind}.parquet"));
            match *kind {
                "heatmap" => ke_density(&p, 4, 30, "steel-dw19", 19.0),
                "series" => vmax_table(&p, "steel-dw19", 19.0, 20_000.0, 5_000.0, 200),
                "kappa" => fluctuation_table(&p, "steel-dw19", 19.0, 300.0),
                "spectrum" => {
                    let mut rows = chain_io::tables::spectrum::Rows::default();
                    for k in 1..200u32 {
                        let f = f64::from(k) * 25.0;
                        let d = 1e-9 * (-((f - 2500.0) / 300.0).powi(2)).exp();
                        rows.push(chain_io::tables::spectrum::Row {
                            k,
                            frequency_hz: f,
                            member: 0,
                            dct_mm2_per_us2: d,
                            power: d * d,
                        });
                    }
                    write_batch(
                        &p,
                        rows.take_batch().unwrap(),
                        metadata(
                            &run_record("toy-n39", 39, 19.0),
                            Some(serde_json::json!({"peak_frequency_hz": 2500.0})),
                        ),
                    );
                }
                "hist" => velocities_table(&p, "steel-dw19", 2e-5),
                "scatter" | "means" => {
                    let mut rows = chain_io::tables::contacts::Rows::default();
                    for k in 0..20u32 {
                        rows.push(chain_io::tables::contacts::Row {
                            t_us: f64::from(k),
                            member: 0,
                            grain_grain: 30 + k % 3,
                            grain_wall: 2,
                        });
                    }
                    write_batch(
                        &p,
                        rows.take_batch().unwrap(),
                        metadata(
                            &run_record("steel-dw19", 38, 19.0),
                            Some(serde_json::json!({
                                "from_us": 0.0, "to_us": 19.0, "samples": 20,
                                "grain_grain_mean": 31.0, "grain_grain_std": 0.8,
                                "grain_wall_mean": 2.0, "grain_wall_std": 0.0,
                            })),
                        ),
                    );
                }
                _ => {
                    let x: Vec<f64> = (1..=8).map(|i| f64::from(i) * 0.7).collect();
                    let y: Vec<f64> = x.iter().map(|x| 1e-3 * x.powf(-0.5)).collect();
                    let e: Vec<f64> = y.iter().map(|y| 0.05 * y).collect();
                    chain_testkit::synthetic::write_f64_table(
                        &p,
                        &[("x", x), ("y", y), ("err", e)],
                        vec![],
                    );
                }
            }
            p
        })
        .collect()
}

/// Draws table `path` as a figure of kind `KINDS[kind]`.
fn draw_table(kind: usize, path: &Path, out: &Path) -> bool {
    let f = path.display().to_string();
    let fig = options(out);
    let r = match KINDS[kind] {
        "heatmap" => {
            let plot = HeatmapPlot {
                bins: 40,
                colormap: ColorMapName::Jet,
                ..HeatmapPlot::default()
            };
            render_svg(&plot, &[f], &fig)
        }
        "series" => render_svg(
            &Lines {
                kind: chain_report::plot::series::Series,
                options: LineOptions::default(),
            },
            &[f],
            &fig,
        ),
        "kappa" => render_svg(
            &Lines {
                kind: chain_report::plot::kappa::Kappa,
                options: LineOptions::default(),
            },
            &[f, "slope:-0.5".into()],
            &fig,
        ),
        "spectrum" => render_svg(
            &Lines {
                kind: chain_report::plot::spectrum::Spectrum,
                options: LineOptions::default(),
            },
            &[f],
            &fig,
        ),
        "hist" => render_svg(
            &Lines {
                kind: chain_report::plot::hist::Hist,
                options: LineOptions::default(),
            },
            &[f],
            &fig,
        ),
        "scatter" => render_svg(
            &Points {
                kind: chain_report::plot::scatter::Scatter,
                options: PointOptions {
                    y: Some("/grain_grain_mean".into()),
                    err: Some("/grain_grain_std".into()),
                    ..PointOptions::default()
                },
            },
            &[f.clone(), "x:n".into(), f],
            &fig,
        ),
        "means" => render_svg(
            &Points {
                kind: chain_report::plot::means::Means,
                options: PointOptions {
                    x: "dw".into(),
                    y: Some("/grain_wall_mean".into()),
                    err: Some("/grain_wall_std".into()),
                    ..PointOptions::default()
                },
            },
            &[f.clone(), "series:b".into(), "x:rho-d".into(), f],
            &fig,
        ),
        _ => render_svg(
            &Points {
                kind: chain_report::plot::scatter::Scatter,
                options: PointOptions::default(),
            },
            &[format!("table:{f}"), "slope:-0.5".into()],
            &fig,
        ),
    };
    check(KINDS[kind], r)
}

#[test]
fn fuzz_table_bytes() {
    let dir = WorkDir::new();
    let tables: Arc<Vec<Vec<u8>>> = Arc::new(
        table_fixtures(&dir)
            .iter()
            .map(|p| std::fs::read(p).unwrap())
            .collect(),
    );
    // Every fixture draws as it is.
    for (k, p) in table_fixtures(&dir).iter().enumerate() {
        assert!(draw_table(k, p, &dir.path("valid")), "{}", KINDS[k]);
    }
    let size = tables.iter().map(Vec::len).max().unwrap();
    let strategy = (0..KINDS.len(), fuzz::mutations(size, 4));
    run_cases("fuzz_table_bytes", &dir, strategy, move |(k, m), folder| {
        let file = folder.join(format!("{}.parquet", KINDS[k]));
        std::fs::write(&file, fuzz::mutate(&tables[k], &m)).unwrap();
        draw_table(k, &file, &folder.join("fig"))
    });
}

/// A table read back: its columns and its key-value metadata.
struct Decoded {
    batch: RecordBatch,
    metadata: Vec<(String, String)>,
}

fn decode(path: &Path) -> Decoded {
    let reader = TableReader::open(path.to_str().unwrap()).unwrap();
    let metadata: Vec<(String, String)> = reader
        .metadata()
        .iter()
        .filter(|(k, _)| k.starts_with("chain."))
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    let names: Vec<String> = reader
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let batches: Vec<RecordBatch> = reader
        .batches(&names, 1 << 20)
        .unwrap()
        .map(|b| b.unwrap())
        .collect();
    assert_eq!(batches.len(), 1);
    Decoded {
        batch: batches.into_iter().next().unwrap(),
        metadata,
    }
}

/// `batch` with cell (`row`, `col`) set to `v` (integers: its nearest, or
/// an edge of the type).
fn with_cell(batch: &RecordBatch, col: usize, row: usize, v: f64) -> RecordBatch {
    let col = col % batch.num_columns();
    let row = row % batch.num_rows().max(1);
    let arr = batch.column(col);
    let new: ArrayRef = if let Some(a) = arr.as_any().downcast_ref::<Float64Array>() {
        let mut vals: Vec<f64> = a.values().to_vec();
        vals[row] = v;
        Arc::new(Float64Array::from(vals))
    } else if let Some(a) = arr.as_any().downcast_ref::<UInt32Array>() {
        let mut vals: Vec<u32> = a.values().to_vec();
        vals[row] = if v.is_nan() { u32::MAX } else { v as u32 };
        Arc::new(UInt32Array::from(vals))
    } else if let Some(a) = arr.as_any().downcast_ref::<UInt64Array>() {
        let mut vals: Vec<u64> = a.values().to_vec();
        vals[row] = if v.is_nan() { u64::MAX } else { v as u64 };
        Arc::new(UInt64Array::from(vals))
    } else {
        arr.clone()
    };
    let mut cols = batch.columns().to_vec();
    cols[col] = new;
    RecordBatch::try_new(batch.schema(), cols).unwrap()
}

#[test]
fn fuzz_table_values() {
    let dir = WorkDir::new();
    let decoded: Arc<Vec<Decoded>> =
        Arc::new(table_fixtures(&dir).iter().map(|p| decode(p)).collect());
    let strategy = (
        0..KINDS.len(),
        any::<usize>(),
        any::<usize>(),
        0..EDGES.len(),
        proptest::collection::vec((any::<usize>(), any::<usize>(), 0..EDGES.len()), 0..3),
    );
    run_cases(
        "fuzz_table_values",
        &dir,
        strategy,
        move |(k, col, row, e, more), folder| {
            let d = &decoded[k];
            let mut batch = with_cell(&d.batch, col, row, EDGES[e]);
            for (c, r, e) in more {
                batch = with_cell(&batch, c, r, EDGES[e]);
            }
            let file = folder.join(format!("{}.parquet", KINDS[k]));
            write_batch(&file, batch, d.metadata.clone());
            draw_table(k, &file, &folder.join("fig"))
        },
    );
}

#[test]
fn fuzz_table_metadata() {
    let dir = WorkDir::new();
    let decoded: Arc<Vec<Decoded>> =
        Arc::new(table_fixtures(&dir).iter().map(|p| decode(p)).collect());
    let size = decoded
        .iter()
        .flat_map(|d| d.metadata.iter().map(|(_, v)| v.len()))
        .max()
        .unwrap();
    let strategy = (0..KINDS.len(), any::<usize>(), json_mutation(size));
    run_cases(
        "fuzz_table_metadata",
        &dir,
        strategy,
        move |(k, key, m), folder| {
            let d = &decoded[k];
            let mut meta = d.metadata.clone();
            if !meta.is_empty() {
                let i = key % meta.len();
                let text = apply_json(&meta[i].1, &m);
                meta[i].1 = String::from_utf8_lossy(&text).into_owned();
            }
            let file = folder.join(format!("{}.parquet", KINDS[k]));
            write_batch(&file, d.batch.clone(), meta);
            draw_table(k, &file, &folder.join("fig"))
        },
    );
}

// ---------------------------------------------------------------- paper values

#[test]
fn fuzz_paper_values() {
    let dir = WorkDir::new();
    // What the shipped values file measures, in part: real tables and fits
    // where it looks for them (the rest read "not built").
    let base = dir.path("out");
    for sub in ["fig1", "fig4", "fig5", "fig6", "fig10"] {
        std::fs::create_dir_all(base.join(sub)).unwrap();
    }
    ke_density(
        &base.join("fig1/ke-dw19.parquet"),
        4,
        30,
        "steel-dw19",
        19.0,
    );
    fluctuation_table(
        &base.join("fig5/fluctuation-dw19.parquet"),
        "steel-dw19",
        19.0,
        300.0,
    );
    for (name, text, _) in fit_fixtures(&dir) {
        let to = match name.as_str() {
            "erfc" => "fig4/erfc-dw19.json",
            "powerlaw" => "fig5/kappa-vs-n-dw19.json",
            _ => "fig6/maxwell-dw19.json",
        };
        std::fs::write(base.join(to), text).unwrap();
    }
    let shipped = std::fs::read_to_string(repo_root().join("data/paper-values.json")).unwrap();
    // The shipped file measures as it is.
    let values = measure::PaperValues::read(&repo_root().join("data/paper-values.json")).unwrap();
    let statements = measure::measure_all(&values, &base).unwrap();
    assert!(statements.iter().any(|s| {
        s.measured
            .iter()
            .any(|m| matches!(m.outcome, measure::Outcome::Value { .. }))
    }));
    let strategy = json_mutation(shipped.len());
    run_cases("fuzz_paper_values", &dir, strategy, move |m, folder| {
        let file = folder.join("paper-values.json");
        std::fs::write(&file, apply_json(&shipped, &m)).unwrap();
        let values = measure::PaperValues::read(&file);
        if !check("paper-values.json", values.as_ref().map(|_| ())) {
            return false;
        }
        let values = values.unwrap();
        let statements = measure::measure_all(&values, &base);
        if !check("measured values", statements.as_ref().map(|_| ())) {
            return false;
        }
        let mut opts = PageOptions::new(&base, folder.join("index.html"));
        opts.values = Some(file.clone());
        let html = render::page(&opts, Some(&values), &statements.unwrap(), &[], &[]);
        assert!(!html.contains("<script"), "an unescaped script in the page");
        true
    });
}

/// The fuzz targets' own check: an input that hangs plotters unguarded
/// (a table holding an inf on a log axis) ends, through the same path the
/// targets use.
#[test]
fn an_inf_on_a_log_axis_ends() {
    let dir = WorkDir::new();
    let tables = table_fixtures(&dir);
    let d = decode(&tables[2]);
    // κ, the column the kappa kind draws on its log y axis
    let kappa = d.batch.schema().index_of("kappa").unwrap();
    let batch = with_cell(&d.batch, kappa, 7, f64::INFINITY);
    let file = dir.path("inf.parquet");
    write_batch(&file, batch, d.metadata);
    let out = dir.path("fig");
    fuzz::within(DEADLINE, move || assert!(!draw_table(2, &file, &out)));
}

/// What `fuzz_table_bytes` found: a footer whose column chunk lies outside
/// the file, which the parquet crate meets with a panic (an assertion in
/// `ColumnChunkMetaData::byte_range`; flipping bit 7 of footer byte 515,
/// 599 or 686 of the x–y table makes one). Every bit flip of that footer
/// is an error or a figure, and some are that error.
#[test]
fn corrupt_footers_are_errors_not_panics() {
    let dir = WorkDir::new();
    let table = table_fixtures(&dir).remove(7);
    let bytes = std::fs::read(&table).unwrap();
    let footer = u32::from_le_bytes(bytes[bytes.len() - 8..bytes.len() - 4].try_into().unwrap());
    let start = bytes.len() - 8 - footer as usize;
    let folder = dir.path("scan");
    std::fs::create_dir_all(&folder).unwrap();
    let gave_up = dir.path("outside.parquet");
    let keep = gave_up.clone();
    fuzz::within(Duration::from_secs(300), move || {
        let mut outside = 0;
        for at in start..bytes.len() - 8 {
            for bit in 0..8 {
                let flipped = fuzz::mutate(&bytes, &[Mutation::FlipBit { at, bit }]);
                let file = folder.join("xy.parquet");
                std::fs::write(&file, &flipped).unwrap();
                let points = Points {
                    kind: chain_report::plot::scatter::Scatter,
                    options: PointOptions::default(),
                };
                let items = [format!("table:{}", file.display())];
                if let Err(e) = render_svg(&points, &items, &options(&folder.join("fig"))) {
                    let e = e.to_string();
                    if e.contains("lies outside the file") {
                        outside += 1;
                        std::fs::write(&keep, &flipped).unwrap();
                    }
                }
            }
        }
        // (chain-io checks the footer's layout before decoding, so the
        // flips that would make the parquet crate panic end here.)
        assert!(outside > 0, "no flip reached a chunk outside the file");
    });
    // The binary prints such a file's error as one line, no panic message.
    let ran = common::run_timeout(
        chain_testkit::Tool::Report,
        &[
            "scatter",
            &format!("table:{}", gave_up.display()),
            "-o",
            &dir.path("fig").display().to_string(),
        ],
        60,
    );
    ran.one_line_error(
        chain_testkit::Tool::Report,
        &["outside.parquet", "lies outside the file"],
    );
}

/// What `fuzz_fit_json` found: a maxwell result whose settings no longer
/// match its parameters (zero_mean flipped: the model wants 3, the result
/// has 2), which would index out of bounds in the model, is refused with
/// an error naming the fit file.
#[test]
fn a_fit_with_another_model_s_parameters_is_refused() {
    let dir = WorkDir::new();
    let fits = fit_fixtures(&dir);
    let (_, text, _) = fits.iter().find(|f| f.0 == "maxwell").unwrap();
    let mut doc: Value = serde_json::from_str(text).unwrap();
    let zero_mean = doc
        .pointer_mut("/settings/zero_mean")
        .expect("maxwell settings");
    assert_eq!(*zero_mean, Value::Bool(true));
    *zero_mean = Value::Bool(false);
    let bad = dir.path("bad.json");
    std::fs::write(&bad, doc.to_string()).unwrap();
    let vel = dir.path("vel.parquet");
    let items = [vel.display().to_string(), format!("fit:{}", bad.display())];
    let out = dir.path("fig");
    fuzz::within(DEADLINE, move || {
        let hist = Lines {
            kind: chain_report::plot::hist::Hist,
            options: LineOptions::default(),
        };
        let err = render_svg(&hist, &items, &options(&out))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("bad.json") && err.contains("parameter_order"),
            "{err}"
        );
    });
}
