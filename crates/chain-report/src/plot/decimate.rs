//! Thinning a long series for drawing: at most about `max_points` points,
//! each bucket's minimum and maximum kept, so that peaks a figure must show
//! survive (the line kinds' `--max-points`).

/// Reduces a long series to at most about `max_points` points, keeping the
/// minimum and the maximum of each bucket (in x order) so that peaks stay.
pub fn decimate(x: &[f64], y: &[f64], max_points: usize) -> (Vec<f64>, Vec<f64>) {
    let n = x.len().min(y.len());
    let keep = decimate_indices(&y[..n], max_points);
    (
        keep.iter().map(|&i| x[i]).collect(),
        keep.iter().map(|&i| y[i]).collect(),
    )
}

/// The indices [`decimate`] keeps (in order), so that other columns (a
/// band) follow the same points.
pub fn decimate_indices(y: &[f64], max_points: usize) -> Vec<usize> {
    let n = y.len();
    if n <= max_points || max_points < 4 {
        return (0..n).collect();
    }
    let buckets = max_points / 2;
    let mut out = Vec::with_capacity(buckets * 2);
    for b in 0..buckets {
        let lo = b * n / buckets;
        let hi = ((b + 1) * n / buckets).max(lo + 1);
        let (mut imin, mut imax) = (lo, lo);
        for i in lo..hi {
            if y[i] < y[imin] {
                imin = i;
            }
            if y[i] > y[imax] {
                imax = i;
            }
        }
        out.extend(if imin <= imax {
            [imin, imax]
        } else {
            [imax, imin]
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_extremes() {
        let x: Vec<f64> = (0..10_000).map(f64::from).collect();
        let mut y = vec![0.0; 10_000];
        y[4321] = 5.0;
        y[777] = -3.0;
        let (dx, dy) = decimate(&x, &y, 100);
        assert!(dx.len() <= 100);
        assert!(dy.contains(&5.0) && dy.contains(&-3.0));
        assert!(dx.windows(2).all(|w| w[0] <= w[1]));
        let (sx, _) = decimate(&x[..50], &y[..50], 100);
        assert_eq!(sx.len(), 50, "short series stay whole");
    }
}
