//! A figure on disk: drawn to PNG and SVG, written atomically with its
//! provenance sidecar.
//!
//! A [`Figure`] draws itself on any plotters backend. [`write_figure`]
//! draws it twice — into an RGB buffer encoded as PNG, and into an SVG
//! string — and writes `STEM.png`, `STEM.svg` and the sidecar `STEM.json`
//! through `chain_io::OutputTarget` (temporary name, then rename), so an
//! interrupted run never leaves a file that looks whole.
//!
//! Raster content (heatmap cells) is drawn as rectangles on the bitmap; in
//! the SVG it becomes one embedded PNG `<image>` per panel instead of tens of
//! thousands of `<rect>`s: the drawing code registers it with
//! [`Raster::place`], which draws a marker text that is replaced afterwards.

use std::io::Write;
use std::path::{Path, PathBuf};

use chain_io::OutputTarget;
use chain_io::pick::Source;
use plotters::coord::Shift;
use plotters::prelude::*;
use serde::Serialize;

use crate::error::{Error, Result};

/// Name and version written into every output.
pub const TOOL: &str = "chain-report";
/// The version of chain-report written into every output.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// A figure that can draw itself on any backend.
pub trait Figure {
    /// Size in pixels (PNG) and user units (SVG).
    fn size(&self) -> (u32, u32);
    /// Draws on `root`; raster content goes through `raster`.
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        raster: &mut Raster,
    ) -> Result<(), String>;
}

/// An RGB image to be shown at a pixel rectangle of the figure.
#[derive(Debug, Clone)]
pub struct RasterImage {
    /// Left edge of the image's rectangle, in figure pixels.
    pub x: i32,
    /// Top edge of the image's rectangle, in figure pixels.
    pub y: i32,
    /// Width of the rectangle the image is stretched to, in figure pixels.
    pub w: i32,
    /// Height of the rectangle the image is stretched to, in figure pixels.
    pub h: i32,
    /// Image size in pixels (`width × height` RGB triples, row 0 at the top).
    pub width: u32,
    /// Image height in pixels (rows of `rgb`).
    pub height: u32,
    /// The pixels, row by row, three bytes (R, G, B) each.
    pub rgb: Vec<u8>,
}

/// How raster content is drawn on the backend at hand.
#[derive(Debug, Default)]
pub struct Raster {
    /// `true` for the SVG pass: images are deferred and embedded afterwards.
    pub deferred: bool,
    /// The images recorded on the SVG pass, embedded after drawing.
    pub images: Vec<RasterImage>,
}

const MARKER: &str = "chain-report-raster-";

impl Raster {
    /// On the bitmap pass, returns `false`: the caller draws the cells itself.
    /// On the SVG pass, records the image, draws a marker, returns `true`.
    pub fn place<DB: DrawingBackend>(
        &mut self,
        root: &DrawingArea<DB, Shift>,
        image: impl FnOnce() -> RasterImage,
    ) -> Result<bool, String> {
        if !self.deferred {
            return Ok(false);
        }
        let img = image();
        let (ox, oy) = (root.get_base_pixel().0, root.get_base_pixel().1);
        let idx = self.images.len();
        let style = TextStyle::from((crate::font::FAMILY, 10).into_font()).color(&BLACK);
        root.draw_text(&format!("{MARKER}{idx}"), &style, (img.x - ox, img.y - oy))
            .map_err(|e| e.to_string())?;
        self.images.push(img);
        Ok(true)
    }
}

/// What the sidecar JSON (and the comments in PNG and SVG) record.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// The program that wrote the figure ([`TOOL`]).
    pub tool: String,
    /// Its version ([`VERSION`]).
    pub version: String,
    /// The subcommand: `heatmap`, `series`, …
    pub kind: String,
    /// The figure's title, if it has one.
    pub title: Option<String>,
    /// The caption the page shows under the figure, if given.
    pub caption: Option<String>,
    /// The command line, as given.
    pub args: Vec<String>,
    /// Every file the figure was drawn from, each once.
    pub inputs: Vec<InputRecord>,
    /// The files written: PNG, SVG and this sidecar.
    pub outputs: Vec<String>,
    /// The images with their hashes: in the sidecar only (empty in the
    /// PNG and SVG comments, which cannot hold their own hash).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub images: Vec<ImageRecord>,
}

/// One input file and what it says about itself.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputRecord {
    /// The input's path, as it was opened.
    pub path: String,
    /// `chain.run` → `name`, when present.
    pub run_name: Option<String>,
    /// `chain.stages` (Parquet) or the provenance object (JSON), when present.
    pub stages: Option<serde_json::Value>,
}

impl InputRecord {
    /// What a table or JSON input says about itself.
    pub fn of(source: &Source) -> InputRecord {
        InputRecord {
            path: source.path.display().to_string(),
            run_name: source.run.as_ref().and_then(|r| r.name.clone()),
            stages: source.stages.clone(),
        }
    }

    /// A fit result drawn over a panel: its path and the run it fitted.
    pub fn of_fit(path: &Path, fit: &chain_fit::FitResult) -> InputRecord {
        InputRecord {
            path: path.display().to_string(),
            run_name: fit.provenance.run.as_ref().and_then(|r| r.name.clone()),
            stages: None,
        }
    }
}

impl Provenance {
    /// The record of a figure of `kind` drawn by this process: tool, version and command line
    /// filled in, no inputs or outputs yet.
    pub fn new(kind: &str, title: Option<String>, caption: Option<String>) -> Self {
        Provenance {
            tool: TOOL.into(),
            version: VERSION.into(),
            kind: kind.into(),
            title,
            caption,
            args: std::env::args().collect(),
            inputs: Vec::new(),
            outputs: Vec::new(),
            images: Vec::new(),
        }
    }

    /// Adds an input unless it is already listed.
    pub fn add_input(&mut self, rec: InputRecord) {
        if !self.inputs.iter().any(|i| i.path == rec.path) {
            self.inputs.push(rec);
        }
    }

    /// A one-line summary safe inside an XML comment.
    fn comment_line(&self) -> String {
        let inputs: Vec<&str> = self.inputs.iter().map(|i| i.path.as_str()).collect();
        let s = format!(
            "{} {} {}; inputs: {}",
            self.tool,
            self.version,
            self.kind,
            inputs.join(" ")
        );
        xml_comment_safe(&s)
    }
}

/// Text that may stand inside `<!-- … -->`: `crate::style::printable`,
/// no `--`, no trailing `-`.
pub fn xml_comment_safe(s: &str) -> String {
    let mut out = crate::style::printable(s).replace("--", "- -");
    while out.contains("--") {
        out = out.replace("--", "- -");
    }
    if out.ends_with('-') {
        out.push(' ');
    }
    out
}

/// An image of a figure as its sidecar lists it: the file name (beside
/// the sidecar) and the SHA-256 of its bytes, so that the page publishes
/// only the images this run of chain-report wrote.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub struct ImageRecord {
    /// The image's file name, beside the sidecar.
    pub file: String,
    /// The SHA-256 of its bytes, in lower-case hex.
    pub sha256: String,
}

/// The largest figure drawn, in pixels (an RGB buffer of 192 MiB).
pub const MAX_PIXELS: u64 = 64 << 20;

/// A figure's size, if it can be drawn: at least one pixel each way, at
/// most [`MAX_PIXELS`] in all. A command-line mistake otherwise.
pub fn check_size(fig: &impl Figure) -> Result<(u32, u32)> {
    let (w, h) = fig.size();
    let pixels = u64::from(w) * u64::from(h);
    if w == 0 || h == 0 || pixels > MAX_PIXELS {
        return Err(Error::usage(format!(
            "the figure would be {w} × {h} pixels; it must have between 1 and {} M: \
             give another --panel-width or --panel-height, or fewer panels",
            MAX_PIXELS >> 20
        )));
    }
    Ok((w, h))
}

/// The files a figure was written to.
#[derive(Debug, Clone)]
pub struct Written {
    /// The PNG image.
    pub png: PathBuf,
    /// The SVG image.
    pub svg: PathBuf,
    /// The provenance sidecar.
    pub json: PathBuf,
}

impl Written {
    /// The files a figure with output stem `stem` writes (`fig1.png` is
    /// taken as the stem `fig1`).
    pub fn for_stem(stem: &Path) -> Written {
        let stem = strip_known_ext(stem);
        Written {
            png: with_ext(&stem, "png"),
            svg: with_ext(&stem, "svg"),
            json: with_ext(&stem, "json"),
        }
    }

    /// The three files.
    pub fn files(&self) -> [&Path; 3] {
        [&self.png, &self.svg, &self.json]
    }
}

/// `STEM` + `.ext` (the stem may contain dots: `out/fig1/fig1`).
pub fn with_ext(stem: &Path, ext: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

/// Draws `fig` and writes `STEM.png`, `STEM.svg`, `STEM.json` atomically.
pub fn write_figure(fig: &impl Figure, stem: &Path, prov: &Provenance) -> Result<Written> {
    crate::font::register();
    let written = Written::for_stem(stem);
    let mut prov = prov.clone();
    prov.outputs = [&written.png, &written.svg, &written.json]
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    // Draw both before writing anything: a drawing error leaves no file.
    check_size(fig)?;
    let png = render_png(fig, &written.png, &prov)?;
    let svg = render_svg(fig, &written.svg, &prov)?;
    let image = |path: &Path, bytes: &[u8]| ImageRecord {
        file: path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        sha256: crate::sha256::sha256_hex(bytes),
    };
    // The sidecar `STEM.json`: the provenance with the images. The page
    // reads it back as a `Provenance`, which refuses a field chain-report
    // does not write.
    let sidecar = Provenance {
        images: vec![
            image(&written.png, &png),
            image(&written.svg, svg.as_bytes()),
        ],
        ..prov
    };
    let json = serde_json::to_string_pretty(&sidecar).expect("provenance serialises") + "\n";
    write_atomic(&written.png, &png)?;
    write_atomic(&written.svg, svg.as_bytes())?;
    write_atomic(&written.json, json.as_bytes())?;
    Ok(written)
}

/// `out/fig1/fig1.png` → `out/fig1/fig1`; other names unchanged.
fn strip_known_ext(stem: &Path) -> PathBuf {
    match stem.extension().and_then(|e| e.to_str()) {
        Some("png" | "svg") => stem.with_extension(""),
        _ => stem.to_path_buf(),
    }
}

/// Writes `bytes` to `path` through a temporary file and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut out = OutputTarget::File(path.to_path_buf()).open()?;
    out.write_all(bytes).map_err(|e| Error::file(path, e))?;
    out.commit()?;
    Ok(())
}

fn render_png(fig: &impl Figure, path: &Path, prov: &Provenance) -> Result<Vec<u8>> {
    let (w, h) = fig.size();
    let mut buf = vec![255u8; (w as usize) * (h as usize) * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        let mut raster = Raster::default();
        fig.draw(&root, &mut raster).map_err(|p| Error::Draw {
            path: path.into(),
            problem: p,
        })?;
        root.present().map_err(|e| draw_err(path, e))?;
    }
    let text = serde_json::to_string(prov).expect("provenance serialises");
    encode_png(&buf, w, h, &[("chain-report", &text)]).map_err(|e| Error::Draw {
        path: path.into(),
        problem: format!("PNG encoding failed: {e}"),
    })
}

/// Encodes an RGB8 buffer as PNG with optional text chunks.
pub fn encode_png(
    rgb: &[u8],
    w: u32,
    h: u32,
    texts: &[(&str, &str)],
) -> Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        for (k, v) in texts {
            enc.add_itxt_chunk((*k).to_string(), (*v).to_string())?;
        }
        let mut writer = enc.write_header()?;
        writer.write_image_data(rgb)?;
        writer.finish()?;
    }
    Ok(out)
}

/// Draws `fig` as SVG in memory (`path` names it in errors), with the
/// provenance comment of `prov`: what [`write_figure`] writes as
/// `STEM.svg`.
pub fn render_svg(fig: &impl Figure, path: &Path, prov: &Provenance) -> Result<String> {
    let (w, h) = check_size(fig)?;
    let mut s = String::new();
    let mut raster = Raster {
        deferred: true,
        images: Vec::new(),
    };
    {
        let root = SVGBackend::with_string(&mut s, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        fig.draw(&root, &mut raster).map_err(|p| Error::Draw {
            path: path.into(),
            problem: p,
        })?;
        root.present().map_err(|e| draw_err(path, e))?;
    }
    for (idx, img) in raster.images.iter().enumerate() {
        let marker = format!("{MARKER}{idx}\n");
        let at = s.find(&marker).ok_or_else(|| Error::Draw {
            path: path.into(),
            problem: format!("raster marker {idx} missing from the SVG"),
        })?;
        let start = s[..at]
            .rfind("<text")
            .expect("marker inside a text element");
        let end = at + marker.len() + s[at + marker.len()..].find("</text>\n").expect("closed") + 8;
        let png = encode_png(&img.rgb, img.width, img.height, &[]).map_err(|e| Error::Draw {
            path: path.into(),
            problem: format!("PNG encoding failed: {e}"),
        })?;
        let element = format!(
            "<image x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" preserveAspectRatio=\"none\" style=\"image-rendering:pixelated;image-rendering:crisp-edges\" href=\"data:image/png;base64,{}\"/>\n",
            img.x,
            img.y,
            img.w,
            img.h,
            base64(&png)
        );
        s.replace_range(start..end, &element);
    }
    // Provenance right after the root element's opening tag.
    let comment = format!("<!-- {} -->\n", prov.comment_line());
    match s.find(">\n") {
        Some(i) => s.insert_str(i + 2, &comment),
        None => s.insert_str(0, &comment),
    }
    Ok(s)
}

fn draw_err<E: std::error::Error + Send + Sync>(path: &Path, e: DrawingAreaErrorKind<E>) -> Error {
    Error::Draw {
        path: path.into(),
        problem: e.to_string(),
    }
}

/// Standard base64 with padding.
pub fn base64(bytes: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        out.push(T[(n >> 18) as usize & 63] as char);
        out.push(T[(n >> 12) as usize & 63] as char);
        out.push(if chunk.len() > 1 {
            T[(n >> 6) as usize & 63] as char
        } else {
            '='
        });
        out.push(if chunk.len() > 2 {
            T[n as usize & 63] as char
        } else {
            '='
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_known_answers() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foo"), "Zm9v");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
    }

    #[test]
    fn comments_never_hold_double_dash() {
        assert_eq!(xml_comment_safe("a--b---c-"), "a- -b- - -c- ");
        assert!(!xml_comment_safe("----").contains("--"));
        assert_eq!(xml_comment_safe("in:\x1b-\x00-"), "in:- - ");
    }

    #[test]
    fn stems_keep_dots() {
        assert_eq!(
            with_ext(Path::new("out/fig1/fig1.v2"), "png"),
            PathBuf::from("out/fig1/fig1.v2.png")
        );
        assert_eq!(strip_known_ext(Path::new("a/b.png")), PathBuf::from("a/b"));
    }
}
