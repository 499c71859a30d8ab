//! Fitted curves from real results (`src/curve.rs`): for every model, the
//! result `chain-fit` wrote, read back with `FitResult::read` and evaluated
//! with `FitResult::eval`, gives the fitted values of its own `--curve`
//! table at every fitted point (log-space models included); the result's
//! settings rebuild the same model.

use std::path::Path;

use chain_fit::FitResult;
use chain_fit::models::{self, ModelChoice};
use chain_fit::result::StderrKind;
use chain_io::{NullPolicy, TableReader};
use chain_testkit::synthetic::write_f64_table;
use chain_testkit::{Tool, WorkDir};

/// A named fit: model, x column, y column, extra options.
type Case<'a> = (&'a str, &'a str, Column<'a>, Column<'a>, Vec<&'a str>);
type Column<'a> = (&'a str, Vec<f64>);

/// Deterministic jitter in [−0.5, 0.5).
fn jitter(i: usize) -> f64 {
    ((i as f64 * 0.618_033_988_75).fract()) - 0.5
}

/// Fits `model` (with `extra` options) to columns `x`, `y` through the
/// binary; returns the result and the curve table's x and fitted columns.
fn fit_with_curve(
    dir: &WorkDir,
    name: &str,
    model: &str,
    x: Column,
    y: Column,
    extra: &[&str],
) -> (FitResult, Vec<f64>, Vec<f64>) {
    let input = dir.path(&format!("{name}.parquet"));
    write_f64_table(&input, &[(x.0, x.1), (y.0, y.1)], vec![]);
    let (json, curve) = (
        dir.str(&format!("{name}.json")),
        dir.str(&format!("{name}-curve.parquet")),
    );
    let mut args = vec![model, input.to_str().unwrap(), "--x", x.0, "--y", y.0];
    args.extend(extra);
    args.extend(["--curve", &curve, "-o", &json]);
    Tool::Fit.run(&args).ok();
    let result = FitResult::read(Path::new(&json)).unwrap();
    let c = TableReader::open(&curve)
        .unwrap()
        .read_f64(&[x.0, chain_fit::Curve::FITTED_COLUMN], NullPolicy::Refuse)
        .unwrap();
    (result, c[0].clone(), c[1].clone())
}

#[test]
fn eval_of_every_model_matches_its_fitted_points() {
    let dir = WorkDir::new();
    let t: Vec<f64> = (0..300).map(|i| i as f64 * 200.0).collect();
    let erfc_y: Vec<f64> = t
        .iter()
        .enumerate()
        .map(|(i, &t)| 0.3 * libm::erfc((t - 25_000.0) / 6_000.0) + 0.05 + 0.01 * jitter(i))
        .collect();
    let xs: Vec<f64> = (1..=30).map(|i| i as f64 * 1.5).collect();
    let power_y: Vec<f64> = xs
        .iter()
        .enumerate()
        .map(|(i, &x)| 2.0 * x.powf(-0.5) * (1.0 + 0.05 * jitter(i)))
        .collect();
    let quad_y: Vec<f64> = xs
        .iter()
        .enumerate()
        .map(|(i, &x)| {
            let u = x.log10();
            10f64.powf(0.2 - 0.5 * u + 0.8 * u * u) * (1.0 + 0.02 * jitter(i))
        })
        .collect();
    let line_y: Vec<f64> = xs
        .iter()
        .enumerate()
        .map(|(i, &x)| 5.0 - 0.25 * x + 0.1 * jitter(i))
        .collect();
    let v: Vec<f64> = (0..61).map(|i| -0.045 + 0.0015 * i as f64).collect();
    let dens: Vec<f64> = v
        .iter()
        .enumerate()
        .map(|(i, &v)| models::maxwell::gaussian(v, 1.0, 0.002, 0.01) * (1.0 + 0.03 * jitter(i)))
        .collect();
    let cases: Vec<Case> = vec![
        (
            "erfc",
            "erfc",
            ("t_us", t.clone()),
            ("vmax_mm_per_us", erfc_y.clone()),
            vec![],
        ),
        (
            "erfc-env",
            "erfc",
            ("t_us", t),
            ("vmax_mm_per_us", erfc_y),
            vec!["--envelope", "1000"],
        ),
        (
            "powerlaw-log",
            "powerlaw",
            ("n", xs.clone()),
            ("kappa", power_y.clone()),
            vec![],
        ),
        (
            "powerlaw-lin",
            "powerlaw",
            ("n", xs.clone()),
            ("kappa", power_y),
            vec!["--space", "linear"],
        ),
        (
            "line",
            "line",
            ("t_us", xs.clone()),
            ("y_mm", line_y),
            vec![],
        ),
        (
            "quadratic-log",
            "quadratic",
            ("x", xs.clone()),
            ("y", quad_y.clone()),
            vec![],
        ),
        (
            "quadratic-lin",
            "quadratic",
            ("x", xs),
            ("y", quad_y),
            vec!["--space", "linear"],
        ),
        (
            "maxwell",
            "maxwell",
            ("v_mid_mm_per_us", v.clone()),
            ("density_per_mm_per_us", dens.clone()),
            vec![],
        ),
        (
            "maxwell-zero",
            "maxwell",
            ("v_mid_mm_per_us", v),
            ("density_per_mm_per_us", dens),
            vec!["--zero-mean", "--mass-mg", "7"],
        ),
    ];
    for (name, model, x, y, extra) in cases {
        let (r, cx, fitted) = fit_with_curve(&dir, name, model, x, y, &extra);
        assert!(r.solver.converged, "{name}");
        assert_eq!(r.model, model);
        assert_eq!(cx.len(), r.statistics.n_points, "{name}");
        for (x, f) in cx.iter().zip(&fitted) {
            let e = r.eval(*x).unwrap();
            // The same arithmetic on the same (round-tripped) parameters.
            assert!(
                (e - f).abs() <= 1e-12 * f.abs().max(1e-300),
                "{name}: eval({x}) = {e}, fitted {f}"
            );
        }
        // The curve over the fitted span starts and ends on eval.
        let (lo, hi) = r.x_span();
        assert_eq!((lo, hi), (cx[0], cx[cx.len() - 1]), "{name}");
        let log = r.fit_space.starts_with("log");
        let (px, py) = r.curve(lo, hi, 50, log).unwrap();
        assert_eq!(px.len(), 50, "{name}");
        assert!((px[0] - lo).abs() <= 1e-12 * lo.abs().max(1.0), "{name}");
        assert!((px[49] - hi).abs() <= 1e-9 * hi.abs().max(1.0), "{name}");
        for (x, y) in px.iter().zip(&py) {
            assert_eq!(*y, r.eval(*x).unwrap(), "{name} at {x}");
        }
        // The settings rebuild the model that wrote the result.
        let rebuilt = r.rebuild_model().unwrap();
        assert_eq!(rebuilt.settings(), r.settings, "{name}");
        assert_eq!(rebuilt.formula(), r.formula, "{name}");
        assert_eq!(rebuilt.fit_space(), r.fit_space, "{name}");
        let names: Vec<String> = rebuilt.params().into_iter().map(|p| p.name).collect();
        assert_eq!(names, r.parameter_order, "{name}");
        assert!(!r.legend().is_empty());
    }
}

#[test]
fn legends_name_the_key_numbers() {
    let dir = WorkDir::new();
    let xs: Vec<f64> = (1..=20).map(f64::from).collect();
    let ys: Vec<f64> = xs
        .iter()
        .map(|x| 1.0 + 2.0 * x + 0.01 * (x * 7.0).sin())
        .collect();
    let (r, _, _) = fit_with_curve(&dir, "l", "line", ("t_us", xs), ("y_mm", ys), &[]);
    let legend = r.legend();
    assert!(legend.starts_with("line fit: slope = 2 ± "), "{legend}");
    assert_eq!(r.value_with_error("nope"), "?");
    // A result of a model this chain-fit does not know: a clear error.
    let mut odd = r.clone();
    odd.model = "cubic".into();
    let err = odd.eval(1.0).unwrap_err().to_string();
    assert!(
        err.contains("unknown model `cubic`") && err.contains("erfc, powerlaw"),
        "{err}"
    );
    assert_eq!(odd.legend(), "cubic fit");
}

/// A `chain-fit/1` file (as chain-fit wrote them before /2) reads with
/// its fields mapped: the members' jackknife becomes `stderr`, the
/// classical error `stderr_classical`, and the legend shows the jackknife.
#[test]
fn chain_fit_1_files_read_with_the_honest_error() {
    let dir = WorkDir::new();
    let xs: Vec<f64> = (1..=20).map(f64::from).collect();
    let ys: Vec<f64> = xs
        .iter()
        .map(|x| 1.0 + 2.0 * x + 0.01 * (x * 7.0).sin())
        .collect();
    let (r, _, _) = fit_with_curve(&dir, "l", "line", ("t_us", xs), ("y_mm", ys), &[]);
    let classical = r.parameters["slope"].stderr;
    // The /1 shape: `stderr` classical, `stderr_members` beside it, and the
    // solver's repeated fields.
    let mut doc = serde_json::to_value(&r).unwrap();
    doc["schema"] = "chain-fit/1".into();
    for (name, members) in [
        ("slope", serde_json::json!(0.25)),
        ("intercept", serde_json::Value::Null),
    ] {
        let v = doc["parameters"][name].as_object_mut().unwrap();
        let se = v.remove("stderr_classical").unwrap();
        v.remove("stderr_kind");
        v.insert("stderr".into(), se);
        v.insert("stderr_members".into(), members);
    }
    let solver = doc["solver"].as_object_mut().unwrap();
    solver.insert("status".into(), "converged".into());
    solver.insert("total_iterations".into(), solver["iterations"].clone());
    solver.insert(
        "total_evaluations".into(),
        solver["cost_evaluations"].clone(),
    );
    let p = dir.write("v1.json", &doc.to_string());
    let old = FitResult::read(&p).unwrap();
    assert_eq!(old.schema, "chain-fit/1");
    assert_eq!(old.stderr("slope"), Some(0.25));
    assert_eq!(old.stderr_kind("slope"), Some(StderrKind::MembersJackknife));
    assert_eq!(old.stderr_classical("slope"), Some(classical));
    assert_eq!(old.stderr_members("slope"), Some(0.25));
    assert_eq!(
        old.stderr("intercept"),
        Some(r.parameters["intercept"].stderr)
    );
    assert_eq!(old.stderr_kind("intercept"), Some(StderrKind::Classical));
    assert_eq!(old.stderr_members("intercept"), None);
    assert_eq!(old.solver, r.solver);
    assert_eq!(old.legend(), "line fit: slope = 2 ± 0.25");
}

#[test]
fn read_refuses_what_is_not_a_result() {
    let dir = WorkDir::new();
    let text = dir.write("t.json", "{\"a\": 1}");
    let err = FitResult::read(&text).unwrap_err().to_string();
    assert!(
        err.starts_with(&format!("{}: not a chain-fit result", text.display())),
        "{err}"
    );
    let err = FitResult::read(&dir.path("missing.json"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("missing.json"), "{err}");
    // Another schema version.
    let xs: Vec<f64> = (1..=10).map(f64::from).collect();
    let ys: Vec<f64> = xs
        .iter()
        .map(|x| 3.0 - x + 0.01 * (x * 3.0).sin())
        .collect();
    let (r, _, _) = fit_with_curve(&dir, "l", "line", ("t_us", xs), ("y_mm", ys), &[]);
    let mut doc = serde_json::to_value(&r).unwrap();
    doc["schema"] = "chain-fit/3".into();
    let p = dir.write("v3.json", &doc.to_string());
    let err = FitResult::read(&p).unwrap_err().to_string();
    assert!(
        err.contains("schema `chain-fit/3`, expected `chain-fit/2` (or `chain-fit/1`)"),
        "{err}"
    );
}

/// Every choice, rebuilt from the settings its model records, is itself.
#[test]
fn rebuild_round_trips_the_settings() {
    use chain_fit::models::{MaxwellOptions, Space};
    let choices = [
        ModelChoice::Erfc,
        ModelChoice::PowerLaw { space: Space::Log },
        ModelChoice::PowerLaw {
            space: Space::Linear,
        },
        ModelChoice::Line,
        ModelChoice::Quadratic { space: Space::Log },
        ModelChoice::Quadratic {
            space: Space::Linear,
        },
        ModelChoice::Maxwell(MaxwellOptions::default()),
        ModelChoice::Maxwell(MaxwellOptions {
            zero_mean: true,
            mass_mg: Some(7.25),
            grains: Some(38),
            mean_kinetic: Some(1.5e-3),
        }),
    ];
    for choice in choices {
        let model = choice.build("t_us", "vmax_mm_per_us", None);
        let settings = model.settings();
        assert_eq!(
            ModelChoice::from_settings(choice.name(), &settings),
            Some(choice.clone())
        );
        let rebuilt = models::rebuild(choice.name(), "t_us", "vmax_mm_per_us", &settings).unwrap();
        assert_eq!(rebuilt.name(), model.name());
        assert_eq!(rebuilt.settings(), settings);
        assert_eq!(rebuilt.formula(), model.formula());
        assert_eq!(rebuilt.params(), model.params());
        let p: Vec<f64> = (0..model.params().len()).map(|k| 0.5 + k as f64).collect();
        for x in [0.5, 1.0, 3.0] {
            assert_eq!(rebuilt.eval(x, &p), model.eval(x, &p), "{}", choice.name());
        }
        assert!(models::NAMES.contains(&choice.name()));
    }
    assert!(models::rebuild("cubic", "x", "y", &serde_json::json!({})).is_none());
    // Settings a result may lack take the command line's defaults.
    assert_eq!(
        ModelChoice::from_settings("powerlaw", &serde_json::json!({})),
        Some(ModelChoice::PowerLaw { space: Space::Log })
    );
}
