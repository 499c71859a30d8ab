//! The JSON a fit writes (`chain-fit/2`), and the mapping that reads the
//! files of `chain-fit/1` into it ([`upgrade_v1`]).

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

/// Version tag of the result format this chain-fit writes.
pub const SCHEMA: &str = "chain-fit/2";

/// The earlier version, which [`FitResult::read`] still reads
/// ([`upgrade_v1`]): `stderr` was the classical error and the members'
/// jackknife sat beside it as `stderr_members`.
pub const SCHEMA_V1: &str = "chain-fit/1";

/// Where a `stderr` comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StderrKind {
    /// The delete-one-member jackknife over an ensemble's members: the
    /// members' scatter, which holds the correlation of each member's
    /// residuals in time.
    MembersJackknife,
    /// s²(JᵀJ)⁻¹ of one series: assumes independent residuals of equal
    /// variance (optimistic for a chaotic run's time series).
    Classical,
    /// (JᵀWJ)⁻¹ of a weighted fit, the given errors taken as exact.
    Weights,
}

impl StderrKind {
    /// The name the JSON writes (`members-jackknife`, `classical`,
    /// `weights`).
    pub fn as_str(self) -> &'static str {
        match self {
            StderrKind::MembersJackknife => "members-jackknife",
            StderrKind::Classical => "classical",
            StderrKind::Weights => "weights",
        }
    }
}

/// A fitted parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParamValue {
    /// The fitted value.
    #[serde(deserialize_with = "f64_or_nan")]
    pub value: f64,
    /// The most honest standard error the fit has: the members' jackknife
    /// when the input was an ensemble and every refit converged, else the
    /// classical one ([`ParamValue::stderr_kind`] says which).
    #[serde(deserialize_with = "f64_or_nan")]
    pub stderr: f64,
    /// Which error `stderr` is.
    pub stderr_kind: StderrKind,
    /// sqrt of the diagonal of `covariance`: s²(JᵀJ)⁻¹, which assumes
    /// independent residuals of equal variance, or (JᵀWJ)⁻¹ of a weighted
    /// fit (the given errors taken as exact). See [`Uncertainty`].
    #[serde(deserialize_with = "f64_or_nan")]
    pub stderr_classical: f64,
    /// Unit, in the toolkit's spelling.
    pub unit: String,
    /// What the parameter is, in words.
    pub description: String,
}

/// A quantity derived from the parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DerivedValue {
    /// Its value at the fitted parameters.
    #[serde(deserialize_with = "f64_or_nan")]
    pub value: f64,
    /// As [`ParamValue::stderr`]: the members' jackknife of the quantity
    /// (computed for every leave-one-member-out fit) where there is one,
    /// else the delta method's classical error; null when neither exists.
    pub stderr: Option<f64>,
    /// Which error `stderr` is.
    pub stderr_kind: StderrKind,
    /// The delta method on the classical covariance (null where the model
    /// gives none).
    pub stderr_classical: Option<f64>,
    /// Unit, in the toolkit's spelling.
    pub unit: String,
    /// What the quantity is, in words.
    pub description: String,
}

/// Where the standard errors come from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Uncertainty {
    /// `classical` (s²(JᵀJ)⁻¹: independent residuals of equal variance),
    /// `weights` (a weighted fit: (JᵀWJ)⁻¹ from the given errors) or
    /// `jackknife` (an ensemble: `stderr` from the members' scatter,
    /// `stderr_classical` as above; each value's `stderr_kind` says which
    /// its `stderr` is, classical where the jackknife failed).
    pub method: String,
    /// K, the members whose mean series was fitted (absent: one series).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub members: Option<u32>,
    /// The column of the errors of a weighted fit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub err_column: Option<String>,
    /// The jackknife covariance of the parameters (rows and columns in
    /// `parameter_order`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub covariance_members: Option<Vec<Vec<f64>>>,
    /// The leave-one-member-out refits: how many, how many converged, and
    /// their iterations together.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refits: Option<Refits>,
    /// What the errors mean, in words.
    pub note: String,
}

impl Default for Uncertainty {
    fn default() -> Self {
        Uncertainty::classical()
    }
}

impl Uncertainty {
    /// s²(JᵀJ)⁻¹ of one series.
    pub fn classical() -> Uncertainty {
        Uncertainty {
            method: "classical".into(),
            members: None,
            err_column: None,
            covariance_members: None,
            refits: None,
            note: CLASSICAL_NOTE.into(),
        }
    }
}

/// What `stderr` of an unweighted fit assumes.
pub const CLASSICAL_NOTE: &str = "stderr = sqrt(diag(s²(JᵀJ)⁻¹)) assumes independent residuals of \
                                  equal variance; for a time series of a chaotic run they are \
                                  correlated and the errors are optimistic";

/// The leave-one-member-out refits of a jackknife.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Refits {
    /// How many (K, one per member left out).
    pub count: u32,
    /// How many converged.
    pub converged: u32,
    /// Their iterations together.
    pub iterations: u64,
}

/// The coarse stage of a start.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CoarseStage {
    /// How it ended (`converged`, …).
    pub outcome: String,
    /// Its iterations.
    pub iterations: u64,
    /// Its cost evaluations.
    pub evaluations: u64,
}

/// One start of the solver, as the result reports it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StartRecord {
    /// `data`, `grid`, `two-point`, `moments`, `optimum` (a refit from a
    /// known solution), …
    pub name: String,
    /// The starting values.
    pub start: BTreeMap<String, f64>,
    /// `converged`, `stalled`, `diverged`, `max-iters` or `error`.
    pub outcome: String,
    /// The test that stopped it, or what went wrong.
    pub termination: String,
    /// Iterations: each one evaluation of the residuals, Jᵀr and JᵀJ at a
    /// trial point.
    pub iterations: u64,
    /// Evaluations: the iterations plus the one at the start.
    pub evaluations: u64,
    /// ½Σr² at its end in the solver's scaled units (comparable between the
    /// starts of one fit; null for an error).
    pub cost: Option<f64>,
    /// The coarse stage on binned points (fits of more than 8192 points):
    /// its outcome, iterations and evaluations, each on ≤ 2048 points.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coarse: Option<CoarseStage>,
    /// The start whose solution is reported.
    pub chosen: bool,
}

/// The fit's goodness, in the fit space.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Statistics {
    /// n, the points fitted.
    pub n_points: usize,
    /// p, the parameters fitted.
    pub n_parameters: usize,
    /// n − p.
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
    /// A weighted fit: χ² = Σ ((y − f)/err)², in the fit space.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chi_squared: Option<f64>,
    /// χ²/(n − p): about 1 when the model fits within the errors.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chi_squared_reduced: Option<f64>,
}

/// The x range: what was asked for and what the fitted points span (in
/// the input's x, before any log).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FittedRange {
    /// The lower end of `--range` (`None`: open).
    pub requested_lo: Option<f64>,
    /// The upper end of `--range` (`None`: open).
    pub requested_hi: Option<f64>,
    /// The smallest x fitted.
    #[serde(deserialize_with = "f64_or_nan")]
    pub x_first: f64,
    /// The largest x fitted.
    #[serde(deserialize_with = "f64_or_nan")]
    pub x_last: f64,
    /// Points in the range before the envelope.
    pub n_selected: usize,
    /// Window width of the envelope (x units), if one was used.
    pub envelope_width: Option<f64>,
}

/// How the solver ran.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolverReport {
    /// The method, in words.
    pub method: String,
    /// Whether the chosen start converged.
    pub converged: bool,
    /// The stopping test of the chosen start (`gtol: …`, `ftol: …`,
    /// argmin's `Maximum number of iterations reached`, `stalled: …`).
    pub termination: String,
    /// Iterations of every start together on every point (one evaluation
    /// of r, Jᵀr and JᵀJ each); each start's, and its coarse stage on
    /// binned points, are in `starts`.
    pub iterations: u64,
    /// Evaluations of every start together (each start's iterations + 1).
    pub cost_evaluations: u64,
    /// How many starts were solved.
    pub starts_tried: usize,
    /// The start the reported solution came from.
    pub start: BTreeMap<String, f64>,
    /// Every start tried, in order.
    #[serde(default)]
    pub starts: Vec<StartRecord>,
}

/// Where the input came from: the simulator's run record and every stage
/// since, this fit last.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Provenance {
    /// The input's name.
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
    /// The column.
    pub column: String,
    /// Its value in the selected rows.
    pub value: String,
}

/// One fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitResult {
    /// [`SCHEMA`] (`chain-fit/2`).
    pub schema: String,
    /// The model's name (`erfc`, `powerlaw`, …).
    pub model: String,
    /// The model's formula, in words.
    pub formula: String,
    /// `linear` or `log10-log10`: where residuals, RSS and R² are taken.
    pub fit_space: String,
    /// The x column.
    pub x_column: String,
    /// The y column.
    pub y_column: String,
    /// The input's name.
    pub input: String,
    /// The `--where` and `--group-by` values that selected its rows.
    pub selection: Vec<GroupKey>,
    /// Parameter names in the model's order.
    pub parameter_order: Vec<String>,
    /// The fitted parameters, by name.
    pub parameters: BTreeMap<String, ParamValue>,
    /// cov = s²(JᵀJ)⁻¹, rows and columns in `parameter_order`.
    #[serde(deserialize_with = "matrix_or_nan")]
    pub covariance: Vec<Vec<f64>>,
    /// The derived quantities, by name.
    pub derived: BTreeMap<String, DerivedValue>,
    /// The fit's goodness.
    pub statistics: Statistics,
    /// The x range fitted.
    pub range: FittedRange,
    /// How the solver ran.
    pub solver: SolverReport,
    /// Where the standard errors come from (absent in results written
    /// before it existed: classical).
    #[serde(default)]
    pub uncertainty: Uncertainty,
    /// The model's settings ([`Model::settings`](crate::Model::settings)).
    pub settings: serde_json::Value,
    /// What the fit warned about, one line each.
    pub warnings: Vec<String>,
    /// Where the input came from.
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

    /// The standard error of a parameter or derived quantity by name: the
    /// honest one (`stderr`: the members' jackknife where there is one).
    pub fn stderr(&self, name: &str) -> Option<f64> {
        self.parameters
            .get(name)
            .map(|p| p.stderr)
            .or_else(|| self.derived.get(name).and_then(|d| d.stderr))
    }

    /// Where [`FitResult::stderr`] of `name` comes from.
    pub fn stderr_kind(&self, name: &str) -> Option<StderrKind> {
        self.parameters
            .get(name)
            .map(|p| p.stderr_kind)
            .or_else(|| self.derived.get(name).map(|d| d.stderr_kind))
    }

    /// The classical standard error (s²(JᵀJ)⁻¹, or a weighted fit's
    /// (JᵀWJ)⁻¹) of a parameter or derived quantity.
    pub fn stderr_classical(&self, name: &str) -> Option<f64> {
        self.parameters
            .get(name)
            .map(|p| p.stderr_classical)
            .or_else(|| self.derived.get(name).and_then(|d| d.stderr_classical))
    }

    /// The members' jackknife standard error, if `stderr` is one.
    pub fn stderr_members(&self, name: &str) -> Option<f64> {
        (self.stderr_kind(name) == Some(StderrKind::MembersJackknife))
            .then(|| self.stderr(name))
            .flatten()
    }
}

/// Maps a `chain-fit/1` document onto the fields of `chain-fit/2`, in
/// place (the `schema` stays `chain-fit/1`, so a reader still knows what
/// the file is): each value's `stderr` (classical in /1) becomes
/// `stderr_classical`, and `stderr` is the old `stderr_members` where that
/// was a number (`stderr_kind` `members-jackknife`), else the classical one
/// (`classical`, or `weights` for a weighted fit); the solver's repeated
/// fields (`status`, `total_iterations`, `total_evaluations`) are dropped
/// (`converged`, `iterations`, `cost_evaluations` held the same numbers).
/// A document of another shape is left for the typed reader to refuse.
pub fn upgrade_v1(doc: &mut serde_json::Value) {
    use serde_json::Value;
    let weighted = doc.pointer("/uncertainty/method").and_then(Value::as_str) == Some("weights");
    let plain = if weighted {
        StderrKind::Weights
    } else {
        StderrKind::Classical
    };
    for group in ["parameters", "derived"] {
        let Some(Value::Object(values)) = doc.get_mut(group) else {
            continue;
        };
        for v in values.values_mut() {
            let Value::Object(v) = v else { continue };
            let classical = v.remove("stderr").unwrap_or(Value::Null);
            let members = v.remove("stderr_members").filter(|m| m.is_number());
            let (stderr, kind) = match members {
                Some(m) => (m, StderrKind::MembersJackknife),
                None => (classical.clone(), plain),
            };
            v.insert("stderr".into(), stderr);
            v.insert("stderr_kind".into(), Value::from(kind.as_str()));
            v.insert("stderr_classical".into(), classical);
        }
    }
    if let Some(Value::Object(solver)) = doc.get_mut("solver") {
        for repeated in ["status", "total_iterations", "total_evaluations"] {
            solver.remove(repeated);
        }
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
            r#"{"value": 1.5, "stderr": null, "stderr_kind": "classical",
                "stderr_classical": null, "unit": "us", "description": ""}"#,
        )
        .unwrap();
        assert_eq!(p.value, 1.5);
        assert!(p.stderr.is_nan() && p.stderr_classical.is_nan());
        let back: ParamValue = serde_json::from_str(&serde_json::to_string(&p).unwrap()).unwrap();
        assert!(back.stderr.is_nan());
    }

    /// A /1 value with a jackknife reads with that as its `stderr`; one
    /// without (one member, or a failed jackknife) keeps the classical one,
    /// and a weighted fit's says so; the repeated solver fields go.
    #[test]
    fn v1_documents_map_onto_v2_fields() {
        let mut doc = serde_json::json!({
            "parameters": {
                "b": {"value": 1.0, "stderr": 0.1, "stderr_members": 0.4},
                "c": {"value": 2.0, "stderr": 0.2, "stderr_members": null}},
            "derived": {"a": {"value": 3.0, "stderr": null}},
            "solver": {"status": "converged", "converged": true, "iterations": 4,
                       "total_iterations": 4, "total_evaluations": 5, "cost_evaluations": 5}});
        upgrade_v1(&mut doc);
        let b = &doc["parameters"]["b"];
        assert_eq!(
            (b["stderr"].as_f64(), b["stderr_classical"].as_f64()),
            (Some(0.4), Some(0.1))
        );
        assert_eq!(b["stderr_kind"], "members-jackknife");
        let c = &doc["parameters"]["c"];
        assert_eq!(
            (c["stderr"].as_f64(), c["stderr_kind"].as_str()),
            (Some(0.2), Some("classical"))
        );
        assert!(c.get("stderr_members").is_none());
        assert!(doc["derived"]["a"]["stderr"].is_null());
        let solver = doc["solver"].as_object().unwrap();
        assert!(!solver.contains_key("status") && !solver.contains_key("total_iterations"));
        assert_eq!(solver["cost_evaluations"], 5);
        let mut weighted = serde_json::json!({"uncertainty": {"method": "weights"},
            "parameters": {"b": {"value": 1.0, "stderr": 0.1}}});
        upgrade_v1(&mut weighted);
        assert_eq!(weighted["parameters"]["b"]["stderr_kind"], "weights");
    }
}
