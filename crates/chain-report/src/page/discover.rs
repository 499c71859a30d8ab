//! Finding what the page shows: the figures (`STEM.json` sidecars written
//! by chain-report, with `STEM.png` beside them) and the fit results
//! (chain-fit JSON, read through chain-fit's library).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use chain_fit::FitResult;
use serde::Deserialize;
use serde_json::Value;

use crate::error::{Error, Result};
use crate::figure::{Provenance, TOOL, with_ext};
use crate::page::publish;
use crate::source::{MAX_JSON_BYTES, regular_file};

/// A figure found under `--figures`, its images read and checked
/// ([`crate::page::publish`]).
#[derive(Debug, Clone)]
pub struct FoundFigure {
    /// The name on the page (`fig1`; `fig5-fig1` when two folders hold a `fig1`).
    pub stem: String,
    /// The PNG image (STEM.png, beside the sidecar).
    pub png: PathBuf,
    /// The SVG image, where the sidecar lists one and it was read.
    pub svg: Option<PathBuf>,
    /// The bytes of `png` and `svg` as read, hashed and checked: what the
    /// page publishes.
    pub png_bytes: Vec<u8>,
    /// The bytes of `svg`, where there is one.
    pub svg_bytes: Option<Vec<u8>>,
    /// The sidecar: title, caption, kind, inputs, images.
    pub sidecar: Provenance,
}

/// A fit result found under `--fits`.
#[derive(Debug, Clone)]
pub struct FoundFit {
    /// The result file.
    pub path: PathBuf,
    /// The result, read.
    pub result: FitResult,
}

/// The deepest folder searched below `--figures` or `--fits`: far below
/// any the pipelines write, and a bound on a walk whatever the links.
pub const MAX_DEPTH: usize = 32;

/// All files under `dir` (sorted), depth-first; unreadable folders are an
/// error. A folder reached again (through a symbolic link to itself or to
/// a folder above it, or two links to one folder) is walked once: folders
/// are known by their canonical path, every link resolved. Deeper than
/// [`MAX_DEPTH`] is an error.
fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> Result<()> {
    let mut seen = std::collections::HashSet::new();
    walk_in(dir, 0, &mut seen, out)
}

fn walk_in(
    dir: &Path,
    depth: usize,
    seen: &mut std::collections::HashSet<PathBuf>,
    out: &mut Vec<PathBuf>,
) -> Result<()> {
    if depth > MAX_DEPTH {
        return Err(Error::input(
            dir,
            format!("more than {MAX_DEPTH} folders deep: not searched further"),
        ));
    }
    if !seen.insert(dir.canonicalize().map_err(|e| Error::file(dir, e))?) {
        return Ok(());
    }
    let rd = std::fs::read_dir(dir).map_err(|e| Error::file(dir, e))?;
    let mut entries: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            walk_in(&p, depth + 1, seen, out)?;
        } else if p.is_file() {
            // Pipes, sockets and devices are skipped: reading one could block.
            out.push(p);
        }
    }
    Ok(())
}

/// What tells the toolkit's JSON documents apart: a sidecar's `tool`, a
/// fit result's `schema` (any other keys are the document's own).
#[derive(Deserialize)]
struct Kind {
    tool: Option<String>,
    schema: Option<String>,
}

impl Kind {
    fn of(doc: &Value) -> Kind {
        Kind::deserialize(doc).unwrap_or(Kind {
            tool: None,
            schema: None,
        })
    }
}

/// The JSON documents under `dir` (files that do not parse, or are larger
/// than any the toolkit writes, are skipped: they are not ours).
fn json_documents(dir: &Path) -> Result<Vec<(PathBuf, Value)>> {
    let mut files = Vec::new();
    walk(dir, &mut files)?;
    Ok(files
        .into_iter()
        .filter(|f| f.extension().and_then(|e| e.to_str()) == Some("json"))
        .filter(|f| std::fs::metadata(f).is_ok_and(|m| m.len() <= MAX_JSON_BYTES))
        .filter_map(|f| {
            let doc = serde_json::from_str::<Value>(&std::fs::read_to_string(&f).ok()?).ok()?;
            Some((f, doc))
        })
        .collect())
}

/// Sort key that orders fig2 before fig10.
pub fn natural_key(s: &str) -> Vec<(u64, String)> {
    let mut out = Vec::new();
    let mut num = String::new();
    let mut txt = String::new();
    for c in s.chars() {
        if c.is_ascii_digit() {
            if !txt.is_empty() {
                out.push((u64::MAX, std::mem::take(&mut txt)));
            }
            num.push(c);
        } else {
            if !num.is_empty() {
                out.push((num.parse().unwrap_or(u64::MAX - 1), String::new()));
                num.clear();
            }
            txt.push(c);
        }
    }
    if !num.is_empty() {
        out.push((num.parse().unwrap_or(u64::MAX - 1), String::new()));
    }
    if !txt.is_empty() {
        out.push((u64::MAX, txt));
    }
    out
}

/// Figures under `dir` (not under `skip`, the page's own folder), in
/// natural order.
pub fn find_figures(dir: &Path, skip: Option<&Path>) -> Result<Vec<FoundFigure>> {
    let mut out = Vec::new();
    for (f, doc) in json_documents(dir)? {
        if skip.is_some_and(|s| f.starts_with(s)) || Kind::of(&doc).tool.as_deref() != Some(TOOL) {
            continue;
        }
        let sidecar = sidecar_of(&f, doc)?;
        let stem_path = f.with_extension("");
        let stem = stem_path
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let png = with_ext(&stem_path, "png");
        let svg = with_ext(&stem_path, "svg");
        let (mut png_bytes, mut svg_bytes) = (None, None);
        for crate::figure::ImageRecord {
            file: name,
            sha256: sha,
        } in sidecar.images.clone()
        {
            let (path, slot) = if name == format!("{stem}.png") {
                (&png, &mut png_bytes)
            } else if name == format!("{stem}.svg") {
                (&svg, &mut svg_bytes)
            } else {
                return Err(Error::input(
                    &f,
                    format!(
                        "images: `{}` is not {stem}.png or {stem}.svg, the images of this figure",
                        chain_io::clip(&name)
                    ),
                ));
            };
            *slot = Some(checked_image(path, &sha)?);
        }
        let png_bytes = png_bytes
            .ok_or_else(|| Error::input(&f, format!("images: {stem}.png is not listed")))?;
        out.push(FoundFigure {
            stem,
            png,
            svg: svg_bytes.is_some().then_some(svg),
            png_bytes,
            svg_bytes,
            sidecar,
        });
    }
    out.sort_by_key(|f| natural_key(&f.stem));
    // Same stem in two folders: prefix the folder name to keep both.
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    for f in &out {
        *seen.entry(f.stem.clone()).or_default() += 1;
    }
    for f in &mut out {
        if seen[&f.stem] > 1 {
            let parent = f
                .png
                .parent()
                .and_then(|p| p.file_name())
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            f.stem = format!("{parent}-{}", f.stem);
        }
        // The copies beside the page are STEM.png and STEM.svg.
        publish::file_name(&format!("{}.png", f.stem)).map_err(|e| {
            Error::input(
                with_ext(&f.png.with_extension(""), "json"),
                format!("figure name: {e}"),
            )
        })?;
    }
    Ok(out)
}

/// A chain-report sidecar read as the [`Provenance`] it was written from,
/// with the images it lists (`images: [{"file": NAME, "sha256": HEX}]`).
fn sidecar_of(path: &Path, doc: Value) -> Result<Provenance> {
    let older = "expected `images`: the list of the figure's files and their sha256 \
                 (written by an older chain-report? draw the figure again)";
    let sidecar = Provenance::deserialize(doc).map_err(|e| {
        let e = e.to_string();
        if e.contains("images") {
            Error::input(path, older)
        } else {
            Error::input(
                path,
                format!("not a chain-report sidecar: {}", chain_io::clip(&e)),
            )
        }
    })?;
    if sidecar.images.is_empty() {
        return Err(Error::input(path, older));
    }
    Ok(sidecar)
}

/// An image's bytes, if they hash to what its sidecar records and hold
/// what chain-report writes (a PNG; an SVG of its elements only).
fn checked_image(path: &Path, sha: &str) -> Result<Vec<u8>> {
    regular_file(path, None)?;
    let bytes = std::fs::read(path).map_err(|e| Error::file(path, e))?;
    if crate::sha256::sha256_hex(&bytes) != sha {
        return Err(Error::input(
            path,
            "its sha256 differs from the one its sidecar records \
             (changed after chain-report wrote it, or left from another run): not published",
        ));
    }
    let checked = if path.extension().is_some_and(|e| e == "svg") {
        std::str::from_utf8(&bytes)
            .map_err(|_| "not UTF-8 text".to_owned())
            .and_then(publish::check_svg)
    } else {
        publish::check_png(&bytes)
    };
    checked.map_err(|e| Error::input(path, format!("{e}: not published")))?;
    Ok(bytes)
}

/// Fit results under `dir`: every JSON whose `schema` is `chain-fit/…`,
/// read as a [`FitResult`] (one that does not read is an error, so a
/// change of chain-fit's schema fails the page instead of dropping rows).
pub fn find_fits(dir: &Path) -> Result<Vec<FoundFit>> {
    let mut out = Vec::new();
    for (path, doc) in json_documents(dir)? {
        let is_fit = Kind::of(&doc)
            .schema
            .is_some_and(|s| s.starts_with("chain-fit/"));
        if is_fit {
            let result = FitResult::read(&path)?;
            out.push(FoundFit { path, result });
        }
    }
    Ok(out)
}

/// Fails unless every stem of `expect` was found.
pub fn check_expected(figures: &[FoundFigure], expect: &[String], dir: &Path) -> Result<()> {
    for want in expect {
        if !figures.iter().any(|f| &f.stem == want) {
            // The names found, up to about 200 characters.
            let mut found = String::new();
            for (i, f) in figures.iter().enumerate() {
                if found.len() > 200 {
                    found.push_str(&format!(", … ({} more)", figures.len() - i));
                    break;
                }
                if i > 0 {
                    found.push_str(", ");
                }
                found.push_str(&chain_io::clip(&f.stem));
            }
            return Err(Error::input(
                dir,
                format!(
                    "expected figure `{}` not found (found: {found})",
                    chain_io::clip(want)
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn natural_order() {
        let mut v = vec!["fig10", "fig2", "fig1", "fig5b"];
        v.sort_by_key(|s| natural_key(s));
        assert_eq!(v, vec!["fig1", "fig2", "fig5b", "fig10"]);
    }
}
