//! The small statistics of the metric: an online straight-line fit of
//! Ω(t₀)/Ω(t) against t, the spread of the grains' time averages, and a
//! mean with its standard error.

/// Online mean and co-moments of (t, r), for the straight-line fit.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct LineFit {
    pub(super) n: u64,
    mt: f64,
    mr: f64,
    ctt: f64,
    crr: f64,
    ctr: f64,
}

impl LineFit {
    pub(super) fn push(&mut self, t: f64, r: f64) {
        self.n += 1;
        let k = self.n as f64;
        let dt = t - self.mt;
        let dr = r - self.mr;
        self.mt += dt / k;
        self.mr += dr / k;
        self.ctt += dt * (t - self.mt);
        self.crr += dr * (r - self.mr);
        self.ctr += dt * (r - self.mr);
    }
    /// (slope, intercept, R²) where defined.
    pub(super) fn line(&self) -> Option<(f64, f64, f64)> {
        if self.n < 3
            || self.ctt.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
            || !self.crr.is_finite()
        {
            return None;
        }
        let slope = self.ctr / self.ctt;
        let r2 = if self.crr > 0.0 {
            self.ctr * self.ctr / (self.ctt * self.crr)
        } else {
            1.0
        };
        Some((slope, self.mr - slope * self.mt, r2))
    }
}

/// (1/N) Σ (y_i − ȳ)², two passes.
pub(super) fn spread(y: impl Iterator<Item = f64> + Clone) -> f64 {
    let (mut n, mut s) = (0usize, 0.0);
    for v in y.clone() {
        n += 1;
        s += v;
    }
    let mean = s / n as f64;
    y.map(|v| (v - mean) * (v - mean)).sum::<f64>() / n as f64
}

/// Mean and standard error (ddof = 1) of `v`.
pub(super) fn mean_se(v: &[f64]) -> (f64, f64) {
    let k = v.len() as f64;
    let mean = v.iter().sum::<f64>() / k;
    let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (k - 1.0);
    (mean, (var / k).sqrt())
}
