//! The `chain-fit` command line. The binary only calls [`main`].

use std::io::Write;

use chain_io::{OutputTarget, STAGES_KEY, StageRecord, ToolInfo};
use clap::Parser;
use serde_json::{Value, json};

use crate::data::Range;
use crate::error::{Error, Result};
use crate::fit::{Curve, FitOptions, fit, fit_with_curve};
use crate::model::Model;
use crate::models::{Erfc, Line, Maxwell, ModelKind, PowerLaw, Quadratic, Space};
use crate::result::{FitResult, GroupKey, Provenance};
use crate::solver::SolverOptions;
use crate::sweep::{SweepRow, write_sweep};
use crate::table::{Condition, Loaded};

/// Exit status of a fit that ran but did not converge (the result is
/// still written, with `solver.converged: false`).
pub const EXIT_NOT_CONVERGED: i32 = 3;
/// Exit status of bad input or a failed fit (one line on stderr).
pub const EXIT_ERROR: i32 = 1;

const EXAMPLES: &str = "\
Examples:
  # Eq. (4) on the fastest grain's speed, straight from the simulator:
  chain-sim run steel38.json -o - | chain-analyze vmax - -o - | chain-fit erfc - -o fit.json

  # the same on a file, only t in [0, 60000] µs, fitting the running maximum
  # over 500 µs windows (robust to the soft-wall gaps of Fig. 3a, b):
  chain-fit erfc vmax.parquet --range 0:60000 --envelope 500 -o fit.json

  # a sweep (Fig. 4): one erfc fit per run, one row per fit, then the power
  # law of sigma_us against rho*D_w through the fits:
  chain-fit erfc vmax-dw*.parquet -o erfc-sweep.parquet
  chain-fit powerlaw erfc-sweep.parquet --x rho_d_w_us2_per_mm2 --y sigma_us \\
      --where converged=true -o sigma-vs-rhod.json

  # kappa(t) tail ~ t^b over the last 10 ms (Fig. 5; defaults --x t_end_us --y kappa):
  chain-fit powerlaw fluct.parquet --range 50000: -o tail.json

  # slope of the cumulative wall impulse, the mean force (Fig. 7b, d):
  chain-fit line impulse.parquet --y impulse_left_mg_mm_per_us --range 54000: -o slope.json

  # Fig. 8: quadratic in log-log of <delta^3/2> against rho*D_w (a sweep table):
  chain-fit quadratic overlaps.parquet --x rho_d_w --y delta32_left_mm3_2 -o q.json

  # Fig. 6: Maxwell-Boltzmann fit of `chain-analyze velocities` -> k_B T, N k_B T/2:
  chain-fit maxwell velocities.parquet --zero-mean -o mb.json

  # the fitted points beside the result, for plotting a fit over its data:
  chain-fit maxwell velocities.parquet --curve mb-curve.parquet -o mb.json

  # one fit per group of a long table (e.g. a column `d_w`), as a sweep table:
  chain-fit erfc all-vmax.parquet --group-by d_w -o per-dw.parquet

Output: one input → a JSON result (schema chain-fit/1: parameters with
standard errors from s²(JᵀJ)⁻¹, R², residual std, points, range, solver
status, provenance); several inputs, --group-by or --sweep → a Parquet table,
one row per fit. `-` is stdin/stdout.

Exit status: 0 converged; 1 bad input or failed fit (one line on stderr);
2 bad command line; 3 a fit did not converge (result still written).";

/// Fits the study's models (Eq. (4), power law, line, log-log quadratic,
/// Maxwell-Boltzmann) to a chain-toolkit table with argmin.
#[derive(Debug, Parser)]
#[command(name = "chain-fit", version, after_long_help = EXAMPLES, after_help = "Run with --help for worked examples.")]
pub struct Cli {
    /// The model to fit.
    #[arg(value_enum)]
    pub model: ModelKind,
    /// Input Parquet table(s); `-` is standard input. More than one makes a
    /// sweep (one row per fit).
    #[arg(required = true, value_name = "IN")]
    pub inputs: Vec<String>,
    /// Output: JSON for one fit, Parquet for a sweep; `-` is standard output.
    #[arg(short = 'o', long = "output", default_value = "-", value_name = "OUT")]
    pub output: String,
    /// x column [default: erfc t_us; powerlaw t_end_us; line t_us; maxwell v_mid_mm_per_us].
    #[arg(long = "x", value_name = "COL")]
    pub x: Option<String>,
    /// y column [default: erfc vmax_mm_per_us; powerlaw kappa; line impulse_left_mg_mm_per_us;
    /// maxwell density_per_mm_per_us].
    #[arg(long = "y", value_name = "COL")]
    pub y: Option<String>,
    /// Fit only points with LO ≤ x ≤ HI (x units; `LO:` and `:HI` are open).
    #[arg(long, value_name = "LO:HI", allow_hyphen_values = true)]
    pub range: Option<String>,
    /// Keep only rows where COL equals VALUE (repeatable; all must hold).
    #[arg(long = "where", value_name = "COL=VALUE")]
    pub conditions: Vec<String>,
    /// Fit one point per window of this width (x units): the window's
    /// maximum y at its centre (the running envelope).
    #[arg(long, value_name = "WIDTH", allow_hyphen_values = true)]
    pub envelope: Option<f64>,
    /// powerlaw and quadratic: residuals in log10 y against log10 x (log) or in y (linear).
    #[arg(long, value_enum, default_value_t = Space::Log)]
    pub space: Space,
    /// maxwell: fix the mean velocity at 0.
    #[arg(long)]
    pub zero_mean: bool,
    /// maxwell: grain mass for k_BT = m s² [default: column mass_ref_mg, else the run's
    /// grain mass if all are equal].
    #[arg(long, value_name = "MG")]
    pub mass_mg: Option<f64>,
    /// maxwell: number of grains N for N k_BT/2 [default: chain.run grain_count].
    #[arg(long, value_name = "N")]
    pub grains: Option<u32>,
    /// maxwell: measured ⟨Σ m v²/2⟩ to compare with [default: column
    /// mean_kinetic_mg_mm2_per_us2].
    #[arg(long, value_name = "MG_MM2_PER_US2")]
    pub mean_kinetic: Option<f64>,
    /// Fit each distinct value of COL separately (output: a sweep table).
    #[arg(long, value_name = "COL")]
    pub group_by: Option<String>,
    /// Write a sweep table even for a single fit.
    #[arg(long)]
    pub sweep: bool,
    /// Also write the fitted points (x, y, fitted in the input's units, and
    /// the fit-space residual) to this Parquet file, for plotting (one fit only).
    #[arg(long, value_name = "FILE")]
    pub curve: Option<String>,
    /// Most solver iterations per start.
    #[arg(long, default_value_t = 500, value_name = "N")]
    pub max_iters: u64,
}

/// Parses the command line, runs, prints any error as one line; returns the
/// exit status.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    match run(&cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("chain-fit: {e}");
            EXIT_ERROR
        }
    }
}

const OPTIONAL_MAXWELL: [&str; 2] = ["mass_ref_mg", "mean_kinetic_mg_mm2_per_us2"];

fn columns(cli: &Cli) -> Result<(String, String)> {
    let (dx, dy) = cli.model.default_columns();
    let x = cli.x.clone().or(dx.map(str::to_owned));
    let y = cli.y.clone().or(dy.map(str::to_owned));
    match (x, y) {
        (Some(x), Some(y)) => Ok((x, y)),
        _ => Err(Error::Usage(format!(
            "the {} model has no default columns: give --x COL and --y COL",
            cli.model.name()
        ))),
    }
}

/// The model for one input (maxwell reads its mass and N from it).
pub fn build_model(
    cli: &Cli,
    x: &str,
    y: &str,
    loaded: Option<&Loaded>,
    run: &Value,
) -> Box<dyn Model> {
    match cli.model {
        ModelKind::Erfc => Box::new(Erfc::new(x, y)),
        ModelKind::Powerlaw => Box::new(PowerLaw::new(x, y, cli.space)),
        ModelKind::Line => Box::new(Line::new(x, y)),
        ModelKind::Quadratic => Box::new(Quadratic { space: cli.space }),
        ModelKind::Maxwell => {
            let mut m = Maxwell::new(x, y, cli.zero_mean);
            let run_mass = run.get("grains").and_then(Value::as_array).and_then(|g| {
                let masses: Vec<f64> = g
                    .iter()
                    .filter_map(|g| g.get("mass_mg")?.as_f64())
                    .collect();
                let first = *masses.first()?;
                masses
                    .iter()
                    .all(|&v| (v - first).abs() <= 1e-12 * first.abs())
                    .then_some(first)
            });
            m.mass_mg = cli
                .mass_mg
                .or_else(|| loaded.and_then(|l| l.first_number("mass_ref_mg")))
                .or(run_mass);
            m.grains = cli.grains.or_else(|| {
                run.get("grain_count")
                    .and_then(Value::as_u64)
                    .map(|n| n as u32)
            });
            m.mean_kinetic = cli
                .mean_kinetic
                .or_else(|| loaded.and_then(|l| l.first_number("mean_kinetic_mg_mm2_per_us2")));
            Box::new(m)
        }
    }
}

fn stage_record(cli: &Cli, input: &str, x: &str, y: &str, model: &dyn Model) -> StageRecord {
    StageRecord {
        tool: ToolInfo::new("chain-fit", env!("CARGO_PKG_VERSION")),
        stage: cli.model.name().to_owned(),
        input: input.to_owned(),
        parameters: json!({
            "model": cli.model.name(),
            "x": x,
            "y": y,
            "range": cli.range,
            "where": cli.conditions,
            "group_by": cli.group_by,
            "envelope": cli.envelope,
            "max_iters": cli.max_iters,
            "settings": model.settings(),
        }),
    }
}

/// Runs the command; `Ok` carries the exit status (0 or 3).
pub fn run(cli: &Cli) -> Result<i32> {
    let (x, y) = columns(cli)?;
    let range = match &cli.range {
        Some(r) => Range::parse(r)?,
        None => Range::default(),
    };
    let conditions: Vec<Condition> = cli
        .conditions
        .iter()
        .map(|c| Condition::parse(c))
        .collect::<Result<_>>()?;
    if cli.inputs.iter().filter(|i| *i == "-").count() > 1 {
        return Err(Error::Usage(
            "`-` (standard input) can be given only once".into(),
        ));
    }
    if let Some(w) = cli.envelope
        && !(w > 0.0 && w.is_finite())
    {
        return Err(Error::Usage(format!(
            "--envelope {w}: the window width must be a positive number (x units)"
        )));
    }
    if cli.max_iters == 0 {
        return Err(Error::Usage("--max-iters must be at least 1".into()));
    }
    let opts = FitOptions {
        range,
        envelope: cli.envelope,
        solver: SolverOptions {
            max_iters: cli.max_iters,
            ..SolverOptions::default()
        },
    };
    let sweep_mode = cli.inputs.len() > 1 || cli.group_by.is_some() || cli.sweep;
    if sweep_mode && cli.curve.is_some() {
        return Err(Error::Usage(
            "--curve writes the points of one fit; it does not go with a sweep".into(),
        ));
    }
    if let Some(c) = &cli.curve
        && (c == "-" || c == &cli.output)
    {
        return Err(Error::Usage(
            "--curve needs a file of its own (not `-`, not the -o output)".into(),
        ));
    }
    let target = OutputTarget::parse(&cli.output);

    let mut required: Vec<&str> = vec![&x, &y];
    required.extend(conditions.iter().map(|c| c.column.as_str()));
    if let Some(g) = &cli.group_by {
        required.push(g);
    }
    let optional: &[&str] = if cli.model == ModelKind::Maxwell {
        &OPTIONAL_MAXWELL
    } else {
        &[]
    };

    if !sweep_mode {
        let loaded = Loaded::read(&cli.inputs[0], &required, optional)?;
        let run = loaded.run_json()?;
        let mut stages = loaded.stages_json()?;
        let model = build_model(cli, &x, &y, Some(&loaded), &run);
        let rows = loaded.select(&conditions);
        let data = loaded.data(&x, &y, &rows)?;
        let (mut result, curve) = fit_with_curve(model.as_ref(), &data, &x, &y, &opts)?;
        result.selection = selection_keys(&conditions);
        stages.push(to_value(&stage_record(
            cli,
            &loaded.input,
            &x,
            &y,
            model.as_ref(),
        )));
        if let Some(path) = &cli.curve {
            write_curve(&OutputTarget::parse(path), &x, &y, &curve, &loaded, &stages)?;
        }
        result.provenance = Provenance {
            input: loaded.input.clone(),
            run,
            stages,
            metadata: loaded.other_metadata(),
        };
        write_json(&target, &result)?;
        return Ok(report_convergence(&result));
    }

    // Sweep: one row per (input, group).
    let mut rows_out: Vec<SweepRow> = Vec::new();
    let mut inputs_meta: Vec<Value> = Vec::new();
    let mut single_meta = None;
    let mut param_names: Vec<String> = Vec::new();
    for input in &cli.inputs {
        let loaded = Loaded::read(input, &required, optional)?;
        let run = loaded.run_json()?;
        let stages = loaded.stages_json()?;
        let model = build_model(cli, &x, &y, Some(&loaded), &run);
        for p in model.params() {
            if !param_names.contains(&p.name) {
                param_names.push(p.name);
            }
        }
        let selected = loaded.select(&conditions);
        let groups: Vec<(Option<GroupKey>, Vec<usize>)> = match &cli.group_by {
            Some(g) => loaded
                .groups(g, &selected)?
                .into_iter()
                .map(|(k, r)| (Some(k), r))
                .collect(),
            None => vec![(None, selected)],
        };
        for (group, rows) in groups {
            let mut selection = selection_keys(&conditions);
            selection.extend(group.clone());
            let mut stages_here = stages.clone();
            stages_here.push(to_value(&stage_record(
                cli,
                &loaded.input,
                &x,
                &y,
                model.as_ref(),
            )));
            let outcome = loaded
                .data(&x, &y, &rows)
                .and_then(|d| fit(model.as_ref(), &d, &x, &y, &opts))
                .map(|mut r| {
                    r.selection = selection.clone();
                    r.provenance = Provenance {
                        input: loaded.input.clone(),
                        run: run.clone(),
                        stages: stages_here,
                        metadata: loaded.other_metadata(),
                    };
                    r
                })
                .map_err(|e| e.to_string());
            match &outcome {
                Err(e) => eprintln!("chain-fit: {e}"),
                Ok(r) if !r.solver.converged => eprintln!(
                    "chain-fit: {}{}: the {} fit did not converge ({})",
                    loaded.input,
                    group
                        .as_ref()
                        .map(|g| format!(" [{}={}]", g.column, g.value))
                        .unwrap_or_default(),
                    r.model,
                    r.solver.termination
                ),
                Ok(_) => {}
            }
            rows_out.push(SweepRow {
                input: loaded.input.clone(),
                selection,
                group,
                run: run.clone(),
                outcome,
            });
        }
        inputs_meta.push(json!({ "input": loaded.input, "run": run, "stages": stages }));
        if cli.inputs.len() == 1 {
            single_meta = Some(loaded.metadata.clone());
        }
    }
    let stage_model = build_model(cli, &x, &y, None, &Value::Null);
    let own = stage_record(cli, &cli.inputs.join(" "), &x, &y, stage_model.as_ref());
    let metadata = match single_meta {
        Some(meta) => {
            let mut stages: Vec<Value> = match meta.get(STAGES_KEY) {
                Some(raw) => serde_json::from_str(raw).unwrap_or_default(),
                None => Vec::new(),
            };
            stages.push(to_value(&own));
            let mut out: Vec<(String, String)> = meta
                .into_iter()
                .filter(|(k, _)| k != STAGES_KEY && k != "ARROW:schema")
                .collect();
            out.push((STAGES_KEY.into(), Value::Array(stages).to_string()));
            out
        }
        None => vec![
            (
                STAGES_KEY.into(),
                Value::Array(vec![to_value(&own)]).to_string(),
            ),
            (
                "chain.fit.inputs".into(),
                Value::Array(inputs_meta).to_string(),
            ),
        ],
    };
    let failed = write_sweep(&target, &param_names, &rows_out, metadata)?;
    Ok(if failed > 0 { EXIT_NOT_CONVERGED } else { 0 })
}

fn selection_keys(conditions: &[Condition]) -> Vec<GroupKey> {
    conditions
        .iter()
        .map(|c| GroupKey {
            column: c.column.clone(),
            value: c.value.clone(),
        })
        .collect()
}

fn to_value(stage: &StageRecord) -> Value {
    serde_json::to_value(stage).expect("stage records serialise")
}

/// Writes a result as pretty JSON (atomically for a file).
pub fn write_json(target: &OutputTarget, result: &FitResult) -> Result<()> {
    let name = target.display_name().display().to_string();
    let mut out = target.open()?;
    let text = serde_json::to_string_pretty(result).map_err(|e| Error::Output {
        path: name.clone(),
        problem: format!("cannot serialise the result ({e})"),
    })?;
    out.write_all(text.as_bytes())
        .and_then(|_| out.write_all(b"\n"))
        .map_err(|e| Error::Output {
            path: name.clone(),
            problem: e.to_string(),
        })?;
    out.commit()?;
    Ok(())
}

/// Prints the one-line notice of a non-converged fit; the exit status.
fn report_convergence(result: &FitResult) -> i32 {
    if result.solver.converged {
        0
    } else {
        eprintln!(
            "chain-fit: {}: the {} fit did not converge ({} after {} iterations); \
             the result is written with solver.converged = false",
            result.input, result.model, result.solver.termination, result.solver.iterations
        );
        EXIT_NOT_CONVERGED
    }
}

/// Writes the fitted points as a Parquet table: the x and y columns under
/// their input names, `fitted` and `residual`, with the input's metadata
/// and the stages (this fit last).
fn write_curve(
    target: &OutputTarget,
    x: &str,
    y: &str,
    curve: &Curve,
    loaded: &Loaded,
    stages: &[Value],
) -> Result<()> {
    use arrow_array::{ArrayRef, Float64Array, RecordBatch};
    use arrow_schema::{DataType, Field, Schema};
    use std::sync::Arc;
    let yn = if x == y {
        format!("{y}_y")
    } else {
        y.to_owned()
    };
    let schema = Arc::new(Schema::new(vec![
        Field::new(x, DataType::Float64, false),
        Field::new(yn, DataType::Float64, false),
        Field::new("fitted", DataType::Float64, false),
        Field::new("residual", DataType::Float64, false),
    ]));
    let cols: Vec<ArrayRef> = [&curve.x, &curve.y, &curve.fitted, &curve.residual]
        .iter()
        .map(|v| Arc::new(Float64Array::from((*v).clone())) as ArrayRef)
        .collect();
    let batch = RecordBatch::try_new(schema.clone(), cols).map_err(|e| Error::Output {
        path: target.display_name().display().to_string(),
        problem: format!("cannot build the curve table ({e})"),
    })?;
    let mut meta: Vec<(String, String)> = loaded
        .metadata
        .iter()
        .filter(|(k, _)| k.as_str() != STAGES_KEY && k.as_str() != "ARROW:schema")
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    meta.push((STAGES_KEY.into(), Value::Array(stages.to_vec()).to_string()));
    let mut w = chain_io::TableWriter::create(
        target,
        schema,
        chain_io::writer_properties(curve.x.len().max(1)),
    )?;
    w.write(&batch)?;
    w.finish(meta)?;
    Ok(())
}
