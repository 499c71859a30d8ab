//! Sweeps: many runs described once, expanded into runs with stable names,
//! split into member shards where a run would outlast a step's time limit,
//! costed (steps, grain-steps, core-hours, disk: [`crate::cost`]) and
//! written as a makefile fragment that makes every run and analysis
//! (`chain-sim plan`, `make sweep`, `make plan`; the format is in
//! `pipelines/sweeps/README.md`).
//!
//! * [`parse`], [`load`]: reading the description and expanding it into
//!   runs ([`Sweep`], [`RunSpec`]);
//! * [`parts`]: runs into member shards under a time limit per step
//!   ([`Part`], [`Sizing`]);
//! * [`makefile()`]: the make rules of every part;
//! * [`estimate()`], [`totals`]: each part's cost at a speed ([`Speed`]:
//!   documented, given or [`calibrate`]d here), the totals;
//!   [`report()`], [`report_json`]: the plan as text or JSON.
//!
//! Each step has a private module of its own (`sweep`, `split`,
//! `makefile`, `estimate`, `report`); the items are here.
//!
//! A sweep is JSON: `{"about": "…", "max_step_hours": 24, "groups":
//! [GROUP, …]}`. Each group is systems × overrides × members × seeds, and
//! every run of it feeds the same analyses:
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
//!   are `t_end_us`, `sample_every_us` and `dt_us` (a number or `"auto"`),
//!   and any JSON pointer into the run description (`"/walls/left/d_w":
//!   [1, 19]`, run as `chain-sim run … --set POINTER=VALUE`,
//!   [`crate::pointer`]), after the named keys in the file's order; with
//!   `"combine": "zip"` a grid's lists are paired instead (a single value
//!   goes with every pair). Every point is resolved through the run's own
//!   parse and checks before anything is written.
//!   With `steel_clock`, `t_end_us` and `sample_every_us` are on the steel
//!   clock and are multiplied by each system's clock factor
//!   (ρD/ρD_steel)^{2/5} exactly, as doubles, the run length chosen for
//!   exactly the steel run's samples ([`crate::on_steel_clock`], as `chain-sim
//!   run --steel-clock` and the figure pipelines do).
//! * `members` (1 … 4096, an ensemble's limit) runs each system as
//!   an ensemble of K members, `chain-sim run … --members K [--seed S]`
//!   (a config's own `ensemble` counts as well).
//! * `trajectory`: `"keep"` writes each run's trajectory and every analysis
//!   reads it; `"pipe"` keeps none: one analysis reads the run through an
//!   unlinked temporary file in TMPDIR (`pipelines/lib/through-file.sh`;
//!   an energy series for a `fluctuation`, [`Part::writes_energy_series`]),
//!   gone when the stage ends, and the plan prices the largest such file
//!   ([`Part::temporary_bytes`]); several (each at most once) run in the
//!   simulator's process, one stage writing every table and no trajectory
//!   at all (`chain-sim run --analyze`, [`Part::analyzes_in_process`]).
//!   Default: pipe when the group has exactly one analysis, keep
//!   otherwise.
//! * `max_step_hours`: the longest a step may run (the cluster's time
//!   limit): an ensemble estimated longer is split into shards of members
//!   (`--only-members A-B`), each its own make target and job step.
//!
//! A run's name is its system (the preset, or the config file's stem) and
//! each value it was given: `steel-n38-dw-19_t50000_dt1e-5_m32_seed1`, a
//! pointer's as its last key and value (`…_d_w19_count40`); a
//! shard's adds its members, `…_seed1_members0-7`. Its files are
//! `DIR/trajectories/NAME.parquet` and `DIR/ANALYSIS/NAME.parquet`.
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

use crate::cost::{self, Cost, EngineId};
use crate::engine::kernel::KernelRequest;

mod estimate;
mod file;
mod json;
mod makefile;
mod report;
mod split;
mod sweep;
#[cfg(test)]
mod tests;

pub use estimate::{
    CalibrationKey, PartEstimate, Speed, Totals, calibrate, estimate, machine, totals,
};
pub use makefile::makefile;
pub use report::{ReportOptions, report, report_json};
pub use split::{Sizing, parts};
pub use sweep::{default_dir, load, parse, single};

/// The most runs one sweep may expand to.
pub(crate) const MAX_RUNS: usize = 1_000_000;
/// Folders of a sweep's output that an analysis may not be named.
const RESERVED: [&str; 2] = ["trajectories", "log"];

/// The time step a run is given.
#[derive(Debug, Clone, PartialEq)]
pub enum TimeStep {
    /// `--dt-us auto`.
    Auto,
    /// `--dt-us` this many µs.
    Us(f64),
}

/// One field of a run's description set through its JSON pointer
/// (`chain-sim run … --set POINTER=VALUE`, [`crate::pointer`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Setting {
    /// `/walls/left/d_w`.
    pub pointer: String,
    /// The value as the command line gives it (`19`, `rubber-hard`).
    pub value: String,
    /// Its part of the run's name: `d_w19`.
    pub name: String,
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
    /// N, grains per member.
    pub grains: u64,
    /// Time steps of the run ([`crate::Plan::steps`]).
    pub steps: u64,
    /// Samples in its trajectory.
    pub samples: u64,
    /// Steps between two samples.
    pub steps_per_sample: u64,
    /// The time step, µs.
    pub dt_us: f64,
    /// The sample interval, µs.
    pub sample_every_us: f64,
    /// The time of the last sample, µs: where the run ends.
    pub t_last_us: f64,
    /// Its ensemble's K (1 without an ensemble).
    pub members: u64,
    /// Whether it is an ensemble (its trajectory has the `member` column).
    pub ensemble: bool,
    /// Whether only the general engine integrates it (power laws, damping,
    /// drives; static loads and gravity run on the Hertz engines).
    pub general: bool,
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
    /// scaled): `--t-end-us`, µs.
    pub t_end_us: Option<f64>,
    /// `--sample-every-us`, µs.
    pub sample_every_us: Option<f64>,
    /// `--dt-us`.
    pub dt_us: Option<TimeStep>,
    /// Fields set through their pointers, in the group's order.
    pub set: Vec<Setting>,
    /// `--members K`.
    pub members: Option<u64>,
    /// `--seed S`.
    pub seed: Option<u64>,
    /// The analyses its trajectory feeds.
    pub analyses: Vec<AnalysisSpec>,
    /// Whether the trajectory is written (else read by the one analysis
    /// through a temporary file, or by several in the simulator's process).
    pub keep: bool,
    /// What it integrates, from its resolved config.
    pub shape: Shape,
}

/// One file a part makes.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputFile {
    /// `DIR/trajectories/RUN.parquet` or `DIR/ANALYSIS/RUN.parquet`.
    pub path: String,
    /// `trajectory`, or the analysis.
    pub kind: String,
    /// Rows (an estimate for some analyses; see `analysis_rows`).
    pub rows: u64,
    /// Bytes per row, uncompressed: the widths of the schema's columns.
    pub bytes_per_row: u64,
    /// The estimate on disk: a trajectory's from [`crate::cost`] (measured
    /// Parquet bytes per row), a table's its uncompressed size.
    pub disk_bytes: u64,
}

impl OutputFile {
    /// rows × bytes per row, uncompressed.
    pub fn bytes(&self) -> u64 {
        self.rows.saturating_mul(self.bytes_per_row)
    }
}

/// A sweep, expanded.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// Where it came from (a path, `-`, or `preset:NAME` for one run).
    pub source: String,
    /// The sweep's `about`, if it has one.
    pub about: Option<String>,
    /// Groups in the sweep.
    pub groups: usize,
    /// The sweep's `max_step_hours`, if it has one.
    pub max_step_hours: Option<f64>,
    /// Every run, in the groups' order.
    pub runs: Vec<RunSpec>,
}

impl RunSpec {
    /// K, the members of the run (1 without an ensemble).
    pub(crate) fn member_count(&self) -> u64 {
        self.shape.members
    }

    /// steps × grains × members.
    pub fn grain_steps(&self) -> u64 {
        self.whole().grain_steps()
    }

    /// The run as one part, unsplit.
    pub fn whole(&self) -> Part<'_> {
        Part {
            run: self,
            shard: None,
        }
    }

    /// The arguments of `chain-sim` for this run, without the kernel, the
    /// shard and the output: `run CONFIG [--t-end-us T] [--sample-every-us
    /// S] [--dt-us D] [--set POINTER=VALUE …] [--members K [--seed S]]`.
    pub(crate) fn sim_args(&self) -> Vec<String> {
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
        for s in &self.set {
            a.extend(["--set".into(), format!("{}={}", s.pointer, s.value)]);
        }
        if let Some(k) = self.members {
            a.extend(["--members".into(), k.to_string()]);
            if let Some(s) = self.seed {
                a.extend(["--seed".into(), s.to_string()]);
            }
        }
        a
    }

    /// The files of the whole run under `dir` (see [`Part::outputs`]).
    pub fn outputs(&self, dir: &str) -> Vec<OutputFile> {
        self.whole().outputs(dir)
    }
}

/// What one chain of make targets runs: a whole run, or one shard of its
/// members (`--only-members A-B`, bit-identical to those members' rows of
/// the whole run).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Part<'a> {
    /// The run it is (a part) of.
    pub run: &'a RunSpec,
    /// The shard's members, first and last (0-based), when the run is split.
    pub shard: Option<(u64, u64)>,
}

impl Part<'_> {
    /// The run's name, and the shard's members: `RUN_members8-15`.
    pub fn id(&self) -> String {
        match self.shard {
            None => self.run.id.clone(),
            Some((a, b)) => format!("{}_members{a}-{b}", self.run.id),
        }
    }

    /// Members this part integrates.
    pub fn members(&self) -> u64 {
        match self.shard {
            None => self.run.member_count(),
            Some((a, b)) => b - a + 1,
        }
    }

    /// steps × grains × members of the part.
    pub fn grain_steps(&self) -> u64 {
        self.cost(false).grain_steps
    }

    /// The engine that runs it.
    pub fn engine(&self, exact: bool) -> EngineId {
        if self.run.shape.general {
            return EngineId {
                kind: crate::engine::EngineKind::General,
                kernel: crate::engine::kernel::Kernel::Exact,
            };
        }
        EngineId::for_members(
            self.members(),
            KernelRequest::from_exact(exact).documented(),
        )
    }

    /// What it costs at the documented speed of its engine on the kernel.
    pub fn cost(&self, exact: bool) -> Cost {
        let s = &self.run.shape;
        Cost::of_run(
            s.grains,
            self.members(),
            s.samples,
            s.steps,
            self.engine(exact),
            s.ensemble,
        )
    }

    /// The arguments of `chain-sim` for this part, without the kernel and
    /// the output: the run's, `--only-members A-B` for a shard, and
    /// `--allow-large` past the sizes `chain-sim run` refuses without it
    /// (the plan has said what it costs).
    pub fn sim_args(&self) -> Vec<String> {
        let mut a = self.run.sim_args();
        if let Some((first, last)) = self.shard {
            a.extend(["--only-members".into(), format!("{first}-{last}")]);
        }
        if self.cost(false).is_large() {
            a.push("--allow-large".into());
        }
        a
    }

    /// Its trajectory's file under `dir`: `DIR/trajectories/ID.parquet`.
    pub(crate) fn trajectory_path(&self, dir: &str) -> String {
        format!("{dir}/trajectories/{}.parquet", self.id())
    }

    /// Analysis `a`'s table under `dir`: `DIR/NAME/ID.parquet`.
    pub(crate) fn analysis_path(&self, dir: &str, a: &AnalysisSpec) -> String {
        format!("{dir}/{}/{}.parquet", a.name, self.id())
    }

    /// Whether this part, its trajectory not kept, runs its several
    /// analyses in the simulator's process (`chain-sim run --analyze`),
    /// writing no trajectory at all; one analysis alone reads the run
    /// through a temporary file instead.
    pub fn analyzes_in_process(&self) -> bool {
        !self.run.keep && self.run.analyses.len() > 1
    }

    /// Whether this part, its trajectory not kept, writes its run as an
    /// energy series (`--energies-only`) for its one analysis: a
    /// `fluctuation` reads each member's K alone, unless only the general
    /// engine runs it (a damped or driven run has no series).
    pub fn writes_energy_series(&self) -> bool {
        !self.run.keep
            && matches!(&self.run.analyses[..], [a] if a.analysis == "fluctuation")
            && !self.run.shape.general
    }

    /// The bytes of the unlinked temporary file this part's run goes into
    /// while it runs, its trajectory not kept and read by its one analysis
    /// (`pipelines/lib/through-file.sh` in TMPDIR; its energy series where
    /// [`Self::writes_energy_series`]); 0 for a kept trajectory, which is
    /// counted among the outputs, and for analyses in the simulator's
    /// process ([`Self::analyzes_in_process`]), which write none.
    pub fn temporary_bytes(&self) -> u64 {
        if self.run.keep || self.analyzes_in_process() {
            return 0;
        }
        let c = self.cost(false);
        if self.writes_energy_series() {
            c.energies_only().bytes
        } else {
            c.bytes
        }
    }

    /// The files this part makes under `dir`: its trajectory if kept, then
    /// one table per analysis (of its members).
    pub fn outputs(&self, dir: &str) -> Vec<OutputFile> {
        let mut out = Vec::new();
        if self.run.keep {
            let c = self.cost(false);
            out.push(OutputFile {
                path: self.trajectory_path(dir),
                kind: "trajectory".into(),
                rows: c.rows,
                bytes_per_row: c.bytes_per_row,
                disk_bytes: c.bytes,
            });
        }
        for a in &self.run.analyses {
            let rows = analysis_rows(a, &self.run.shape, self.members());
            let bytes_per_row = table_spec(&a.analysis)
                .map(|s| cost::schema_bytes(&s.schema()))
                .unwrap_or(0);
            out.push(OutputFile {
                path: self.analysis_path(dir, a),
                kind: a.analysis.clone(),
                rows,
                bytes_per_row,
                disk_bytes: rows.saturating_mul(bytes_per_row),
            });
        }
        out
    }
}

/// The contract of the analysis table called `name`.
pub(crate) fn table_spec(name: &str) -> Option<&'static chain_io::TableSpec> {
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

/// Rows of an analysis table of `members` members: per member a row per
/// sample (`energy`, `vmax`, `contacts`, `impulse`), per sample and grain
/// (`ke-density`), per window of `--tau-us` (default 100 µs:
/// `fluctuation`), per sample of the `--from-us`/`--to-us` range
/// (`spectrum`, at most: components cut below the frequency floor are not
/// written); `velocities` pools the members into its `--bins` (default 61)
/// unless `--per-member`; `lyapunov` has a row per sample of each member
/// but member 0, the one the others' distances are measured from.
pub(crate) fn analysis_rows(a: &AnalysisSpec, shape: &Shape, members: u64) -> u64 {
    let per_member = match a.analysis.as_str() {
        "lyapunov" => return shape.samples.saturating_mul(members.saturating_sub(1)),
        "ke-density" => shape.samples.saturating_mul(shape.grains),
        "fluctuation" => {
            let tau = arg_value(&a.args, "--tau-us").unwrap_or(100.0);
            if tau > 0.0 {
                (shape.t_last_us / tau).floor() as u64
            } else {
                0
            }
        }
        "velocities" if !a.args.iter().any(|x| x == "--per-member") => {
            return arg_value(&a.args, "--bins").unwrap_or(61.0) as u64;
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
    };
    per_member.saturating_mul(members)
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
