//! Engines: what advances a simulation's members, behind one interface.
//!
//! An *engine* holds the members' state in the layout its kernels want
//! and advances them by whole steps of the scheme ([`crate::integrator`]);
//! a *kernel* ([`kernel::Kernel`]) is the arithmetic of those steps. Three
//! engines integrate velocity Verlet:
//!
//! | engine | holds | layout | file |
//! |---|---|---|---|
//! | `single` | one member | one chain in padded lanes (from 10⁴ grains, 4·10⁴ on avx512, its grains split over the threads) | `single.rs` (over `integrator::velocity_verlet`) |
//! | `lanes` | any number of members | one member per SIMD lane, 8 (or 4, to balance the threads) per group | `lanes.rs` (over `integrator::ensemble`) |
//! | `general` | any number of members, any power law F = k δ^p per contact | each member its own arrays, scalar but for the `avx2` kernel's powers | `general/` |
//!
//! Each engine declares the physics it integrates (`EngineKind::supports`)
//! and the documented speed of each of its kernels
//! ([`EngineId::ns_per_grain_step`]). [`select`] takes what a run needs
//! ([`Needs`]), the kernel asked for and this CPU ([`cpu::Cpu`]), and picks
//! the engine and kernel that support it at the lowest documented cost per
//! member; [`Selection::reason`] says why, and `chain.run.engine` records
//! both. A member's trajectory is bit-identical whichever engine runs it,
//! for the same kernel (tested).
//!
//! ```
//! use chain_sim::engine::{self, cpu::Cpu, kernel::{Kernel, KernelRequest}, EngineKind, Needs};
//! let s = engine::select(&Needs::hertz(32), KernelRequest::Exact, &Cpu::portable()).unwrap();
//! assert_eq!((s.id.kind, s.id.kernel), (EngineKind::Lanes, Kernel::Exact));
//! let s = engine::select(&Needs::hertz(1), KernelRequest::Fastest, &Cpu::portable()).unwrap();
//! assert_eq!(s.id.kind, EngineKind::Single);
//! assert!(s.reason.contains("1 member"));
//! ```

// pub: `cpu::Cpu::this` and `kernel::KernelRequest`: a CPU and a kernel
// are named beside the engine that runs them; the engines themselves are
// private (each reached through `select`).
pub mod cpu;
mod general;
pub mod kernel;
mod lanes;
mod single;

use chain_io::EnergyRecord;

use crate::integrator::ChainState;
use crate::integrator::ensemble::{Group, LANES, Shared};
use cpu::Cpu;
use kernel::{Kernel, KernelRequest};

/// What advances the members of one simulation, in blocks of steps.
///
/// Every method that takes a `slot` takes the index of a member among
/// those the engine holds (0..[`Engine::members`]).
pub trait Engine: Send {
    /// Which engine and kernel this is.
    fn id(&self) -> EngineId;

    /// Members held.
    fn members(&self) -> usize;

    /// Advances every member by `steps` steps of `dt` (µs). On entry and
    /// on exit the state is synchronised (x, v and the forces at one
    /// instant).
    fn advance(&mut self, dt: f64, steps: u64);

    /// The energies of the member in `slot`.
    fn energy(&self, slot: usize) -> EnergyRecord;

    /// Every member's total energy, in slot order, into `out` (cleared
    /// first).
    fn total_energies(&self, out: &mut Vec<f64>);

    /// ∫F dt of the left wall on grain 1 and of the right wall on grain N.
    fn wall_impulse(&self, slot: usize) -> [f64; 2];

    /// True when every member's state is finite.
    fn is_finite(&self) -> bool;

    /// Displacements of grains 1..=N of the member in `slot`.
    fn x_of(&self, slot: usize, out: &mut [f64]);

    /// Velocities of grains 1..=N of the member in `slot`.
    fn v_of(&self, slot: usize, out: &mut [f64]);

    /// Displacements then velocities of every member, member-major
    /// (slot s's N values at s·N).
    fn all_xv(&self, x: &mut [f64], v: &mut [f64]);

    /// Puts back one member's state (a checkpoint's).
    fn restore(&mut self, slot: usize, x: &[f64], v: &[f64], wall_impulse: [f64; 2]);

    /// Raises every member's overlap floor (below which a contact counts
    /// as open: `integrator::state`) to at least what an initial speed
    /// `speed` sets, for a run whose later kicks are faster than its
    /// start: a chain at rest kicked later then runs as if kicked at 0.
    fn raise_overlap_floor(&mut self, speed: f64);

    /// The energy the damping of the member in `slot` has dissipated so
    /// far (0 for a conservative engine).
    fn dissipated(&self, _slot: usize) -> f64 {
        0.0
    }

    /// Puts back what [`Engine::dissipated`] said (a checkpoint's).
    fn restore_dissipated(&mut self, _slot: usize, _dissipated: f64) {}

    /// The work the drives did on the member in `slot` so far (0 for an
    /// engine without drives).
    fn drive_work(&self, _slot: usize) -> f64 {
        0.0
    }

    /// Puts back what [`Engine::drive_work`] said (a checkpoint's).
    fn restore_drive_work(&mut self, _slot: usize, _work: f64) {}

    /// Puts the engine at step `step` of a run with time step `dt` (a
    /// checkpoint's): what is a function of time alone, the driven walls,
    /// follows. (The members' own state comes with [`Engine::restore`].)
    fn seek(&mut self, _step: u64, _dt: f64) {}

    /// Where the walls of the member in `slot` are, [x_L, x_R] (where a
    /// static load put them unless driven).
    fn wall_x_of(&self, _slot: usize) -> [f64; 2] {
        [0.0; 2]
    }

    /// The compiled variant that runs (`avx512`, `avx2`, `exact-avx2`,
    /// `exact`, `portable`), as `chain.run.kernel` records it.
    fn variant(&self) -> &'static str {
        self.id().kernel.variant(&Cpu::this())
    }

    /// Independent parts that may advance on separate threads.
    fn parts(&self) -> usize {
        1
    }

    /// The parts of [`Engine::parts`] lent out separately, with what they
    /// share for steps of `dt`; `None` for an engine of one part.
    fn split(&mut self, _dt: f64) -> Option<(Shared<'_>, Vec<Group<'_>>)> {
        None
    }

    /// The single chain's state, for an engine that holds one.
    fn chain_state(&self) -> Option<&ChainState> {
        None
    }
}

/// The engines there are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum EngineKind {
    /// One member: the single-chain kernels.
    Single,
    /// Any number of members, one per SIMD lane.
    Lanes,
    /// Any number of members and any power-law contacts, scalar.
    General,
}

impl EngineKind {
    /// Every engine: single, lanes, general.
    pub const ALL: [EngineKind; 3] = [EngineKind::Single, EngineKind::Lanes, EngineKind::General];

    /// `single` or `lanes`.
    pub fn name(self) -> &'static str {
        match self {
            EngineKind::Single => "single",
            EngineKind::Lanes => "lanes",
            EngineKind::General => "general",
        }
    }

    /// Why this engine cannot integrate `needs`, if it cannot: the physics
    /// each engine declares.
    pub(crate) fn supports(self, needs: &Needs) -> Result<(), String> {
        if let Some(what) = &needs.beyond
            && self != EngineKind::General
        {
            return Err(format!(
                "integrates conservative contacts alone, not {what}"
            ));
        }
        match (self, needs.law) {
            (_, ContactLaw::Hertz)
            | (EngineKind::General, ContactLaw::PowerLaw | ContactLaw::RealPowerLaw) => {}
            (_, ContactLaw::PowerLaw | ContactLaw::RealPowerLaw) => {
                return Err("integrates Hertz contacts (p = 3/2) only".into());
            }
        }
        match self {
            EngineKind::Single if needs.members != 1 => {
                Err(format!("holds one member, not {}", needs.members))
            }
            _ if needs.members == 0 => Err("no members".into()),
            _ => Ok(()),
        }
    }

    /// The kernels this engine is built with for `law`: the general
    /// engine's avx2 kernel differs from its exact one only in the powers
    /// without a closed form, so it offers it for those alone.
    pub fn kernels(self, law: ContactLaw) -> &'static [Kernel] {
        match (self, law) {
            (EngineKind::General, ContactLaw::RealPowerLaw) => &[Kernel::Exact, Kernel::Avx2],
            (EngineKind::General, _) => &[Kernel::Exact],
            _ => &Kernel::ALL,
        }
    }
}

/// The general engine's documented ns per (member-)grain-step, one
/// thread, whole process: its dearest case, a damped run whose exponent
/// takes `powf` (one call per contact and step), so that a plan does not
/// underprice a run on it. The exponents with a form of their own (1,
/// 3/2, 2, 5/2, integers; `general/`) cost a fraction of it: `make bench`
/// measures both against the C loop doing the same work, and
/// docs/benchmarks.md has the figures, the machine and the date. It is
/// above every Hertz engine's figure, so that Hertz runs never take it.
pub(crate) const GENERAL_NS_PER_GRAIN_STEP: f64 = 13.0;

/// The portable kernel's documented ns per grain-step, single chain and
/// lanes: the exact kernel's figures times the portable : exact ratio
/// measured on AMD Zen 3 (docs/benchmarks.md: 1.6 single, 1.85 lanes,
/// SSE2 against AVX2 code). It is the fastest kernel of no x86-64
/// machine, so a plan prices it only when asked for by name.
const PORTABLE_SINGLE: f64 = 2.1;
const PORTABLE_LANES: f64 = 3.5;

/// One engine with one kernel: what a run or a plan is priced at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct EngineId {
    /// The engine.
    pub kind: EngineKind,
    /// The kernel it runs.
    pub kernel: Kernel,
}

impl EngineId {
    /// The engine that holds `members` members with `kernel`: the
    /// single-chain engine for one, lanes for more (what [`select`] picks).
    pub fn for_members(members: u64, kernel: Kernel) -> EngineId {
        EngineId {
            kind: if members > 1 {
                EngineKind::Lanes
            } else {
                EngineKind::Single
            },
            kernel,
        }
    }

    /// Documented ns per (member-)grain-step, whole process, one kernel
    /// thread: `make bench`'s figures, as [`crate::cost`]'s module doc
    /// says where they were measured. The AVX2 kernel runs on no AVX-512
    /// machine, so its figures are the exact kernel's here times the
    /// ratio of the two on an AMD Zen 3 (docs/benchmarks.md).
    pub fn ns_per_grain_step(self) -> f64 {
        match (self.kind, self.kernel) {
            (EngineKind::Single, Kernel::Avx512) => 0.9,
            (EngineKind::Single, Kernel::Avx2) => 1.5,
            (EngineKind::Single, Kernel::Exact) => 1.3,
            (EngineKind::Single, Kernel::Portable) => PORTABLE_SINGLE,
            (EngineKind::Lanes, Kernel::Avx512) => 0.5,
            (EngineKind::Lanes, Kernel::Avx2) => 1.2,
            (EngineKind::Lanes, Kernel::Exact) => 1.9,
            (EngineKind::Lanes, Kernel::Portable) => PORTABLE_LANES,
            (EngineKind::General, _) => GENERAL_NS_PER_GRAIN_STEP,
        }
    }

    /// The members integrated per step for `members` held: the lanes
    /// engine fills whole groups of [`LANES`].
    pub fn slots(self, members: u64) -> u64 {
        match self.kind {
            EngineKind::Single | EngineKind::General => members,
            EngineKind::Lanes => members.div_ceil(LANES as u64) * LANES as u64,
        }
    }

    /// Documented ns per grain-step of each member held.
    pub(crate) fn ns_per_member_grain_step(self, members: u64) -> f64 {
        self.ns_per_grain_step() * self.slots(members.max(1)) as f64 / members.max(1) as f64
    }

    /// `lanes, exact`.
    pub fn describe(self) -> String {
        format!("{}, {}", self.kind.name(), self.kernel.name())
    }
}

/// The contact laws the engines know.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactLaw {
    /// F = (5/2) a δ^{3/2} on every contact ([`chain_physics::hertz`]).
    Hertz,
    /// F = k δ^p with some p ≠ 3/2 ([`chain_physics::power_law`]), each
    /// p one with a closed form of δ^p (1, 3/2, 2, 5/2, an integer up to
    /// 16: the general engine).
    PowerLaw,
    /// A power law where some p has no closed form (2.4, say): δ^p is
    /// `powf` on the exact kernel, four at a time on the avx2 one.
    RealPowerLaw,
}

impl ContactLaw {
    /// The law of `physics`: power law when some contact has p ≠ 3/2,
    /// a real one when some p has no closed form.
    pub fn of(physics: &chain_physics::Chain) -> ContactLaw {
        if physics.is_hertz() {
            ContactLaw::Hertz
        } else if (0..=physics.len()).any(|k| general::takes_powf(physics.law(k).exponent)) {
            ContactLaw::RealPowerLaw
        } else {
            ContactLaw::PowerLaw
        }
    }

    /// `Hertz contacts`, `power-law contacts`: how a reason names it.
    pub fn describe(self) -> &'static str {
        match self {
            ContactLaw::Hertz => "Hertz contacts",
            ContactLaw::PowerLaw | ContactLaw::RealPowerLaw => "power-law contacts",
        }
    }
}

/// What a run asks of an engine.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Needs {
    /// Members to hold.
    pub members: usize,
    /// The contacts' law: Hertz on every one, or power laws.
    pub law: ContactLaw,
    /// What acts beyond conservative contacts under gravity and a static
    /// load ([`chain_physics::Chain::beyond_plain`]: damping, drives),
    /// which only the general engine integrates; `None` otherwise.
    pub beyond: Option<String>,
}

impl Needs {
    /// Conservative Hertz contacts for `members` members.
    pub fn hertz(members: usize) -> Needs {
        Needs {
            members,
            law: ContactLaw::Hertz,
            beyond: None,
        }
    }

    /// The contacts and loads of `physics` for `members` members.
    pub fn of(physics: &chain_physics::Chain, members: usize) -> Needs {
        Needs {
            members,
            law: ContactLaw::of(physics),
            // Walls moved in by a static load are where the wall slots
            // hold them, and gravity is an increment after each kick:
            // every engine takes both.
            beyond: (!(physics.is_conservative() && physics.drives().is_empty()))
                .then(|| physics.beyond_plain()),
        }
    }
}

/// The engine and kernel picked for a run, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Selection {
    /// The engine and kernel picked.
    pub id: EngineId,
    /// One line: why this engine and this kernel.
    pub reason: String,
}

/// The engine and kernel that integrate `needs` on `cpu` at the lowest
/// documented cost per member, among the kernels `request` allows; an
/// error line when none can.
///
/// An engine that lacks the kernel asked for is priced with its own
/// fastest one when the request is `fastest` (the general engine has
/// `exact`, and `avx2` for the powers without a closed form), and is named in the error when no engine runs `needs`
/// with a kernel asked for by name; it is not named in the reason of an
/// engine that runs, so a Hertz run's reason is the same as before the
/// general engine.
pub fn select(needs: &Needs, request: KernelRequest, cpu: &Cpu) -> Result<Selection, String> {
    let (kernel, kernel_why) = request.resolve(cpu)?;
    let mut refusals = Vec::new();
    let mut lacking = Vec::new();
    let mut best: Option<EngineId> = None;
    for kind in EngineKind::ALL {
        if let Err(why) = kind.supports(needs) {
            refusals.push(format!("{} {why}", kind.name()));
            continue;
        }
        let kernel = if kind.kernels(needs.law).contains(&kernel) {
            kernel
        } else if request == KernelRequest::Fastest
            && let Some(own) = kind
                .kernels(needs.law)
                .iter()
                .copied()
                .rfind(|k| k.unavailable(cpu).is_none())
        {
            own
        } else {
            lacking.push(format!("{} has no kernel {}", kind.name(), kernel.name()));
            continue;
        };
        let id = EngineId { kind, kernel };
        let members = needs.members as u64;
        if best.is_none_or(|b| {
            id.ns_per_member_grain_step(members) < b.ns_per_member_grain_step(members)
        }) {
            best = Some(id);
        }
    }
    let Some(id) = best else {
        refusals.extend(lacking);
        return Err(format!("no engine runs this: {}", refusals.join("; ")));
    };
    let kernel_why = if id.kernel == kernel {
        kernel_why
    } else {
        format!(
            "the {} engine's fastest kernel here (it has no {})",
            id.kind.name(),
            kernel.name()
        )
    };
    let kernel = id.kernel;
    let members = match needs.members {
        1 => "1 member".to_owned(),
        k => format!("{k} members"),
    };
    Ok(Selection {
        id,
        reason: format!(
            "{members}: the {} engine, the cheapest per member that integrates {}{}{}; kernel {}: {kernel_why}",
            id.kind.name(),
            needs.law.describe(),
            needs
                .beyond
                .as_ref()
                .map_or_else(String::new, |what| format!(" with {what}")),
            if refusals.is_empty() {
                String::new()
            } else {
                format!(" ({})", refusals.join("; "))
            },
            kernel.name()
        ),
    })
}

/// Builds the engine `id` for members starting at displacements `x0`
/// (N; all 0, the touching positions, but for a static load) with
/// velocities `v0s[slot]` (N each), the walls where `physics` has them.
pub fn build(
    id: EngineId,
    physics: &chain_physics::Chain,
    x0: &[f64],
    v0s: &[Vec<f64>],
) -> Box<dyn Engine> {
    build_for_threads(id, physics, x0, v0s, 1)
}

/// As [`build`], the members laid out to advance on `threads` threads
/// (the lanes engine's groups: [`crate::integrator::ensemble::layout`];
/// a long single chain's grains:
/// [`crate::integrator::velocity_verlet::split`]); the members' bits are
/// the same for any `threads`.
pub(crate) fn build_for_threads(
    id: EngineId,
    physics: &chain_physics::Chain,
    x0: &[f64],
    v0s: &[Vec<f64>],
    threads: usize,
) -> Box<dyn Engine> {
    match id.kind {
        EngineKind::Single => Box::new(single::SingleEngine::new(
            id.kernel, physics, x0, &v0s[0], threads,
        )),
        EngineKind::Lanes => Box::new(lanes::LanesEngine::new(
            id.kernel, physics, x0, v0s, threads,
        )),
        EngineKind::General => Box::new(general::GeneralEngine::new(id.kernel, physics, x0, v0s)),
    }
}

#[cfg(test)]
mod tests;
