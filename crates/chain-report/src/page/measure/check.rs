//! The check of a measured value against the number the paper states or
//! the exact prediction: [`Check`] as the values file writes it, and the
//! [`Verdict`] it gives (the criterion, [`SE_LIMIT`] combined standard
//! errors, in one place: `Verdict::by_distance`).

use chain_io::numfmt::short_number;
use chain_physics::equilibrium::{VIRIAL_KINETIC_FRACTION, kappa_eq};
use serde::Deserialize;
use serde_json::Value;

use super::SE_LIMIT;
use super::values::{CheckSpec, entry_error};

/// The check's outcome.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Judgement {
    /// Within [`SE_LIMIT`] combined standard errors of the number (or inside the range).
    Agrees,
    /// Farther than that.
    Differs,
    /// Nothing to judge by: no stated number, or no standard error.
    Shown,
}

impl Judgement {
    /// The word on the page (also its CSS class).
    pub fn word(self) -> &'static str {
        match self {
            Judgement::Agrees => "agrees",
            Judgement::Differs => "differs",
            Judgement::Shown => "shown",
        }
    }
}

/// A value's verdict, and against what.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// Agrees, differs or shown.
    pub judgement: Judgement,
    /// The distance from the number (or the range's nearer end; 0 inside
    /// it) in combined standard errors, where there is one.
    pub distance_se: Option<f64>,
    /// "0.4 ± 2 s.e.", "within [lo, hi]", "no number stated", …
    pub why: String,
}

impl Verdict {
    /// The cell's text: `agrees (1.2 s.e.)`, `differs (3.1 s.e.)`, `shown`.
    pub fn text(&self) -> String {
        match (self.judgement, self.distance_se) {
            (Judgement::Shown, _) => "shown".to_owned(),
            (j, Some(d)) if d.is_finite() => format!("{} ({:.1} s.e.)", j.word(), d),
            (j, _) => j.word().to_owned(),
        }
    }

    /// Nothing to judge by, and `why`.
    pub(super) fn shown(why: impl Into<String>) -> Verdict {
        Verdict {
            judgement: Judgement::Shown,
            distance_se: None,
            why: why.into(),
        }
    }

    /// The rule, in one place: agrees within [`SE_LIMIT`] standard errors
    /// (`distance_se`), else differs.
    fn by_distance(distance_se: f64, why: String) -> Verdict {
        Verdict {
            judgement: if distance_se <= SE_LIMIT {
                Judgement::Agrees
            } else {
                Judgement::Differs
            },
            distance_se: Some(distance_se),
            why,
        }
    }
}

/// The number a value is checked against: given, or exact theory.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// A number (the paper's, or a prediction written out: 0.4, 0.6, 1).
    Number(f64),
    /// 5/9 (`chain_physics::equilibrium::VIRIAL_KINETIC_FRACTION`).
    VirialKineticFraction,
    /// κ_eq = √(8/(9N+10)) with N from the measured file's run record.
    KappaEq,
}

/// The check of a statement.
#[derive(Debug, Clone, PartialEq)]
pub enum Check {
    /// Within [`SE_LIMIT`] combined standard errors of a number (which may
    /// carry its own standard error, `stderr`, combined in quadrature).
    Target {
        /// The number.
        target: Target,
        /// Its own standard error (0 where none is given).
        stderr: f64,
    },
    /// Inside a range the paper states.
    Range {
        /// Its lower end.
        lo: f64,
        /// Its upper end (≥ `lo`).
        hi: f64,
    },
}

impl Check {
    /// A `check` object as JSON: `Ok(None)` when it names no number (the
    /// value is shown); an error names what is wrong with it.
    pub fn parse(check: &Value) -> std::result::Result<Option<Check>, String> {
        let spec = CheckSpec::deserialize(check).map_err(|e| {
            let e = entry_error(&e.to_string());
            if e.starts_with("check.") {
                e
            } else {
                format!("check: {e}")
            }
        })?;
        Check::from_spec(&spec)
    }

    /// The check `spec` states: `Ok(None)` when it names no number.
    pub fn from_spec(spec: &CheckSpec) -> std::result::Result<Option<Check>, String> {
        if let Some(r) = &spec.range {
            return match r[..] {
                [lo, hi] if lo <= hi => Ok(Some(Check::Range { lo, hi })),
                _ => Err("check.range: expected [lo, hi], two numbers with lo ≤ hi".into()),
            };
        }
        let target = match (spec.value, spec.exact.as_deref()) {
            (Some(v), None) => Target::Number(
                Some(v)
                    .filter(|v| v.is_finite())
                    .ok_or("check.value: expected a number")?,
            ),
            (None, Some(name)) => match name {
                "virial_kinetic_fraction" => Target::VirialKineticFraction,
                "kappa_eq" => Target::KappaEq,
                other => {
                    return Err(format!(
                        "check.exact: `{}` is none of virial_kinetic_fraction, kappa_eq",
                        chain_io::clip(other)
                    ));
                }
            },
            (Some(_), Some(_)) => return Err("check: give value or exact, not both".into()),
            (None, None) => return Ok(None),
        };
        let stderr = match spec.stderr {
            None => 0.0,
            Some(e) => Some(e)
                .filter(|e| e.is_finite() && *e >= 0.0)
                .ok_or("check.stderr: expected a number ≥ 0")?,
        };
        Ok(Some(Check::Target { target, stderr }))
    }

    /// The number a target stands for; `grains` is N of the measured run.
    fn number(target: &Target, grains: Option<u32>) -> Option<(f64, String)> {
        match target {
            Target::Number(v) => Some((*v, short_number(*v))),
            Target::VirialKineticFraction => Some((VIRIAL_KINETIC_FRACTION, "5/9".into())),
            Target::KappaEq => grains.filter(|n| *n > 0).map(|n| {
                let k = kappa_eq(n);
                (k, format!("κ_eq(N = {n}) = {}", short_number(k)))
            }),
        }
    }

    /// The verdict on `v` ± `e` (`e` its standard error, if it has one);
    /// `grains`: N of the measured run (for κ_eq).
    pub fn verdict(&self, v: f64, e: Option<f64>, grains: Option<u32>) -> Verdict {
        let e = e.filter(|e| e.is_finite() && *e > 0.0);
        if !v.is_finite() {
            return Verdict::shown("the value is not a number");
        }
        match self {
            Check::Range { lo, hi } => {
                let why = format!("within [{}, {}]", short_number(*lo), short_number(*hi));
                let gap = if v < *lo {
                    lo - v
                } else if v > *hi {
                    v - hi
                } else {
                    0.0
                };
                match e {
                    Some(e) => Verdict::by_distance(gap / e, format!("{why} (± 2 s.e.)")),
                    None => Verdict {
                        judgement: if gap == 0.0 {
                            Judgement::Agrees
                        } else {
                            Judgement::Differs
                        },
                        distance_se: None,
                        why: if gap == 0.0 {
                            why
                        } else {
                            format!("outside [{}, {}]", short_number(*lo), short_number(*hi))
                        },
                    },
                }
            }
            Check::Target { target, stderr } => {
                let Some((t, name)) = Check::number(target, grains) else {
                    return Verdict::shown("κ_eq needs N: the measured file has no run record");
                };
                let combined = (e.unwrap_or(0.0).powi(2) + stderr.powi(2)).sqrt();
                if combined <= 0.0 {
                    return Verdict::shown(format!(
                        "against {name}: no standard error to judge the distance by"
                    ));
                }
                Verdict::by_distance(
                    (v - t).abs() / combined,
                    format!("{name} ± 2 combined s.e."),
                )
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn check(c: Value) -> Check {
        Check::parse(&c).unwrap().unwrap()
    }

    #[test]
    fn two_standard_errors_decide() {
        let c = check(json!({"value": 0.4}));
        let v = c.verdict(0.4 + 1.9 * 0.02, Some(0.02), None);
        assert_eq!(v.judgement, Judgement::Agrees);
        assert_eq!(v.text(), "agrees (1.9 s.e.)");
        let v = c.verdict(0.4 - 2.1 * 0.02, Some(0.02), None);
        assert_eq!(v.judgement, Judgement::Differs);
        assert_eq!(v.text(), "differs (2.1 s.e.)");
        // The case: 0.3545 ± 0.021 against 2/5 differs.
        assert_eq!(
            c.verdict(0.3545, Some(0.021), None).text(),
            "differs (2.2 s.e.)"
        );
        // Combined in quadrature with the number's own error.
        let c = check(json!({"value": 1.0, "stderr": 0.3}));
        assert_eq!(c.verdict(1.9, Some(0.4), None).text(), "agrees (1.8 s.e.)");
        // No standard error: nothing to judge by.
        let v = check(json!({"value": 0.4})).verdict(0.4, None, None);
        assert_eq!(v.judgement, Judgement::Shown);
    }

    #[test]
    fn exact_predictions_from_chain_physics() {
        let c = check(json!({"exact": "kappa_eq"}));
        let k = (8.0f64 / (9.0 * 38.0 + 10.0)).sqrt();
        assert_eq!(
            c.verdict(k, Some(1e-3), Some(38)).text(),
            "agrees (0.0 s.e.)"
        );
        assert_eq!(
            c.verdict(k * 0.95, Some(1e-3), Some(38)).judgement,
            Judgement::Differs
        );
        assert!(c.verdict(k, Some(1e-3), Some(38)).why.contains("N = 38"));
        assert_eq!(
            c.verdict(k, Some(1e-3), None).judgement,
            Judgement::Shown,
            "κ_eq needs N"
        );
        let c = check(json!({"exact": "virial_kinetic_fraction"}));
        assert_eq!(
            c.verdict(5.0 / 9.0 + 0.019, Some(0.01), None).judgement,
            Judgement::Agrees
        );
        assert_eq!(
            c.verdict(5.0 / 9.0 + 0.021, Some(0.01), None).judgement,
            Judgement::Differs
        );
    }

    #[test]
    fn ranges_the_paper_states() {
        let c = check(json!({"range": [4000, 5000]}));
        assert_eq!(c.verdict(4500.0, None, None).text(), "agrees");
        let v = c.verdict(780.0, None, None);
        assert_eq!(v.text(), "differs");
        assert_eq!(v.why, "outside [4000, 5000]");
        assert_eq!(
            c.verdict(5190.0, Some(100.0), None).text(),
            "agrees (1.9 s.e.)"
        );
        assert_eq!(
            c.verdict(3790.0, Some(100.0), None).text(),
            "differs (2.1 s.e.)"
        );
        assert_eq!(
            c.verdict(4200.0, Some(100.0), None).text(),
            "agrees (0.0 s.e.)"
        );
    }

    #[test]
    fn no_number_is_shown_and_tolerances_are_refused() {
        assert_eq!(Check::parse(&json!({})), Ok(None));
        let e = Check::parse(&json!({"value": 0.15, "rel_tol": 0.33})).unwrap_err();
        assert!(
            e.contains("rel_tol") && e.contains("2 standard errors"),
            "{e}"
        );
        assert!(Check::parse(&json!({"value": 1, "abs_tol": 0.1})).is_err());
        assert!(Check::parse(&json!({"range": [2, 1]})).is_err());
        assert!(Check::parse(&json!({"range": [1, 2, 3]})).is_err());
        assert!(Check::parse(&json!({"exact": "pi"})).is_err());
        assert!(Check::parse(&json!({"value": "0.4"})).is_err());
        let e = Check::parse(&json!({"valeu": 1})).unwrap_err();
        assert!(e.starts_with("check: unknown field `valeu`"), "{e}");
    }
}
