//! Reading a sweep description and expanding it into runs: systems ×
//! overrides × members × seeds per group, each resolved through the run
//! description it names (so a sweep's mistakes are found before any run).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde_json::{Map, Value};

use super::json::{Ctx, glob, object, one_or_many, positive_number, string, whole_number};
use super::{AnalysisSpec, MAX_RUNS, RESERVED, RunSpec, Shape, Sweep, TimeStep, number, safe};
use crate::chain::{Chain, Plan};
use crate::error::SimError;
use crate::{Overrides, load_config, presets};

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

/// The shape of a run (its config's own ensemble, if it has one) and, for
/// a homogeneous chain, its clock factor.
fn resolve(config: &str, values: &Values, source: &str) -> Result<(Shape, Option<f64>), SimError> {
    let overrides = Overrides {
        t_end_us: values.t_end_us,
        sample_every_us: values.sample_every_us,
        dt_us: values.dt_us.as_ref().map(|d| match d {
            TimeStep::Auto => "auto".to_owned(),
            TimeStep::Us(x) => number(*x),
        }),
        ..Default::default()
    };
    let in_sweep = |e: SimError| SimError::Config {
        path: source.to_owned(),
        field: String::new(),
        problem: e.to_string(),
    };
    let loaded = load_config(config, &overrides).map_err(in_sweep)?;
    let chain = Chain::from_config(&loaded.config, &loaded.source)?;
    let plan = Plan::from_config(&loaded.config, &chain, &loaded.source).map_err(in_sweep)?;
    let members = match &loaded.config.ensemble {
        Some(e) => Some(e.check(&loaded.source).map_err(in_sweep)?.0 as u64),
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
                .map(|m| whole_number(m, ctx, &f, 1, crate::ensemble::MAX_MEMBERS as u64).map(Some))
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
        for given in &combos {
            // On the steel clock: both times scaled exactly, with the steel
            // run's number of samples (crate::steel_clock), or one of them
            // times the factor as a double; never through decimal text.
            let (t_end_us, sample_every_us) = match (clock, given.t_end_us, given.sample_every_us) {
                (Some(_), Some(t), Some(e)) => {
                    let (t, e) = crate::steel_clock::on_steel_clock(
                        &sys.config,
                        &Overrides::default(),
                        t,
                        e,
                    )
                    .map_err(|err| ctx.err(format!("{field}.steel_clock"), err.to_string()))?;
                    (Some(t), Some(e))
                }
                (Some(f), t, e) => (t.map(|x| x * f), e.map(|x| x * f)),
                (None, t, e) => (t, e),
            };
            let values = Values {
                t_end_us,
                sample_every_us,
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
                        shape: Shape {
                            members: m.unwrap_or(shape.members),
                            ensemble: m.is_some() || shape.ensemble,
                            ..shape
                        },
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
    let top = object(&doc, &ctx, "", &["about", "max_step_hours", "groups"])?;
    let about = match top.get("about") {
        None => None,
        Some(v) => Some(string(v, &ctx, "about")?.to_owned()),
    };
    let max_step_hours = match top.get("max_step_hours") {
        None => None,
        Some(v) => Some(positive_number(v, &ctx, "max_step_hours")?),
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
        max_step_hours,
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
