//! The (x, y) points a model is fitted to, their checks, and the
//! preprocessing options (range, windowed envelope).

use crate::error::{Error, Result};

/// Points to fit, with the table row each came from (for messages).
#[derive(Debug, Clone, PartialEq)]
pub struct Data {
    /// The input's name in messages (a path, `-`, or a label).
    pub input: String,
    /// The abscissae.
    pub x: Vec<f64>,
    /// The ordinates, one per x.
    pub y: Vec<f64>,
    /// 0-based row in the source table of each point.
    pub rows: Vec<u64>,
    /// The standard error of each y (`--err COL`), for a weighted fit;
    /// `None` for an unweighted one.
    pub err: Option<Vec<f64>>,
}

/// A closed interval `[lo, hi]` of x; either end may be open.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Range {
    /// The lower end (`None`: open).
    pub lo: Option<f64>,
    /// The upper end (`None`: open).
    pub hi: Option<f64>,
}

impl Range {
    /// Parses `LO:HI`, `LO:` or `:HI`.
    pub fn parse(s: &str) -> Result<Range> {
        let bad = || {
            Error::Usage(format!(
                "--range `{s}`: expected LO:HI, LO: or :HI with numbers (x units), e.g. 20000:60000"
            ))
        };
        let (lo, hi) = s.split_once(':').ok_or_else(bad)?;
        let num = |t: &str| -> Result<Option<f64>> {
            let t = t.trim();
            if t.is_empty() {
                Ok(None)
            } else {
                let v: f64 = t.parse().map_err(|_| bad())?;
                if v.is_finite() {
                    Ok(Some(v))
                } else {
                    Err(bad())
                }
            }
        };
        let r = Range {
            lo: num(lo)?,
            hi: num(hi)?,
        };
        if let (Some(a), Some(b)) = (r.lo, r.hi)
            && a >= b
        {
            return Err(Error::Usage(format!(
                "--range `{s}`: LO must be smaller than HI"
            )));
        }
        Ok(r)
    }

    /// Whether `x` lies in the interval, ends included.
    pub fn contains(&self, x: f64) -> bool {
        self.lo.is_none_or(|lo| x >= lo) && self.hi.is_none_or(|hi| x <= hi)
    }
}

impl Data {
    /// Unweighted points of `input`, rows 0.. in order.
    ///
    /// # Panics
    /// When `x` and `y` differ in length.
    pub fn new(input: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Data {
        assert_eq!(x.len(), y.len(), "x and y of equal length");
        let rows = (0..x.len() as u64).collect();
        Data {
            input: input.into(),
            x,
            y,
            rows,
            err: None,
        }
    }

    /// The same points with a standard error for each y (a weighted fit).
    pub fn with_err(mut self, err: Vec<f64>) -> Data {
        assert_eq!(err.len(), self.x.len(), "one error per point");
        self.err = Some(err);
        self
    }

    /// An empty set of points of the same input (with an error column if
    /// this one has one), with room for `n`.
    fn empty_like(&self, n: usize) -> Data {
        Data {
            input: self.input.clone(),
            x: Vec::with_capacity(n),
            y: Vec::with_capacity(n),
            rows: Vec::with_capacity(n),
            err: self.err.as_ref().map(|_| Vec::with_capacity(n)),
        }
    }

    /// Appends point `i` of `from`.
    fn push_from(&mut self, from: &Data, i: usize) {
        self.x.push(from.x[i]);
        self.y.push(from.y[i]);
        self.rows.push(from.rows[i]);
        if let (Some(out), Some(e)) = (self.err.as_mut(), from.err.as_ref()) {
            out.push(e[i]);
        }
    }

    /// log10 of x and y; an error e of y becomes e/(y·ln 10), the error of
    /// log10 y to first order. Every x and y must be > 0.
    pub fn log10(&self) -> Data {
        Data {
            input: self.input.clone(),
            x: self.x.iter().map(|v| v.log10()).collect(),
            y: self.y.iter().map(|v| v.log10()).collect(),
            rows: self.rows.clone(),
            err: self.err.as_ref().map(|e| {
                e.iter()
                    .zip(&self.y)
                    .map(|(e, y)| e / (y.abs() * std::f64::consts::LN_10))
                    .collect()
            }),
        }
    }

    /// The number of points.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Keeps the points with x inside `range`, and those with a
    /// non-finite x (so that the finiteness check reports them instead of
    /// a range dropping them silently).
    pub fn select(&self, range: &Range) -> Data {
        if *range == Range::default() {
            return self.clone();
        }
        let keep = |x: f64| !x.is_finite() || range.contains(x);
        let mut out = self.empty_like(self.x.iter().filter(|&&x| keep(x)).count());
        for i in 0..self.len() {
            if keep(self.x[i]) {
                out.push_from(self, i);
            }
        }
        out
    }

    /// Sorts the points by x (stable, so ties keep their order).
    pub fn sort_by_x(&mut self) {
        if self.x.windows(2).all(|w| w[0] <= w[1]) {
            return;
        }
        let mut idx: Vec<usize> = (0..self.len()).collect();
        idx.sort_by(|&a, &b| self.x[a].total_cmp(&self.x[b]));
        self.x = idx.iter().map(|&i| self.x[i]).collect();
        self.y = idx.iter().map(|&i| self.y[i]).collect();
        self.rows = idx.iter().map(|&i| self.rows[i]).collect();
        if let Some(e) = &self.err {
            self.err = Some(idx.iter().map(|&i| e[i]).collect());
        }
    }

    /// Every x and y finite: otherwise an error naming the first bad row.
    pub fn check_finite(&self, x_name: &str, y_name: &str) -> Result<()> {
        for i in 0..self.len() {
            for (name, v) in [(x_name, self.x[i]), (y_name, self.y[i])] {
                if !v.is_finite() {
                    return Err(Error::column(
                        &self.input,
                        name,
                        format!(
                            "row {}: value {v} is not a finite number (NaN and ±inf cannot be fitted)",
                            self.rows[i]
                        ),
                    ));
                }
            }
        }
        if let Some(err) = &self.err
            && let Some(i) = err.iter().position(|e| !(e.is_finite() && *e > 0.0))
        {
            return Err(Error::data(
                &self.input,
                format!(
                    "row {}: the error of {y_name} is {}; a weighted fit needs every error \
                     positive and finite",
                    self.rows[i], err[i]
                ),
            ));
        }
        Ok(())
    }

    /// At least `n_params + 1` points, so that the residual variance has a
    /// degree of freedom.
    pub fn check_count(&self, n_params: usize, model: &str) -> Result<()> {
        if self.len() <= n_params {
            return Err(Error::data(
                &self.input,
                format!(
                    "{} point(s) to fit, but the {model} model has {n_params} parameters: \
                     need at least {} (check --range/--where)",
                    self.len(),
                    n_params + 1
                ),
            ));
        }
        Ok(())
    }

    /// y is not constant (a constant series determines no shape).
    pub fn check_not_constant(&self, y_name: &str) -> Result<()> {
        if is_constant(&self.y) {
            return Err(Error::column(
                &self.input,
                y_name,
                format!(
                    "constant series (every one of the {} values is {}): nothing to fit",
                    self.len(),
                    self.y.first().copied().unwrap_or(f64::NAN)
                ),
            ));
        }
        Ok(())
    }

    /// x takes at least `k` distinct values.
    pub fn check_x_spread(&self, x_name: &str, k: usize, model: &str) -> Result<()> {
        let distinct = if self.x.is_empty() {
            0
        } else if self.x.windows(2).all(|w| w[0] <= w[1]) {
            1 + self.x.windows(2).filter(|w| w[0] != w[1]).count()
        } else {
            let mut xs = self.x.clone();
            xs.sort_by(f64::total_cmp);
            xs.dedup();
            xs.len()
        };
        if distinct < k {
            return Err(Error::column(
                &self.input,
                x_name,
                format!("only {distinct} distinct value(s); the {model} model needs at least {k}"),
            ));
        }
        Ok(())
    }

    /// Every value of the chosen axis is > 0 (log-space fits).
    pub fn check_positive(&self, name: &str, use_x: bool, model: &str) -> Result<()> {
        let v = if use_x { &self.x } else { &self.y };
        if let Some(i) = v.iter().position(|&v| v <= 0.0) {
            return Err(Error::column(
                &self.input,
                name,
                format!(
                    "row {}: value {} is not positive, but the {model} fit takes its logarithm",
                    self.rows[i], v[i]
                ),
            ));
        }
        Ok(())
    }

    /// The windowed envelope: the points are cut into consecutive windows
    /// of `width` (x units) starting at the first x, and each non-empty
    /// window gives one point, (window centre, max y in the window). Needs
    /// sorted x.
    /// The error column, when there is one, goes with the window's maximum.
    pub fn envelope(&self, width: f64) -> Data {
        let mut out = self.empty_like(0);
        if self.is_empty() {
            return out;
        }
        let x0 = self.x[0];
        // (window, index of its maximum so far)
        let mut current: Option<(i64, usize)> = None;
        let flush = |out: &mut Data, cw: i64, best: usize| {
            out.push_from(self, best);
            *out.x.last_mut().expect("pushed") = x0 + (cw as f64 + 0.5) * width;
        };
        for i in 0..self.len() {
            let w = ((self.x[i] - x0) / width).floor() as i64;
            match current {
                Some((cw, best)) if cw == w => {
                    if self.y[i] > self.y[best] {
                        current = Some((cw, i));
                    }
                }
                _ => {
                    if let Some((cw, best)) = current {
                        flush(&mut out, cw, best);
                    }
                    current = Some((w, i));
                }
            }
        }
        if let Some((cw, best)) = current {
            flush(&mut out, cw, best);
        }
        out
    }
}

/// True when every value equals the first (to 1e-12 relative).
pub fn is_constant(v: &[f64]) -> bool {
    let Some(&first) = v.first() else {
        return true;
    };
    let scale = v.iter().fold(0.0f64, |m, &y| m.max(y.abs()));
    v.iter()
        .all(|&y| (y - first).abs() <= 1e-12 * scale.max(f64::MIN_POSITIVE))
}

/// Centred moving average over `2·half + 1` points (shrinking at the ends).
pub fn moving_average(y: &[f64], half: usize) -> Vec<f64> {
    let n = y.len();
    let mut prefix = Vec::with_capacity(n + 1);
    prefix.push(0.0);
    for &v in y {
        prefix.push(prefix.last().unwrap() + v);
    }
    (0..n)
        .map(|i| {
            let a = i.saturating_sub(half);
            let b = (i + half + 1).min(n);
            (prefix[b] - prefix[a]) / (b - a) as f64
        })
        .collect()
}

/// The median of a slice (NaN for an empty one).
pub fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    // Selection instead of a sort: O(n), the same value.
    let mut s = v.to_vec();
    let m = s.len() / 2;
    let (lower, mid, _) = s.select_nth_unstable_by(m, f64::total_cmp);
    let mid = *mid;
    if v.len() % 2 == 1 {
        mid
    } else {
        let below = lower
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, |a, b| match a.total_cmp(&b) {
                std::cmp::Ordering::Less => b,
                _ => a,
            });
        0.5 * (below + mid)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_parses_open_ends() {
        assert_eq!(
            Range::parse("1:2").unwrap(),
            Range {
                lo: Some(1.0),
                hi: Some(2.0)
            }
        );
        assert_eq!(Range::parse("5:").unwrap().hi, None);
        assert_eq!(Range::parse(":5").unwrap().lo, None);
        assert!(Range::parse("5").is_err());
        assert!(Range::parse("3:1").is_err());
        assert!(Range::parse("a:1").is_err());
    }

    #[test]
    fn envelope_takes_window_maxima() {
        let d = Data::new(
            "t",
            vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
            vec![1.0, 3.0, 2.0, 0.5, 0.7, 0.1, 9.0],
        );
        let e = d.envelope(3.0);
        assert_eq!(e.x, vec![1.5, 4.5, 7.5]);
        assert_eq!(e.y, vec![3.0, 0.7, 9.0]);
        assert_eq!(e.rows, vec![1, 4, 6]);
    }

    #[test]
    fn moving_average_and_median() {
        assert_eq!(
            moving_average(&[1.0, 2.0, 3.0, 4.0], 1),
            vec![1.5, 2.0, 3.0, 3.5]
        );
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(is_constant(&[2.0, 2.0, 2.0]));
        assert!(!is_constant(&[2.0, 2.0, 2.1]));
    }
}
