//! The forces: the forms of δ^p ([`Power`], one compiled loop each), the
//! contacts in runs of one exponent and damping ([`Run`]), and a member's
//! elastic, predicted and current forces.
use chain_physics::dissipation::{Damping, Model};
use chain_physics::power_law;

use super::Member;

/// δ^p for a closed contact, δ ≥ 0 (0 for δ = 0): the form chosen once,
/// from p, for a run of contacts that share their law (`Run`), so that
/// the step loops are compiled once per form and the common exponents
/// take a few multiplies and a square root instead of `powf`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Power {
    /// p = 1: δ, which is `powf`'s result exactly.
    One,
    /// p = 3/2: δ·√δ, the Hertz kernels' expression
    /// ([`chain_physics::hertz::closed_force`]), so that k·(δ·√δ) is
    /// their force bit for bit.
    ThreeHalves,
    /// p = 2: δ·δ, correctly rounded (`powf` is not always: its result
    /// differs in the last bit now and then).
    Two,
    /// p = 5/2: δ·(δ·√δ).
    FiveHalves,
    /// Another integer p (up to [`Power::MAX_INTEGER`]): `powi`, repeated
    /// multiplication.
    Integer(i32),
    /// Any other p: `powf`.
    Real(f64),
    /// Any other p with the `avx2` kernel: four contacts' powers at once
    /// from series (`avx2_pow`), within its bound of `powf`.
    Avx2Real(f64),
}

impl Power {
    /// The largest integer p taken by `powi` rather than `powf`.
    const MAX_INTEGER: f64 = 16.0;

    /// The form of δ^p; `avx2` where the `avx2` kernel runs on a CPU
    /// with AVX2 and FMA.
    fn of(p: f64, avx2: bool) -> Power {
        match p {
            1.0 => Power::One,
            1.5 => Power::ThreeHalves,
            2.0 => Power::Two,
            2.5 => Power::FiveHalves,
            _ if p.fract() == 0.0 && p > 0.0 && p <= Self::MAX_INTEGER => Power::Integer(p as i32),
            _ if avx2 => Power::Avx2Real(p),
            _ => Power::Real(p),
        }
    }
}

/// One form of [`Power`]: the force k δ^p of a contact of stiffness k at
/// overlap δ (already floored: ≥ 0, or 0 when open).
trait Form: Copy {
    fn force(self, k: f64, d: f64) -> f64;
}

#[derive(Clone, Copy)]
struct One;
#[derive(Clone, Copy)]
struct ThreeHalves;
#[derive(Clone, Copy)]
struct Two;
#[derive(Clone, Copy)]
struct FiveHalves;
#[derive(Clone, Copy)]
struct Integer(i32);
#[derive(Clone, Copy)]
struct Real(f64);

// Without a branch (δ = 0 gives 0), so that the loops vectorise; `powf`
// keeps [`power_law::force`]'s branch, which skips the call for an open
// contact.
impl Form for One {
    #[inline(always)]
    fn force(self, k: f64, d: f64) -> f64 {
        k * d
    }
}
impl Form for ThreeHalves {
    #[inline(always)]
    fn force(self, k: f64, d: f64) -> f64 {
        chain_physics::hertz::closed_force(k, d)
    }
}
impl Form for Two {
    #[inline(always)]
    fn force(self, k: f64, d: f64) -> f64 {
        k * (d * d)
    }
}
impl Form for FiveHalves {
    #[inline(always)]
    fn force(self, k: f64, d: f64) -> f64 {
        k * (d * (d * d.sqrt()))
    }
}
impl Form for Integer {
    #[inline(always)]
    fn force(self, k: f64, d: f64) -> f64 {
        k * d.powi(self.0)
    }
}
impl Form for Real {
    #[inline(always)]
    fn force(self, k: f64, d: f64) -> f64 {
        power_law::force(self.0, k, d)
    }
}

/// Whether δ^p takes `powf` on the exact kernel (and the AVX2 series on
/// the avx2 one): p has no closed form of its own.
pub(crate) fn takes_powf(p: f64) -> bool {
    matches!(Power::of(p, false), Power::Real(_))
}

/// `$body` with `$form` bound to the [`Form`] of `$power`: one copy of
/// the body per form.
macro_rules! with_form {
    ($power:expr, |$form:ident| $body:expr) => {
        match $power {
            Power::One => {
                let $form = One;
                $body
            }
            Power::ThreeHalves => {
                let $form = ThreeHalves;
                $body
            }
            Power::Two => {
                let $form = Two;
                $body
            }
            Power::FiveHalves => {
                let $form = FiveHalves;
                $body
            }
            Power::Integer(n) => {
                let $form = Integer(n);
                $body
            }
            Power::Real(p) => {
                let $form = Real(p);
                $body
            }
            Power::Avx2Real(_) => unreachable!("elastic_run takes the AVX2 powers"),
        }
    };
}

/// `$body` with `$total` bound to `$damp`'s [`Damping::total`] for its
/// model and clamp, made constants: one copy of the body per model and
/// clamp. The whole force is [`Damping::total`]'s expression, F_el + F_d
/// ([`Damping::force`]) clamped at 0 when asked, computed for every
/// contact and masked to 0 where it is open (δ = 0 after the floor; its
/// F_el is 0 and F_d finite then), rather than branched on: the same
/// bits, and a loop without branches, which the compiler vectorises.
macro_rules! with_damping {
    ($damp:expr, |$total:ident| $body:expr) => {{
        let gamma = $damp.gamma;
        macro_rules! arm {
            ($model:expr, $clamp:expr) => {{
                let damp = Damping {
                    model: $model,
                    gamma,
                    clamp: $clamp,
                };
                let $total = |elastic: f64, d: f64, rate: f64| {
                    let whole = elastic + damp.force(d, rate);
                    let whole = if $clamp { whole.max(0.0) } else { whole };
                    closed_only(d, whole)
                };
                $body
            }};
        }
        match ($damp.model, $damp.clamp) {
            (Model::Viscous, true) => arm!(Model::Viscous, true),
            (Model::Viscous, false) => arm!(Model::Viscous, false),
            (Model::Viscoelastic, true) => arm!(Model::Viscoelastic, true),
            (Model::Viscoelastic, false) => arm!(Model::Viscoelastic, false),
        }
    }};
}

/// `z` where the contact is closed (δ > 0), else 0, by a bit mask.
#[inline(always)]
fn closed_only(d: f64, z: f64) -> f64 {
    let mask = if d > 0.0 { u64::MAX } else { 0 };
    f64::from_bits(z.to_bits() & mask)
}

/// Contacts `start..end`, consecutive, of one exponent and one damping.
#[derive(Debug, Clone, Copy)]
pub(super) struct Run {
    start: usize,
    end: usize,
    power: Power,
    damping: Option<Damping>,
}

/// The runs of contacts 0..=N (`damping` empty when conservative), with
/// the AVX2 powers where `avx2`.
pub(super) fn runs(exponent: &[f64], damping: &[Option<Damping>], avx2: bool) -> Vec<Run> {
    let mut runs: Vec<Run> = Vec::new();
    for (k, p) in exponent.iter().enumerate() {
        let (power, damping) = (Power::of(*p, avx2), damping.get(k).copied().flatten());
        match runs.last_mut() {
            Some(r) if r.power == power && r.damping == damping => r.end = k + 1,
            _ => runs.push(Run {
                start: k,
                end: k + 1,
                power,
                damping,
            }),
        }
    }
    runs
}

/// δ = x_k − x_{k+1} when above `floor`, else 0 (open).
#[inline(always)]
fn overlap(left: f64, right: f64, floor: f64) -> f64 {
    let d = left - right;
    if d > floor { d } else { 0.0 }
}

/// f_k = k_k δ_k^p over one run: `x` its slots (one more than its
/// contacts), `k` and `f` its contacts. (Every slice is cut to its length
/// first, so that the indexing needs no bounds checks.)
#[inline(always)]
fn forces_run<F: Form>(form: F, x: &[f64], k: &[f64], f: &mut [f64], floor: f64) {
    let n = k.len();
    let (x0, x1, f) = (&x[..n], &x[1..=n], &mut f[..n]);
    for i in 0..n {
        f[i] = form.force(k[i], overlap(x0[i], x1[i], floor));
    }
}

/// f_k = k_k δ_k^p over one run in `power`'s form: [`forces_run`], or
/// the AVX2 powers four at a time.
#[inline(always)]
fn elastic_run(power: Power, x: &[f64], k: &[f64], f: &mut [f64], floor: f64) {
    if let Power::Avx2Real(p) = power {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Power::Avx2Real` is chosen only where the CPU has AVX2
        // and FMA (`GeneralEngine::new`).
        unsafe {
            crate::integrator::avx2_pow::forces(p, x, k, f, floor)
        };
        #[cfg(not(target_arch = "x86_64"))]
        unreachable!("AVX2 powers on x86-64 only ({p})");
        return;
    }
    with_form!(power, |form| forces_run(form, x, k, f, floor));
}

/// e_k = k_k δ_k^p and f_k the whole force at the rates of `rates` (the
/// predicted velocities) over one run, as [`Damping::total`] forms it
/// (f = e undamped): `x` and `rates` its slots, `k`, `e` and `f` its
/// contacts.
#[inline(always)]
fn predicted_forces_run<F: Form>(
    form: F,
    damping: Option<Damping>,
    (x, rates): (&[f64], &[f64]),
    k: &[f64],
    (e, f): (&mut [f64], &mut [f64]),
    floor: f64,
) {
    let n = k.len();
    let (x0, x1, e, f) = (&x[..n], &x[1..=n], &mut e[..n], &mut f[..n]);
    match damping {
        None => {
            for i in 0..n {
                let elastic = form.force(k[i], overlap(x0[i], x1[i], floor));
                e[i] = elastic;
                f[i] = elastic;
            }
        }
        Some(damp) => with_damping!(damp, |total| {
            let (r0, r1) = (&rates[..n], &rates[1..=n]);
            for i in 0..n {
                let d = overlap(x0[i], x1[i], floor);
                let elastic = form.force(k[i], d);
                e[i] = elastic;
                f[i] = total(elastic, d, r0[i] - r1[i]);
            }
        }),
    }
}

/// f_k from the elastic forces `e` at the rates of `v` (the state's own)
/// over one run; adds the power the damping takes out, (f − e)_k δ̇_k, to
/// `power` in contact order.
#[inline(always)]
fn current_forces_run(
    damping: Option<Damping>,
    (x, v): (&[f64], &[f64]),
    (e, f): (&[f64], &mut [f64]),
    floor: f64,
    power: &mut f64,
) {
    let n = e.len();
    let Some(damp) = damping else {
        f[..n].copy_from_slice(e);
        return;
    };
    let (x0, x1, v0, v1, f) = (&x[..n], &x[1..=n], &v[..n], &v[1..=n], &mut f[..n]);
    with_damping!(damp, |total| {
        let mut sum = *power;
        for i in 0..n {
            let d = overlap(x0[i], x1[i], floor);
            let rate = v0[i] - v1[i];
            let whole = total(e[i], d, rate);
            sum += (whole - e[i]) * rate;
            f[i] = whole;
        }
        *power = sum;
    })
}

impl Member {
    /// f[k + 1] = k_k δ_k^{p_k} for every contact k.
    #[inline(always)]
    pub(super) fn forces(&mut self, runs: &[Run], stiffness: &[f64]) {
        for r in runs {
            let (x, k) = (&self.x[r.start..=r.end], &stiffness[r.start..r.end]);
            let f = &mut self.f[r.start + 1..=r.end];
            elastic_run(r.power, x, k, f, self.floor);
        }
    }

    /// With damping: e = the elastic forces at x and f the whole forces
    /// at the predicted velocities, for the closing kick.
    #[inline(always)]
    pub(super) fn predicted_forces(&mut self, runs: &[Run], stiffness: &[f64]) {
        for r in runs {
            let (x, rates) = (&self.x[r.start..=r.end], &self.predicted[r.start..=r.end]);
            let k = &stiffness[r.start..r.end];
            let e = &mut self.e[r.start + 1..=r.end];
            let f = &mut self.f[r.start + 1..=r.end];
            if let Power::Avx2Real(_) = r.power {
                // The elastic forces four at a time, then the whole ones
                // from them as `predicted_forces_run` forms them.
                elastic_run(r.power, x, k, e, self.floor);
                let mut unused = 0.0;
                current_forces_run(r.damping, (x, rates), (e, f), self.floor, &mut unused);
                continue;
            }
            with_form!(r.power, |form| predicted_forces_run(
                form,
                r.damping,
                (x, rates),
                k,
                (&mut *e, &mut *f),
                self.floor
            ));
        }
    }

    /// With damping: f = the whole forces at (x, v), from e when
    /// `elastic` is false (e holds the elastic forces at x), else from the
    /// elastic forces computed here into e; returns the power the damping
    /// takes out, P = Σ_k (f − e)_k δ̇_k (≥ 0 clamped).
    #[inline(always)]
    pub(super) fn current_forces(&mut self, runs: &[Run], stiffness: &[f64], elastic: bool) -> f64 {
        if elastic {
            for r in runs {
                let (x, k) = (&self.x[r.start..=r.end], &stiffness[r.start..r.end]);
                let e = &mut self.e[r.start + 1..=r.end];
                elastic_run(r.power, x, k, e, self.floor);
            }
        }
        let mut power = 0.0;
        for r in runs {
            let (x, v) = (&self.x[r.start..=r.end], &self.v[r.start..=r.end]);
            let e = &self.e[r.start + 1..=r.end];
            let f = &mut self.f[r.start + 1..=r.end];
            current_forces_run(r.damping, (x, v), (e, f), self.floor, &mut power);
        }
        power
    }
}
