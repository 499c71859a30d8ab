//! The page as HTML: one self-contained file (inline CSS, no scripts,
//! nothing fetched) that shows the statements beside the measured values,
//! every fit result, and the figures with their captions and provenance.

use std::fmt::Write as _;

use chain_io::numfmt::short_number;

use crate::figure::{TOOL, VERSION, xml_comment_safe};
use crate::page::PageOptions;
use crate::page::discover::{FoundFigure, FoundFit};
use crate::page::measure::{CRITERION, Outcome, PaperValues, Statement};
use crate::page::publish::href;

/// A figure as the page shows it: its record and the links to its copies
/// beside the page (checked, percent-encoded file names:
/// [`crate::page::publish::href`]).
#[derive(Debug, Clone)]
pub struct Shown<'a> {
    pub(crate) figure: &'a FoundFigure,
    pub(crate) png: String,
    pub(crate) svg: Option<String>,
}

/// Text safe inside HTML elements and attributes:
/// `crate::style::printable`, then `& < > " '` escaped.
pub fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in crate::style::printable(s).chars() {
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

/// `value ± stderr`, short; the error left out when it is not positive.
fn pm(v: f64, e: Option<f64>) -> String {
    match e {
        Some(e) if e.is_finite() && e > 0.0 => format!("{} ± {}", short_number(v), short_number(e)),
        _ => short_number(v),
    }
}

const CSS: &str = "body{font-family:'DejaVu Sans',Verdana,sans-serif;margin:2em auto;max-width:1400px;padding:0 1em;color:#222}\
h1{font-size:1.6em}h2{margin-top:2em;border-bottom:1px solid #ccc}\
table{border-collapse:collapse;margin:1em 0;font-size:.9em}th,td{border:1px solid #ccc;padding:.3em .5em;vertical-align:top}\
th{background:#f2f2f2}td.num{font-variant-numeric:tabular-nums;white-space:nowrap}\
.agrees{color:#05702d;font-weight:bold}.differs{color:#b00020;font-weight:bold}.shown{color:#444}.missing{color:#888}\
.se{color:#555;font-size:.85em}\
figure{margin:1.5em 0;padding:1em;border:1px solid #ddd}figure img{max-width:100%;height:auto;display:block}\
figcaption{margin-top:.5em}blockquote{margin:0;color:#555;font-style:italic}details{font-size:.85em;color:#444}";

/// The whole page.
pub fn page(
    opts: &PageOptions,
    values: Option<&PaperValues>,
    statements: &[Statement],
    fits: &[FoundFit],
    shown: &[Shown<'_>],
) -> String {
    let mut h = String::new();
    head(&mut h, opts, values, fits.len(), shown);
    if values.is_some() {
        values_table(&mut h, statements);
    }
    fits_table(&mut h, opts, fits);
    figures(&mut h, shown);
    h.push_str("</body>\n</html>\n");
    h
}

/// Head, title and the table of contents.
fn head(
    h: &mut String,
    opts: &PageOptions,
    values: Option<&PaperValues>,
    n_fits: usize,
    shown: &[Shown<'_>],
) {
    let values_from = match &opts.values {
        Some(v) => format!("values from {}", v.display()),
        None => "no values file".to_owned(),
    };
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<!-- {} -->\n<style>{CSS}</style>\n</head>\n<body>\n<h1>{}</h1>\n",
        esc(&opts.title),
        xml_comment_safe(&format!(
            "written by {TOOL} {VERSION}; figures from {}; {values_from}; fits from {}",
            opts.figures.display(),
            opts.fits.display()
        )),
        esc(&opts.title)
    );
    if let Some(p) = values.and_then(|v| v.paper.as_ref()) {
        let _ = writeln!(h, "<p>Reproducing: {}.</p>", esc(p));
    }
    let _ = writeln!(
        h,
        "<p>{} figures, {} fit results. Written by {TOOL} {VERSION}.</p>\n<ul>",
        shown.len(),
        n_fits
    );
    if values.is_some() {
        let _ = writeln!(
            h,
            "<li><a href=\"#values\">The paper's values beside ours</a></li>"
        );
    }
    let _ = writeln!(h, "<li><a href=\"#fits\">Every fit result</a></li>");
    for s in shown {
        let f = s.figure;
        let title = f.sidecar.title.as_deref().unwrap_or("");
        let _ = writeln!(
            h,
            "<li><a href=\"#{}\">{}</a> {}</li>",
            href(&f.stem),
            esc(&f.stem),
            esc(title)
        );
    }
    h.push_str("</ul>\n");
}

/// The paper's statements beside the measured values.
fn values_table(h: &mut String, statements: &[Statement]) {
    h.push_str("<h2 id=\"values\">The paper's values beside ours</h2>\n");
    let _ = writeln!(
        h,
        "<p id=\"criterion\"><b>The check.</b> {}</p>",
        esc(CRITERION)
    );
    h.push_str("<table>\n<tr><th>quantity</th><th>figure</th><th>the paper</th><th>prediction</th><th>measured here</th><th>check</th><th>where the paper says it</th></tr>\n");
    for st in statements {
        let mut mcell = String::new();
        let mut scell = String::new();
        if st.measured.is_empty() {
            mcell.push_str("<span class=\"missing\">—</span>");
        }
        for m in &st.measured {
            match &m.outcome {
                Outcome::Value {
                    value,
                    stderr,
                    error_kind,
                    verdict,
                } => {
                    let kind = match (stderr, error_kind) {
                        (Some(e), Some(k)) if e.is_finite() && *e > 0.0 => {
                            format!(" <span class=\"se\">({})</span>", esc(&k.label()))
                        }
                        _ => String::new(),
                    };
                    let _ = write!(
                        mcell,
                        "{}: {}{kind}<br>",
                        esc(&m.label),
                        esc(&pm(*value, *stderr))
                    );
                    let class = verdict.judgement.word();
                    let _ = write!(
                        scell,
                        "<span class=\"{class}\" title=\"{}\">{}</span><br>",
                        esc(&verdict.why),
                        esc(&verdict.text())
                    );
                }
                Outcome::NotBuilt(file) => {
                    let _ = write!(
                        mcell,
                        "{}: <span class=\"missing\">{}</span><br>",
                        esc(&m.label),
                        esc(&format!("not built ({file})"))
                    );
                    scell.push_str("<span class=\"missing\">—</span><br>");
                }
            }
        }
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td class=\"num\">{}</td><td>{}</td><td class=\"num\">{}</td><td>{}</td><td><blockquote>{}</blockquote></td></tr>",
            esc(&st.quantity),
            esc(&st.figure),
            esc(&st.paper),
            esc(&st.prediction),
            mcell,
            scell,
            esc(&st.source)
        );
    }
    h.push_str("</table>\n");
}

/// Every fit result: run, model, parameters and derived values ± their
/// standard errors, R², points.
fn fits_table(h: &mut String, opts: &PageOptions, fits: &[FoundFit]) {
    h.push_str("<h2 id=\"fits\">Every fit result</h2>\n");
    if fits.is_empty() {
        h.push_str("<p class=\"missing\">No chain-fit results were found.</p>\n");
        return;
    }
    h.push_str("<table>\n<tr><th>file</th><th>run</th><th>model</th><th>parameters (value ± standard error)</th><th>derived</th><th>R²</th><th>points</th></tr>\n");
    for FoundFit { path, result: r } in fits {
        let rel = path
            .strip_prefix(&opts.fits)
            .unwrap_or(path)
            .display()
            .to_string();
        let run = r
            .provenance
            .run
            .as_ref()
            .and_then(|run| run.name.as_deref())
            .unwrap_or("");
        let line = |name: &str, unit: &str| {
            let unit = if unit == "1" { "" } else { unit };
            format!(
                "{} = {} {}<br>",
                esc(name),
                esc(&r.value_with_error(name)),
                esc(unit)
            )
        };
        let parameters: String = r.parameters.iter().map(|(n, p)| line(n, &p.unit)).collect();
        let derived: String = r.derived.iter().map(|(n, d)| line(n, &d.unit)).collect();
        let r2 = Some(r.statistics.r_squared)
            .filter(|v| v.is_finite())
            .map(short_number)
            .unwrap_or_default();
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td></tr>",
            esc(&rel),
            esc(run),
            esc(&r.model),
            parameters,
            derived,
            r2,
            r.statistics.n_points
        );
    }
    h.push_str("</table>\n");
}

/// The figures, each with its caption, SVG link and provenance.
fn figures(h: &mut String, shown: &[Shown<'_>]) {
    h.push_str("<h2>Figures</h2>\n");
    if shown.is_empty() {
        h.push_str("<p class=\"missing\">No figures were found.</p>\n");
    }
    for Shown {
        figure: f,
        png,
        svg,
    } in shown
    {
        let p = &f.sidecar;
        let _ = writeln!(
            h,
            "<figure id=\"{0}\">\n<img src=\"{1}\" alt=\"{0}: {2}\">\n<figcaption><b>{0}</b> {2} {3}",
            esc(&f.stem),
            esc(png),
            esc(p.title.as_deref().unwrap_or("")),
            esc(p.caption.as_deref().unwrap_or(""))
        );
        if let Some(svg) = svg {
            let _ = write!(h, " <a href=\"{}\">SVG</a>", esc(svg));
        }
        let inputs: Vec<String> = p
            .inputs
            .iter()
            .map(|i| match &i.run_name {
                Some(r) => format!("{} ({r})", i.path),
                None => i.path.clone(),
            })
            .collect();
        let _ = writeln!(
            h,
            "\n<details><summary>provenance</summary>{} {} {}; inputs:<br>{}</details>\n</figcaption>\n</figure>",
            esc(&p.tool),
            esc(&p.version),
            esc(&p.kind),
            inputs
                .iter()
                .map(|s| esc(s))
                .collect::<Vec<_>>()
                .join("<br>")
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_and_errors() {
        assert_eq!(esc("<a&\"b\">"), "&lt;a&amp;&quot;b&quot;&gt;");
        assert_eq!(esc("a\x1bb\nc"), "ab c");
        assert_eq!(pm(-0.52, Some(0.03)), "-0.52 ± 0.03");
        assert_eq!(pm(0.16, Some(0.0)), "0.16");
        assert_eq!(pm(0.16, None), "0.16");
    }
}
