//! Sweeps: many runs described once, expanded into runs with stable names,
//! their cost (steps, grain-steps, core-hours, disk) and a makefile fragment
//! that makes every run and analysis (`chain-sim plan`, `make sweep`,
//! `make plan`; the format is in `pipelines/sweeps/README.md`).
//!
//! A sweep is JSON: `{"about": "…", "groups": [GROUP, …]}`. Each group is
//! systems × overrides × members × seeds, and every run of it feeds the
//! same analyses:
//!
//! ```json
//! {"presets": ["steel-n38-dw-*"], "configs": ["my-chain.json"],
//!  "steel_clock": false,
//!  "overrides": {"t_end_us": [20000, 50000], "dt_us": ["auto", 1e-4]},
//!  "members": [1, 8], "seeds": [1, 2],
//!  "analyses": ["vmax", {"analysis": "fluctuation", "args": ["--tau-us", "50"],
//!                        "name": "fluct-tau50"}],
//!  "trajectory": "keep"}
//! ```
//!
//! * `overrides` is a grid (every combination of the listed values, the
//!   first key varying slowest) or a list of grids (concatenated); the keys
//!   are `t_end_us`, `sample_every_us` and `dt_us` (a number or `"auto"`).
//!   With `steel_clock`, `t_end_us` and `sample_every_us` are on the steel
//!   clock and are multiplied by each system's clock factor
//!   (ρD/ρD_steel)^{2/5}, rounded to 10 significant digits (as
//!   `pipelines/lib/sim.sh` does).
//! * `members` (1 … 4096) runs each system as an ensemble of K members,
//!   `chain-sim run … --members K [--seed S]`.
//! * `trajectory`: `"keep"` writes each run's trajectory and every analysis
//!   reads it; `"pipe"` streams it into the one analysis
//!   (`chain-sim run … -o - | chain-analyze A - …`). Default: pipe when the
//!   group has exactly one analysis, keep otherwise.
//!
//! A run's name is its system (the preset, or the config file's stem) and
//! each value it was given: `steel-n38-dw-19_t50000_dt1e-5_m32_seed1`. Its
//! files are `DIR/trajectories/NAME.parquet` and `DIR/ANALYSIS/NAME.parquet`.
//!
//! ```
//! use chain_sim::plan;
//!
//! let sweep = plan::parse(r#"{"groups": [{
//!     "presets": ["steel-n38-dw-19", "steel-n38-dw-5"],
//!     "overrides": {"t_end_us": [1000, 2000]},
//!     "analyses": ["vmax"]}]}"#, "sweep.json")?;
//! assert_eq!(sweep.runs.len(), 4);
//! assert_eq!(sweep.runs[1].id, "steel-n38-dw-19_t2000");
//! assert!(!sweep.runs[1].keep); // one analysis: piped
//! assert_eq!(sweep.runs[1].shape.grains, 38);
//! assert_eq!(sweep.runs[1].outputs("out/sweeps/s")[0].path,
//!            "out/sweeps/s/vmax/steel-n38-dw-19_t2000.parquet");
//! # Ok::<(), chain_sim::SimError>(())
//! ```

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

use serde_json::{Map, Value, json};

use crate::chain::{Chain, Plan};
use crate::error::SimError;
use crate::{Overrides, load_config, numfmt, presets};

/// The most runs one sweep may expand to.
pub const MAX_RUNS: usize = 1_000_000;
/// The most members of one run (the ensemble's limit).
pub const MAX_MEMBERS: u64 = 4096;
/// Calibration runs keep the run's steps per sample up to this many (a
/// sample costs its Parquet row; past this the writing is negligible).
pub const CALIBRATION_MAX_STEPS_PER_SAMPLE: u64 = 4096;
/// Folders of a sweep's output that an analysis may not be named.
const RESERVED: [&str; 2] = ["trajectories", "log"];

/// The time step a run is given.
#[derive(Debug, Clone, PartialEq)]
pub enum TimeStep {
    Auto,
    Us(f64),
}

/// One analysis every run of a group feeds.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisSpec {
    /// Its output folder, `DIR/NAME/RUN.parquet` (default: the analysis).
    pub name: String,
    /// The `chain-analyze` subcommand: the name of an analysis table
    /// (`chain_io::tables::ALL`).
    pub analysis: String,
    /// Its further arguments.
    pub args: Vec<String>,
}

/// What a run integrates, resolved from its config and overrides.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shape {
    pub grains: u64,
    pub steps: u64,
    pub samples: u64,
    pub steps_per_sample: u64,
    pub dt_us: f64,
    pub sample_every_us: f64,
    pub t_last_us: f64,
}

/// One run of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// Its name: system and values (`steel-n38-dw-19_t50000_m8`).
    pub id: String,
    /// The group it came from, 1-based.
    pub group: usize,
    /// The CONFIG of `chain-sim run`: `preset:NAME` or a path.
    pub config: String,
    /// The config file, when it is one (a prerequisite of the run).
    pub config_file: Option<String>,
    /// Overrides as given to `chain-sim run` (steel-clock values already
    /// scaled).
    pub t_end_us: Option<f64>,
    pub sample_every_us: Option<f64>,
    pub dt_us: Option<TimeStep>,
    pub members: Option<u64>,
    pub seed: Option<u64>,
    pub analyses: Vec<AnalysisSpec>,
    /// Whether the trajectory is written (else piped into the one analysis).
    pub keep: bool,
    pub shape: Shape,
}

/// One file a run makes.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputFile {
    pub path: String,
    /// `trajectory`, or the analysis.
    pub kind: String,
    /// Rows (an estimate for some analyses; see [`analysis_rows`]).
    pub rows: u64,
    /// Bytes per row, uncompressed: the widths of the schema's columns.
    pub bytes_per_row: u64,
}

impl OutputFile {
    pub fn bytes(&self) -> u64 {
        self.rows.saturating_mul(self.bytes_per_row)
    }
}

/// A sweep, expanded.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// Where it came from (a path, `-`, or `preset:NAME` for one run).
    pub source: String,
    pub about: Option<String>,
    pub groups: usize,
    pub runs: Vec<RunSpec>,
}

impl RunSpec {
    pub fn member_count(&self) -> u64 {
        self.members.unwrap_or(1)
    }

    /// steps × grains × members.
    pub fn grain_steps(&self) -> u64 {
        self.shape
            .steps
            .saturating_mul(self.shape.grains)
            .saturating_mul(self.member_count())
    }

    /// The arguments of `chain-sim` for this run, without the kernel and
    /// the output: `run CONFIG [--t-end-us T] [--sample-every-us S]
    /// [--dt-us D] [--members K [--seed S]]`.
    pub fn sim_args(&self) -> Vec<String> {
        let mut a = vec!["run".to_owned(), self.config.clone()];
        if let Some(t) = self.t_end_us {
            a.extend(["--t-end-us".into(), number(t)]);
        }
        if let Some(s) = self.sample_every_us {
            a.extend(["--sample-every-us".into(), number(s)]);
        }
        match &self.dt_us {
            Some(TimeStep::Auto) => a.extend(["--dt-us".into(), "auto".into()]),
            Some(TimeStep::Us(d)) => a.extend(["--dt-us".into(), number(*d)]),
            None => {}
        }
        if let Some(k) = self.members {
            a.extend(["--members".into(), k.to_string()]);
            if let Some(s) = self.seed {
                a.extend(["--seed".into(), s.to_string()]);
            }
        }
        a
    }

    pub fn trajectory_path(&self, dir: &str) -> String {
        format!("{dir}/trajectories/{}.parquet", self.id)
    }

    pub fn analysis_path(&self, dir: &str, a: &AnalysisSpec) -> String {
        format!("{dir}/{}/{}.parquet", a.name, self.id)
    }

    /// The files this run makes under `dir`: its trajectory if kept, then
    /// one table per analysis.
    pub fn outputs(&self, dir: &str) -> Vec<OutputFile> {
        let k = self.member_count();
        let mut out = Vec::new();
        if self.keep {
            out.push(OutputFile {
                path: self.trajectory_path(dir),
                kind: "trajectory".into(),
                rows: self
                    .shape
                    .samples
                    .saturating_mul(self.shape.grains)
                    .saturating_mul(k),
                bytes_per_row: schema_bytes(&chain_io::trajectory_schema()),
            });
        }
        for a in &self.analyses {
            out.push(OutputFile {
                path: self.analysis_path(dir, a),
                kind: a.analysis.clone(),
                rows: analysis_rows(a, &self.shape).saturating_mul(k),
                bytes_per_row: table_spec(&a.analysis)
                    .map(|s| schema_bytes(&s.schema()))
                    .unwrap_or(0),
            });
        }
        out
    }

    /// What calibrates this run's speed: grains, members and steps per
    /// sample (rounded down to a power of two, at most
    /// [`CALIBRATION_MAX_STEPS_PER_SAMPLE`]).
    pub fn calibration_key(&self) -> CalibrationKey {
        CalibrationKey {
            grains: self.shape.grains,
            members: self.member_count(),
            steps_per_sample: bucket(self.shape.steps_per_sample),
        }
    }

    /// The `chain-sim` arguments of a short run like this one, of about
    /// `grain_steps` grain-steps (at least 1000 steps): the same system,
    /// dt and members, at most the run's own length, sampled every
    /// `calibration_key().steps_per_sample` steps. With `members` false the
    /// run has one member (a chain-sim without `--members`). Returns the
    /// arguments and the grain-steps they integrate.
    pub fn calibration_args(&self, grain_steps: f64, members: bool) -> (Vec<String>, u64) {
        let k = if members { self.member_count() } else { 1 };
        let per_step = (self.shape.grains * k).max(1);
        let want = ((grain_steps / per_step as f64).ceil() as u64).max(1000);
        let steps = want.min(self.shape.steps.max(1));
        let every = bucket(self.shape.steps_per_sample).min(steps).max(1);
        let samples = (steps / every).max(1);
        let dt = self.shape.dt_us;
        let mut a = vec![
            "run".to_owned(),
            self.config.clone(),
            "--dt-us".into(),
            number(dt),
            "--sample-every-us".into(),
            number(every as f64 * dt),
            "--t-end-us".into(),
            number((samples * every) as f64 * dt),
        ];
        if members && let Some(m) = self.members {
            a.extend(["--members".into(), m.to_string()]);
            if let Some(s) = self.seed {
                a.extend(["--seed".into(), s.to_string()]);
            }
        }
        (a, samples * every * per_step)
    }
}

/// Runs that one calibration measures for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct CalibrationKey {
    pub grains: u64,
    pub members: u64,
    pub steps_per_sample: u64,
}

fn bucket(steps_per_sample: u64) -> u64 {
    let s = steps_per_sample.clamp(1, CALIBRATION_MAX_STEPS_PER_SAMPLE);
    1 << (63 - s.leading_zeros())
}

/// Bytes per row of a schema: the widths of its fixed-width columns (8 for
/// any other).
pub fn schema_bytes(schema: &arrow_schema::Schema) -> u64 {
    schema
        .fields()
        .iter()
        .map(|f| f.data_type().primitive_width().unwrap_or(8) as u64)
        .sum()
}

/// The contract of the analysis table called `name`.
pub fn table_spec(name: &str) -> Option<&'static chain_io::TableSpec> {
    chain_io::tables::ALL.iter().find(|s| s.name == name)
}

/// The value after `--flag` (or in `--flag=value`) among `args`.
fn arg_value(args: &[String], flag: &str) -> Option<f64> {
    let eq = format!("{flag}=");
    args.iter().enumerate().find_map(|(i, a)| {
        if a == flag {
            args.get(i + 1)?.parse().ok()
        } else {
            a.strip_prefix(&eq)?.parse().ok()
        }
    })
}

/// Rows of one member's analysis table: a row per sample (`energy`, `vmax`,
/// `contacts`, `impulse`), per sample and grain (`ke-density`), per window
/// of `--tau-us` (default 100 µs: `fluctuation`), per bin (`--bins`,
/// default 61: `velocities`), per sample of the `--from-us`/`--to-us`
/// range (`spectrum`, at most: components cut below the frequency floor
/// are not written).
pub fn analysis_rows(a: &AnalysisSpec, shape: &Shape) -> u64 {
    match a.analysis.as_str() {
        "ke-density" => shape.samples.saturating_mul(shape.grains),
        "fluctuation" => {
            let tau = arg_value(&a.args, "--tau-us").unwrap_or(100.0);
            if tau > 0.0 {
                (shape.t_last_us / tau).floor() as u64
            } else {
                0
            }
        }
        "velocities" => arg_value(&a.args, "--bins").unwrap_or(61.0) as u64,
        "spectrum" => {
            let from = arg_value(&a.args, "--from-us").unwrap_or(0.0).max(0.0);
            let to = arg_value(&a.args, "--to-us")
                .unwrap_or(shape.t_last_us)
                .min(shape.t_last_us);
            if to > from {
                ((to - from) / shape.sample_every_us).floor() as u64 + 1
            } else {
                0
            }
        }
        _ => shape.samples,
    }
}

/// A number for a command line or a name: Rust's shortest round-trip form,
/// or its exponent form when that is shorter and the plain one is longer
/// than 6 characters (`50000`, `0.0071`, `1e6`, `1e-5`).
pub fn number(x: f64) -> String {
    let plain = format!("{x}");
    let exp = format!("{x:e}");
    if plain.len() > 6 && exp.len() < plain.len() {
        exp
    } else {
        plain
    }
}

/// Characters allowed in paths, names and arguments that go into a
/// makefile and a shell command line unquoted.
fn safe(text: &str, extra: &str) -> bool {
    !text.is_empty()
        && text
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "._-/+".contains(c) || extra.contains(c))
}

/// `*` matches any run of characters.
fn glob(pattern: &str, name: &str) -> bool {
    let parts: Vec<&str> = pattern.split('*').collect();
    if parts.len() == 1 {
        return pattern == name;
    }
    let (first, last) = (parts[0], parts[parts.len() - 1]);
    if !name.starts_with(first) || name.len() < first.len() + last.len() || !name.ends_with(last) {
        return false;
    }
    let mut rest = &name[first.len()..name.len() - last.len()];
    for mid in &parts[1..parts.len() - 1] {
        match rest.find(mid) {
            Some(i) => rest = &rest[i + mid.len()..],
            None => return false,
        }
    }
    true
}

/// Errors name the sweep file and the field.
struct Ctx<'a> {
    source: &'a str,
}

impl Ctx<'_> {
    fn err(&self, field: impl Into<String>, problem: impl Into<String>) -> SimError {
        SimError::Config {
            path: self.source.to_owned(),
            field: field.into(),
            problem: problem.into(),
        }
    }
}

/// A value or a list of values (a list may not be empty).
fn one_or_many<'v>(v: &'v Value, ctx: &Ctx, field: &str) -> Result<Vec<&'v Value>, SimError> {
    match v {
        Value::Array(items) if items.is_empty() => Err(ctx.err(field, "an empty list")),
        Value::Array(items) => Ok(items.iter().collect()),
        other => Ok(vec![other]),
    }
}

fn positive_number(v: &Value, ctx: &Ctx, field: &str) -> Result<f64, SimError> {
    match v.as_f64() {
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        _ => Err(ctx.err(
            field,
            format!(
                "expected a number > 0, got {}",
                chain_io::clip(&v.to_string())
            ),
        )),
    }
}

fn whole_number(v: &Value, ctx: &Ctx, field: &str, lo: u64, hi: u64) -> Result<u64, SimError> {
    match v.as_u64() {
        Some(x) if (lo..=hi).contains(&x) => Ok(x),
        _ => Err(ctx.err(
            field,
            format!(
                "expected a whole number from {lo} to {hi}, got {}",
                chain_io::clip(&v.to_string())
            ),
        )),
    }
}

fn string<'v>(v: &'v Value, ctx: &Ctx, field: &str) -> Result<&'v str, SimError> {
    v.as_str().ok_or_else(|| {
        ctx.err(
            field,
            format!("expected a string, got {}", chain_io::clip(&v.to_string())),
        )
    })
}

fn object<'v>(
    v: &'v Value,
    ctx: &Ctx,
    field: &str,
    known: &[&str],
) -> Result<&'v Map<String, Value>, SimError> {
    let obj = v.as_object().ok_or_else(|| {
        ctx.err(
            field,
            format!("expected an object, got {}", chain_io::clip(&v.to_string())),
        )
    })?;
    for key in obj.keys() {
        if !known.contains(&key.as_str()) {
            return Err(ctx.err(
                format!("{field}.{key}").trim_start_matches('.'),
                format!("unknown key; known: {}", known.join(", ")),
            ));
        }
    }
    Ok(obj)
}

/// One combination of override values.
#[derive(Debug, Clone, Default, PartialEq)]
struct Values {
    t_end_us: Option<f64>,
    sample_every_us: Option<f64>,
    dt_us: Option<TimeStep>,
}

const OVERRIDE_KEYS: [&str; 3] = ["t_end_us", "sample_every_us", "dt_us"];

/// Every combination of one grid, the first key varying slowest.
fn grid(v: &Value, ctx: &Ctx, field: &str) -> Result<Vec<Values>, SimError> {
    let obj = object(v, ctx, field, &OVERRIDE_KEYS)?;
    let mut out = vec![Values::default()];
    for key in OVERRIDE_KEYS {
        let Some(list) = obj.get(key) else { continue };
        let f = format!("{field}.{key}");
        let mut next = Vec::new();
        for base in &out {
            for (i, item) in one_or_many(list, ctx, &f)?.into_iter().enumerate() {
                let fi = if list.is_array() {
                    format!("{f}[{i}]")
                } else {
                    f.clone()
                };
                let mut v = base.clone();
                match key {
                    "t_end_us" => v.t_end_us = Some(positive_number(item, ctx, &fi)?),
                    "sample_every_us" => v.sample_every_us = Some(positive_number(item, ctx, &fi)?),
                    _ => {
                        v.dt_us = Some(if item.as_str() == Some("auto") {
                            TimeStep::Auto
                        } else {
                            TimeStep::Us(positive_number(item, ctx, &fi).map_err(|_| {
                                ctx.err(
                                    &fi,
                                    format!(
                                        "expected a number > 0 or \"auto\", got {}",
                                        chain_io::clip(&item.to_string())
                                    ),
                                )
                            })?)
                        })
                    }
                }
                next.push(v);
            }
        }
        out = next;
    }
    Ok(out)
}

/// A system of a group: its name in run names, the CONFIG, the file.
struct System {
    name: String,
    config: String,
    file: Option<String>,
}

fn systems(g: &Map<String, Value>, ctx: &Ctx, field: &str) -> Result<Vec<System>, SimError> {
    let mut out = Vec::new();
    if let Some(list) = g.get("presets") {
        let f = format!("{field}.presets");
        for (i, p) in one_or_many(list, ctx, &f)?.into_iter().enumerate() {
            let fi = format!("{f}[{i}]");
            let pattern = string(p, ctx, &fi)?;
            let names: Vec<&str> = presets::names()
                .into_iter()
                .filter(|n| glob(pattern, n))
                .collect();
            if names.is_empty() {
                return Err(ctx.err(
                    fi,
                    format!(
                        "no preset {} `{}` (see `chain-sim presets`)",
                        if pattern.contains('*') {
                            "matches"
                        } else {
                            "is called"
                        },
                        chain_io::clip(pattern)
                    ),
                ));
            }
            out.extend(names.into_iter().map(|n| System {
                name: n.to_owned(),
                config: format!("preset:{n}"),
                file: None,
            }));
        }
    }
    if let Some(list) = g.get("configs") {
        let f = format!("{field}.configs");
        for (i, p) in one_or_many(list, ctx, &f)?.into_iter().enumerate() {
            let fi = format!("{f}[{i}]");
            let path = string(p, ctx, &fi)?;
            if !safe(path, "") {
                return Err(ctx.err(
                    fi,
                    format!(
                        "`{}`: a config path may hold only letters, digits and ._-/+",
                        chain_io::clip(path)
                    ),
                ));
            }
            let stem = std::path::Path::new(path)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            out.push(System {
                name: stem,
                config: path.to_owned(),
                file: Some(path.to_owned()),
            });
        }
    }
    if out.is_empty() {
        return Err(ctx.err(field, "no systems: give `presets` or `configs`"));
    }
    Ok(out)
}

fn analyses(g: &Map<String, Value>, ctx: &Ctx, field: &str) -> Result<Vec<AnalysisSpec>, SimError> {
    let Some(list) = g.get("analyses") else {
        return Ok(Vec::new());
    };
    let f = format!("{field}.analyses");
    let items = list
        .as_array()
        .ok_or_else(|| ctx.err(&f, "expected a list of analyses"))?;
    let known: Vec<&str> = chain_io::tables::ALL.iter().map(|s| s.name).collect();
    let mut out: Vec<AnalysisSpec> = Vec::new();
    for (i, item) in items.iter().enumerate() {
        let fi = format!("{f}[{i}]");
        let spec = if let Some(name) = item.as_str() {
            AnalysisSpec {
                name: name.to_owned(),
                analysis: name.to_owned(),
                args: Vec::new(),
            }
        } else {
            let obj = object(item, ctx, &fi, &["analysis", "args", "name"])?;
            let analysis = string(
                obj.get("analysis")
                    .ok_or_else(|| ctx.err(&fi, "no `analysis`"))?,
                ctx,
                &format!("{fi}.analysis"),
            )?
            .to_owned();
            let mut args = Vec::new();
            if let Some(a) = obj.get("args") {
                let fa = format!("{fi}.args");
                let a = a
                    .as_array()
                    .ok_or_else(|| ctx.err(&fa, "expected a list of strings"))?;
                for (j, x) in a.iter().enumerate() {
                    let fj = format!("{fa}[{j}]");
                    let s = match x {
                        Value::Number(n) => n.to_string(),
                        other => string(other, ctx, &fj)?.to_owned(),
                    };
                    if !safe(&s, ":=,") {
                        return Err(ctx.err(
                            fj,
                            format!(
                                "`{}`: an argument may hold only letters, digits and ._-/+:=,",
                                chain_io::clip(&s)
                            ),
                        ));
                    }
                    if ["-o", "--output"].contains(&s.as_str()) || s.starts_with("--output=") {
                        return Err(ctx.err(fj, "the output is the sweep's: leave out -o"));
                    }
                    args.push(s);
                }
            }
            let name = match obj.get("name") {
                Some(n) => string(n, ctx, &format!("{fi}.name"))?.to_owned(),
                None => analysis.clone(),
            };
            AnalysisSpec {
                name,
                analysis,
                args,
            }
        };
        if !known.contains(&spec.analysis.as_str()) {
            return Err(ctx.err(
                &fi,
                format!(
                    "unknown analysis `{}`; known: {}",
                    chain_io::clip(&spec.analysis),
                    known.join(", ")
                ),
            ));
        }
        if !safe(&spec.name, "")
            || spec.name.contains('/')
            || RESERVED.contains(&spec.name.as_str())
        {
            return Err(ctx.err(
                &fi,
                format!(
                    "`{}` cannot name an output folder (letters, digits, ._-+; not {})",
                    chain_io::clip(&spec.name),
                    RESERVED.join(" or ")
                ),
            ));
        }
        if out.iter().any(|o| o.name == spec.name) {
            return Err(ctx.err(
                &fi,
                format!(
                    "a second analysis named `{}`: give each a \"name\"",
                    spec.name
                ),
            ));
        }
        out.push(spec);
    }
    Ok(out)
}

/// The shape of a run and, for a homogeneous chain, its clock factor.
fn resolve(config: &str, values: &Values, source: &str) -> Result<(Shape, Option<f64>), SimError> {
    // `..Default::default()`: Overrides may grow fields (ensembles) that a
    // plan leaves as they are.
    #[allow(clippy::needless_update)]
    let overrides = Overrides {
        t_end_us: values.t_end_us,
        sample_every_us: values.sample_every_us,
        dt_us: values.dt_us.as_ref().map(|d| match d {
            TimeStep::Auto => "auto".to_owned(),
            TimeStep::Us(x) => number(*x),
        }),
        ..Default::default()
    };
    let loaded = load_config(config, &overrides).map_err(|e| SimError::Config {
        path: source.to_owned(),
        field: String::new(),
        problem: e.to_string(),
    })?;
    let chain = Chain::from_config(&loaded.config, &loaded.source)?;
    let plan = Plan::from_config(&loaded.config, &chain, &loaded.source).map_err(|e| {
        SimError::Config {
            path: source.to_owned(),
            field: String::new(),
            problem: e.to_string(),
        }
    })?;
    Ok((
        Shape {
            grains: chain.len() as u64,
            steps: plan.steps(),
            samples: plan.samples,
            steps_per_sample: plan.steps_per_sample,
            dt_us: plan.dt_us,
            sample_every_us: plan.sample_every_us,
            t_last_us: plan.t_last_us(),
        },
        chain.clock().map(|c| c.factor),
    ))
}

fn expand_group(g: &Value, gi: usize, ctx: &Ctx, out: &mut Vec<RunSpec>) -> Result<(), SimError> {
    let field = format!("groups[{gi}]");
    let g = object(
        g,
        ctx,
        &field,
        &[
            "about",
            "presets",
            "configs",
            "steel_clock",
            "overrides",
            "members",
            "seeds",
            "analyses",
            "trajectory",
        ],
    )?;
    let systems = systems(g, ctx, &field)?;
    let steel_clock = match g.get("steel_clock") {
        None => false,
        Some(Value::Bool(b)) => *b,
        Some(_) => return Err(ctx.err(format!("{field}.steel_clock"), "expected true or false")),
    };
    let combos = match g.get("overrides") {
        None => vec![Values::default()],
        Some(Value::Array(list)) if list.is_empty() => {
            return Err(ctx.err(format!("{field}.overrides"), "an empty list"));
        }
        Some(Value::Array(list)) => {
            let mut all = Vec::new();
            for (i, item) in list.iter().enumerate() {
                all.extend(grid(item, ctx, &format!("{field}.overrides[{i}]"))?);
            }
            all
        }
        Some(v) => grid(v, ctx, &format!("{field}.overrides"))?,
    };
    let members: Vec<Option<u64>> = match g.get("members") {
        None => vec![None],
        Some(v) => {
            let f = format!("{field}.members");
            one_or_many(v, ctx, &f)?
                .into_iter()
                .map(|m| whole_number(m, ctx, &f, 1, MAX_MEMBERS).map(Some))
                .collect::<Result<_, _>>()?
        }
    };
    let seeds: Vec<Option<u64>> = match g.get("seeds") {
        None => vec![None],
        Some(_) if g.get("members").is_none() => {
            return Err(ctx.err(
                format!("{field}.seeds"),
                "seeds perturb the members of an ensemble: give `members` too",
            ));
        }
        Some(v) => {
            let f = format!("{field}.seeds");
            one_or_many(v, ctx, &f)?
                .into_iter()
                .map(|s| whole_number(s, ctx, &f, 0, u64::MAX).map(Some))
                .collect::<Result<_, _>>()?
        }
    };
    let analyses = analyses(g, ctx, &field)?;
    let keep = match g.get("trajectory").map(|v| v.as_str()) {
        None => analyses.len() != 1,
        Some(Some("keep")) => true,
        Some(Some("pipe")) if analyses.len() == 1 => false,
        Some(Some("pipe")) => {
            return Err(ctx.err(
                format!("{field}.trajectory"),
                format!(
                    "\"pipe\" streams a run into one analysis, and this group has {}: keep it, or split the group",
                    analyses.len()
                ),
            ));
        }
        Some(_) => {
            return Err(ctx.err(
                format!("{field}.trajectory"),
                "expected \"keep\" or \"pipe\"",
            ));
        }
    };
    for sys in &systems {
        let clock = if steel_clock {
            let (_, f) = resolve(&sys.config, &Values::default(), ctx.source)?;
            Some(f.ok_or_else(|| {
                ctx.err(
                    format!("{field}.steel_clock"),
                    format!(
                        "{} has no clock factor (its grains are not all of one material and radius)",
                        sys.config
                    ),
                )
            })?)
        } else {
            None
        };
        let scale = |x: f64| match clock {
            Some(f) => numfmt::significant(x * f, 10)
                .parse::<f64>()
                .expect("a number"),
            None => x,
        };
        for given in &combos {
            let values = Values {
                t_end_us: given.t_end_us.map(scale),
                sample_every_us: given.sample_every_us.map(scale),
                dt_us: given.dt_us.clone(),
            };
            let (shape, _) = resolve(&sys.config, &values, ctx.source)?;
            for &m in &members {
                for &s in &seeds {
                    let mut id = sys.name.clone();
                    if let Some(t) = given.t_end_us {
                        write!(id, "_t{}", number(t)).unwrap();
                    }
                    if let Some(e) = given.sample_every_us {
                        write!(id, "_every{}", number(e)).unwrap();
                    }
                    match &given.dt_us {
                        Some(TimeStep::Auto) => id.push_str("_dtauto"),
                        Some(TimeStep::Us(d)) => write!(id, "_dt{}", number(*d)).unwrap(),
                        None => {}
                    }
                    if let Some(m) = m {
                        write!(id, "_m{m}").unwrap();
                    }
                    if let Some(s) = s {
                        write!(id, "_seed{s}").unwrap();
                    }
                    if out.len() >= MAX_RUNS {
                        return Err(ctx.err(
                            "groups",
                            format!("more than {MAX_RUNS} runs: split the sweep"),
                        ));
                    }
                    out.push(RunSpec {
                        id,
                        group: gi + 1,
                        config: sys.config.clone(),
                        config_file: sys.file.clone(),
                        t_end_us: values.t_end_us,
                        sample_every_us: values.sample_every_us,
                        dt_us: values.dt_us.clone(),
                        members: m,
                        seed: s,
                        analyses: analyses.clone(),
                        keep,
                        shape,
                    });
                }
            }
        }
    }
    Ok(())
}

/// Expands a sweep description (`source` names it in errors).
pub fn parse(text: &str, source: &str) -> Result<Sweep, SimError> {
    let ctx = Ctx { source };
    let doc: Value = serde_json::from_str(text).map_err(|e| {
        ctx.err(
            "",
            format!("not JSON: {e} (line {}, column {})", e.line(), e.column()),
        )
    })?;
    let top = object(&doc, &ctx, "", &["about", "groups"])?;
    let about = match top.get("about") {
        None => None,
        Some(v) => Some(string(v, &ctx, "about")?.to_owned()),
    };
    let groups = top
        .get("groups")
        .ok_or_else(|| ctx.err("groups", "missing: a sweep is {\"groups\": [GROUP, ...]}"))?
        .as_array()
        .filter(|g| !g.is_empty())
        .ok_or_else(|| ctx.err("groups", "expected a non-empty list of groups"))?;
    let mut runs = Vec::new();
    for (gi, g) in groups.iter().enumerate() {
        expand_group(g, gi, &ctx, &mut runs)?;
    }
    let mut seen: BTreeMap<&str, usize> = BTreeMap::new();
    for r in &runs {
        if let Some(first) = seen.insert(&r.id, r.group) {
            return Err(ctx.err(
                format!("groups[{}]", r.group - 1),
                format!(
                    "run `{}` twice (also in group {}): give each run once",
                    r.id, first
                ),
            ));
        }
    }
    Ok(Sweep {
        source: source.to_owned(),
        about,
        groups: groups.len(),
        runs,
    })
}

/// One run description (a path or `preset:NAME`) as a sweep of one run
/// that keeps its trajectory.
pub fn single(config: &str) -> Result<Sweep, SimError> {
    let (shape, _) = resolve(config, &Values::default(), config)?;
    let (name, file) = match config.strip_prefix("preset:") {
        Some(n) => (n.to_owned(), None),
        None => (
            std::path::Path::new(config)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "run".into()),
            Some(config.to_owned()),
        ),
    };
    Ok(Sweep {
        source: config.to_owned(),
        about: None,
        groups: 1,
        runs: vec![RunSpec {
            id: name,
            group: 1,
            config: config.to_owned(),
            config_file: file,
            t_end_us: None,
            sample_every_us: None,
            dt_us: None,
            members: None,
            seed: None,
            analyses: Vec::new(),
            keep: true,
            shape,
        }],
    })
}

/// Reads a sweep: a file, `-` (stdin), or one run description (`preset:NAME`,
/// or a JSON file without `groups`).
pub fn load(arg: &str) -> Result<Sweep, SimError> {
    if arg.starts_with("preset:") {
        return single(arg);
    }
    let text = if arg == "-" {
        let mut t = String::new();
        std::io::Read::read_to_string(&mut std::io::stdin(), &mut t).map_err(|e| {
            SimError::Config {
                path: "-".into(),
                field: String::new(),
                problem: format!("cannot read the sweep from stdin: {e}"),
            }
        })?;
        t
    } else {
        std::fs::read_to_string(arg).map_err(|e| SimError::Config {
            path: arg.into(),
            field: String::new(),
            problem: format!("cannot read the sweep: {e}"),
        })?
    };
    // A run description has grains; anything else is read as a sweep (and
    // its mistakes reported as a sweep's).
    let is_sweep = !serde_json::from_str::<Value>(&text)
        .ok()
        .and_then(|v| v.as_object().map(|o| o.contains_key("grains")))
        .unwrap_or(false);
    if is_sweep || arg == "-" {
        parse(&text, arg)
    } else {
        single(arg)
    }
}

/// The folder a sweep's files go to by default: `out/sweeps/STEM`.
pub fn default_dir(source: &str) -> String {
    if source == "-" {
        return "out/sweeps/sweep".into();
    }
    let stem = source.strip_prefix("preset:").unwrap_or_else(|| {
        std::path::Path::new(source)
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("sweep")
    });
    format!("out/sweeps/{stem}")
}

/// The makefile fragment that makes every file of `sweep` under `dir`
/// (included by `pipelines/lib/sweep.mk`, which defines `LAUNCH`, `BIN`,
/// `ANALYZE`, `STAGE`, `EXACT_FLAG`, `T0`/`T1`). Each run is its own rule:
/// its trajectory (kept) or its analysis (piped), each analysis of a kept
/// trajectory another. The tools are order-only prerequisites: rebuilding
/// chain-sim does not rerun a sweep; a config file is a prerequisite.
pub fn makefile(sweep: &Sweep, dir: &str) -> Result<String, SimError> {
    if !safe(dir, "") {
        return Err(SimError::Usage(format!(
            "--dir `{}`: a folder for make may hold only letters, digits and ._-/+",
            chain_io::clip(dir)
        )));
    }
    let dir = dir.trim_end_matches('/');
    let mut mk = String::new();
    let outputs: usize = sweep.runs.iter().map(|r| r.outputs(dir).len()).sum();
    writeln!(
        mk,
        "# Generated by `chain-sim plan {src} --makefile FILE --dir {dir}`:\n\
         # {runs} runs, {outputs} files. Do not edit: `make sweep SWEEP={src}` writes it\n\
         # anew whenever {src} or chain-sim changes. Included by pipelines/lib/sweep.mk.\n\
         SWEEP_FROM := {src}\nSWEEP_DIR := {dir}\nSWEEP_RUNS := {runs}\n\
         {dir}/%: LOG_DIR := {dir}/log\n",
        src = sweep.source,
        runs = sweep.runs.len(),
    )
    .unwrap();
    let mut seen = BTreeSet::new();
    for (i, r) in sweep.runs.iter().enumerate() {
        let files: Vec<String> = r.outputs(dir).into_iter().map(|o| o.path).collect();
        for f in &files {
            if !seen.insert(f.clone()) {
                return Err(SimError::Config {
                    path: sweep.source.clone(),
                    field: format!("groups[{}]", r.group - 1),
                    problem: format!("{f} would be made twice"),
                });
            }
        }
        writeln!(
            mk,
            "# run {n}: {id} (group {g}; {k} member{s}, {steps} steps of {grains} grains)\n\
             SWEEP_RUN_{n} := {files}",
            n = i + 1,
            id = r.id,
            g = r.group,
            k = r.member_count(),
            s = if r.member_count() == 1 { "" } else { "s" },
            steps = r.shape.steps,
            grains = r.shape.grains,
            files = files.join(" "),
        )
        .unwrap();
        let sim = format!("$(BIN)/chain-sim {} $(EXACT_FLAG)", r.sim_args().join(" "));
        let config_dep = r.config_file.as_deref().unwrap_or("");
        if r.keep {
            let traj = r.trajectory_path(dir);
            writeln!(
                mk,
                "{traj}: {config_dep} | $(BIN)/chain-sim\n\t$(T0) $(LAUNCH) {sim} -o $@ $(T1)"
            )
            .unwrap();
            for a in &r.analyses {
                writeln!(
                    mk,
                    "{out}: {traj} | $(ANALYZE)\n\t$(T0) $(LAUNCH) $(ANALYZE) {an} $< {args}-o $@ $(T1)",
                    out = r.analysis_path(dir, a),
                    an = a.analysis,
                    args = a.args.iter().map(|x| format!("{x} ")).collect::<String>(),
                )
                .unwrap();
            }
        } else {
            let a = &r.analyses[0];
            writeln!(
                mk,
                "{out}: {config_dep} | $(BIN)/chain-sim $(ANALYZE)\n\t$(T0) $(LAUNCH) $(STAGE) \
                 \"{sim} -o - | $(ANALYZE) {an} - {args}-o $@\" $(T1)",
                out = r.analysis_path(dir, a),
                an = a.analysis,
                args = a.args.iter().map(|x| format!("{x} ")).collect::<String>(),
            )
            .unwrap();
        }
        mk.push('\n');
    }
    Ok(mk)
}

/// How fast runs go: ns per (member-)grain-step, and where it comes from.
#[derive(Debug, Clone, PartialEq)]
pub struct Speed {
    pub ns_per_grain_step: f64,
    /// How it was found (a calibration run's command and timing, or "given").
    pub how: String,
}

/// The estimate of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunEstimate<'a> {
    pub run: &'a RunSpec,
    pub ns_per_grain_step: f64,
    pub seconds: f64,
    pub outputs: Vec<OutputFile>,
}

impl RunEstimate<'_> {
    /// Job steps under a launcher: one per file.
    pub fn steps_submitted(&self) -> usize {
        self.outputs.len()
    }
}

/// The estimate of every run, at the speed of its calibration key (or the
/// one speed given for all).
pub fn estimate<'a>(
    sweep: &'a Sweep,
    dir: &str,
    speed: &dyn Fn(&RunSpec) -> f64,
) -> Vec<RunEstimate<'a>> {
    sweep
        .runs
        .iter()
        .map(|r| {
            let ns = speed(r);
            RunEstimate {
                run: r,
                ns_per_grain_step: ns,
                seconds: r.grain_steps() as f64 * ns * 1e-9,
                outputs: r.outputs(dir),
            }
        })
        .collect()
}

/// Bytes as kB, MB, GB, TB (powers of 1000).
pub fn bytes(b: u64) -> String {
    let b = b as f64;
    for (unit, scale) in [("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)] {
        if b >= scale {
            return format!("{} {unit}", numfmt::significant(b / scale, 3));
        }
    }
    format!("{b} B")
}

/// A count as 1.23e9 (three significant digits) past 99 999.
fn count(n: u64) -> String {
    if n < 100_000 {
        n.to_string()
    } else {
        format!("{:.2e}", n as f64)
    }
}

/// Three significant digits, without an exponent from 1e-4 to 1e9.
pub fn amount(x: f64) -> String {
    if (1000.0..1e9).contains(&x.abs()) {
        format!(
            "{:.0}",
            numfmt::significant(x, 3).parse::<f64>().unwrap_or(x)
        )
    } else {
        numfmt::significant(x, 3)
    }
}

fn plural(n: u64) -> &'static str {
    if n == 1 { "" } else { "s" }
}

/// Seconds of one CPU as a readable length.
pub fn duration(s: f64) -> String {
    if s < 120.0 {
        format!("{} s", numfmt::significant(s, 3))
    } else if s < 7200.0 {
        format!("{} min", numfmt::significant(s / 60.0, 3))
    } else if s < 3.0 * 86400.0 {
        format!("{} h", numfmt::significant(s / 3600.0, 3))
    } else {
        format!("{} days", numfmt::significant(s / 86400.0, 3))
    }
}

/// Options of the printed plan.
#[derive(Debug, Clone, Default)]
pub struct ReportOptions {
    /// Only the totals, not a line per run.
    pub totals_only: bool,
    /// CPUs of the allocation, for a wall-time bound.
    pub cores: Option<u64>,
    /// `exact` or `fastest`.
    pub kernel: String,
    /// The machine the calibrations ran on, if they did.
    pub measured_on: Option<String>,
}

/// Totals over the runs.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Totals {
    pub runs: usize,
    pub steps: u64,
    pub grain_steps: u64,
    pub members: u64,
    pub seconds: f64,
    pub trajectory_bytes: u64,
    pub trajectory_files: usize,
    pub table_bytes: u64,
    pub table_files: usize,
    pub steps_submitted: usize,
    pub longest_seconds: f64,
    pub longest: String,
    /// Runs longer than [`DAY_S`] on one CPU.
    pub over_a_day: usize,
}

/// A day, in seconds: past it a single step outlasts many clusters' limit.
pub const DAY_S: f64 = 86400.0;

pub fn totals(est: &[RunEstimate]) -> Totals {
    let mut t = Totals {
        runs: est.len(),
        ..Default::default()
    };
    for e in est {
        t.steps = t.steps.saturating_add(e.run.shape.steps);
        t.grain_steps = t.grain_steps.saturating_add(e.run.grain_steps());
        t.members += e.run.member_count();
        t.seconds += e.seconds;
        for o in &e.outputs {
            if o.kind == "trajectory" {
                t.trajectory_bytes += o.bytes();
                t.trajectory_files += 1;
            } else {
                t.table_bytes += o.bytes();
                t.table_files += 1;
            }
        }
        t.steps_submitted += e.steps_submitted();
        if e.seconds > DAY_S {
            t.over_a_day += 1;
        }
        if e.seconds > t.longest_seconds || t.longest.is_empty() {
            t.longest_seconds = e.seconds;
            t.longest = e.run.id.clone();
        }
    }
    t
}

/// The plan as text: the speed and where it comes from, a line per run,
/// the totals, what would be submitted.
pub fn report(
    sweep: &Sweep,
    dir: &str,
    est: &[RunEstimate],
    speeds: &[(String, Speed)],
    opts: &ReportOptions,
) -> String {
    let mut s = String::new();
    let t = totals(est);
    writeln!(
        s,
        "plan: {}{}: {} run{} in {} group{}, kernel {}, files under {dir}/",
        sweep.source,
        sweep
            .about
            .as_deref()
            .map(|a| format!(" ({})", chain_io::clip(a)))
            .unwrap_or_default(),
        t.runs,
        if t.runs == 1 { "" } else { "s" },
        sweep.groups,
        if sweep.groups == 1 { "" } else { "s" },
        opts.kernel,
    )
    .unwrap();
    match &opts.measured_on {
        Some(m) => writeln!(
            s,
            "ns per grain-step (one grain of one member, one step), measured on {m}:"
        ),
        None => writeln!(s, "ns per grain-step (one grain of one member, one step):"),
    }
    .unwrap();
    for (what, sp) in speeds {
        writeln!(
            s,
            "  {what}: {} ns  ({})",
            numfmt::significant(sp.ns_per_grain_step, 3),
            sp.how
        )
        .unwrap();
    }
    if !opts.totals_only {
        let w = est.iter().map(|e| e.run.id.len()).max().unwrap_or(3).max(3);
        writeln!(
            s,
            "\n{:w$}  {:>5} {:>7} {:>9} {:>11} {:>9} {:>10} {:>10} {:>5}",
            "run",
            "N",
            "members",
            "steps",
            "grain-steps",
            "core-h",
            "trajectory",
            "tables",
            "steps"
        )
        .unwrap();
        for e in est {
            let traj: u64 = e
                .outputs
                .iter()
                .filter(|o| o.kind == "trajectory")
                .map(OutputFile::bytes)
                .sum();
            let tables: u64 = e
                .outputs
                .iter()
                .filter(|o| o.kind != "trajectory")
                .map(OutputFile::bytes)
                .sum();
            writeln!(
                s,
                "{:w$}  {:>5} {:>7} {:>9} {:>11} {:>9} {:>10} {:>10} {:>5}",
                e.run.id,
                e.run.shape.grains,
                e.run.member_count(),
                count(e.run.shape.steps),
                count(e.run.grain_steps()),
                amount(e.seconds / 3600.0),
                if e.run.keep {
                    bytes(traj)
                } else {
                    "piped".into()
                },
                bytes(tables),
                e.steps_submitted(),
            )
            .unwrap();
        }
    }
    writeln!(
        s,
        "\ntotal: {} run{}, {} member{}, {} steps, {} grain-steps",
        t.runs,
        plural(t.runs as u64),
        t.members,
        plural(t.members),
        count(t.steps),
        count(t.grain_steps)
    )
    .unwrap();
    writeln!(
        s,
        "expected: {} core-hours ({} on one CPU) of simulation at the speeds above \
         (the analyses read a row per sample and grain, one per `steps per sample` \
         grain-steps: a small fraction more)",
        amount(t.seconds / 3600.0),
        duration(t.seconds),
    )
    .unwrap();
    writeln!(
        s,
        "longest step: {}, {} on one CPU",
        t.longest,
        duration(t.longest_seconds)
    )
    .unwrap();
    if t.over_a_day > 0 {
        writeln!(
            s,
            "note: {} run{} need more than a day on one CPU, longer than many clusters \
             allow one job: split {} (fewer members or a shorter t_end_us per run)",
            t.over_a_day,
            plural(t.over_a_day as u64),
            if t.over_a_day == 1 { "it" } else { "them" },
        )
        .unwrap();
    }
    if let Some(c) = opts.cores {
        let wall = (t.seconds / c as f64).max(t.longest_seconds);
        writeln!(
            s,
            "on {c} CPUs: at least {} of wall time (the larger of total/{c} and the longest step)",
            duration(wall)
        )
        .unwrap();
    }
    writeln!(
        s,
        "disk: {} uncompressed (rows × bytes per row of the schemas; a Parquet \
         trajectory takes about half on disk): {} trajector{} {}, {} analysis table{} {}",
        bytes(t.trajectory_bytes + t.table_bytes),
        t.trajectory_files,
        if t.trajectory_files == 1 { "y" } else { "ies" },
        bytes(t.trajectory_bytes),
        t.table_files,
        plural(t.table_files as u64),
        bytes(t.table_bytes),
    )
    .unwrap();
    writeln!(
        s,
        "submitted: 1 job (the salloc or sbatch allocation), {} job step{} (one per file, \
         `make sweep LAUNCH='$(SRUN)'`)",
        t.steps_submitted,
        plural(t.steps_submitted as u64),
    )
    .unwrap();
    s
}

/// The plan as JSON: every run with its files, the speeds, the totals.
pub fn report_json(
    sweep: &Sweep,
    dir: &str,
    est: &[RunEstimate],
    speeds: &[(String, Speed)],
    kernel: &str,
    measured_on: Option<&str>,
) -> Value {
    let t = totals(est);
    json!({
        "sweep": sweep.source,
        "about": sweep.about,
        "dir": dir,
        "kernel": kernel,
        "measured_on": measured_on,
        "speeds": speeds.iter().map(|(what, sp)| json!({
            "runs": what, "ns_per_grain_step": sp.ns_per_grain_step, "how": sp.how,
        })).collect::<Vec<_>>(),
        "runs": est.iter().map(|e| json!({
            "id": e.run.id,
            "group": e.run.group,
            "command": format!("chain-sim {}", e.run.sim_args().join(" ")),
            "grains": e.run.shape.grains,
            "members": e.run.member_count(),
            "steps": e.run.shape.steps,
            "samples": e.run.shape.samples,
            "dt_us": e.run.shape.dt_us,
            "grain_steps": e.run.grain_steps(),
            "ns_per_grain_step": e.ns_per_grain_step,
            "seconds": e.seconds,
            "core_hours": e.seconds / 3600.0,
            "kept": e.run.keep,
            "files": e.outputs.iter().map(|o| json!({
                "path": o.path, "kind": o.kind, "rows": o.rows,
                "bytes_per_row": o.bytes_per_row, "bytes": o.bytes(),
            })).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "totals": {
            "runs": t.runs,
            "members": t.members,
            "steps": t.steps,
            "grain_steps": t.grain_steps,
            "seconds": t.seconds,
            "core_hours": t.seconds / 3600.0,
            "longest_run": t.longest,
            "longest_seconds": t.longest_seconds,
            "runs_over_a_day": t.over_a_day,
            "trajectory_bytes": t.trajectory_bytes,
            "trajectory_files": t.trajectory_files,
            "table_bytes": t.table_bytes,
            "table_files": t.table_files,
            "jobs": 1,
            "job_steps": t.steps_submitted,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sweep(text: &str) -> Result<Sweep, SimError> {
        parse(text, "s.json")
    }

    #[test]
    fn glob_matches_stars_only() {
        assert!(glob("steel-n38-dw-*", "steel-n38-dw-19"));
        assert!(glob("*-n38-*", "homogeneous-n38-pvc"));
        assert!(glob("toy-n39-3-rubber", "toy-n39-3-rubber"));
        assert!(!glob("steel-n38-dw-*", "sweep-dw19-n038"));
        assert!(!glob("a*b*c", "acb"));
        assert!(glob("a*b*c", "axbyc"));
        assert!(!glob("ab*ba", "aba"));
    }

    #[test]
    fn numbers_and_names() {
        assert_eq!(number(50000.0), "50000");
        assert_eq!(number(1e6), "1e6");
        assert_eq!(number(1e-5), "1e-5");
        assert_eq!(number(0.0071), "0.0071");
        assert_eq!(number(3994325.872), "3994325.872");
        for x in [1e-5, 2.5e-7, 1e6, 3994325.872, 0.1 + 0.2] {
            assert_eq!(number(x).parse::<f64>().unwrap(), x, "{x} round-trips");
        }
    }

    #[test]
    fn grid_list_members_seeds_expand_in_order() {
        let s = sweep(
            r#"{"groups": [{"presets": ["steel-n38-dw-19"],
                "overrides": [{"t_end_us": [1000, 2000], "dt_us": ["auto", 1e-3]},
                              {"sample_every_us": 5}],
                "members": [2, 4], "seeds": [7], "analyses": ["vmax", "energy"]}]}"#,
        )
        .unwrap();
        let ids: Vec<&str> = s.runs.iter().map(|r| r.id.as_str()).collect();
        assert_eq!(
            ids,
            [
                "steel-n38-dw-19_t1000_dtauto_m2_seed7",
                "steel-n38-dw-19_t1000_dtauto_m4_seed7",
                "steel-n38-dw-19_t1000_dt0.001_m2_seed7",
                "steel-n38-dw-19_t1000_dt0.001_m4_seed7",
                "steel-n38-dw-19_t2000_dtauto_m2_seed7",
                "steel-n38-dw-19_t2000_dtauto_m4_seed7",
                "steel-n38-dw-19_t2000_dt0.001_m2_seed7",
                "steel-n38-dw-19_t2000_dt0.001_m4_seed7",
                "steel-n38-dw-19_every5_m2_seed7",
                "steel-n38-dw-19_every5_m4_seed7",
            ]
        );
        let r = &s.runs[3];
        assert!(r.keep, "two analyses: kept");
        assert_eq!(
            r.sim_args().join(" "),
            "run preset:steel-n38-dw-19 --t-end-us 1000 --dt-us 0.001 --members 4 --seed 7"
        );
        // 1000 µs at dt 1e-3, a sample every 10 µs (the preset's)
        assert_eq!(r.shape.steps, 1_000_000);
        assert_eq!(r.shape.samples, 101);
        assert_eq!(r.grain_steps(), 1_000_000 * 38 * 4);
        let out = r.outputs("d");
        assert_eq!(
            out[0].path,
            "d/trajectories/steel-n38-dw-19_t1000_dt0.001_m4_seed7.parquet"
        );
        assert_eq!(out[0].rows, 101 * 38 * 4);
        assert_eq!(
            out[0].bytes_per_row, 28,
            "t_us f64, grain u32, x f64, v f64"
        );
        assert_eq!(out[1].kind, "vmax");
        assert_eq!(out[1].rows, 101 * 4);
        assert_eq!(out[1].bytes_per_row, 20);
    }

    #[test]
    fn steel_clock_scales_times_by_the_clock_factor() {
        let s = sweep(
            r#"{"groups": [{"presets": ["homogeneous-n38-teflon", "homogeneous-n38-stainless-steel"],
                "steel_clock": true, "overrides": {"t_end_us": 20000, "sample_every_us": 10}}]}"#,
        )
        .unwrap();
        // as pipelines/lib/sim.sh: 20000 * 3.994325872 (10 digits)
        assert_eq!(s.runs[0].t_end_us, Some(79886.51744));
        assert_eq!(s.runs[0].id, "homogeneous-n38-teflon_t20000_every10");
        assert_eq!(s.runs[1].t_end_us, Some(20000.0));
        assert_eq!(s.runs[0].shape.samples, s.runs[1].shape.samples);
        let e = sweep(r#"{"groups": [{"presets": ["toy-*"], "steel_clock": true}]}"#).unwrap_err();
        assert!(e.to_string().contains("no clock factor"), "{e}");
    }

    #[test]
    fn pipe_and_keep() {
        let s = sweep(
            r#"{"groups": [{"presets": ["sweep-dw19-n010"],
                "analyses": [{"analysis": "fluctuation", "args": ["--tau-us", "50"], "name": "f50"}]}]}"#,
        )
        .unwrap();
        let r = &s.runs[0];
        assert!(!r.keep);
        let out = r.outputs("d");
        assert_eq!(out.len(), 1);
        assert_eq!(out[0].path, "d/f50/sweep-dw19-n010.parquet");
        assert_eq!(out[0].rows, (r.shape.t_last_us / 50.0) as u64);
        let mk = makefile(&s, "d").unwrap();
        assert!(
            mk.contains(
                "d/f50/sweep-dw19-n010.parquet:  | $(BIN)/chain-sim $(ANALYZE)\n\t$(T0) $(LAUNCH) $(STAGE) \
                 \"$(BIN)/chain-sim run preset:sweep-dw19-n010 $(EXACT_FLAG) -o - | $(ANALYZE) fluctuation - --tau-us 50 -o $@\" $(T1)"
            ),
            "{mk}"
        );
        assert!(mk.contains("SWEEP_RUN_1 := d/f50/sweep-dw19-n010.parquet\n"));
        let e = sweep(r#"{"groups": [{"presets": ["sweep-dw19-n010"], "trajectory": "pipe"}]}"#)
            .unwrap_err();
        assert!(e.to_string().contains("has 0"), "{e}");
    }

    #[test]
    fn kept_runs_make_one_rule_per_file() {
        let s = sweep(
            r#"{"groups": [{"presets": ["steel-n38-dw-5"], "overrides": {"t_end_us": 1000},
                "analyses": ["vmax"], "trajectory": "keep"}]}"#,
        )
        .unwrap();
        let mk = makefile(&s, "o/x/").unwrap();
        assert!(mk.contains(
            "o/x/trajectories/steel-n38-dw-5_t1000.parquet:  | $(BIN)/chain-sim\n\t$(T0) $(LAUNCH) \
             $(BIN)/chain-sim run preset:steel-n38-dw-5 --t-end-us 1000 $(EXACT_FLAG) -o $@ $(T1)\n"
        ), "{mk}");
        assert!(mk.contains(
            "o/x/vmax/steel-n38-dw-5_t1000.parquet: o/x/trajectories/steel-n38-dw-5_t1000.parquet | $(ANALYZE)\n\t\
             $(T0) $(LAUNCH) $(ANALYZE) vmax $< -o $@ $(T1)\n"
        ), "{mk}");
        assert!(mk.contains("o/x/%: LOG_DIR := o/x/log\n"));
        assert!(mk.contains("SWEEP_RUNS := 1\n"));
    }

    #[test]
    fn mistakes_name_the_field() {
        let cases = [
            (r#"{"groups": []}"#, "groups: expected a non-empty list"),
            (r#"{"group": []}"#, ": group: unknown key"),
            (r#"{"groups": [{}]}"#, "groups[0]: no systems"),
            (
                r#"{"groups": [{"presets": ["nope-*"]}]}"#,
                "groups[0].presets[0]: no preset matches",
            ),
            (
                r#"{"groups": [{"presets": ["toy-*"], "overrides": {"t_end_us": [1, -2]}}]}"#,
                "groups[0].overrides.t_end_us[1]: expected a number > 0",
            ),
            (
                r#"{"groups": [{"presets": ["toy-*"], "overrides": {"dt": 1}}]}"#,
                "groups[0].overrides.dt: unknown key",
            ),
            (
                r#"{"groups": [{"presets": ["toy-*"], "overrides": {"dt_us": "fast"}}]}"#,
                "expected a number > 0 or \"auto\"",
            ),
            (
                r#"{"groups": [{"presets": ["toy-*"], "members": 0}]}"#,
                "groups[0].members: expected a whole number from 1 to 4096",
            ),
            (
                r#"{"groups": [{"presets": ["toy-*"], "seeds": 1}]}"#,
                "give `members` too",
            ),
            (
                r#"{"groups": [{"presets": ["toy-*"], "analyses": ["vmx"]}]}"#,
                "groups[0].analyses[0]: unknown analysis `vmx`",
            ),
            (
                r#"{"groups": [{"presets": ["toy-*"], "analyses": [{"analysis": "vmax", "args": ["a b"]}]}]}"#,
                "groups[0].analyses[0].args[0]: `a b`: an argument may hold only",
            ),
            (
                r#"{"groups": [{"presets": ["toy-*"], "analyses": [{"analysis": "vmax", "args": ["-o", "x"]}]}]}"#,
                "leave out -o",
            ),
            (
                r#"{"groups": [{"presets": ["toy-*"], "analyses": ["vmax", "vmax"]}]}"#,
                "a second analysis named `vmax`",
            ),
            (
                r#"{"groups": [{"presets": ["toy-*"], "analyses": [{"analysis": "vmax", "name": "log"}]}]}"#,
                "cannot name an output folder",
            ),
            (
                r#"{"groups": [{"presets": ["toy-n39-3-rubber", "toy-*"]}]}"#,
                "run `toy-n39-3-rubber` twice",
            ),
            (
                r#"{"groups": [{"configs": ["my chain.json"]}]}"#,
                "a config path may hold only",
            ),
            (
                r#"{"groups": [{"configs": ["absent.json"]}]}"#,
                "absent.json: cannot read",
            ),
            (
                r#"{"groups": [{"presets": ["toy-*"], "overrides": {"sample_every_us": 1e9}}]}"#,
                "longer than the run",
            ),
            (
                r#"{"groups": [{"presets": ["toy-*"], "trajectory": "tee"}]}"#,
                "expected \"keep\" or \"pipe\"",
            ),
            ("{", "not JSON"),
        ];
        for (text, want) in cases {
            let e = sweep(text).expect_err(text).to_string();
            assert!(e.starts_with("s.json"), "{text}: {e}");
            assert!(e.contains(want), "{text}: want `{want}` in `{e}`");
            assert!(!e.contains('\n'), "one line: {e}");
        }
    }

    #[test]
    fn calibration_runs_are_short_and_like_the_run() {
        let s = sweep(
            r#"{"groups": [{"presets": ["steel-n38-dw-19"], "overrides": {"dt_us": 1e-5},
                "members": 32, "seeds": 1}]}"#,
        )
        .unwrap();
        let r = &s.runs[0];
        assert_eq!(r.shape.steps, 100_000_000_000);
        assert_eq!(r.shape.steps_per_sample, 1_000_000);
        assert_eq!(
            r.calibration_key(),
            CalibrationKey {
                grains: 38,
                members: 32,
                steps_per_sample: 4096
            }
        );
        let (args, gs) = r.calibration_args(1e8, true);
        // 1e8 / (38 * 32) = 82 237 steps, 20 samples of 4096 steps
        assert_eq!(gs, 20 * 4096 * 38 * 32);
        assert_eq!(
            args.join(" "),
            format!(
                "run preset:steel-n38-dw-19 --dt-us 1e-5 --sample-every-us {} --t-end-us {} --members 32 --seed 1",
                number(4096.0 * 1e-5),
                number(20.0 * 4096.0 * 1e-5)
            )
        );
        let (args, gs) = r.calibration_args(1e8, false);
        assert!(!args.contains(&"--members".to_owned()));
        assert_eq!(gs, (2_631_579 / 4096) * 4096 * 38);
        // the calibration run itself is a valid run of that many steps
        let c = &sweep(&format!(
            r#"{{"groups": [{{"presets": ["steel-n38-dw-19"], "overrides": {{"dt_us": 1e-5,
                "sample_every_us": {}, "t_end_us": {}}}}}]}}"#,
            args[5], args[7]
        ))
        .unwrap()
        .runs[0];
        assert_eq!(c.grain_steps(), gs);
    }

    #[test]
    fn estimates_add_up() {
        let s = sweep(
            r#"{"groups": [{"presets": ["steel-n38-dw-19", "sweep-steel-n010"],
                "overrides": {"t_end_us": 1000}, "analyses": ["vmax", "ke-density"]}]}"#,
        )
        .unwrap();
        let est = estimate(&s, "d", &|_| 2.0);
        let t = totals(&est);
        assert_eq!(t.runs, 2);
        assert_eq!(
            t.grain_steps,
            s.runs[0].grain_steps() + s.runs[1].grain_steps()
        );
        assert!((t.seconds - t.grain_steps as f64 * 2e-9).abs() < 1e-12);
        assert_eq!(t.steps_submitted, 6, "2 trajectories, 4 tables");
        assert_eq!((t.trajectory_files, t.table_files), (2, 4));
        let r = &s.runs[0];
        let ke = &est[0].outputs[2];
        assert_eq!(ke.rows, r.shape.samples * 38);
        assert_eq!(ke.bytes_per_row, 28);
        let text = report(
            &s,
            "d",
            &est,
            &[(
                "all".into(),
                Speed {
                    ns_per_grain_step: 2.0,
                    how: "given".into(),
                },
            )],
            &ReportOptions {
                kernel: "exact".into(),
                cores: Some(4),
                ..Default::default()
            },
        );
        assert!(text.contains("steel-n38-dw-19_t1000"), "{text}");
        assert!(text.contains("submitted: 1 job"), "{text}");
        assert!(text.contains("on 4 CPUs"), "{text}");
        let j = report_json(&s, "d", &est, &[], "exact", None);
        assert_eq!(j["totals"]["job_steps"], 6);
        assert_eq!(j["runs"][1]["grains"], 10);
    }

    #[test]
    fn units() {
        assert_eq!(bytes(999), "999 B");
        assert_eq!(bytes(12_345_678), "12.3 MB");
        assert_eq!(bytes(3_400_000_000_000), "3.4 TB");
        assert_eq!(duration(30.0), "30 s");
        assert_eq!(duration(3600.0 * 30.0), "30 h");
        assert_eq!(duration(86400.0 * 10.0), "10 days");
        assert_eq!(bucket(339), 256);
        assert_eq!(bucket(1_000_000), 4096);
        assert_eq!(bucket(0), 1);
        assert_eq!(amount(2063.7), "2060");
        assert_eq!(amount(0.000521), "0.000521");
        assert_eq!(amount(12.345), "12.3");
    }
}
