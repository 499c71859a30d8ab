//! Maxwell–Boltzmann (one-dimensional Gaussian) fit to a velocity
//! histogram (Fig. 6):
//! y = norm/(√(2π)·s)·exp(−(v − mean)²/(2 s²)), with s² = k_BT/m.
//!
//! For a density (`density_per_mm_per_us`, which integrates to 1) `norm`
//! comes out ≈ 1; for counts it is count × bin width. With the reference
//! mass m (the `mass_ref_mg` column of `chain-analyze velocities`, or
//! `--mass-mg`) the fit gives k_BT = m s², and with N grains the kinetic
//! energy N·k_BT/2 that equipartition predicts in 1D, compared with the
//! measured ⟨Σ m v²/2⟩ (the `mean_kinetic_mg_mm2_per_us2` column).

use std::f64::consts::PI;

use chain_io::tables::velocities;

use crate::data::Data;
use crate::error::{Error, Result};
use crate::model::{Derived, Model, ParamSpec, Start, unit_of};
use crate::models::line::{checked, span_and_scale};
use crate::table::Table;

/// The columns `chain-fit maxwell` fits by default: the histogram of
/// `chain-analyze velocities`.
pub const DEFAULT_COLUMNS: (&str, &str) = (
    velocities::col::v_mid_mm_per_us,
    velocities::col::density_per_mm_per_us,
);

/// Columns of `chain-analyze velocities` read when present: the reference
/// mass and the measured mean kinetic energy.
pub const OPTIONAL_COLUMNS: [&str; 2] = [
    velocities::col::mass_ref_mg,
    velocities::col::mean_kinetic_mg_mm2_per_us2,
];

/// What the command line says about a Maxwell–Boltzmann fit; what it
/// leaves open comes from each input ([`MaxwellOptions::build`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MaxwellOptions {
    /// As [`Maxwell::zero_mean`].
    pub zero_mean: bool,
    /// As [`Maxwell::mass_mg`].
    pub mass_mg: Option<f64>,
    /// As [`Maxwell::grains`].
    pub grains: Option<u32>,
    /// As [`Maxwell::mean_kinetic`].
    pub mean_kinetic: Option<f64>,
}

impl MaxwellOptions {
    /// The model for one input: the mass from the options, else the
    /// `mass_ref_mg` column, else the run's grain mass if all grains have
    /// it (to 1e-12); N from the options, else `chain.run`; the mean
    /// kinetic energy from the options, else its column.
    pub fn build(&self, x_column: &str, y_column: &str, input: Option<&Table>) -> Maxwell {
        let run = input.and_then(|t| t.run.as_ref());
        let run_mass = run.and_then(|r| {
            let masses = r.masses_mg();
            let first = *masses.first()?;
            masses
                .iter()
                .all(|&v| (v - first).abs() <= 1e-12 * first.abs())
                .then_some(first)
        });
        let column = |name: &str| input.and_then(|t| t.first_number(name));
        let mut m = Maxwell::new(x_column, y_column, self.zero_mean);
        m.mass_mg = self
            .mass_mg
            .or_else(|| column(velocities::col::mass_ref_mg))
            .or(run_mass);
        m.grains = self.grains.or_else(|| run.map(|r| r.grain_count));
        m.mean_kinetic = self
            .mean_kinetic
            .or_else(|| column(velocities::col::mean_kinetic_mg_mm2_per_us2));
        m
    }

    /// Refuses what the command line gives that is not a positive number:
    /// a mass, a grain count or a mean kinetic energy of NaN, ±inf, 0 or
    /// less would make k_BT and the ratio meaningless.
    pub fn check(&self) -> Result<()> {
        for (flag, v) in [
            ("--mass-mg", self.mass_mg),
            ("--mean-kinetic", self.mean_kinetic),
        ] {
            if let Some(v) = v
                && !(v.is_finite() && v > 0.0)
            {
                return Err(Error::Usage(format!(
                    "{flag} {v}: expected a positive number"
                )));
            }
        }
        if self.grains == Some(0) {
            return Err(Error::Usage("--grains 0: expected at least 1 grain".into()));
        }
        Ok(())
    }

    /// The options a result records in its settings ([`Model::settings`]).
    pub fn from_settings(settings: &serde_json::Value) -> MaxwellOptions {
        MaxwellOptions {
            zero_mean: settings
                .get("zero_mean")
                .and_then(|z| z.as_bool())
                .unwrap_or(false),
            mass_mg: settings.get("mass_mg").and_then(|v| v.as_f64()),
            grains: settings
                .get("grains")
                .and_then(|v| v.as_u64())
                .and_then(|g| u32::try_from(g).ok()),
            mean_kinetic: settings
                .get("mean_kinetic_mg_mm2_per_us2")
                .and_then(|v| v.as_f64()),
        }
    }
}

/// The Maxwell–Boltzmann (Gaussian) velocity distribution model.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Maxwell {
    /// The unit of x, from the x column's name.
    pub x_unit: String,
    /// The unit of y, from the y column's name.
    pub y_unit: String,
    /// Fix the mean at 0 (two parameters) instead of fitting it.
    pub zero_mean: bool,
    /// Reference grain mass m (mg) for k_BT = m s².
    pub mass_mg: Option<f64>,
    /// Number of grains N for N·k_BT/2.
    pub grains: Option<u32>,
    /// Measured ⟨Σ m v²/2⟩ (mg·mm²/µs²) to compare with.
    pub mean_kinetic: Option<f64>,
}

impl Maxwell {
    /// The model for x in `x_column` and y in `y_column`, its mean fixed at
    /// 0 when `zero_mean`; no mass, N or measured energy.
    pub fn new(x_column: &str, y_column: &str, zero_mean: bool) -> Self {
        Maxwell {
            x_unit: unit_of(x_column),
            y_unit: unit_of(y_column),
            zero_mean,
            ..Default::default()
        }
    }

    /// (norm, mean, s) from p.
    fn unpack(&self, p: &[f64]) -> (f64, f64, f64) {
        if self.zero_mean {
            (p[0], 0.0, p[1])
        } else {
            (p[0], p[1], p[2])
        }
    }

    fn s_index(&self) -> usize {
        if self.zero_mean { 1 } else { 2 }
    }
}

/// The Gaussian density times `norm`.
pub fn gaussian(v: f64, norm: f64, mean: f64, s: f64) -> f64 {
    let d = v - mean;
    norm / ((2.0 * PI).sqrt() * s) * (-d * d / (2.0 * s * s)).exp()
}

impl Model for Maxwell {
    fn name(&self) -> &'static str {
        "maxwell"
    }
    fn formula(&self) -> String {
        if self.zero_mean {
            "y = norm/(sqrt(2 pi) s) * exp(-x^2/(2 s^2)),  s = sigma_v".into()
        } else {
            "y = norm/(sqrt(2 pi) s) * exp(-(x - mean)^2/(2 s^2)),  s = sigma_v".into()
        }
    }
    fn fit_space(&self) -> &'static str {
        "linear"
    }
    fn params(&self) -> Vec<ParamSpec> {
        let mut v = vec![ParamSpec {
            name: "norm".into(),
            unit: format!("({})*({})", self.y_unit, self.x_unit),
            description: "area under the curve (1 for a density)".into(),
        }];
        if !self.zero_mean {
            v.push(ParamSpec {
                name: "mean".into(),
                unit: self.x_unit.clone(),
                description: "centre of the distribution (0 at rest)".into(),
            });
        }
        v.push(ParamSpec {
            name: "sigma_v".into(),
            unit: self.x_unit.clone(),
            description: "standard deviation s = sqrt(k_B T / m), > 0".into(),
        });
        v
    }
    fn prepare(&self, data: &Data, x_name: &str, y_name: &str) -> Result<Data> {
        // The mass and mean kinetic energy may come from the input's
        // columns: a value there that is not a positive number is bad input.
        for (what, v) in [
            ("the grain mass (mg)", self.mass_mg),
            ("the mean kinetic energy", self.mean_kinetic),
        ] {
            if let Some(v) = v
                && !(v.is_finite() && v > 0.0)
            {
                return Err(Error::data(
                    &data.input,
                    format!("{what} is {v}; expected a positive number"),
                ));
            }
        }
        if self.grains == Some(0) {
            return Err(Error::data(
                &data.input,
                "N = 0 grains; expected at least 1",
            ));
        }
        let k = if self.zero_mean { 2 } else { 3 };
        checked(data, x_name, y_name, k, "maxwell")
    }
    fn eval(&self, x: f64, p: &[f64]) -> f64 {
        let (n, m, s) = self.unpack(p);
        gaussian(x, n, m, s)
    }
    fn gradient(&self, x: f64, p: &[f64], out: &mut [f64]) {
        let (n, m, s) = self.unpack(p);
        let f = gaussian(x, n, m, s);
        let d = x - m;
        out[0] = if n != 0.0 {
            f / n
        } else {
            gaussian(x, 1.0, m, s)
        };
        let si = self.s_index();
        if !self.zero_mean {
            out[1] = f * d / (s * s);
        }
        out[si] = f * (d * d / (s * s * s) - 1.0 / s);
    }
    fn starts(&self, data: &Data) -> Result<Vec<Start>> {
        // Moments of the histogram (weights |y|), area by the trapezoid rule.
        let w: f64 = data.y.iter().map(|y| y.abs()).sum();
        let mean = if self.zero_mean || w == 0.0 {
            0.0
        } else {
            data.x
                .iter()
                .zip(&data.y)
                .map(|(x, y)| x * y.abs())
                .sum::<f64>()
                / w
        };
        let var = if w == 0.0 {
            0.0
        } else {
            data.x
                .iter()
                .zip(&data.y)
                .map(|(x, y)| (x - mean).powi(2) * y.abs())
                .sum::<f64>()
                / w
        };
        let (span, _) = span_and_scale(data);
        let s = if var > 0.0 { var.sqrt() } else { span / 4.0 };
        let area: f64 = data
            .x
            .windows(2)
            .zip(data.y.windows(2))
            .map(|(x, y)| 0.5 * (y[0] + y[1]) * (x[1] - x[0]))
            .sum();
        let norm = if area != 0.0 { area } else { 1.0 };
        let p = if self.zero_mean {
            vec![norm, s]
        } else {
            vec![norm, mean, s]
        };
        Ok(vec![Start::new("moments", p)])
    }
    fn scales(&self, data: &Data, start: &[f64]) -> Vec<f64> {
        let (span, _) = span_and_scale(data);
        let s = start[self.s_index()].abs().max(1e-6 * span);
        if self.zero_mean {
            vec![start[0].abs().max(f64::MIN_POSITIVE), s]
        } else {
            vec![start[0].abs().max(f64::MIN_POSITIVE), s, s]
        }
    }
    fn canonical(&self, p: &mut [f64]) {
        let si = self.s_index();
        p[si] = p[si].abs();
    }
    fn derived(&self, p: &[f64], cov: &[Vec<f64>]) -> Vec<Derived> {
        let si = self.s_index();
        let s = p[si];
        let se_s = cov[si][si].max(0.0).sqrt();
        let mut out = Vec::new();
        let Some(m) = self.mass_mg else {
            return out;
        };
        let kbt = m * s * s;
        let se_kbt = 2.0 * m * s * se_s;
        out.push(Derived {
            name: "kbt_mg_mm2_per_us2".into(),
            value: kbt,
            stderr: Some(se_kbt),
            unit: "mg_mm2_per_us2".into(),
            description: format!("k_B T = m sigma_v^2 with m = {m} mg"),
        });
        if let Some(n) = self.grains {
            let k = n as f64 * kbt / 2.0;
            out.push(Derived {
                name: "kinetic_from_t_mg_mm2_per_us2".into(),
                value: k,
                stderr: Some(n as f64 * se_kbt / 2.0),
                unit: "mg_mm2_per_us2".into(),
                description: format!("N k_B T / 2 with N = {n} (1D equipartition)"),
            });
            if let Some(kin) = self.mean_kinetic {
                out.push(Derived {
                    name: "mean_kinetic_mg_mm2_per_us2".into(),
                    value: kin,
                    stderr: None,
                    unit: "mg_mm2_per_us2".into(),
                    description: "measured <sum m v^2/2> over the histogram's time range".into(),
                });
                if kin > 0.0 {
                    out.push(Derived {
                        name: "kinetic_ratio".into(),
                        value: k / kin,
                        stderr: Some(n as f64 * se_kbt / 2.0 / kin),
                        unit: "1".into(),
                        description: "(N k_B T / 2) / <sum m v^2/2>: 1 at equipartition".into(),
                    });
                }
            }
        }
        out
    }
    fn warnings(&self, data: &Data, p: &[f64], _se: &[f64]) -> Vec<String> {
        let mut w = Vec::new();
        let s = p[self.s_index()];
        let (x0, x1) = (data.x[0], data.x[data.len() - 1]);
        if self.mass_mg.is_none() {
            w.push(
                "no grain mass (column mass_ref_mg, equal masses in chain.run, or --mass-mg): \
                 k_B T is not derived"
                    .into(),
            );
        }
        if 3.0 * s > (x1 - x0) {
            w.push("sigma_v is wider than a third of the histogram: its tails are cut".into());
        }
        w
    }
    fn legend(&self, r: &crate::result::FitResult) -> String {
        match r.value("kbt_mg_mm2_per_us2") {
            Some(t) => format!(
                "Maxwell–Boltzmann, k_BT = {}",
                chain_io::numfmt::short_number(t)
            ),
            None => format!("Maxwell–Boltzmann, σ_v = {}", r.value_with_error("sigma_v")),
        }
    }
    fn settings(&self) -> serde_json::Value {
        serde_json::json!({
            "zero_mean": self.zero_mean,
            "mass_mg": self.mass_mg,
            "grains": self.grains,
            "mean_kinetic_mg_mm2_per_us2": self.mean_kinetic,
        })
    }
}
