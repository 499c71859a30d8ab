//! Time against ensemble: each grain's time average over the late part
//! set against the ensemble average over the members at the snapshot
//! instants, and the verdict drawn from that and the members' fits.

use chain_io::tables::ergodicity::{Pooled, Results};

use super::stats::mean_se;
use super::{ErgodicityMember, Options};

/// The time averages against the ensemble average, for K ≥ 2 members
/// that all have late samples.
pub(super) fn compare(states: &[ErgodicityMember]) -> Option<Pooled> {
    if states.len() < 2
        || states
            .iter()
            .any(|s| s.late_n == 0 || s.snap_times.is_empty())
    {
        return None;
    }
    let n = states[0].chain.len();
    let mut best: Option<(f64, u32, f64)> = None;
    let mut max_rel = 0.0f64;
    for i in 0..n {
        let t: Vec<f64> = states.iter().map(|s| s.late[i] / s.late_n as f64).collect();
        let a: Vec<f64> = states
            .iter()
            .flat_map(|s| s.snaps.chunks(n).map(move |c| c[i]))
            .collect();
        let (tm, ts) = mean_se(&t);
        let (am, asd) = mean_se(&a);
        let se = (ts * ts + asd * asd).sqrt();
        let diff = tm - am;
        let z = if se > 0.0 {
            diff / se
        } else if diff == 0.0 {
            0.0
        } else {
            f64::INFINITY
        };
        let rel = diff / am;
        max_rel = max_rel.max(rel.abs());
        if best.is_none_or(|(bz, _, _)| z.abs() > bz) {
            best = Some((z.abs(), i as u32 + 1, rel));
        }
    }
    let (z, grain, rel) = best?;
    let line = states[0].ens_fit.line();
    Some(Pooled {
        mean_ratio_slope_per_us: line.map(|l| l.0),
        mean_ratio_r2: line.map(|l| l.2),
        mean_ratio_linear: line.is_some_and(|(b, _, r2)| b > 0.0 && r2 >= states[0].opts.min_r2),
        members: states.len() as u32,
        snapshot_times_us: states[0].snap_times.clone(),
        max_abs_z: z,
        grain_at_max_z: grain,
        rel_diff_at_max_z: rel,
        max_abs_rel_diff: max_rel,
    })
}

/// The system's verdict from every member's result and the comparison:
/// for K ≥ 2, the members' mean ratio must grow linearly and every grain's
/// time average lie within `max_z` standard errors of the ensemble average;
/// one member is never enough.
pub(super) fn verdict(
    results: &[Results],
    cmp: Option<&Pooled>,
    opts: &Options,
) -> (String, String) {
    let line = |s: Option<f64>, r2: Option<f64>| match (s, r2) {
        (Some(s), Some(r2)) => format!("slope {s:.3e}/µs, R² {r2:.3}"),
        _ => "no fit (fewer than 3 samples)".into(),
    };
    let mut why = Vec::new();
    if results.len() < 2 {
        let r = &results[0];
        why.push(format!(
            "one member: the time averages have no ensemble to be compared with \
             (chain-sim run --members K, K ≥ 2); its Ω(t₀)/Ω(t) {} linearly ({})",
            if r.ratio_linear {
                "grows"
            } else {
                "does not grow"
            },
            line(r.ratio_slope_per_us, r.ratio_r2)
        ));
        return ("not shown".into(), why.join("; "));
    }
    let Some(c) = cmp else {
        return (
            "not shown".into(),
            "no late samples to compare with the ensemble".into(),
        );
    };
    if !c.mean_ratio_linear {
        why.push(format!(
            "the members' mean Ω(t₀)/Ω(t) does not grow linearly (slope > 0, R² ≥ {}): {}",
            opts.min_r2,
            line(c.mean_ratio_slope_per_us, c.mean_ratio_r2)
        ));
    }
    if c.max_abs_z.is_nan() || c.max_abs_z > opts.max_z {
        why.push(format!(
            "grain {}'s time-averaged energy differs from the ensemble average by {:.2} \
             standard errors (> {}; relative difference {:.3})",
            c.grain_at_max_z, c.max_abs_z, opts.max_z, c.rel_diff_at_max_z
        ));
    }
    if why.is_empty() {
        (
            "ergodic".into(),
            format!(
                "the mean over {} members of Ω(t₀)/Ω(t) grows linearly ({}; R² ≥ {}), and \
                 every grain's time-averaged energy is within {} standard errors of the \
                 ensemble average (largest {:.2}, grain {})",
                results.len(),
                line(c.mean_ratio_slope_per_us, c.mean_ratio_r2),
                opts.min_r2,
                opts.max_z,
                c.max_abs_z,
                c.grain_at_max_z
            ),
        )
    } else {
        ("not shown".into(), why.join("; "))
    }
}
