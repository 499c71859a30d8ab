//! The standard error a measured input carries for a value, and where it
//! comes from ([`ErrorKind`]): a fit's jackknife over an ensemble's
//! members, its classical one, a weighted fit's, or an analysis table's
//! standard error of the mean; the page labels each.

use chain_io::numfmt::short_number;
use chain_io::pick::{Source, ValueSpec};
use serde_json::Value;

/// Where a standard error comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum ErrorKind {
    /// A fit's jackknife over an ensemble's members (`stderr` of kind
    /// `members-jackknife`; `stderr_members` in `chain-fit/1`); the
    /// classical one beside it, if the fit has it.
    Jackknife {
        /// The ensemble's members, where the fit records them.
        members: Option<u64>,
        /// The fit's classical standard error beside it, where it has one.
        classical: Option<f64>,
    },
    /// The standard error of the mean over an ensemble's members
    /// (`across_members/FIELD/sem`).
    Members {
        /// The members the mean is over, where the table records them.
        members: Option<u64>,
    },
    /// A fit's classical standard error of one series: assumes independent
    /// residuals. `members`: the fitted series was an ensemble's rows
    /// (K members taken as one series); `one_run`: it was one run's.
    Classical {
        /// The fitted series was one run's.
        one_run: bool,
        /// The members whose rows were fitted as one series (more than one).
        members: Option<u64>,
    },
    /// A weighted fit's: from the errors of its points, taken as exact.
    Weighted,
    /// Given by the values file's `stderr` spec, of no known kind.
    Given,
}

impl ErrorKind {
    /// How the page labels it.
    pub fn label(&self) -> String {
        let k = |m: &Option<u64>| m.map(|m| format!(" over {m} members")).unwrap_or_default();
        match self {
            ErrorKind::Jackknife { members, classical } => format!(
                "jackknife s.e.{}{}",
                k(members),
                classical
                    .filter(|c| c.is_finite())
                    .map(|c| format!("; classical s.e. {}", short_number(c)))
                    .unwrap_or_default()
            ),
            ErrorKind::Members { members } => format!("s.e. of the mean{}", k(members)),
            ErrorKind::Classical {
                members: Some(m), ..
            } => format!(
                "classical s.e., the {m} members' rows fitted as one series: assumes independent residuals"
            ),
            ErrorKind::Classical { one_run: true, .. } => {
                "classical s.e. of one run, assumes independent residuals".to_owned()
            }
            ErrorKind::Classical { .. } => {
                "classical s.e., assumes independent residuals".to_owned()
            }
            ErrorKind::Weighted => "s.e. of a weighted fit, from its points' errors".to_owned(),
            ErrorKind::Given => "s.e.".to_owned(),
        }
    }
}

/// A number at `pointer` in the source's result document.
fn at(source: &Source, pointer: &str) -> Option<f64> {
    source
        .result
        .as_ref()?
        .pointer(pointer)?
        .as_f64()
        .filter(|v| v.is_finite())
}

/// A count at `pointer` in the source's result document.
fn count_at(source: &Source, pointer: &str) -> Option<u64> {
    source.result.as_ref()?.pointer(pointer)?.as_u64()
}

/// The JSON pointer of a plain `/POINTER` or `result:/POINTER` spec.
fn pointer_of(spec: &str) -> Option<&str> {
    let p = spec.strip_prefix("result:").unwrap_or(spec);
    p.starts_with('/').then_some(p)
}

/// A value's standard error and its kind, as [`uncertainty`] returns it.
type Uncertainty = (Option<f64>, Option<ErrorKind>);

/// The standard error the input carries for the value at `value_spec`, and
/// its kind: a fit's `…/stderr` (the jackknife where `…/stderr_kind` says
/// so, or a `chain-fit/1` file's `…/stderr_members`) beside
/// `…/value`; an analysis result's `/across_members/FIELD/sem`. With
/// `stderr_spec` given, that (upgraded to the jackknife sibling of a
/// `…/stderr` where the fit has one).
pub(super) fn uncertainty(
    source: &Source,
    value_spec: &str,
    stderr_spec: Option<&str>,
) -> std::result::Result<Uncertainty, String> {
    if let Some(spec) = stderr_spec {
        return given(source, spec);
    }
    let Some(p) = pointer_of(value_spec) else {
        return Ok((None, None));
    };
    if let Some(base) = p.strip_suffix("/value") {
        if let Some(j) = jackknife(source, base) {
            return Ok(j);
        }
        if let Some(e) = at(source, &format!("{base}/stderr")) {
            return Ok((Some(e), Some(classical(source))));
        }
    }
    let field = &p[1..];
    if let Some(e) = at(source, &format!("/across_members/{field}/sem")) {
        return Ok((
            Some(e),
            Some(ErrorKind::Members {
                members: count_at(source, &format!("/across_members/{field}/n")),
            }),
        ));
    }
    Ok((None, None))
}

/// The standard error at the values file's `stderr` spec: the jackknife
/// sibling of a fit's `…/stderr` where it has one, else the value there
/// (classical for a fit's `…/stderr`, the mean's for an analysis table's
/// `across_members/…/sem`, of no known kind otherwise).
fn given(source: &Source, spec: &str) -> std::result::Result<Uncertainty, String> {
    if let Some(base) = pointer_of(spec).and_then(|p| p.strip_suffix("/stderr")) {
        if let Some(j) = jackknife(source, base) {
            return Ok(j);
        }
        let e = ValueSpec::parse(spec)
            .and_then(|s| s.eval(source))
            .map_err(|e| e.to_string())?;
        return Ok((Some(e), Some(classical(source))));
    }
    let e = ValueSpec::parse(spec)
        .and_then(|s| s.eval(source))
        .map_err(|e| e.to_string())?;
    let kind = if spec.contains("across_members") && spec.ends_with("/sem") {
        ErrorKind::Members {
            members: count_at(source, &spec.replace("/sem", "/n")),
        }
    } else {
        ErrorKind::Given
    };
    Ok((Some(e), Some(kind)))
}

/// The jackknife error of the fit parameter at `base`, where the fit has
/// one. chain-fit/2: `stderr` is the jackknife when `stderr_kind` says so,
/// the classical one beside it; chain-fit/1: `stderr_members` beside the
/// classical `stderr`.
fn jackknife(source: &Source, base: &str) -> Option<Uncertainty> {
    let members = count_at(source, "/uncertainty/members");
    let kind = source
        .result
        .as_ref()
        .and_then(|r| r.pointer(&format!("{base}/stderr_kind")))
        .and_then(Value::as_str);
    if kind == Some("members-jackknife") {
        return at(source, &format!("{base}/stderr")).map(|e| {
            (
                Some(e),
                Some(ErrorKind::Jackknife {
                    members,
                    classical: at(source, &format!("{base}/stderr_classical")),
                }),
            )
        });
    }
    at(source, &format!("{base}/stderr_members")).map(|e| {
        (
            Some(e),
            Some(ErrorKind::Jackknife {
                members,
                classical: at(source, &format!("{base}/stderr")),
            }),
        )
    })
}

/// The kind of a fit's plain `stderr`: a fit of one series (or a weighted
/// fit) has a classical one.
fn classical(source: &Source) -> ErrorKind {
    let doc = source.result.as_ref();
    match doc
        .and_then(|r| r.pointer("/uncertainty/method"))
        .and_then(Value::as_str)
    {
        Some("weights") => ErrorKind::Weighted,
        _ => ErrorKind::Classical {
            one_run: doc
                .and_then(|r| r.pointer("/provenance/run"))
                .is_some_and(|r| !r.is_null()),
            members: count_at(source, "/provenance/run/ensemble/members").filter(|m| *m > 1),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn src(doc: Value) -> Source {
        Source::from_parts("fit.json", None, Some(doc))
    }

    #[test]
    fn the_uncertainty_the_input_carries() {
        // A fit of an ensemble: the jackknife error, the classical one beside it.
        let fit = src(
            json!({"parameters": {"b": {"value": 0.39, "stderr": 0.002, "stderr_members": 0.02}},
                             "uncertainty": {"method": "jackknife", "members": 32}}),
        );
        // chain-fit/2: the same errors under their new names.
        let fit2 = src(json!({"parameters": {"b": {"value": 0.39, "stderr": 0.02,
                                   "stderr_kind": "members-jackknife", "stderr_classical": 0.002}},
                              "uncertainty": {"method": "jackknife", "members": 32}}));
        for fit in [&fit, &fit2] {
            for stderr in [None, Some("/parameters/b/stderr")] {
                let (e, kind) = uncertainty(fit, "/parameters/b/value", stderr).unwrap();
                assert_eq!(e, Some(0.02));
                let kind = kind.unwrap();
                assert_eq!(
                    kind.label(),
                    "jackknife s.e. over 32 members; classical s.e. 0.002"
                );
            }
        }
        // A fit of one series: classical, and labelled so.
        let fit = src(json!({"parameters": {"b": {"value": 0.39, "stderr": 0.002}}}));
        let (e, kind) = uncertainty(&fit, "/parameters/b/value", None).unwrap();
        let classical = ErrorKind::Classical {
            one_run: false,
            members: None,
        };
        assert_eq!((e, kind.clone()), (Some(0.002), Some(classical)));
        let fit = src(
            json!({"parameters": {"b": {"value": 0.39, "stderr": 0.002}},
                             "provenance": {"run": {"name": "steel"}}}),
        );
        let (_, one) = uncertainty(&fit, "/parameters/b/value", None).unwrap();
        assert_eq!(
            one.unwrap().label(),
            "classical s.e. of one run, assumes independent residuals"
        );
        let fit = src(
            json!({"parameters": {"b": {"value": 0.39, "stderr": 0.002}},
                             "provenance": {"run": {"name": "steel", "ensemble": {"members": 4}}}}),
        );
        let (_, rows) = uncertainty(&fit, "/parameters/b/value", None).unwrap();
        assert!(
            rows.unwrap()
                .label()
                .contains("the 4 members' rows fitted as one series")
        );
        assert!(
            kind.unwrap()
                .label()
                .contains("assumes independent residuals")
        );
        // An analysis result of an ensemble: the s.e. of the mean.
        let table = src(json!({"kappa_final": 0.14,
            "across_members": {"kappa_final": {"mean": 0.14, "std": 0.01, "sem": 0.002, "n": 25}}}));
        let (e, kind) = uncertainty(&table, "/kappa_final", None).unwrap();
        assert_eq!(e, Some(0.002));
        assert_eq!(kind.unwrap().label(), "s.e. of the mean over 25 members");
        // One run, no error anywhere.
        let (e, kind) =
            uncertainty(&src(json!({"kappa_final": 0.14})), "/kappa_final", None).unwrap();
        assert_eq!((e, kind), (None, None));
        assert!(uncertainty(&fit, "/parameters/b/value", Some("/nope")).is_err());
    }
}
