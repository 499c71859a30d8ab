//! The report page: one self-contained HTML file (inline CSS, no scripts,
//! nothing fetched) with the figures copied beside it, a table of the
//! paper's statements beside what the pipelines measured, and a table of
//! every fit result found.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::cli::PageArgs;
use crate::data::{Source, ValueSpec, fmt_num};
use crate::error::{Error, Result};
use crate::render::{TOOL, VERSION, with_ext, write_atomic, xml_comment_safe};

/// A figure found under `--figures`.
#[derive(Debug, Clone)]
pub struct FoundFigure {
    pub stem: String,
    pub png: PathBuf,
    pub svg: Option<PathBuf>,
    pub sidecar: Value,
}

/// All files under `dir` (sorted), depth-first; unreadable folders are an error.
fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> Result<()> {
    let rd = std::fs::read_dir(dir).map_err(|e| Error::file(dir, e))?;
    let mut entries: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            walk(&p, out)?;
        } else {
            out.push(p);
        }
    }
    Ok(())
}

/// Sort key that orders fig2 before fig10.
fn natural_key(s: &str) -> Vec<(u64, String)> {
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

/// Figures under `dir`: every `STEM.json` written by chain-report with its
/// `STEM.png` beside it.
pub fn find_figures(dir: &Path, skip: &Path) -> Result<Vec<FoundFigure>> {
    let mut files = Vec::new();
    walk(dir, &mut files)?;
    let mut out = Vec::new();
    for f in files {
        if f.extension().and_then(|e| e.to_str()) != Some("json") || f.starts_with(skip) {
            continue;
        }
        let Ok(text) = std::fs::read_to_string(&f) else {
            continue;
        };
        let Ok(doc) = serde_json::from_str::<Value>(&text) else {
            continue;
        };
        if doc.get("tool").and_then(Value::as_str) != Some(TOOL) {
            continue;
        }
        let stem_path = f.with_extension("");
        let png = with_ext(&stem_path, "png");
        if !png.is_file() {
            return Err(Error::input(
                &f,
                format!("figure record without its image {}", png.display()),
            ));
        }
        let svg = Some(with_ext(&stem_path, "svg")).filter(|p| p.is_file());
        let stem = stem_path
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        out.push(FoundFigure {
            stem,
            png,
            svg,
            sidecar: doc,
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
    }
    Ok(out)
}

/// Fit results (schema `chain-fit/…`) under `dir`.
pub fn find_fits(dir: &Path) -> Result<Vec<(PathBuf, Value)>> {
    let mut files = Vec::new();
    walk(dir, &mut files)?;
    let mut out = Vec::new();
    for f in files {
        if f.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let Ok(text) = std::fs::read_to_string(&f) else {
            continue;
        };
        let Ok(doc) = serde_json::from_str::<Value>(&text) else {
            continue;
        };
        if doc
            .get("schema")
            .and_then(Value::as_str)
            .is_some_and(|s| s.starts_with("chain-fit/"))
        {
            out.push((f, doc));
        }
    }
    Ok(out)
}

pub fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

fn pm(v: f64, e: Option<f64>) -> String {
    match e {
        Some(e) if e.is_finite() && e > 0.0 => format!("{} ± {}", fmt_num(v), fmt_num(e)),
        _ => fmt_num(v),
    }
}

/// One measured value of a paper statement.
#[derive(Debug, Clone)]
struct Measured {
    label: String,
    value: Option<(f64, Option<f64>)>,
    note: Option<String>,
}

fn measure(entry: &Value, base: &Path, values_path: &Path) -> Result<Vec<Measured>> {
    let list = match entry.get("measured") {
        None | Some(Value::Null) => return Ok(Vec::new()),
        Some(Value::Array(a)) => a.clone(),
        Some(v @ Value::Object(_)) => vec![v.clone()],
        Some(_) => {
            return Err(Error::input(
                values_path,
                format!(
                    "entry `{}`: `measured` must be an object or an array of objects",
                    entry.get("id").and_then(Value::as_str).unwrap_or("?")
                ),
            ));
        }
    };
    let mut out = Vec::new();
    for m in list {
        let id = entry.get("id").and_then(Value::as_str).unwrap_or("?");
        let file = m.get("file").and_then(Value::as_str).ok_or_else(|| {
            Error::input(values_path, format!("entry `{id}`: measured.file missing"))
        })?;
        let spec = m.get("value").and_then(Value::as_str).ok_or_else(|| {
            Error::input(
                values_path,
                format!(
                    "entry `{id}`: measured.value (a value spec, e.g. /parameters/b/value) missing"
                ),
            )
        })?;
        let label = m
            .get("label")
            .and_then(Value::as_str)
            .unwrap_or(file)
            .to_owned();
        let path = base.join(file);
        if !path.exists() {
            out.push(Measured {
                label,
                value: None,
                note: Some(format!("not built ({file})")),
            });
            continue;
        }
        let src = Source::open(&path)?;
        let v = ValueSpec::parse(spec)
            .map_err(|e| Error::input(values_path, format!("entry `{id}`: {e}")))?
            .eval(&src)?;
        let scale = m.get("scale").and_then(Value::as_f64).unwrap_or(1.0);
        let e = match m.get("stderr").and_then(Value::as_str) {
            Some(es) => Some(ValueSpec::parse(es)?.eval(&src)?),
            None => None,
        };
        out.push(Measured {
            label,
            value: Some((v * scale, e.map(|e| e * scale))),
            note: None,
        });
    }
    Ok(out)
}

/// "agrees", "differs" or "" by the entry's `check`.
fn status(entry: &Value, v: f64, e: Option<f64>) -> (&'static str, String) {
    let Some(check) = entry.get("check") else {
        return ("", String::new());
    };
    let e = e.unwrap_or(0.0).abs();
    if let Some(r) = check.get("range").and_then(Value::as_array) {
        let (lo, hi) = (
            r.first()
                .and_then(Value::as_f64)
                .unwrap_or(f64::NEG_INFINITY),
            r.get(1).and_then(Value::as_f64).unwrap_or(f64::INFINITY),
        );
        let ok = v + e >= lo && v - e <= hi;
        return (
            if ok { "agrees" } else { "differs" },
            format!("within [{}, {}]", fmt_num(lo), fmt_num(hi)),
        );
    }
    if let Some(target) = check.get("value").and_then(Value::as_f64) {
        let tol = check
            .get("abs_tol")
            .and_then(Value::as_f64)
            .or_else(|| {
                check
                    .get("rel_tol")
                    .and_then(Value::as_f64)
                    .map(|r| r * target.abs())
            })
            .unwrap_or(0.0);
        let ok = (v - target).abs() <= tol + 2.0 * e;
        return (
            if ok { "agrees" } else { "differs" },
            format!("{} ± {} (± 2 s.e.)", fmt_num(target), fmt_num(tol)),
        );
    }
    ("", String::new())
}

const CSS: &str = "body{font-family:'DejaVu Sans',Verdana,sans-serif;margin:2em auto;max-width:1400px;padding:0 1em;color:#222}\
h1{font-size:1.6em}h2{margin-top:2em;border-bottom:1px solid #ccc}\
table{border-collapse:collapse;margin:1em 0;font-size:.9em}th,td{border:1px solid #ccc;padding:.3em .5em;vertical-align:top}\
th{background:#f2f2f2}td.num{font-variant-numeric:tabular-nums;white-space:nowrap}\
.agrees{color:#05702d;font-weight:bold}.differs{color:#b00020;font-weight:bold}.missing{color:#888}\
figure{margin:1.5em 0;padding:1em;border:1px solid #ddd}figure img{max-width:100%;height:auto;display:block}\
figcaption{margin-top:.5em}blockquote{margin:0;color:#555;font-style:italic}details{font-size:.85em;color:#444}";

/// Writes the page and copies the figures beside it.
pub fn write_page(a: &PageArgs) -> Result<()> {
    let out_dir = match a.output.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !out_dir.is_dir() {
        return Err(Error::input(
            &a.output,
            format!("the folder {} does not exist", out_dir.display()),
        ));
    }
    if !a.figures.is_dir() {
        return Err(Error::input(&a.figures, "--figures: not a folder"));
    }
    if !a.fits.is_dir() {
        return Err(Error::input(&a.fits, "--fits: not a folder"));
    }
    let values_text = std::fs::read_to_string(&a.values).map_err(|e| Error::file(&a.values, e))?;
    let values: Value = serde_json::from_str(&values_text)
        .map_err(|e| Error::input(&a.values, format!("not valid JSON ({e})")))?;
    let entries = values
        .get("values")
        .and_then(Value::as_array)
        .ok_or_else(|| Error::input(&a.values, "expected an object with a `values` array"))?;

    let figures = find_figures(&a.figures, &out_dir)?;
    for want in &a.expect {
        if !figures.iter().any(|f| &f.stem == want) {
            return Err(Error::input(
                &a.figures,
                format!(
                    "expected figure `{want}` not found (found: {})",
                    figures
                        .iter()
                        .map(|f| f.stem.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ));
        }
    }
    let fits = find_fits(&a.fits)?;

    // Copy the images first: the page appears last, so a page on disk
    // always has its images.
    let mut shown = Vec::new();
    for f in &figures {
        let png_name = format!("{}.png", f.stem);
        let bytes = std::fs::read(&f.png).map_err(|e| Error::file(&f.png, e))?;
        write_atomic(&out_dir.join(&png_name), &bytes)?;
        let svg_name = match &f.svg {
            Some(svg) => {
                let name = format!("{}.svg", f.stem);
                let bytes = std::fs::read(svg).map_err(|e| Error::file(svg, e))?;
                write_atomic(&out_dir.join(&name), &bytes)?;
                Some(name)
            }
            None => None,
        };
        shown.push((f, png_name, svg_name));
    }

    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<!-- {} -->\n<style>{CSS}</style>\n</head>\n<body>\n<h1>{}</h1>\n",
        esc(&a.title),
        xml_comment_safe(&format!(
            "written by {TOOL} {VERSION}; figures from {}; values from {}; fits from {}",
            a.figures.display(),
            a.values.display(),
            a.fits.display()
        )),
        esc(&a.title)
    );
    if let Some(p) = values.get("paper").and_then(Value::as_str) {
        let _ = writeln!(h, "<p>Reproducing: {}.</p>", esc(p));
    }
    let _ = writeln!(
        h,
        "<p>{} figures, {} fit results. Written by {TOOL} {VERSION}.</p>\n<ul>",
        shown.len(),
        fits.len()
    );
    let _ = writeln!(
        h,
        "<li><a href=\"#values\">The paper's values beside ours</a></li>"
    );
    let _ = writeln!(h, "<li><a href=\"#fits\">Every fit result</a></li>");
    for (f, _, _) in &shown {
        let title = f.sidecar.get("title").and_then(Value::as_str).unwrap_or("");
        let _ = writeln!(
            h,
            "<li><a href=\"#{}\">{}</a> {}</li>",
            esc(&f.stem),
            esc(&f.stem),
            esc(title)
        );
    }
    h.push_str("</ul>\n");

    // The paper's statements beside the measured values.
    h.push_str("<h2 id=\"values\">The paper's values beside ours</h2>\n<table>\n<tr><th>quantity</th><th>figure</th><th>the paper</th><th>prediction</th><th>measured here</th><th>check</th><th>where the paper says it</th></tr>\n");
    for e in entries {
        let get = |k: &str| e.get(k).and_then(Value::as_str).unwrap_or("");
        let measured = measure(e, &a.fits, &a.values)?;
        let mut mcell = String::new();
        let mut scell = String::new();
        if measured.is_empty() {
            mcell.push_str("<span class=\"missing\">—</span>");
        }
        for m in &measured {
            match (m.value, &m.note) {
                (Some((v, se)), _) => {
                    let (st, why) = status(e, v, se);
                    let _ = write!(mcell, "{}: {}<br>", esc(&m.label), esc(&pm(v, se)));
                    if !st.is_empty() {
                        let _ = write!(
                            scell,
                            "<span class=\"{st}\" title=\"{}\">{st}</span><br>",
                            esc(&why)
                        );
                    } else {
                        scell.push_str("<br>");
                    }
                }
                (None, note) => {
                    let _ = write!(
                        mcell,
                        "{}: <span class=\"missing\">{}</span><br>",
                        esc(&m.label),
                        esc(note.as_deref().unwrap_or("missing"))
                    );
                    scell.push_str("<span class=\"missing\">—</span><br>");
                }
            }
        }
        let prediction = match e.get("prediction") {
            Some(Value::String(s)) => esc(s),
            Some(Value::Object(o)) => esc(&format!(
                "{}{}",
                o.get("text").and_then(Value::as_str).unwrap_or(""),
                o.get("basis")
                    .and_then(Value::as_str)
                    .map(|b| format!(" ({b})"))
                    .unwrap_or_default()
            )),
            _ => String::new(),
        };
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td class=\"num\">{}</td><td>{}</td><td class=\"num\">{}</td><td>{}</td><td><blockquote>{}</blockquote></td></tr>",
            esc(get("quantity")),
            esc(get("figure")),
            esc(get("paper")),
            prediction,
            mcell,
            scell,
            esc(get("source"))
        );
    }
    h.push_str("</table>\n");

    // Every fit.
    h.push_str("<h2 id=\"fits\">Every fit result</h2>\n");
    if fits.is_empty() {
        h.push_str("<p class=\"missing\">No chain-fit results were found.</p>\n");
    } else {
        h.push_str("<table>\n<tr><th>file</th><th>run</th><th>model</th><th>parameters (value ± standard error)</th><th>derived</th><th>R²</th><th>points</th></tr>\n");
        for (path, doc) in &fits {
            let rel = path
                .strip_prefix(&a.fits)
                .unwrap_or(path)
                .display()
                .to_string();
            let run = doc
                .pointer("/provenance/run/name")
                .and_then(Value::as_str)
                .unwrap_or("");
            let model = doc.get("model").and_then(Value::as_str).unwrap_or("?");
            let list = |key: &str| -> String {
                let mut s = String::new();
                if let Some(obj) = doc.get(key).and_then(Value::as_object) {
                    for (name, p) in obj {
                        if let Some(v) = p.get("value").and_then(Value::as_f64) {
                            let e = p.get("stderr").and_then(Value::as_f64);
                            let unit = p.get("unit").and_then(Value::as_str).unwrap_or("");
                            let unit = if unit == "1" { "" } else { unit };
                            let _ =
                                write!(s, "{} = {} {}<br>", esc(name), esc(&pm(v, e)), esc(unit));
                        }
                    }
                }
                s
            };
            let r2 = doc
                .pointer("/statistics/r_squared")
                .and_then(Value::as_f64)
                .map(fmt_num)
                .unwrap_or_default();
            let n = doc
                .pointer("/statistics/n_points")
                .and_then(Value::as_u64)
                .map(|n| n.to_string())
                .unwrap_or_default();
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td></tr>",
                esc(&rel),
                esc(run),
                esc(model),
                list("parameters"),
                list("derived"),
                r2,
                n
            );
        }
        h.push_str("</table>\n");
    }

    // Figures.
    h.push_str("<h2>Figures</h2>\n");
    if shown.is_empty() {
        h.push_str("<p class=\"missing\">No figures were found.</p>\n");
    }
    for (f, png, svg) in &shown {
        let title = f.sidecar.get("title").and_then(Value::as_str).unwrap_or("");
        let caption = f
            .sidecar
            .get("caption")
            .and_then(Value::as_str)
            .unwrap_or("");
        let _ = writeln!(
            h,
            "<figure id=\"{0}\">\n<img src=\"{1}\" alt=\"{0}: {2}\">\n<figcaption><b>{0}</b> {2} {3}",
            esc(&f.stem),
            esc(png),
            esc(title),
            esc(caption)
        );
        if let Some(svg) = svg {
            let _ = write!(h, " <a href=\"{}\">SVG</a>", esc(svg));
        }
        let inputs: Vec<String> = f
            .sidecar
            .get("inputs")
            .and_then(Value::as_array)
            .map(|a| {
                a.iter()
                    .map(|i| {
                        let p = i.get("path").and_then(Value::as_str).unwrap_or("?");
                        match i.get("run_name").and_then(Value::as_str) {
                            Some(r) => format!("{p} ({r})"),
                            None => p.to_owned(),
                        }
                    })
                    .collect()
            })
            .unwrap_or_default();
        let _ = writeln!(
            h,
            "\n<details><summary>provenance</summary>{} {} {}; inputs:<br>{}</details>\n</figcaption>\n</figure>",
            esc(f.sidecar.get("tool").and_then(Value::as_str).unwrap_or("")),
            esc(f
                .sidecar
                .get("version")
                .and_then(Value::as_str)
                .unwrap_or("")),
            esc(f.sidecar.get("kind").and_then(Value::as_str).unwrap_or("")),
            inputs
                .iter()
                .map(|s| esc(s))
                .collect::<Vec<_>>()
                .join("<br>")
        );
    }
    h.push_str("</body>\n</html>\n");
    write_atomic(&a.output, h.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn natural_order() {
        let mut v = vec!["fig10", "fig2", "fig1", "fig5b"];
        v.sort_by_key(|s| natural_key(s));
        assert_eq!(v, vec!["fig1", "fig2", "fig5b", "fig10"]);
    }

    #[test]
    fn checks_use_range_and_tolerance() {
        let e = json!({"check": {"range": [0.5, 0.6]}});
        assert_eq!(status(&e, 0.55, None).0, "agrees");
        assert_eq!(status(&e, 0.7, Some(0.01)).0, "differs");
        assert_eq!(status(&e, 0.62, Some(0.05)).0, "agrees");
        let e = json!({"check": {"value": -0.5, "abs_tol": 0.1}});
        assert_eq!(status(&e, -0.45, None).0, "agrees");
        assert_eq!(status(&e, -0.8, Some(0.01)).0, "differs");
        assert_eq!(status(&json!({}), 1.0, None).0, "");
        assert_eq!(esc("<a&\"b\">"), "&lt;a&amp;&quot;b&quot;&gt;");
    }
}
