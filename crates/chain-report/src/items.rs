//! ITEMS: the inputs of the x–y kinds, a list of files and the tokens that
//! arrange them into panels and series (`docs/report.md`).
//!
//! | token | meaning |
//! |---|---|
//! | `panel:TITLE` | starts a new panel (a), (b), … |
//! | `label:TEXT` | legend label of the next file (line kinds) |
//! | `series:TEXT` | starts a new series of points (point kinds) |
//! | `x:SPEC` `y:SPEC` `err:SPEC` | value specs for the next files (point kinds) |
//! | `xcol:C` `ycol:C` `errcol:C` | columns of the next `table:` items |
//! | `xlabel:TEXT` `ylabel:TEXT` | axis labels of the current panel |
//! | `fit:FILE.json` | draws a `chain-fit` result over the current panel |
//! | `slope:B` | a guide line ∝ x^B through the panel's points |
//! | `theory:kappa-eq` | κ_eq = √(8/(9N + 10)) against N (x), the equilibrium prediction |
//! | `table:FILE` | points from columns of a table (point kinds) |
//!
//! ```
//! use chain_report::items::{Entry, parse_items};
//!
//! let items: Vec<String> = ["panel:soft walls", "y:/kappa_final", "a.parquet", "slope:-0.5"]
//!     .iter().map(|s| s.to_string()).collect();
//! let panels = parse_items(&items)?;
//! assert_eq!(panels[0].title.as_deref(), Some("soft walls"));
//! assert!(matches!(&panels[0].entries[0], Entry::File { y: Some(y), .. } if y == "/kappa_final"));
//! # Ok::<(), chain_report::Error>(())
//! ```

use std::path::PathBuf;

use crate::error::{Error, Result};

/// One panel's worth of items, as given.
#[derive(Debug, Default, Clone)]
pub struct PanelItems {
    /// The panel's title (`panel:TITLE`), if given.
    pub title: Option<String>,
    /// The x axis' label (`xlabel:TEXT`), else the kind's default.
    pub x_label: Option<String>,
    /// The y axis' label (`ylabel:TEXT`), else the kind's default.
    pub y_label: Option<String>,
    /// The panel's inputs and overlays, in the order given.
    pub entries: Vec<Entry>,
}

/// One input of a panel, with the tokens in force where it stood.
#[derive(Debug, Clone)]
pub enum Entry {
    /// A file: a table (line kinds) or an input whose provenance gives one point (point kinds).
    File {
        /// The file.
        path: PathBuf,
        /// Its legend label (`label:TEXT`), else its run's.
        label: Option<String>,
        /// The series its point belongs to (`series:TEXT`).
        series: Option<String>,
        /// The value spec of its point's x (`x:SPEC`), else the option's.
        x: Option<String>,
        /// The value spec of its point's y (`y:SPEC`), else the option's.
        y: Option<String>,
        /// The value spec of its point's error bar (`err:SPEC`), else the option's.
        err: Option<String>,
    },
    /// A table whose rows are points (`table:FILE`, point kinds).
    Table {
        /// The table.
        path: PathBuf,
        /// The series its points belong to (`series:TEXT`).
        series: Option<String>,
        /// Column overrides (`xcol:`, `ycol:`, `errcol:`).
        cols: [Option<String>; 3],
    },
    /// A chain-fit result drawn over the panel (`fit:FILE.json`).
    Fit(PathBuf),
    /// A guide line ∝ x^B through the panel's points (`slope:B`).
    Slope(f64),
    /// An exact prediction drawn over the panel (`theory:NAME`).
    Theory(Theory),
}

/// An exact prediction drawn over a panel (`theory:NAME`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Theory {
    /// κ_eq = √(8/(9N + 10)) against N (`chain_physics::equilibrium`).
    KappaEq,
}

const TOKENS: [&str; 15] = [
    "panel:", "label:", "series:", "x:", "y:", "err:", "xlabel:", "ylabel:", "fit:", "slope:",
    "table:", "xcol:", "ycol:", "errcol:", "theory:",
];

/// A `label:` names the file right after it (other tokens for that file,
/// `x:` … `errcol:`, may stand between). One followed by something it
/// cannot name — `fit:` (a fit carries its run's label), `slope:`,
/// `theory:`, `table:`, `panel:`, another `label:` or the end — would be
/// dropped without a word: it is an error naming both.
fn misplaced_label(label: &Option<String>, next: &str) -> Result<()> {
    match label {
        Some(l) => Err(Error::usage(format!(
            "`label:{}` is followed by {}: a label names the file right after it",
            chain_io::clip(l),
            next
        ))),
        None => Ok(()),
    }
}

/// Splits ITEMS into panels. An item starting with `./` is always a file.
pub fn parse_items(items: &[String]) -> Result<Vec<PanelItems>> {
    let mut panels: Vec<PanelItems> = Vec::new();
    let mut cur = PanelItems::default();
    let mut started = false;
    let (mut label, mut series) = (None::<String>, None::<String>);
    let (mut x, mut y, mut err) = (None::<String>, None::<String>, None::<String>);
    let mut cols: [Option<String>; 3] = [None, None, None];
    for item in items {
        let (key, rest) = match item.split_once(':') {
            Some((k, r)) if TOKENS.contains(&format!("{k}:").as_str()) => (k, r),
            _ => ("", item.as_str()),
        };
        if matches!(
            key,
            "panel" | "label" | "fit" | "slope" | "theory" | "table"
        ) {
            misplaced_label(&label, &format!("`{}`", chain_io::clip(item)))?;
        }
        match key {
            "panel" => {
                if started {
                    panels.push(std::mem::take(&mut cur));
                }
                started = true;
                cur.title = Some(rest.to_owned());
                // A new panel starts from the command-line defaults.
                (label, series, x, y, err) = (None, None, None, None, None);
                cols = [None, None, None];
            }
            "label" => label = Some(rest.to_owned()),
            "series" => series = Some(rest.to_owned()),
            "x" => x = Some(rest.to_owned()),
            "y" => y = Some(rest.to_owned()),
            "err" => err = Some(rest.to_owned()),
            "xlabel" => cur.x_label = Some(rest.to_owned()),
            "ylabel" => cur.y_label = Some(rest.to_owned()),
            "fit" => cur.entries.push(Entry::Fit(PathBuf::from(rest))),
            "slope" => cur.entries.push(Entry::Slope(slope_of(item, rest)?)),
            "theory" => cur.entries.push(Entry::Theory(theory_of(item, rest)?)),
            "xcol" => cols[0] = Some(rest.to_owned()),
            "ycol" => cols[1] = Some(rest.to_owned()),
            "errcol" => cols[2] = Some(rest.to_owned()),
            "table" => {
                started = true;
                cur.entries.push(Entry::Table {
                    path: PathBuf::from(rest),
                    series: series.clone(),
                    cols: cols.clone(),
                });
            }
            _ => {
                started = true;
                cur.entries.push(Entry::File {
                    path: PathBuf::from(rest),
                    label: label.take(),
                    series: series.clone(),
                    x: x.clone(),
                    y: y.clone(),
                    err: err.clone(),
                });
            }
        }
    }
    misplaced_label(&label, "no file")?;
    if started || !cur.entries.is_empty() {
        panels.push(cur);
    }
    if panels.iter().all(|p| p.entries.is_empty()) {
        return Err(Error::usage("no input files among the ITEMS"));
    }
    Ok(panels)
}

/// The exponent of `slope:B` (`rest` is B): a finite number.
fn slope_of(item: &str, rest: &str) -> Result<f64> {
    rest.parse()
        .ok()
        .filter(|b: &f64| b.is_finite())
        .ok_or_else(|| {
            Error::usage(format!(
                "`{}`: expected slope:NUMBER (a finite number), e.g. slope:-0.5",
                chain_io::clip(item)
            ))
        })
}

/// The curve of `theory:NAME` (`rest` is NAME): `kappa-eq` only.
fn theory_of(item: &str, rest: &str) -> Result<Theory> {
    match rest {
        "kappa-eq" => Ok(Theory::KappaEq),
        _ => Err(Error::usage(format!(
            "`{}`: expected theory:kappa-eq (κ_eq = √(8/(9N+10)) against N)",
            chain_io::clip(item)
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(v: &[&str]) -> Vec<String> {
        v.iter().map(|x| (*x).to_owned()).collect()
    }

    #[test]
    fn items_split_into_panels() {
        let p = parse_items(&s(&[
            "panel:soft walls",
            "series:steel",
            "y:/sigma",
            "a.json",
            "b.json",
            "fit:f.json",
            "panel:homogeneous",
            "label:Steel",
            "c.parquet",
            "slope:-0.5",
        ]))
        .unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!(p[0].title.as_deref(), Some("soft walls"));
        assert_eq!(p[0].entries.len(), 3);
        match &p[0].entries[1] {
            Entry::File { series, y, .. } => {
                assert_eq!(series.as_deref(), Some("steel"));
                assert_eq!(y.as_deref(), Some("/sigma"));
            }
            e => panic!("{e:?}"),
        }
        match &p[1].entries[0] {
            Entry::File { label, .. } => assert_eq!(label.as_deref(), Some("Steel")),
            e => panic!("{e:?}"),
        }
        assert!(matches!(p[1].entries[1], Entry::Slope(b) if b == -0.5));
        // Without panel: tokens all files form one panel.
        assert_eq!(parse_items(&s(&["a", "b"])).unwrap().len(), 1);
        assert!(parse_items(&s(&["slope:x", "a"])).is_err());
        assert!(parse_items(&s(&["slope:inf", "a"])).is_err());
        assert!(parse_items(&s(&["slope:NaN", "a"])).is_err());
        assert!(matches!(
            parse_items(&s(&["a", "theory:kappa-eq"])).unwrap()[0].entries[1],
            Entry::Theory(Theory::KappaEq)
        ));
        assert!(parse_items(&s(&["a", "theory:kappa"])).is_err());
        assert!(parse_items(&s(&["panel:x"])).is_err());
    }

    /// A `label:` that names no file is an error naming it and what
    /// followed, not dropped: before `fit:`, another label, a new panel or
    /// the end; tokens for the same file may stand between.
    #[test]
    fn misplaced_labels_are_errors() {
        for (items, next) in [
            (
                &["label:steel", "fit:f.json", "a.parquet"][..],
                "`fit:f.json`",
            ),
            (
                &["label:steel", "label:rubber", "a.parquet"][..],
                "`label:rubber`",
            ),
            (
                &["a.parquet", "label:steel", "panel:b", "b.parquet"][..],
                "`panel:b`",
            ),
            (&["a.parquet", "label:steel"][..], "no file"),
        ] {
            let e = parse_items(&s(items)).unwrap_err().to_string();
            assert!(e.contains("`label:") && e.contains(next), "{items:?}: {e}");
        }
        let ok = parse_items(&s(&["label:steel", "x:n", "a.parquet", "fit:f.json"])).unwrap();
        assert!(matches!(&ok[0].entries[0], Entry::File { label: Some(l), .. } if l == "steel"));
    }

    #[test]
    fn table_items_take_the_column_tokens() {
        let p = parse_items(&s(&[
            "xcol:rho",
            "ycol:sigma_us",
            "table:t.parquet",
            "panel:b",
            "table:u.parquet",
        ]))
        .unwrap();
        match (&p[0].entries[0], &p[1].entries[0]) {
            (Entry::Table { cols: a, .. }, Entry::Table { cols: b, .. }) => {
                assert_eq!(a[0].as_deref(), Some("rho"));
                assert_eq!(a[1].as_deref(), Some("sigma_us"));
                assert!(b.iter().all(Option::is_none), "panel: resets the columns");
            }
            e => panic!("{e:?}"),
        }
    }
}
