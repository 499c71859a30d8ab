//! `lyapunov`: the largest Lyapunov exponent of a chain from an ensemble.
//!
//! An ensemble's members differ from member 0 by a tiny perturbation of
//! the initial velocities (`chain-sim run --members K --perturbation ε`:
//! kinetic energy ε × the kick's, zero momentum, orthogonal to the kick).
//! While the difference stays small it evolves by the linearised motion,
//! and in a chaotic system its size grows as e^{λt}, λ the largest
//! Lyapunov exponent, until it saturates at the size of the attractor.
//!
//! The size of the difference from member 0 is its energy norm
//!
//! ```text
//! d_m² = (Σ_i m_i Δv_i² + Σ_k K_k (Δx_k − Δx_{k+1})²) / (2 E_0),
//! K_k = p k δ_k^{p−1} at member 0's closed contacts, 0 at open ones,
//! ```
//!
//! (Δx_0 = Δx_{N+1} = 0: the walls), twice the energy of the difference in
//! the linearised motion around member 0 over E_0, member 0's initial
//! energy. Any norm gives the same λ; this one is conserved exactly by a
//! harmonic chain (p = 1, every contact closed), whose λ is 0, and starts
//! at d_m(0) = √(ε E_kick/E_0). Saturated, it is of order one.
//!
//! Per member the rate is the least-squares slope of ln d_m against t over
//! a window chosen by a stated rule: from the first sample at or after
//! `from_us` to the first sample where d_m ≥ `max_distance` (default
//! 10⁻³, where the difference is still linear), or the end of the run.
//! λ is the mean over the perturbed members, its error the spread over the
//! members (std/√(K − 1)), not a regression's.

use chain_io::Frame;
use chain_io::tables::Spread;
use chain_io::tables::lyapunov::{MemberFit, Results, Row, Rows};
use chain_physics::Chain;
use serde_json::json;

use crate::analysis::{Analysis, Context, Needs};
use crate::error::{Error, Result};
use chain_io::RowBuffer;

/// The default distance that ends a member's fit.
pub const MAX_DISTANCE: f64 = 1e-3;

/// d² · 2E_0 and its velocities' part: Σ m Δv² + Σ K (ΔΔx)² of the
/// difference of (`x`, `v`) from member 0's (`x0`, `v0`).
pub fn energy_norm2(chain: &Chain, x0: &[f64], v0: &[f64], x: &[f64], v: &[f64]) -> (f64, f64) {
    let n = chain.len();
    let mut kinetic = 0.0;
    for i in 0..n {
        let dv = v[i] - v0[i];
        kinetic += chain.masses()[i] * dv * dv;
    }
    let mut elastic = 0.0;
    for k in 0..=n {
        let delta = chain.overlap_at(x0, k);
        if delta <= 0.0 {
            continue;
        }
        let law = chain.law(k);
        let stiff = law.exponent * law.stiffness * delta.powf(law.exponent - 1.0);
        let left = if k == 0 { 0.0 } else { x[k - 1] - x0[k - 1] };
        let right = if k == n { 0.0 } else { x[k] - x0[k] };
        elastic += stiff * (left - right) * (left - right);
    }
    (kinetic + elastic, kinetic)
}

/// A running least-squares line through (t, y) (Welford's updates).
#[derive(Debug, Clone, Copy, Default)]
struct Line {
    n: u64,
    mean_t: f64,
    mean_y: f64,
    stt: f64,
    sty: f64,
}

impl Line {
    fn push(&mut self, t: f64, y: f64) {
        self.n += 1;
        let dt = t - self.mean_t;
        self.mean_t += dt / self.n as f64;
        self.mean_y += (y - self.mean_y) / self.n as f64;
        self.stt += dt * (t - self.mean_t);
        self.sty += dt * (y - self.mean_y);
    }
    fn slope(&self) -> Option<f64> {
        (self.n >= 3 && self.stt > 0.0).then(|| self.sty / self.stt)
    }
}

/// One perturbed member's running fit.
#[derive(Debug, Clone)]
struct Member {
    member: u32,
    line: Line,
    fit_from: Option<f64>,
    fit_to: f64,
    initial: Option<f64>,
    last: f64,
    saturated: bool,
}

/// The largest Lyapunov exponent of an ensemble.
pub struct Lyapunov {
    input: String,
    chain: Chain,
    e0: Option<f64>,
    from_us: f64,
    max_distance: f64,
    x0: Vec<f64>,
    v0: Vec<f64>,
    index0: Option<u64>,
    members: Vec<Member>,
    rows: Rows,
}

impl Lyapunov {
    /// The analysis of the ensemble `ctx`: member 0 first, K ≥ 2.
    pub fn new(ctx: &Context, from_us: f64, max_distance: f64) -> Result<Lyapunov> {
        if ctx.member_count() < 2 {
            return Err(Error::input(
                &ctx.input,
                "lyapunov needs an ensemble (chain-sim run --members K, K ≥ 2); this file holds \
                 one member",
            ));
        }
        if ctx.members[0].member != 0 {
            return Err(Error::input(
                &ctx.input,
                format!(
                    "lyapunov measures distances from member 0, the unperturbed run; this file's \
                     first member is {}",
                    ctx.members[0].member
                ),
            ));
        }
        if !(max_distance.is_finite() && max_distance > 0.0) {
            return Err(Error::option(
                "--max-distance",
                format!("{max_distance}: expected a number > 0"),
            ));
        }
        if !(from_us.is_finite() && from_us <= ctx.t_last_us) {
            return Err(Error::option(
                "--from-us",
                format!(
                    "{from_us}: expected a time up to the last sample, {} µs",
                    ctx.t_last_us
                ),
            ));
        }
        let members = ctx.members[1..]
            .iter()
            .map(|m| Member {
                member: m.member,
                line: Line::default(),
                fit_from: None,
                fit_to: f64::NAN,
                initial: None,
                last: f64::NAN,
                saturated: false,
            })
            .collect();
        Ok(Lyapunov {
            input: ctx.input.clone(),
            chain: ctx.chain.clone(),
            e0: ctx.members[0].recorded_energy,
            from_us,
            max_distance,
            x0: Vec::new(),
            v0: Vec::new(),
            index0: None,
            members,
            rows: Rows::default(),
        })
    }

    fn reference(&mut self, frame: &Frame<'_>) -> Result<()> {
        self.x0.clear();
        self.x0.extend_from_slice(frame.x_mm);
        self.v0.clear();
        self.v0.extend_from_slice(frame.v_mm_per_us);
        self.index0 = Some(frame.index);
        if self.e0.is_none() {
            let e = self.chain.energy(frame.x_mm, frame.v_mm_per_us);
            if !(e.is_finite() && e > 0.0) {
                return Err(Error::input(
                    &self.input,
                    format!("member 0's energy is {e}: a distance needs a positive energy"),
                ));
            }
            self.e0 = Some(e);
        }
        Ok(())
    }

    fn perturbed(&mut self, frame: &Frame<'_>) -> Result<()> {
        if self.index0 != Some(frame.index) {
            return Err(Error::input(
                &self.input,
                format!(
                    "sample {}: member {} came before member 0",
                    frame.index, frame.member
                ),
            ));
        }
        let scale = 2.0 * self.e0.expect("set with member 0");
        let (d2, dv2) = energy_norm2(
            &self.chain,
            &self.x0,
            &self.v0,
            frame.x_mm,
            frame.v_mm_per_us,
        );
        let d = (d2 / scale).sqrt();
        let max = self.max_distance;
        let from = self.from_us;
        let m = &mut self.members[frame.slot - 1];
        m.initial.get_or_insert(d);
        m.last = d;
        let t = frame.t_us;
        if t >= from - 1e-9 * (1.0 + from.abs()) && !m.saturated && d > 0.0 {
            m.fit_from.get_or_insert(t);
            m.line.push(t, d.ln());
            m.fit_to = t;
            m.saturated = d >= max;
        }
        self.rows.push(Row {
            t_us: t,
            member: frame.member,
            distance: d,
            velocity_distance: (dv2 / scale).sqrt(),
        });
        Ok(())
    }
}

impl Analysis for Lyapunov {
    type Results = Results;

    fn name(&self) -> &'static str {
        "lyapunov"
    }
    fn needs(&self) -> Needs {
        Needs { x: true, v: true }
    }
    fn parameters(&self) -> serde_json::Value {
        json!({"from_us": self.from_us, "max_distance": self.max_distance})
    }
    fn push(&mut self, frame: &Frame<'_>) -> Result<()> {
        if frame.slot == 0 {
            self.reference(frame)
        } else {
            self.perturbed(frame)
        }
    }
    fn rows(&mut self) -> &mut dyn RowBuffer {
        &mut self.rows
    }
    fn finish(&mut self) -> Result<Results> {
        let mut fits = Vec::with_capacity(self.members.len());
        for m in &self.members {
            let slope = m.line.slope().ok_or_else(|| {
                Error::input(
                    &self.input,
                    format!(
                        "member {}: fewer than 3 samples from --from-us {} µs to d ≥ {}: \
                         nothing to fit",
                        m.member, self.from_us, self.max_distance
                    ),
                )
            })?;
            fits.push(MemberFit {
                member: m.member,
                lambda_per_us: slope,
                fit_from_us: m.fit_from.unwrap_or(f64::NAN),
                fit_to_us: m.fit_to,
                fit_samples: m.line.n,
                initial_distance: m.initial.unwrap_or(f64::NAN),
                final_distance: m.last,
                saturated: m.saturated,
            });
        }
        let rates: Vec<f64> = fits.iter().map(|f| f.lambda_per_us).collect();
        let spread = Spread::of(&rates).expect("at least one perturbed member");
        let d0: Vec<f64> = fits.iter().map(|f| f.initial_distance).collect();
        let d0 = Spread::of(&d0).expect("one").mean;
        let lambda = spread.mean;
        let positive = (lambda > 0.0).then_some(lambda);
        Ok(Results {
            members: self.members.len() as u32 + 1,
            from_us: self.from_us,
            max_distance: self.max_distance,
            lambda_per_us: lambda,
            lambda_std_per_us: spread.std,
            lambda_sem_per_us: spread.sem,
            lyapunov_time_us: positive.map(|l| 1.0 / l),
            initial_distance: d0,
            decorrelation_us: positive.map(|l| (1.0 / d0).ln() / l),
            saturated_members: fits.iter().filter(|f| f.saturated).count() as u32,
            per_member: fits,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_is_fitted_exactly() {
        let mut l = Line::default();
        for i in 0..10 {
            let t = 1e4 + i as f64;
            l.push(t, 0.25 * t - 3.0);
        }
        assert!((l.slope().unwrap() - 0.25).abs() < 1e-12);
    }

    /// Two grains on a spring between walls: the norm is Σ m Δv² plus the
    /// closed contacts' K (ΔΔx)².
    #[test]
    fn the_energy_norm_weighs_closed_contacts_only() {
        let chain = Chain::new(vec![2.0, 3.0], vec![1.0, 1.0, 1.0]);
        let x0 = [0.01, 0.0];
        let (d2, dv2) = energy_norm2(&chain, &x0, &[0.0, 0.0], &[0.01, 0.001], &[0.1, 0.0]);
        assert!((dv2 - 2.0 * 0.01).abs() < 1e-15);
        // Contact 1 (δ = 0.01) is closed: K = 1.5 · 2.5 · √0.01; the walls' are open.
        let k = 1.5 * 2.5 * 0.1;
        assert!((d2 - dv2 - k * 0.001 * 0.001).abs() < 1e-15, "{d2}");
    }
}
