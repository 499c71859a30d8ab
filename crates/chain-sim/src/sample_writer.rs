//! A run's writer thread: blocks of samples from the integrator become
//! trajectory rows, in the output itself ([`TrajectoryWriter`]) or in the
//! numbered parts of a checkpoint folder ([`Parts`]). The Parquet encoding
//! runs beside the integration, so a densely sampled run costs little more
//! than its steps.

use std::path::PathBuf;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::{self, JoinHandle};

use chain_io::{
    Energies, EnergySeriesWriter, FrameColumns, FrameScalars, OutputTarget, TrajectoryWriter,
};

use crate::checkpoint;
use crate::error::SimError;
use crate::simulation::Simulation;

/// Samples handed from the integrator to the writer thread: per sample,
/// every member's N displacements and velocities, members in order, and
/// for a damped or driven run each member's per-frame values (the energy
/// dissipated, the drives' work, the driven walls' positions).
pub(crate) struct Block {
    pub t: Vec<f64>,
    pub x: Vec<f64>,
    pub v: Vec<f64>,
    /// Per sample and member (damped or driven runs; empty otherwise).
    pub w: Vec<FrameScalars>,
}

impl Block {
    /// Room for `samples` samples of `values_per_sample` values each.
    pub fn with_capacity(values_per_sample: usize, samples: usize) -> Block {
        Block {
            t: Vec::with_capacity(samples),
            x: Vec::with_capacity(samples * values_per_sample),
            v: Vec::with_capacity(samples * values_per_sample),
            w: Vec::new(),
        }
    }

    /// Each member's per-frame values now, for a damped or driven run.
    fn push_scalars(&mut self, sim: &Simulation) {
        if sim.frame_columns() != FrameColumns::NONE {
            self.w
                .extend((0..sim.members().len()).map(|slot| sim.frame_scalars(slot)));
        }
    }

    /// Samples held.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Appends the simulation's current sample.
    pub fn push_current(&mut self, sim: &Simulation) {
        self.t.push(sim.t_us());
        let (at, values) = (self.x.len(), sim.chain.len() * sim.members().len());
        self.x.resize(at + values, 0.0);
        self.v.resize(at + values, 0.0);
        sim.all_xv(&mut self.x[at..], &mut self.v[at..]);
        self.push_scalars(sim);
    }

    /// Integrates `count` samples onto the end.
    pub fn advance(
        &mut self,
        sim: &mut Simulation,
        count: u64,
        source: &str,
    ) -> Result<(), SimError> {
        let (at, values) = (self.x.len(), sim.chain.len() * sim.members().len());
        let end = at + count as usize * values;
        self.x.resize(end, 0.0);
        self.v.resize(end, 0.0);
        let first = sim.sample();
        if sim.frame_columns() != FrameColumns::NONE {
            // Damped or driven: the general engine, one part; the values
            // after each sample.
            for s in 0..count as usize {
                let at = at + s * values;
                let rows = at..at + values;
                sim.advance_samples(1, &mut self.x[rows.clone()], &mut self.v[rows], source)?;
                self.push_scalars(sim);
            }
        } else {
            sim.advance_samples(count, &mut self.x[at..], &mut self.v[at..], source)?;
        }
        self.t
            .extend((first + 1..=first + count).map(|s| sim.t_of(s)));
        Ok(())
    }
}

/// Samples per block handed to the writer: about 2^18 values of x (and of
/// v), at least one sample.
pub(crate) fn samples_per_block(values_per_sample: usize) -> usize {
    ((1usize << 18) / values_per_sample.max(1)).clamp(1, 256)
}

/// How rows are laid out: N grains, the members in order, and whether the
/// file has a member column.
#[derive(Clone)]
pub(crate) struct Layout {
    pub grains: usize,
    pub members: Vec<u32>,
    pub ensemble: bool,
    /// The per-frame columns rows carry.
    pub columns: FrameColumns,
}

impl Layout {
    pub fn of(sim: &Simulation) -> Layout {
        Layout {
            grains: sim.chain.len(),
            members: sim.members().to_vec(),
            ensemble: sim.ensemble().is_some(),
            columns: sim.frame_columns(),
        }
    }

    /// A trajectory writer for these rows at `target`.
    pub fn writer(&self, target: &OutputTarget) -> Result<TrajectoryWriter, SimError> {
        Ok(TrajectoryWriter::create_with(
            target,
            self.grains,
            self.ensemble.then(|| self.members.clone()),
            self.columns,
        )?)
    }

    /// One member's rows of one sample, with its per-frame values.
    pub fn push(
        &self,
        w: &mut TrajectoryWriter,
        t: f64,
        member: u32,
        (x, v): (&[f64], &[f64]),
        scalars: FrameScalars,
    ) -> Result<(), SimError> {
        w.push_frame(t, member, x, v, scalars)?;
        Ok(())
    }
}

/// Where the writer thread puts rows.
pub(crate) trait RowSink: Send + 'static {
    /// One member's rows of one sample.
    fn push(
        &mut self,
        layout: &Layout,
        t: f64,
        member: u32,
        xv: (&[f64], &[f64]),
        scalars: FrameScalars,
    ) -> Result<(), SimError>;

    /// Closes the part being written and returns its rows (a checkpoint);
    /// a sink without parts closes nothing.
    fn cut(&mut self) -> Result<u64, SimError> {
        Ok(0)
    }
}

/// The output itself: it has no parts.
impl RowSink for TrajectoryWriter {
    fn push(
        &mut self,
        layout: &Layout,
        t: f64,
        member: u32,
        xv: (&[f64], &[f64]),
        scalars: FrameScalars,
    ) -> Result<(), SimError> {
        layout.push(self, t, member, xv, scalars)
    }
}

/// An energy series: each member's K and V at every sample, computed here
/// (on the writer thread) from the x and v the trajectory would hold, with
/// the chain of the run's own record, as an analysis of that trajectory
/// computes them ([`Energies::of`]).
pub(crate) struct EnergySink {
    pub writer: EnergySeriesWriter,
    chain: chain_physics::Chain,
}

impl EnergySink {
    /// The series of `sim`'s run at `job`'s target. Refused for a damped or
    /// driven run, whose energy balance needs the per-frame work.
    pub fn create(sim: &Simulation, job: &crate::run::Job<'_>) -> Result<EnergySink, SimError> {
        if sim.frame_columns() != FrameColumns::NONE {
            return Err(SimError::Run {
                path: job.source.into(),
                problem: "--energies-only: this run damps or drives, and its energy balance \
                          needs the work per frame; write the trajectory"
                    .into(),
            });
        }
        Ok(EnergySink {
            writer: EnergySeriesWriter::create(job.target, sim.ensemble().is_some())?,
            chain: job.record(sim).chain(),
        })
    }
}

impl RowSink for EnergySink {
    fn push(
        &mut self,
        _layout: &Layout,
        t: f64,
        member: u32,
        (x, v): (&[f64], &[f64]),
        _scalars: FrameScalars,
    ) -> Result<(), SimError> {
        self.writer
            .push(t, member, Energies::of(&self.chain, x, v))?;
        Ok(())
    }
}

/// The parts of a checkpointed run: part `next` is being written.
pub(crate) struct Parts {
    dir: PathBuf,
    next: usize,
    current: Option<(TrajectoryWriter, u64)>,
    layout: Layout,
    /// The record every part carries (structurally valid; the final file
    /// gets the final one).
    metadata: (String, String),
}

impl Parts {
    /// Parts in `dir` from number `next` on, each carrying `metadata`.
    pub fn new(dir: PathBuf, next: usize, layout: Layout, metadata: (String, String)) -> Parts {
        Parts {
            dir,
            next,
            current: None,
            layout,
            metadata,
        }
    }

    fn open(&self) -> Result<TrajectoryWriter, SimError> {
        let path = self.dir.join(checkpoint::part_name(self.next));
        self.layout.writer(&OutputTarget::File(path))
    }
}

impl RowSink for Parts {
    fn push(
        &mut self,
        layout: &Layout,
        t: f64,
        member: u32,
        xv: (&[f64], &[f64]),
        scalars: FrameScalars,
    ) -> Result<(), SimError> {
        if self.current.is_none() {
            self.current = Some((self.open()?, 0));
        }
        let (w, rows) = self.current.as_mut().expect("just opened");
        layout.push(w, t, member, xv, scalars)?;
        *rows += xv.0.len() as u64;
        Ok(())
    }

    /// Closes the current part (an empty part when nothing was written).
    fn cut(&mut self) -> Result<u64, SimError> {
        let (w, rows) = match self.current.take() {
            Some(c) => c,
            None => (self.open()?, 0),
        };
        w.finish(vec![self.metadata.clone()])?;
        self.next += 1;
        Ok(rows)
    }
}

/// What the integrator tells the writer thread.
enum ToWriter {
    Samples(Block),
    /// Close the current part and report its rows.
    Cut(SyncSender<Result<u64, SimError>>),
}

/// The writer thread and the channel to it.
pub(crate) struct WriterThread<S> {
    tx: SyncSender<ToWriter>,
    handle: JoinHandle<Result<S, SimError>>,
}

impl<S: RowSink> WriterThread<S> {
    /// Starts writing rows laid out as `layout` into `sink`.
    pub fn start(sink: S, layout: Layout) -> WriterThread<S> {
        let (tx, rx) = sync_channel::<ToWriter>(4);
        let handle = thread::spawn(move || write_blocks(sink, rx, layout));
        WriterThread { tx, handle }
    }

    /// Hands a block over; false when the writer has stopped (its error
    /// comes with [`WriterThread::join`]).
    pub fn send(&self, block: Block) -> bool {
        self.tx.send(ToWriter::Samples(block)).is_ok()
    }

    /// Closes the part being written once every block sent is in it: its
    /// rows, or `None` when the writer has stopped.
    pub fn cut(&self) -> Option<Result<u64, SimError>> {
        let (reply_tx, reply_rx) = sync_channel(1);
        self.tx.send(ToWriter::Cut(reply_tx)).ok()?;
        reply_rx.recv().ok()
    }

    /// Waits for every block to be written and returns the sink.
    pub fn join(self) -> Result<S, SimError> {
        drop(self.tx);
        self.handle
            .join()
            .expect("the writer thread does not panic")
    }
}

fn write_blocks<S: RowSink>(
    mut sink: S,
    rx: Receiver<ToWriter>,
    layout: Layout,
) -> Result<S, SimError> {
    let (n, k) = (layout.grains, layout.members.len());
    for msg in rx {
        match msg {
            ToWriter::Samples(block) => {
                for (s, t) in block.t.iter().enumerate() {
                    for (slot, &member) in layout.members.iter().enumerate() {
                        let at = (s * k + slot) * n;
                        sink.push(
                            &layout,
                            *t,
                            member,
                            (&block.x[at..at + n], &block.v[at..at + n]),
                            block.w.get(s * k + slot).copied().unwrap_or_default(),
                        )?;
                    }
                }
            }
            ToWriter::Cut(reply) => {
                let result = sink.cut();
                let failed = result.is_err();
                let _ = reply.send(result);
                if failed {
                    break;
                }
            }
        }
    }
    Ok(sink)
}
