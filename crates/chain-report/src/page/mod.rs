//! The report page: one self-contained HTML file with the figures copied
//! beside it, a table of the paper's statements beside what the pipelines
//! measured, and a table of every fit result found. Three steps:
//!
//! * [`discover`]: the figures (chain-report sidecars) and the fit results
//!   (chain-fit JSON) under the given folders;
//! * [`measure`]: the values of `data/paper-values.json`, each with its check;
//! * [`render`]: the HTML;
//! * [`publish`]: what the page may link and copy (checked names, images
//!   that hash to their sidecar's record and hold only what chain-report
//!   writes).
//!
//! ```no_run
//! use chain_report::page::{PageOptions, write_page};
//!
//! let mut opts = PageOptions::new("out", "out/report/index.html");
//! opts.values = Some("data/paper-values.json".into());
//! opts.expect = vec!["fig1".into(), "fig10".into()];
//! write_page(&opts)?;
//! # Ok::<(), chain_report::Error>(())
//! ```

use std::path::{Path, PathBuf};

use crate::error::{Error, Result, show_path};
use crate::figure::write_atomic;

pub mod discover;
pub mod measure;
pub mod publish;
pub mod render;

/// What the page is built from and where it goes.
#[derive(Debug, Clone)]
pub struct PageOptions {
    /// Folder searched (recursively) for figures: STEM.png with its STEM.json.
    pub figures: PathBuf,
    /// The paper's values (data/paper-values.json); without them the page
    /// has no table of the paper's statements.
    pub values: Option<PathBuf>,
    /// Folder searched (recursively) for chain-fit results, and the base of
    /// the `measured.file` paths in the values file.
    pub fits: PathBuf,
    /// The page; the images are copied beside it.
    pub output: PathBuf,
    /// The page's title (its `<title>` and heading).
    pub title: String,
    /// Figure stems that must be present.
    pub expect: Vec<String>,
}

/// The title the command line gives by default.
pub const DEFAULT_TITLE: &str = "Granular chains with soft boundaries: reproduction report";

impl PageOptions {
    /// Figures and fits from one folder (`out/`, as the pipelines write it).
    pub fn new(out: impl Into<PathBuf>, output: impl Into<PathBuf>) -> PageOptions {
        let out = out.into();
        PageOptions {
            figures: out.clone(),
            values: None,
            fits: out,
            output: output.into(),
            title: DEFAULT_TITLE.into(),
            expect: Vec::new(),
        }
    }
}

/// Writes the page and copies the figures beside it. The images are
/// copied first and the page last, both atomically, so a page on disk
/// always has its images.
pub fn write_page(opts: &PageOptions) -> Result<()> {
    let out_dir = match opts.output.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !out_dir.is_dir() {
        return Err(Error::input(
            &opts.output,
            format!("the folder {} does not exist", show_path(&out_dir)),
        ));
    }
    if !opts.figures.is_dir() {
        return Err(Error::input(&opts.figures, "--figures: not a folder"));
    }
    if !opts.fits.is_dir() {
        return Err(Error::input(&opts.fits, "--fits: not a folder"));
    }
    let values = opts
        .values
        .as_deref()
        .map(measure::PaperValues::read)
        .transpose()?;
    // The page's own folder holds copies: skip it, unless it is the
    // figures folder itself (a page written beside its figures).
    let same = |a: &Path, b: &Path| match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    let skip = (!same(&out_dir, &opts.figures)).then_some(out_dir.as_path());
    let figures = discover::find_figures(&opts.figures, skip)?;
    discover::check_expected(&figures, &opts.expect, &opts.figures)?;
    let fits = discover::find_fits(&opts.fits)?;
    let statements = match &values {
        Some(v) => measure::measure_all(v, &opts.fits)?,
        None => Vec::new(),
    };

    // Everything is read and checked above; only now is anything written:
    // the checked bytes, under names checked in `discover`.
    let mut shown = Vec::new();
    for f in &figures {
        let png = publish_beside(&f.png_bytes, &out_dir, &format!("{}.png", f.stem))?;
        let svg = match &f.svg_bytes {
            Some(svg) => Some(publish_beside(svg, &out_dir, &format!("{}.svg", f.stem))?),
            None => None,
        };
        shown.push(render::Shown {
            figure: f,
            png,
            svg,
        });
    }
    let html = render::page(opts, values.as_ref(), &statements, &fits, &shown);
    write_atomic(&opts.output, html.as_bytes())
}

/// Writes `bytes` to `dir/name` atomically (`name` a plain file name:
/// [`publish::file_name`]); returns the link to it.
fn publish_beside(bytes: &[u8], dir: &Path, name: &str) -> Result<String> {
    publish::file_name(name).map_err(|e| Error::input(dir.join(name), e))?;
    write_atomic(&dir.join(name), bytes)?;
    Ok(publish::href(name))
}
