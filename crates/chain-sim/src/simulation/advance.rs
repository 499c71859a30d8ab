//! Advancing a simulation by samples: one at a time
//! ([`Simulation::advance_to_next_sample`]), or many, an ensemble's groups
//! shared out over threads ([`Simulation::advance_samples`], each thread's
//! part a [`Lot`]).

use super::Simulation;
#[cfg(doc)]
use super::SimulationOptions;
use super::checks::{CheckSchedule, Step, record_energies};
use crate::error::SimError;
use crate::integrator::ensemble::{self as lanes, Group, Shared};

/// One thread's part of [`Simulation::advance_samples`]: a run of groups,
/// its members' rows of every sample, and their worst energy errors.
struct Lot<'a, 'g> {
    groups: Vec<Group<'g>>,
    x: Vec<&'a mut [f64]>,
    v: Vec<&'a mut [f64]>,
    worst: &'a mut [f64],
}

impl Lot<'_, '_> {
    /// Advances the groups over their samples, from sample `first` of
    /// `samples`, as [`Simulation::advance_to_next_sample`] does each,
    /// and stops after a sample at which a group is no longer finite.
    fn run(
        mut self,
        shared: &Shared<'_>,
        (reference, scale): (&[f64], &[f64]),
        mut schedule: CheckSchedule,
        first: u64,
        samples: u64,
    ) -> Share {
        let offset = self.groups[0].first();
        let count = self.x.len() as u64;
        for (done, (xs, vs)) in self.x.into_iter().zip(self.v).enumerate() {
            let last = first + done as u64 + 2 >= samples;
            let (groups, worst) = (&mut self.groups, &mut *self.worst);
            schedule.sample(last, |step| match step {
                Step::Advance(steps) => groups.iter_mut().for_each(|g| g.advance(shared, steps)),
                Step::CheckEnergy => {
                    for g in groups.iter() {
                        let members = g.first()..g.first() + g.len();
                        record_energies(
                            &mut worst[members.start - offset..members.end - offset],
                            &reference[members.clone()],
                            &scale[members],
                            &g.total_energies(shared),
                        );
                    }
                }
            });
            if !self.groups.iter().all(|g| g.is_finite()) {
                return Share {
                    schedule,
                    samples: done as u64 + 1,
                };
            }
            let n = shared.grains();
            for g in &self.groups {
                let rows = (g.first() - offset) * n..(g.first() - offset + g.len()) * n;
                g.rows(n, &mut xs[rows.clone()], &mut vs[rows]);
            }
        }
        Share {
            schedule,
            samples: count,
        }
    }
}

/// What one thread of [`Simulation::advance_samples`] did.
struct Share {
    schedule: CheckSchedule,
    /// Samples its groups completed (all asked, unless one stopped being
    /// finite).
    samples: u64,
}

impl Simulation {
    /// Integrates to the next sample time. Errors when the state stops
    /// being finite (a time step far too large).
    pub fn advance_to_next_sample(&mut self, source: &str) -> Result<(), SimError> {
        let dt = self.plan.dt_us;
        let mut schedule = self.schedule();
        let last = self.sample + 2 >= self.plan.samples;
        let Simulation {
            engine,
            reference,
            scale,
            max_rel_error,
            ..
        } = self;
        let mut energies = Vec::with_capacity(reference.len());
        schedule.sample(last, |step| match step {
            Step::Advance(steps) => engine.advance(dt, steps),
            Step::CheckEnergy => {
                engine.total_energies(&mut energies);
                record_energies(max_rel_error, reference, scale, &energies);
            }
        });
        self.adopt(schedule);
        self.sample += 1;
        if !self.engine.is_finite() {
            return Err(self.not_finite(source));
        }
        // The sample is taken after its kicks (the caller reads it now).
        self.kick_at_this_sample();
        Ok(())
    }

    fn not_finite(&self, source: &str) -> SimError {
        SimError::Run {
            path: source.into(),
            problem: format!(
                "the state is no longer finite (or past 1e30 mm) at t = {} µs: dt_us = {} is far too large for these contacts (shortest collision time {} µs)",
                crate::numfmt::echo(self.t_us()),
                crate::numfmt::echo(self.plan.dt_us),
                self.plan
                    .shortest_collision_time_us
                    .map_or_else(|| "n/a".to_owned(), crate::numfmt::echo)
            ),
        }
    }

    /// Integrates `count` more samples and writes each one's displacements
    /// and velocities, member-major as [`Simulation::all_xv`], into `x` and
    /// `v` (sample s at s·K·N; `count`·K·N values each). The same as
    /// `count` × ([`Simulation::advance_to_next_sample`], `all_xv`), bit
    /// for bit, but an ensemble's groups (of 8 members, or 4 where that
    /// shares the vectors out more evenly: [`lanes::layout`]) are shared
    /// out over the threads of [`SimulationOptions::threads`]: the groups
    /// are independent, and each runs its `count` samples with no wait for
    /// the others (one join per call, not one per sample, so the threads cost
    /// nothing noticeable even at N = 38).
    pub fn advance_samples(
        &mut self,
        count: u64,
        x: &mut [f64],
        v: &mut [f64],
        source: &str,
    ) -> Result<(), SimError> {
        let kn = self.chain.len() * self.members.len();
        assert!(x.len() == count as usize * kn && v.len() == x.len());
        assert!(
            self.sample + count < self.plan.samples,
            "past the last sample"
        );
        // Later kicks act between samples: the runs of samples end where
        // one acts, and its sample is taken again once it has.
        if let Some(k) = self.next_kick_sample()
            && k < self.sample + count
        {
            let first = k - self.sample;
            let (x0, x1) = x.split_at_mut(first as usize * kn);
            let (v0, v1) = v.split_at_mut(first as usize * kn);
            self.advance_samples(first, x0, v0, source)?;
            return self.advance_samples(count - first, x1, v1, source);
        }
        let threads = self.threads.min(self.engine.parts());
        if threads <= 1 || count == 0 {
            for (xs, vs) in x.chunks_mut(kn.max(1)).zip(v.chunks_mut(kn.max(1))) {
                self.advance_to_next_sample(source)?;
                self.all_xv(xs, vs);
            }
            return Ok(());
        }
        self.advance_on_threads(count, threads, x, v, source)?;
        // The last sample's rows were taken before its kicks: again.
        if self.kick_at_this_sample() {
            let last = (count as usize - 1) * kn;
            self.all_xv(&mut x[last..], &mut v[last..]);
        }
        Ok(())
    }

    /// [`Simulation::advance_samples`] of `count` samples with no kick
    /// before the last, the groups' runs on `threads` threads (the caller's
    /// and `threads` − 1 more).
    fn advance_on_threads(
        &mut self,
        count: u64,
        threads: usize,
        x: &mut [f64],
        v: &mut [f64],
        source: &str,
    ) -> Result<(), SimError> {
        let n = self.chain.len();
        let (dt, first, samples) = (self.plan.dt_us, self.sample, self.plan.samples);
        let schedule = self.schedule();
        let Simulation {
            engine,
            reference,
            scale,
            max_rel_error,
            ..
        } = self;
        let (shared, groups) = engine
            .split(dt)
            .expect("an engine of several parts lends them out");
        let lots = lots(groups, threads, max_rel_error, (x, v), n);
        let (shared, reference) = (&shared, (&reference[..], &scale[..]));
        let work = |lot: Lot<'_, '_>| lot.run(shared, reference, schedule, first, samples);
        let shares: Vec<Share> = std::thread::scope(|scope| {
            let mut lots = lots.into_iter();
            let own = lots.next().expect("at least one lot");
            let others: Vec<_> = lots.map(|lot| scope.spawn(move || work(lot))).collect();
            let mut shares = vec![work(own)];
            shares.extend(
                others
                    .into_iter()
                    .map(|h| h.join().expect("a kernel thread does not panic")),
            );
            shares
        });
        // Every run followed the same schedule; the first sample at which
        // any group stopped being finite is where the run fails.
        let done = shares.iter().map(|s| s.samples).min().unwrap_or(count);
        let schedule = shares
            .iter()
            .find(|s| s.samples == done)
            .map_or(schedule, |s| s.schedule);
        self.adopt(schedule);
        self.sample = first + done;
        if done < count {
            return Err(self.not_finite(source));
        }
        Ok(())
    }
}

/// The groups as contiguous runs, one [`Lot`] per thread, as even in
/// vectors as whole groups allow (the runs the engine's layout was made
/// for); each sample's rows of `x` and `v` (K·N values a sample, N = `n`)
/// and the worst errors `worst` cut at the same members.
fn lots<'a, 'g>(
    groups: Vec<Group<'g>>,
    threads: usize,
    mut worst: &'a mut [f64],
    (x, v): (&'a mut [f64], &'a mut [f64]),
    n: usize,
) -> Vec<Lot<'a, 'g>> {
    let kn = worst.len() * n;
    let runs = lanes::runs(&groups, threads);
    let mut lots = Vec::new();
    let mut groups = groups.into_iter();
    for per in runs {
        let run: Vec<Group<'_>> = groups.by_ref().take(per).collect();
        let (mine, rest) = worst.split_at_mut(run.iter().map(|g| g.len()).sum());
        worst = rest;
        lots.push(Lot {
            groups: run,
            x: Vec::new(),
            v: Vec::new(),
            worst: mine,
        });
    }
    for (mut xs, mut vs) in x.chunks_mut(kn).zip(v.chunks_mut(kn)) {
        for lot in &mut lots {
            let len = lot.worst.len() * n;
            let (xa, xb) = std::mem::take(&mut xs).split_at_mut(len);
            let (va, vb) = std::mem::take(&mut vs).split_at_mut(len);
            lot.x.push(xa);
            lot.v.push(va);
            (xs, vs) = (xb, vb);
        }
    }
    lots
}
