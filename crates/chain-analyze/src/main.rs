//! `chain-analyze ANALYSIS IN -o OUT [options]`: the thin binary over the
//! library. Parses arguments, runs one subcommand (`src/cmd/NAME.rs`), and
//! ends through `chain_io::cli::main` (any error one line on stderr).

use chain_analyze::cmd;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

const ABOUT: &str = "Analyses of chain-sim trajectories (Parquet in, tidy Parquet out).";

const LONG_ABOUT: &str = "\
Analyses of chain-sim trajectories. Each analysis reads a trajectory (IN, `-`
for stdin), streams it once, and writes a tidy Parquet table (OUT, `-` for
stdout) whose metadata carries the run record (`chain.run`), the stages
(`chain.stages`, this one appended) and the analysis' scalar results
(`chain.analyze.result`). The columns of every table are listed in
docs/analyses.md. Units: mm, µs, mg; frequencies in Hz.

Ensembles (chain-sim run --members K): every analysis reads them; per-member
tables gain a `member` column after their key, results for K > 1 hold the
mean over the members (plus per_member, across_members); velocities pools
the members into one histogram unless --per-member. `ensemble` reduces any
per-member table to mean, std and sem over the members at every key.

`many` runs several analyses over one read (a pipe read once), each writing
the table its own command writes.";

const EXAMPLES: &str = "\
Examples:
  # The fastest grain at every sample, straight from the simulator:
  chain-sim run my-chain.json -o - | chain-analyze vmax - -o vmax.parquet

  # Energies; over a long run ⟨K⟩/E comes out as 5/9:
  chain-analyze energy traj.parquet -o energy.parquet

  # σ_K over 100 µs windows and κ(t):
  chain-analyze fluctuation traj.parquet -o kappa.parquet --tau-us 100

  # Velocity histogram over the last 10 % of the run, 81 bins:
  chain-analyze velocities traj.parquet -o vel.parquet --bins 81

  # Contacts and wall impulse, statistics over t ≥ 15 000 µs:
  chain-analyze contacts traj.parquet -o contacts.parquet --from-us 15000
  chain-analyze impulse traj.parquet -o impulse.parquet --from-us 15000

  # DCT of v² of grain 19 over the first 10 000 µs, f < 200 Hz removed:
  chain-analyze spectrum toy39.parquet -o dct.parquet --grain 19 --to-us 10000

  # Kinetic energy per grain over the initial kick energy, every 10th sample:
  chain-analyze ke-density toy39.parquet -o ke.parquet \\
      --normalize kick --stride 10

  # Overlap and forces of contacts 0, 19 and 38 (a damped run's damping too):
  chain-analyze forces traj.parquet -o forces.parquet --contacts 0,19,38

  # Wall-contact episodes; the energy metric of Thirumalai and Mountain:
  chain-analyze walls traj.parquet -o walls.parquet
  chain-analyze ergodicity traj.parquet -o ergodicity.parquet

  # The leading solitary wave: position, speed, amplitude; V_s vs Nesterenko:
  chain-analyze waves traj.parquet -o waves.parquet

  # The largest Lyapunov exponent from an ensemble (9 members, ε = 1e-20):
  chain-sim run my-chain.json --members 9 --perturbation 1e-20 -q \\
      -o ens9.parquet
  chain-analyze lyapunov ens9.parquet -o lyapunov.parquet

  # The energy a pulse takes across contact 19, and what it leaves behind:
  chain-analyze transmission traj.parquet -o tr.parquet --interface 19

  # Several analyses over one read of the trajectory, each its own table:
  chain-analyze many traj.parquet --vmax vmax.parquet \\
      --fluctuation kappa.parquet --fluctuation-tau-us 50

  # Headline numbers as JSON:
  chain-analyze summary traj.parquet | grep mean_kinetic_fraction

  # An ensemble of 8: |v_max|(t) per member, then mean, std, sem over them:
  chain-sim run my-chain.json --members 8 -q -o ens.parquet
  chain-analyze vmax ens.parquet -o vmax-ens.parquet
  chain-analyze ensemble vmax-ens.parquet -o vmax-mean.parquet";

#[derive(Parser)]
#[command(name = "chain-analyze", version, about = ABOUT, long_about = LONG_ABOUT, after_help = EXAMPLES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    Energy(cmd::energy::Args),
    KeDensity(cmd::ke_density::Args),
    Vmax(cmd::vmax::Args),
    Fluctuation(cmd::fluctuation::Args),
    Velocities(cmd::velocities::Args),
    Contacts(cmd::contacts::Args),
    Forces(cmd::forces::Args),
    Impulse(cmd::impulse::Args),
    Spectrum(cmd::spectrum::Args),
    Summary(cmd::summary::Args),
    Ensemble(cmd::ensemble::Args),
    Walls(cmd::walls::Args),
    Ergodicity(cmd::ergodicity::Args),
    Waves(cmd::waves::Args),
    Lyapunov(cmd::lyapunov::Args),
    Transmission(cmd::transmission::Args),
    Many(cmd::many::Args),
}

fn main() -> ExitCode {
    chain_io::cli::main("chain-analyze", |cli: Cli| match cli.command {
        Command::Energy(args) => cmd::run(args),
        Command::KeDensity(args) => cmd::run(args),
        Command::Vmax(args) => cmd::run(args),
        Command::Fluctuation(args) => cmd::run(args),
        Command::Velocities(args) => cmd::run(args),
        Command::Contacts(args) => cmd::run(args),
        Command::Forces(args) => cmd::run(args),
        Command::Impulse(args) => cmd::run(args),
        Command::Spectrum(args) => cmd::run(args),
        Command::Summary(args) => cmd::summary::run(args),
        Command::Ensemble(args) => cmd::ensemble::run(args),
        Command::Walls(args) => cmd::run(args),
        Command::Ergodicity(args) => cmd::run(args),
        Command::Waves(args) => cmd::run(args),
        Command::Lyapunov(args) => cmd::run(args),
        Command::Transmission(args) => cmd::run(args),
        Command::Many(args) => cmd::many::run(args),
    })
}
