//! Reading a sweep description and expanding it into runs: systems ×
//! overrides × members × seeds per group, each resolved through the run
//! description it names (so a sweep's mistakes are found before any run).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde_json::Value;

use super::file::{self, AnalysisFile, GroupFile, OneOrMany, Trajectory};
use super::json::{Ctx, glob};
use super::{
    AnalysisSpec, MAX_RUNS, RESERVED, RunSpec, Setting, Shape, Sweep, TimeStep, number, safe,
};
use crate::chain::{Chain, Plan};
use crate::error::SimError;
use crate::{Overrides, load_config, presets};

/// One combination of override values.
#[derive(Debug, Clone, Default, PartialEq)]
struct Values {
    t_end_us: Option<f64>,
    sample_every_us: Option<f64>,
    dt_us: Option<TimeStep>,
    set: Vec<Setting>,
}

/// One value of one key of a grid.
#[derive(Debug, Clone)]
enum Item {
    TEnd(f64),
    Every(f64),
    Dt(TimeStep),
    Set(Setting),
}

impl Values {
    fn with(mut self, item: &Item) -> Values {
        match item {
            Item::TEnd(t) => self.t_end_us = Some(*t),
            Item::Every(e) => self.sample_every_us = Some(*e),
            Item::Dt(d) => self.dt_us = Some(d.clone()),
            Item::Set(s) => self.set.push(s.clone()),
        }
        self
    }

    /// The overrides of `chain-sim run` these values are.
    fn overrides(&self) -> Overrides {
        Overrides {
            t_end_us: self.t_end_us,
            sample_every_us: self.sample_every_us,
            dt_us: self.dt_us.as_ref().map(|d| match d {
                TimeStep::Auto => "auto".to_owned(),
                TimeStep::Us(x) => number(*x),
            }),
            set: self
                .set
                .iter()
                .map(|s| (s.pointer.clone(), s.value.clone()))
                .collect(),
            ..Default::default()
        }
    }

    /// Their part of a run's name, in a fixed order: `_t50000_every10_dt1e-5`
    /// and then each pointer's, `_d_w19_count40`.
    fn name(&self) -> String {
        let mut id = String::new();
        if let Some(t) = self.t_end_us {
            write!(id, "_t{}", number(t)).unwrap();
        }
        if let Some(e) = self.sample_every_us {
            write!(id, "_every{}", number(e)).unwrap();
        }
        match &self.dt_us {
            Some(TimeStep::Auto) => id.push_str("_dtauto"),
            Some(TimeStep::Us(d)) => write!(id, "_dt{}", number(*d)).unwrap(),
            None => {}
        }
        for s in &self.set {
            write!(id, "_{}", s.name).unwrap();
        }
        id
    }
}

/// Every combination of one grid, the first list varying slowest, or its
/// lists zipped (`"combine": "zip"`).
fn grid(g: &file::Grid, ctx: &Ctx, field: &str) -> Result<Vec<Values>, SimError> {
    let axes = axes(g);
    if g.zip {
        return zipped(&axes, ctx, field);
    }
    // Counted before it is made: a few long lists would fill the memory.
    let points = axes.iter().fold(1usize, |n, a| n.saturating_mul(a.len()));
    if points > MAX_RUNS {
        return Err(ctx.err(
            field,
            format!("{points} combinations, more than {MAX_RUNS} runs: split the sweep"),
        ));
    }
    Ok(product(&axes))
}

fn product(axes: &[Vec<Item>]) -> Vec<Values> {
    let mut out = vec![Values::default()];
    for axis in axes {
        out = out
            .iter()
            .flat_map(|base| axis.iter().map(|i| base.clone().with(i)))
            .collect();
    }
    out
}

/// The lists zipped: the first values, the second, …; a single value goes
/// with every point.
fn zipped(axes: &[Vec<Item>], ctx: &Ctx, field: &str) -> Result<Vec<Values>, SimError> {
    let n = axes.iter().map(Vec::len).max().unwrap_or(1);
    if axes.iter().any(|a| a.len() != n && a.len() != 1) {
        let lengths: Vec<String> = axes.iter().map(|a| a.len().to_string()).collect();
        return Err(ctx.err(
            format!("{field}.combine"),
            format!(
                "\"zip\" pairs lists of one length (or single values); these have {}",
                lengths.join(", ")
            ),
        ));
    }
    Ok((0..n)
        .map(|i| {
            axes.iter()
                .fold(Values::default(), |v, a| v.with(&a[i.min(a.len() - 1)]))
        })
        .collect())
}

/// The lists of a grid: the named keys in their fixed order (`t_end_us`,
/// `sample_every_us`, `dt_us`), then the pointers in the file's.
fn axes(g: &file::Grid) -> Vec<Vec<Item>> {
    let mut out = Vec::new();
    if let Some(t) = &g.t_end_us {
        out.push(t.items.iter().map(|x| Item::TEnd(x.0)).collect());
    }
    if let Some(e) = &g.sample_every_us {
        out.push(e.items.iter().map(|x| Item::Every(x.0)).collect());
    }
    if let Some(d) = &g.dt_us {
        out.push(d.items.iter().map(|x| Item::Dt(x.0.clone())).collect());
    }
    let pointers: Vec<&str> = g.pointers.iter().map(|(p, _)| p.as_str()).collect();
    for ((p, values), slug) in g.pointers.iter().zip(slugs(&pointers)) {
        out.push(
            values
                .items
                .iter()
                .map(|v| {
                    Item::Set(Setting {
                        pointer: p.clone(),
                        value: v.value.clone(),
                        name: format!("{slug}{}", v.shown),
                    })
                })
                .collect(),
        );
    }
    out
}

/// Each pointer's part of a run's name: as few of its keys from the end,
/// joined by `-`, as tell it from the grid's other pointers and hold a
/// letter (`/grains/0/count` is `count`; `/walls/left/d_w` beside
/// `/walls/right/d_w` is `left-d_w`).
fn slugs(pointers: &[&str]) -> Vec<String> {
    let keys: Vec<Vec<&str>> = pointers
        .iter()
        .map(|p| p[1..].split('/').collect())
        .collect();
    let tail = |k: &[&str], n: usize| k[k.len().saturating_sub(n)..].join("-");
    keys.iter()
        .map(|k| {
            (1..=k.len())
                .map(|n| (n, tail(k, n)))
                .find(|(n, s)| {
                    s.chars().any(|c| c.is_ascii_alphabetic())
                        && keys.iter().filter(|o| tail(o, *n) == *s).count() == 1
                })
                .map_or_else(|| tail(k, k.len()), |(_, s)| s)
        })
        .collect()
}

/// A system of a group: its name in run names, the CONFIG, the file.
struct System {
    name: String,
    config: String,
    file: Option<String>,
}

/// A list's `i`th item's name: `KEY[i]`, or `KEY` for a single value.
fn item<T>(list: &OneOrMany<T>, f: &str, i: usize) -> String {
    if list.many {
        format!("{f}[{i}]")
    } else {
        f.to_owned()
    }
}

fn systems(g: &GroupFile, ctx: &Ctx, field: &str) -> Result<Vec<System>, SimError> {
    let mut out = Vec::new();
    if let Some(list) = &g.presets {
        let f = format!("{field}.presets");
        for (i, pattern) in list.items.iter().enumerate() {
            out.extend(presets_matching(pattern, ctx, &format!("{f}[{i}]"))?);
        }
    }
    if let Some(list) = &g.configs {
        let f = format!("{field}.configs");
        for (i, path) in list.items.iter().enumerate() {
            out.push(config_file(path, ctx, &format!("{f}[{i}]"))?);
        }
    }
    if out.is_empty() {
        return Err(ctx.err(field, "no systems: give `presets` or `configs`"));
    }
    Ok(out)
}

fn presets_matching(pattern: &str, ctx: &Ctx, fi: &str) -> Result<Vec<System>, SimError> {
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
    Ok(names
        .into_iter()
        .map(|n| System {
            name: n.to_owned(),
            config: format!("preset:{n}"),
            file: None,
        })
        .collect())
}

fn config_file(path: &str, ctx: &Ctx, fi: &str) -> Result<System, SimError> {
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
    Ok(System {
        name: stem,
        config: path.to_owned(),
        file: Some(path.to_owned()),
    })
}

fn analyses(g: &GroupFile, ctx: &Ctx, field: &str) -> Result<Vec<AnalysisSpec>, SimError> {
    let mut out: Vec<AnalysisSpec> = Vec::new();
    for (i, a) in g.analyses.iter().flatten().enumerate() {
        let fi = format!("{field}.analyses[{i}]");
        let spec = analysis(a, ctx, &fi)?;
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

/// One analysis of a group, checked: a known one, arguments make and the
/// shell take as they are, a name that can be a folder.
fn analysis(a: &AnalysisFile, ctx: &Ctx, fi: &str) -> Result<AnalysisSpec, SimError> {
    let spec = match a {
        AnalysisFile::Name(name) => AnalysisSpec {
            name: name.clone(),
            analysis: name.clone(),
            args: Vec::new(),
        },
        AnalysisFile::Spec(o) => AnalysisSpec {
            name: o.name.clone().unwrap_or_else(|| o.analysis.clone()),
            analysis: o.analysis.clone(),
            args: arguments(&o.args, ctx, &format!("{fi}.args"))?,
        },
    };
    let known: Vec<&str> = chain_io::tables::ALL.iter().map(|s| s.name).collect();
    if !known.contains(&spec.analysis.as_str()) {
        return Err(ctx.err(
            fi,
            format!(
                "unknown analysis `{}`; known: {}",
                chain_io::clip(&spec.analysis),
                known.join(", ")
            ),
        ));
    }
    if !safe(&spec.name, "") || spec.name.contains('/') || RESERVED.contains(&spec.name.as_str()) {
        return Err(ctx.err(
            fi,
            format!(
                "`{}` cannot name an output folder (letters, digits, ._-+; not {})",
                chain_io::clip(&spec.name),
                RESERVED.join(" or ")
            ),
        ));
    }
    Ok(spec)
}

fn arguments(args: &[file::Arg], ctx: &Ctx, fa: &str) -> Result<Vec<String>, SimError> {
    let mut out = Vec::new();
    for (j, file::Arg(s)) in args.iter().enumerate() {
        let fj = format!("{fa}[{j}]");
        if !safe(s, ":=,") {
            return Err(ctx.err(
                fj,
                format!(
                    "`{}`: an argument may hold only letters, digits and ._-/+:=,",
                    chain_io::clip(s)
                ),
            ));
        }
        if ["-o", "--output"].contains(&s.as_str()) || s.starts_with("--output=") {
            return Err(ctx.err(fj, "the output is the sweep's: leave out -o"));
        }
        out.push(s.clone());
    }
    Ok(out)
}

/// The shape of a run (its config's own ensemble, if it has one) and, for
/// a homogeneous chain, its clock factor; the description's errors are
/// put in the sweep's (`source`).
fn resolve(config: &str, values: &Values, source: &str) -> Result<(Shape, Option<f64>), SimError> {
    let in_sweep = |e: SimError| SimError::Config {
        path: source.to_owned(),
        field: String::new(),
        problem: e.to_string(),
    };
    resolve_with(config, values, &in_sweep)
}

/// [`resolve`], the errors of loading and planning passed through `wrap`.
fn resolve_with(
    config: &str,
    values: &Values,
    wrap: &dyn Fn(SimError) -> SimError,
) -> Result<(Shape, Option<f64>), SimError> {
    let loaded = load_config(config, &values.overrides()).map_err(wrap)?;
    let chain = Chain::from_config(&loaded.config, &loaded.source)?;
    let plan = Plan::from_config(&loaded.config, &chain, &loaded.source).map_err(wrap)?;
    let members = match &loaded.config.ensemble {
        Some(e) => Some(e.check(&loaded.source).map_err(wrap)?.0 as u64),
        None => None,
    };
    Ok((
        Shape {
            grains: chain.len() as u64,
            steps: plan.steps(),
            samples: plan.samples,
            steps_per_sample: plan.steps_per_sample,
            dt_us: plan.dt_us,
            sample_every_us: plan.sample_every_us,
            t_last_us: plan.t_last_us(),
            members: members.unwrap_or(1),
            ensemble: members.is_some(),
            general: {
                let needs = crate::engine::Needs::of(&chain.physics(), 1);
                needs.law != crate::engine::ContactLaw::Hertz || needs.beyond.is_some()
            },
        },
        chain.clock().map(|c| c.factor),
    ))
}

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
        keep: keep(g.trajectory, ctx, &field, analyses.len())?,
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

/// Whether the group's trajectories are kept (`trajectory`).
fn keep(t: Option<Trajectory>, ctx: &Ctx, field: &str, analyses: usize) -> Result<bool, SimError> {
    match t {
        None => Ok(analyses != 1),
        Some(Trajectory::Keep) => Ok(true),
        Some(Trajectory::Pipe) if analyses == 1 => Ok(false),
        Some(Trajectory::Pipe) => Err(ctx.err(
            format!("{field}.trajectory"),
            format!(
                "\"pipe\" streams a run into one analysis, and this group has {analyses}: keep it, or split the group"
            ),
        )),
    }
}

/// The values a system runs at: on the steel clock both times scaled
/// exactly, with the steel run's number of samples (crate::steel_clock), or
/// one of them times the factor as a double; never through decimal text.
/// The factor is the point's own (a pointer may change the grains).
fn clocked(sys: &System, given: &Values, g: &Group, ctx: &Ctx) -> Result<Values, SimError> {
    let fields = Values {
        set: given.set.clone(),
        ..Values::default()
    };
    let (_, f) = resolve_point(sys, &fields, given, g, ctx)?;
    let f = f.ok_or_else(|| {
        ctx.err(
            format!("{}.steel_clock", g.field),
            format!(
                "{} has no clock factor (its grains are not all of one material and radius)",
                sys.config
            ),
        )
    })?;
    let (t_end_us, sample_every_us) = match (given.t_end_us, given.sample_every_us) {
        (Some(t), Some(e)) => {
            let (t, e) = crate::steel_clock::on_steel_clock(&sys.config, &fields.overrides(), t, e)
                .map_err(|err| ctx.err(format!("{}.steel_clock", g.field), err.to_string()))?;
            (Some(t), Some(e))
        }
        (t, e) => (t.map(|x| x * f), e.map(|x| x * f)),
    };
    Ok(Values {
        t_end_us,
        sample_every_us,
        ..given.clone()
    })
}

/// [`resolve`] of one point of a group; with pointers, an error names the
/// pointer it comes from and the run, in one line.
fn resolve_point(
    sys: &System,
    values: &Values,
    given: &Values,
    g: &Group,
    ctx: &Ctx,
) -> Result<(Shape, Option<f64>), SimError> {
    if given.set.is_empty() {
        return resolve(&sys.config, values, ctx.source);
    }
    resolve_with(&sys.config, values, &|e| e).map_err(|e| point_error(e, sys, given, g, ctx))
}

/// A point's error as one line: the pointer it comes from (the one whose
/// field the error names, or the point's only one), its value, the run.
fn point_error(e: SimError, sys: &System, given: &Values, g: &Group, ctx: &Ctx) -> SimError {
    let (inner, problem) = match &e {
        SimError::Config { field, problem, .. } => (field.clone(), problem.clone()),
        other => (String::new(), other.to_string()),
    };
    // `a.b` is within `a` (and `a` holds `a.b`); `a.bc` is neither.
    let within = |x: &str, y: &str| {
        x.strip_prefix(y)
            .is_some_and(|rest| rest.is_empty() || rest.starts_with(['.', '[']))
    };
    let named = given
        .set
        .iter()
        .find(|s| {
            let d = dotted(&s.pointer);
            s.pointer == inner || within(&inner, &d) || (!inner.is_empty() && within(&d, &inner))
        })
        .or((given.set.len() == 1).then(|| &given.set[0]));
    let what = named.map_or(String::new(), |s| format!("{} = {} ", s.pointer, s.value));
    let at = if inner.is_empty() || inner.starts_with('/') {
        String::new()
    } else {
        format!("{inner}: ")
    };
    let field = format!("{}.overrides", g.field);
    let text = format!("{what}(run {}{}): {at}{problem}", sys.name, given.name());
    // One short line: the whole message at most LINE characters.
    let room = LINE.saturating_sub(ctx.source.chars().count() + field.chars().count() + 4);
    let mut text: String = text
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect();
    if text.chars().count() > room {
        text = text
            .chars()
            .take(room.saturating_sub(1))
            .collect::<String>()
            + "…";
    }
    ctx.err(field, text)
}

/// The longest error line a point gives, characters.
const LINE: usize = 200;

/// A pointer as a parse error names its field: `/grains/0/count` is
/// `grains[0].count`.
fn dotted(pointer: &str) -> String {
    let mut out = String::new();
    for t in pointer[1..].split('/') {
        if t.bytes().all(|b| b.is_ascii_digit()) {
            write!(out, "[{t}]").unwrap();
        } else {
            if !out.is_empty() {
                out.push('.');
            }
            out.push_str(t);
        }
    }
    out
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
