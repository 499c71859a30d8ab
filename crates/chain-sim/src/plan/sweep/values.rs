//! A group's override values: each grid's keys and lists, their product
//! or zip, and the part of a run's name each combination gives.

use std::fmt::Write as _;

use crate::Overrides;
use crate::error::SimError;
use crate::plan::file;
use crate::plan::json::Ctx;
use crate::plan::{MAX_RUNS, Setting, TimeStep, number};

/// One combination of override values.
#[derive(Debug, Clone, Default, PartialEq)]
pub(super) struct Values {
    pub(super) t_end_us: Option<f64>,
    pub(super) sample_every_us: Option<f64>,
    pub(super) dt_us: Option<TimeStep>,
    pub(super) set: Vec<Setting>,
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
    pub(super) fn overrides(&self) -> Overrides {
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
    pub(super) fn name(&self) -> String {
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
pub(super) fn grid(g: &file::Grid, ctx: &Ctx, field: &str) -> Result<Vec<Values>, SimError> {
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
