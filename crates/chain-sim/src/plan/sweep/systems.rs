//! What a group names besides its values: its systems (presets by
//! pattern, config files) and the analyses every run of it feeds.

use crate::error::SimError;
use crate::plan::file::{self, AnalysisFile, GroupFile, OneOrMany};
use crate::plan::json::{Ctx, glob};
use crate::plan::{AnalysisSpec, RESERVED, safe};
use crate::presets;

/// A system of a group: its name in run names, the CONFIG, the file.
pub(super) struct System {
    pub(super) name: String,
    pub(super) config: String,
    pub(super) file: Option<String>,
}

/// A list's `i`th item's name: `KEY[i]`, or `KEY` for a single value.
pub(super) fn item<T>(list: &OneOrMany<T>, f: &str, i: usize) -> String {
    if list.many {
        format!("{f}[{i}]")
    } else {
        f.to_owned()
    }
}

pub(super) fn systems(g: &GroupFile, ctx: &Ctx, field: &str) -> Result<Vec<System>, SimError> {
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

pub(super) fn analyses(
    g: &GroupFile,
    ctx: &Ctx,
    field: &str,
) -> Result<Vec<AnalysisSpec>, SimError> {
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
