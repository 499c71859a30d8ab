//! Drawing space–time heatmaps (Figs. 1, 2, 9): time on the horizontal
//! axis, grain on the vertical one, a logarithmic colour scale shared by
//! all panels, and one colour bar. The cells come binned
//! ([`crate::plot::heatmap`] reads and bins the tables).

use std::ops::Range;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::draw::limits;
use crate::figure::{Figure, Raster, RasterImage};
use crate::font::FAMILY;
use crate::style::{self, TimeUnit};

/// Colour maps, dark (low) to light (high).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ColorMapName {
    // No doc comment: clap would show it as the value's help in `--help`.
    #[allow(missing_docs)]
    Viridis,
    /// Blue–cyan–yellow–red, like the paper's figures.
    Jet,
    // No doc comment: clap would show it as the value's help in `--help`.
    #[allow(missing_docs)]
    Gray,
}

const VIRIDIS: [(u8, u8, u8); 8] = [
    (68, 1, 84),
    (70, 50, 127),
    (54, 92, 141),
    (39, 127, 143),
    (31, 162, 136),
    (74, 194, 110),
    (160, 219, 57),
    (254, 232, 37),
];
const JET: [(u8, u8, u8); 6] = [
    (0, 0, 131),
    (0, 60, 255),
    (0, 255, 255),
    (255, 255, 0),
    (255, 60, 0),
    (128, 0, 0),
];
const GRAY: [(u8, u8, u8); 2] = [(0, 0, 0), (255, 255, 255)];

impl ColorMapName {
    /// Colour of `f` in [0, 1] (clamped).
    pub fn at(self, f: f64) -> RGBColor {
        let stops: &[(u8, u8, u8)] = match self {
            ColorMapName::Viridis => &VIRIDIS,
            ColorMapName::Jet => &JET,
            ColorMapName::Gray => &GRAY,
        };
        let f = if f.is_finite() {
            f.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let pos = f * (stops.len() - 1) as f64;
        let i = (pos.floor() as usize).min(stops.len() - 2);
        let w = pos - i as f64;
        let mix = |a: u8, b: u8| (f64::from(a) * (1.0 - w) + f64::from(b) * w).round() as u8;
        let (a, b) = (stops[i], stops[i + 1]);
        RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
    }
}

/// One panel: a grid of `grains × bins` values (NaN where no sample fell).
#[derive(Debug, Clone)]
pub struct HeatPanel {
    /// Shown as "(a) title" above the panel.
    pub title: String,
    /// Start of the time axis, in µs.
    pub t0_us: f64,
    /// End of the time axis, in µs.
    pub t1_us: f64,
    /// The lowest grain shown (row 0).
    pub g0: i64,
    /// The highest grain shown (the last row).
    pub g1: i64,
    /// Time bins per row (columns of `cells`).
    pub bins: usize,
    /// Row `g − g0`, column `bin`.
    pub cells: Vec<f64>,
}

impl HeatPanel {
    /// Rows of the grid: one per grain from `g0` to `g1`.
    pub(crate) fn rows(&self) -> usize {
        (self.g1 - self.g0 + 1) as usize
    }

    /// The value of the cell at `row`, `bin` (NaN where no sample fell).
    pub(crate) fn get(&self, row: usize, bin: usize) -> f64 {
        self.cells[row * self.bins + bin]
    }

    /// Largest finite positive value.
    pub fn max(&self) -> f64 {
        self.cells
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// Heatmap panels in a grid with one colour bar.
#[derive(Debug, Clone)]
pub struct Heatmap {
    /// The figure title above all panels, if any.
    pub title: Option<String>,
    /// The panels, in reading order.
    pub panels: Vec<HeatPanel>,
    /// Panel letters in order (`abcd…` by default).
    pub letters: Vec<String>,
    /// Panels per row of the grid.
    pub cols: usize,
    /// Size of one panel in pixels (width, height).
    pub panel_size: (u32, u32),
    /// The unit the time axis is labelled in (the panels hold µs).
    pub time_unit: TimeUnit,
    /// log10 of the value at the bottom of the colour scale (the lowest colour).
    pub log_lo: f64,
    /// log10 of the value at the top of the colour scale (the highest colour).
    pub log_hi: f64,
    /// The colour map of the cells and the bar.
    pub colormap: ColorMapName,
    /// The colour bar's label (what the cells hold).
    pub value_label: String,
    /// The vertical axis' label.
    pub grain_label: String,
}

const BAR_W: u32 = 150;

impl Heatmap {
    fn rows(&self) -> usize {
        self.panels.len().div_ceil(self.cols.max(1)).max(1)
    }

    fn cols(&self) -> usize {
        self.cols.max(1).min(self.panels.len().max(1))
    }

    /// Colour of a value on the log scale (≤ 0 or NaN: the lowest colour).
    pub fn color_of(&self, v: f64) -> RGBColor {
        let f = if v > 0.0 {
            (v.log10() - self.log_lo) / (self.log_hi - self.log_lo)
        } else {
            0.0
        };
        self.colormap.at(f)
    }

    /// Default colour range: `decades` below the largest value of all panels.
    pub fn auto_range(panels: &[HeatPanel], decades: f64) -> (f64, f64) {
        let max = panels
            .iter()
            .map(HeatPanel::max)
            .fold(f64::NEG_INFINITY, f64::max);
        let hi = if max > 0.0 { max.log10().ceil() } else { 0.0 };
        (hi - decades.max(0.5), hi)
    }
}

impl Figure for Heatmap {
    fn size(&self) -> (u32, u32) {
        let title = if self.title.is_some() {
            style::TITLE_H
        } else {
            0
        };
        let cols = u32::try_from(self.cols()).unwrap_or(u32::MAX);
        let rows = u32::try_from(self.rows()).unwrap_or(u32::MAX);
        (
            cols.saturating_mul(self.panel_size.0).saturating_add(BAR_W),
            rows.saturating_mul(self.panel_size.1).saturating_add(title),
        )
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        raster: &mut Raster,
    ) -> Result<(), String> {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let area = match &self.title {
            Some(t) => root
                .titled(&style::printable(t), (FAMILY, style::TITLE_FONT))
                .map_err(err)?,
            None => root.clone(),
        };
        let (w, _) = area.dim_in_pixel();
        let (panels_area, bar_area) = area.split_horizontally(w.saturating_sub(BAR_W));
        let cells = panels_area.split_evenly((self.rows(), self.cols()));
        for (i, (p, cell)) in self.panels.iter().zip(cells.iter()).enumerate() {
            let letter = (self.panels.len() > 1)
                .then(|| self.letters.get(i).map(String::as_str))
                .flatten();
            self.draw_panel(cell, p, letter, raster)?;
        }
        self.draw_bar(&bar_area)
    }
}

impl Heatmap {
    fn draw_panel<DB: DrawingBackend>(
        &self,
        cell: &DrawingArea<DB, Shift>,
        p: &HeatPanel,
        letter: Option<&str>,
        raster: &mut Raster,
    ) -> Result<(), String> {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let k = self.time_unit.per_us();
        let (t0, t1) = (p.t0_us * k, p.t1_us * k);
        let (y0, y1) = (p.g0 as f64 - 0.5, p.g1 as f64 + 0.5);
        let place = letter.map(|l| format!("panel ({l}), ")).unwrap_or_default();
        limits::drawable(t0, t1, false).map_err(|e| format!("{place}time axis: {e}"))?;
        limits::drawable(y0, y1, false).map_err(|e| format!("{place}grain axis: {e}"))?;
        let mut builder = ChartBuilder::on(cell);
        builder
            .margin(10)
            .margin_right(20)
            .x_label_area_size(48)
            .y_label_area_size(60);
        let caption = style::caption(letter, &p.title);
        if !caption.is_empty() {
            builder.caption(&caption, (FAMILY, style::CAPTION_FONT));
        }
        let mut chart = builder.build_cartesian_2d(t0..t1, y0..y1).map_err(err)?;
        let rows = p.rows();
        let (px, py) = chart.plotting_area().get_pixel_range();
        let placed = raster.place(cell, || self.panel_image(p, px, py))?;
        if !placed {
            let dt = (t1 - t0) / p.bins as f64;
            chart
                .draw_series((0..rows).flat_map(|r| {
                    let g = (p.g0 + r as i64) as f64;
                    (0..p.bins).map(move |b| {
                        let c = self.color_of(p.get(r, b));
                        let xa = t0 + b as f64 * dt;
                        Rectangle::new([(xa, g - 0.5), (xa + dt, g + 0.5)], c.filled())
                    })
                }))
                .map_err(err)?;
        }
        let grains = p.g1 - p.g0 + 1;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(self.time_unit.label())
            .y_desc(style::printable(&self.grain_label))
            .x_labels(7)
            .y_labels(grains.clamp(2, 9) as usize)
            .x_label_formatter(&|v| style::tick(*v, false))
            .y_label_formatter(&|v| {
                if (v - v.round()).abs() < 1e-9 {
                    format!("{}", v.round() as i64)
                } else {
                    String::new()
                }
            })
            .label_style((FAMILY, style::TICK_FONT))
            .axis_desc_style((FAMILY, style::AXIS_FONT))
            .draw()
            .map_err(err)?;
        Ok(())
    }

    /// The panel's cells as an image, one pixel per cell (the highest grain
    /// in the top row), stretched over the plotting area's pixels `px`, `py`.
    fn panel_image(&self, p: &HeatPanel, px: Range<i32>, py: Range<i32>) -> RasterImage {
        let rows = p.rows();
        let mut rgb = Vec::with_capacity(rows * p.bins * 3);
        for r in (0..rows).rev() {
            for b in 0..p.bins {
                let c = self.color_of(p.get(r, b));
                rgb.extend_from_slice(&[c.0, c.1, c.2]);
            }
        }
        RasterImage {
            x: px.start,
            y: py.start,
            w: px.end - px.start,
            h: py.end - py.start,
            width: p.bins as u32,
            height: rows as u32,
            rgb,
        }
    }

    fn draw_bar<DB: DrawingBackend>(&self, bar: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let (lo, hi) = (self.log_lo, self.log_hi);
        limits::drawable(lo, hi, false)
            .map_err(|e| format!("colour bar (log10 of the values): {e}"))?;
        let (_, h) = bar.dim_in_pixel();
        let pad = (h / 8).min(120);
        let mut chart = ChartBuilder::on(bar)
            .margin_top(pad)
            .margin_bottom(pad)
            .margin_left(8)
            .margin_right(14)
            .right_y_label_area_size(92)
            .build_cartesian_2d(0.0..1.0, lo..hi)
            .map_err(err)?;
        let steps = 128;
        let dv = (hi - lo) / steps as f64;
        chart
            .draw_series((0..steps).map(|i| {
                let v = lo + (i as f64 + 0.5) * dv;
                let c = self.colormap.at((v - lo) / (hi - lo));
                Rectangle::new(
                    [(0.0, lo + i as f64 * dv), (1.0, lo + (i + 1) as f64 * dv)],
                    c.filled(),
                )
            }))
            .map_err(err)?;
        let decades = (hi - lo).round().max(1.0) as usize;
        chart
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_labels(decades + 1)
            .y_label_formatter(&|v| {
                if (v - v.round()).abs() < 1e-6 {
                    chain_io::numfmt::pow10(v.round() as i32)
                } else {
                    String::new()
                }
            })
            .y_desc(style::printable(&self.value_label))
            .label_style((FAMILY, style::TICK_FONT))
            .axis_desc_style((FAMILY, style::AXIS_FONT))
            .draw()
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(0.0, lo), (1.0, hi)],
                BLACK.stroke_width(1),
            )))
            .map_err(err)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colormap_ends_and_clamps() {
        assert_eq!(ColorMapName::Viridis.at(0.0), RGBColor(68, 1, 84));
        assert_eq!(ColorMapName::Viridis.at(1.0), RGBColor(254, 232, 37));
        assert_eq!(ColorMapName::Viridis.at(7.0), RGBColor(254, 232, 37));
        assert_eq!(ColorMapName::Gray.at(0.5), RGBColor(128, 128, 128));
    }

    #[test]
    fn log_scale_maps_decades() {
        let hm = Heatmap {
            title: None,
            panels: vec![],
            letters: vec![],
            cols: 1,
            panel_size: (100, 100),
            time_unit: TimeUnit::Ms,
            log_lo: -4.0,
            log_hi: 0.0,
            colormap: ColorMapName::Gray,
            value_label: String::new(),
            grain_label: String::new(),
        };
        assert_eq!(hm.color_of(1e-2), RGBColor(128, 128, 128));
        assert_eq!(hm.color_of(0.0), RGBColor(0, 0, 0));
        assert_eq!(hm.color_of(1e-9), RGBColor(0, 0, 0));
        assert_eq!(hm.color_of(10.0), RGBColor(255, 255, 255));
    }
}
