//! Reading a sweep description and expanding it into runs: systems ×
//! overrides × members × seeds per group, each resolved through the run
//! description it names (so a sweep's mistakes are found before any run).
//!
//! The group's parts: `values` (its override grids), `systems` (its
//! presets, configs and analyses), `points` (each point resolved).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde_json::Value;

use crate::error::SimError;
use crate::plan::file::{self, GroupFile, Trajectory};
use crate::plan::json::Ctx;
use crate::plan::{AnalysisSpec, MAX_RUNS, RunSpec, Shape, Sweep};

mod points;
mod systems;
mod values;

use points::{clocked, resolve, resolve_point};
use systems::{System, analyses, item, systems};
use values::{Values, grid};

/// What a group gives each of its runs.
struct Group {
    field: String,
    systems: Vec<System>,
    steel_clock: bool,
    combos: Vec<Values>,
    members: Vec<Option<u64>>,
    seeds: Vec<Option<u64>>,
    analyses: Vec<AnalysisSpec>,
    keep: bool,
}

fn read_group(g: &GroupFile, field: String, ctx: &Ctx) -> Result<Group, SimError> {
    let systems = systems(g, ctx, &field)?;
    let combos = combos(g, ctx, &field)?;
    let members: Vec<Option<u64>> = match &g.members {
        None => vec![None],
        Some(list) => list.items.iter().map(|m| Some(m.0)).collect(),
    };
    let seeds: Vec<Option<u64>> = match &g.seeds {
        None => vec![None],
        Some(_) if g.members.is_none() => {
            return Err(ctx.err(
                format!("{field}.seeds"),
                "seeds perturb the members of an ensemble: give `members` too",
            ));
        }
        Some(list) => list.items.iter().map(|s| Some(s.0)).collect(),
    };
    let analyses = analyses(g, ctx, &field)?;
    Ok(Group {
        keep: keep(g.trajectory, ctx, &field, &analyses)?,
        systems,
        steel_clock: g.steel_clock.0,
        combos,
        members,
        seeds,
        analyses,
        field,
    })
}

fn combos(g: &GroupFile, ctx: &Ctx, field: &str) -> Result<Vec<Values>, SimError> {
    let Some(list) = &g.overrides else {
        return Ok(vec![Values::default()]);
    };
    let f = format!("{field}.overrides");
    let mut all = Vec::new();
    for (i, one) in list.items.iter().enumerate() {
        all.extend(grid(one, ctx, &item(list, &f, i))?);
    }
    Ok(all)
}

/// Whether the group's trajectories are kept (`trajectory`). Not kept,
/// one analysis reads the run through a temporary file, and several run in
/// the simulator's process (`chain-sim run --analyze`, which takes each
/// analysis once).
fn keep(
    t: Option<Trajectory>,
    ctx: &Ctx,
    field: &str,
    analyses: &[AnalysisSpec],
) -> Result<bool, SimError> {
    match t {
        None => Ok(analyses.len() != 1),
        Some(Trajectory::Keep) => Ok(true),
        Some(Trajectory::Pipe) if analyses.is_empty() => Err(ctx.err(
            format!("{field}.trajectory"),
            "\"pipe\" hands a run to its analyses, and this group has 0: keep it, or name one",
        )),
        Some(Trajectory::Pipe) => {
            for (i, a) in analyses.iter().enumerate() {
                if analyses[..i].iter().any(|b| b.analysis == a.analysis) {
                    return Err(ctx.err(
                        format!("{field}.trajectory"),
                        format!(
                            "\"pipe\" runs a group's analyses in the simulator's process, each \
                             once, and this group runs {} twice: keep the trajectories, or split \
                             the group",
                            a.analysis
                        ),
                    ));
                }
            }
            Ok(false)
        }
    }
}

fn expand_group(
    g: &GroupFile,
    gi: usize,
    ctx: &Ctx,
    out: &mut Vec<RunSpec>,
) -> Result<(), SimError> {
    let g = read_group(g, format!("groups[{gi}]"), ctx)?;
    for sys in &g.systems {
        for given in &g.combos {
            let values = if g.steel_clock {
                clocked(sys, given, &g, ctx)?
            } else {
                given.clone()
            };
            let (shape, _) = resolve_point(sys, &values, given, &g, ctx)?;
            for &m in &g.members {
                for &s in &g.seeds {
                    if out.len() >= MAX_RUNS {
                        return Err(ctx.err(
                            "groups",
                            format!("more than {MAX_RUNS} runs: split the sweep"),
                        ));
                    }
                    out.push(run(sys, given, &values, shape, (m, s), gi, &g));
                }
            }
        }
    }
    Ok(())
}

/// One run of a group: its name is the system and the values as given
/// (before the steel clock), then members and seed.
fn run(
    sys: &System,
    given: &Values,
    values: &Values,
    shape: Shape,
    (m, s): (Option<u64>, Option<u64>),
    gi: usize,
    g: &Group,
) -> RunSpec {
    let mut id = format!("{}{}", sys.name, given.name());
    if let Some(m) = m {
        write!(id, "_m{m}").unwrap();
    }
    if let Some(s) = s {
        write!(id, "_seed{s}").unwrap();
    }
    RunSpec {
        id,
        group: gi + 1,
        config: sys.config.clone(),
        config_file: sys.file.clone(),
        t_end_us: values.t_end_us,
        sample_every_us: values.sample_every_us,
        dt_us: values.dt_us.clone(),
        set: values.set.clone(),
        members: m,
        seed: s,
        analyses: g.analyses.clone(),
        keep: g.keep,
        shape: Shape {
            members: m.unwrap_or(shape.members),
            ensemble: m.is_some() || shape.ensemble,
            ..shape
        },
    }
}

/// Expands a sweep description (`source` names it in errors).
pub fn parse(text: &str, source: &str) -> Result<Sweep, SimError> {
    let ctx = Ctx { source };
    // Syntax first, and an object: a typed parse alone would take serde's
    // sequence form of a struct.
    let doc: Value = serde_json::from_str(text).map_err(|e| {
        ctx.err(
            "",
            format!("not JSON: {e} (line {}, column {})", e.line(), e.column()),
        )
    })?;
    if !doc.is_object() {
        return Err(ctx.err(
            "",
            format!(
                "expected an object, got {}",
                chain_io::clip(&doc.to_string())
            ),
        ));
    }
    let sweep = file::read(text, &ctx)?;
    let groups = sweep
        .groups
        .ok_or_else(|| ctx.err("groups", "missing: a sweep is {\"groups\": [GROUP, ...]}"))?;
    if groups.is_empty() {
        return Err(ctx.err("groups", "expected a non-empty list of groups"));
    }
    let mut runs = Vec::new();
    for (gi, g) in groups.iter().enumerate() {
        expand_group(&g.0, gi, &ctx, &mut runs)?;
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
        about: sweep.about,
        groups: groups.len(),
        max_step_hours: sweep.max_step_hours.map(|h| h.0),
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
        max_step_hours: None,
        runs: vec![RunSpec {
            id: name,
            group: 1,
            config: config.to_owned(),
            config_file: file,
            t_end_us: None,
            sample_every_us: None,
            dt_us: None,
            set: Vec::new(),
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
