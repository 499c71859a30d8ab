//! The JSON a fit writes (`chain-fit/1`).

use std::collections::BTreeMap;

use chain_io::{RunRecord, StageRecord};
use serde::{Deserialize, Serialize};

/// JSON has no NaN: serde_json writes a NaN (an undefined R², a standard
/// error of a singular fit) as `null`, so `null` reads back as NaN.
fn f64_or_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

fn matrix_or_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<Vec<f64>>, D::Error> {
    let m = Vec::<Vec<Option<f64>>>::deserialize(d)?;
    Ok(m.into_iter()
        .map(|row| row.into_iter().map(|v| v.unwrap_or(f64::NAN)).collect())
        .collect())
}

/// Version tag of the result format.
pub const SCHEMA: &str = "chain-fit/1";

/// A fitted parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParamValue {
    #[serde(deserialize_with = "f64_or_nan")]
    pub value: f64,
    /// sqrt of the diagonal of cov = s²(JᵀJ)⁻¹.
    #[serde(deserialize_with = "f64_or_nan")]
    pub stderr: f64,
    pub unit: String,
    pub description: String,
}

/// A quantity derived from the parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DerivedValue {
    #[serde(deserialize_with = "f64_or_nan")]
    pub value: f64,
    pub stderr: Option<f64>,
    pub unit: String,
    pub description: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Statistics {
    pub n_points: usize,
    pub n_parameters: usize,
    pub dof: usize,
    /// Σ (y − f)², in the fit space.
    #[serde(deserialize_with = "f64_or_nan")]
    pub rss: f64,
    /// Σ (y − ȳ)², in the fit space.
    #[serde(deserialize_with = "f64_or_nan")]
    pub tss: f64,
    /// 1 − RSS/TSS.
    #[serde(deserialize_with = "f64_or_nan")]
    pub r_squared: f64,
    /// s = sqrt(RSS/(n − p)).
    #[serde(deserialize_with = "f64_or_nan")]
    pub residual_std: f64,
}

/// The x range: what was asked for and what the fitted points span (in
/// the input's x, before any log).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FittedRange {
    pub requested_lo: Option<f64>,
    pub requested_hi: Option<f64>,
    #[serde(deserialize_with = "f64_or_nan")]
    pub x_first: f64,
    #[serde(deserialize_with = "f64_or_nan")]
    pub x_last: f64,
    /// Points in the range before the envelope.
    pub n_selected: usize,
    /// Window width of the envelope (x units), if one was used.
    pub envelope_width: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolverReport {
    pub method: String,
    /// `converged` or `not-converged`.
    pub status: String,
    pub converged: bool,
    /// argmin's termination reason (or ours, for a stall).
    pub termination: String,
    pub iterations: u64,
    pub cost_evaluations: u64,
    pub starts_tried: usize,
    /// The start the reported solution came from.
    pub start: BTreeMap<String, f64>,
}

/// Where the input came from: the simulator's run record and every stage
/// since, this fit last.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Provenance {
    pub input: String,
    /// `chain.run` of the input (null if it had none, e.g. a `collect`
    /// table of many runs).
    pub run: Option<RunRecord>,
    /// `chain.stages` of the input, then this fit's stage record.
    pub stages: Vec<StageRecord>,
    /// The input's other key-value metadata (e.g. `chain.analyze.result`,
    /// or `chain.fit.inputs` of a sweep table), parsed where it is JSON.
    #[serde(default)]
    pub metadata: BTreeMap<String, serde_json::Value>,
}

/// A selection of rows by one column's value (`--where`, `--group-by`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupKey {
    pub column: String,
    pub value: String,
}

/// One fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitResult {
    pub schema: String,
    pub model: String,
    pub formula: String,
    /// `linear` or `log10-log10`: where residuals, RSS and R² are taken.
    pub fit_space: String,
    pub x_column: String,
    pub y_column: String,
    pub input: String,
    pub selection: Vec<GroupKey>,
    /// Parameter names in the model's order.
    pub parameter_order: Vec<String>,
    pub parameters: BTreeMap<String, ParamValue>,
    /// cov = s²(JᵀJ)⁻¹, rows and columns in `parameter_order`.
    #[serde(deserialize_with = "matrix_or_nan")]
    pub covariance: Vec<Vec<f64>>,
    pub derived: BTreeMap<String, DerivedValue>,
    pub statistics: Statistics,
    pub range: FittedRange,
    pub solver: SolverReport,
    pub settings: serde_json::Value,
    pub warnings: Vec<String>,
    pub provenance: Provenance,
}

impl FitResult {
    /// Value of a parameter or derived quantity by name.
    pub fn value(&self, name: &str) -> Option<f64> {
        self.parameters
            .get(name)
            .map(|p| p.value)
            .or_else(|| self.derived.get(name).map(|d| d.value))
    }

    /// Standard error of a parameter or derived quantity by name.
    pub fn stderr(&self, name: &str) -> Option<f64> {
        self.parameters
            .get(name)
            .map(|p| p.stderr)
            .or_else(|| self.derived.get(name).and_then(|d| d.stderr))
    }
}

impl FitResult {
    /// Writes the result as pretty JSON: a file appears only when complete;
    /// `-` is standard output (a failure there is an I/O error naming `-`).
    pub fn write(&self, target: &chain_io::OutputTarget) -> crate::Result<()> {
        use std::io::Write;
        let name = target.display_name();
        let text = serde_json::to_string_pretty(self).map_err(|e| crate::Error::Output {
            path: name.clone(),
            problem: format!("cannot serialise the result ({e})"),
        })?;
        let mut out = target.open()?;
        out.write_all(text.as_bytes())
            .and_then(|_| out.write_all(b"\n"))
            .map_err(|e| crate::Error::io(name, e))?;
        out.commit()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A NaN written as `null` (an R² of a constant fit, a stderr of a
    /// singular one) reads back as NaN instead of failing the reader.
    #[test]
    fn null_numbers_read_back_as_nan() {
        let p: ParamValue = serde_json::from_str(
            r#"{"value": 1.5, "stderr": null, "unit": "us", "description": ""}"#,
        )
        .unwrap();
        assert_eq!(p.value, 1.5);
        assert!(p.stderr.is_nan());
        let back: ParamValue = serde_json::from_str(&serde_json::to_string(&p).unwrap()).unwrap();
        assert!(back.stderr.is_nan());
    }
}
