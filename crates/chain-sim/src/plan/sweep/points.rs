//! Each point of a group resolved through the run description it names:
//! its shape and clock factor, its values on the steel clock, and its
//! errors in one line naming the pointer they come from.

use std::fmt::Write as _;

use super::Group;
use super::systems::System;
use super::values::Values;
use crate::chain::{Chain, Plan};
use crate::error::SimError;
use crate::load_config;
use crate::plan::Shape;
use crate::plan::json::Ctx;

/// The shape of a run (its config's own ensemble, if it has one) and, for
/// a homogeneous chain, its clock factor; the description's errors are
/// put in the sweep's (`source`).
pub(super) fn resolve(
    config: &str,
    values: &Values,
    source: &str,
) -> Result<(Shape, Option<f64>), SimError> {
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

/// The values a system runs at: on the steel clock both times scaled
/// exactly, with the steel run's number of samples (crate::steel_clock), or
/// one of them times the factor as a double; never through decimal text.
/// The factor is the point's own (a pointer may change the grains).
pub(super) fn clocked(
    sys: &System,
    given: &Values,
    g: &Group,
    ctx: &Ctx,
) -> Result<Values, SimError> {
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
pub(super) fn resolve_point(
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
