use crate::defaults::transmission;
use crate::{Context, Result};
use crate::{Transmission, TransmissionOptions as Options};
use chain_io::RunRecord;
use chain_io::tables::transmission::SPEC;

const PROSE: &str = "\
One row per sample and member: a pulse's energy on either side of an
interface and near it. Grain i holds e_i = m_i v_i²/2 plus half of each of
its two contacts' potential (a wall's contact wholly), each contact by its
own law, so Σ e_i = K + V. The interface is contact k, between grains k and
k + 1: by default the one contact whose grains differ (mass, radius,
material), or with identical grains the one change of contact law;
--interface K names it. E_left sums grains 1..k − W, E_near k − W + 1..k + W
(W = --near), E_right k + W + 1..N; E_0 is the energy at t = 0. The result
reads R = E_left/E_0 (reflected) and T = E_right/E_0 (transmitted) at the
last sample before the transmitted front (a grain with e_i ≥ F·E_0, F =
--floor) reaches the far wall's last max(W, 1) grains, or a reflected front
the near wall's, or at --at-us; and counts the pulses running away from the
interface there (velocity peaks at grains with e_i ≥ F·E_0). Light grains
into heavy ones reflect part of a pulse; heavy into light break it into a
train of solitary waves (Nesterenko 2001). Conservative runs only.";

const EXAMPLES: &str = "\
# Hertz contacts, then p = 2.5: found from the contact laws:
chain-sim run preset:interface-n38-p1.5-p2.5 --t-end-us 2000 -q \\
    -o iface.parquet
chain-analyze transmission iface.parquet -o tr.parquet

# Identical grains: an interface named by hand reflects nothing:
chain-analyze transmission traj.parquet -o tr-19.parquet --interface 19 \\
    --at-us 800";

/// The energy a pulse takes across an interface, and what it leaves.
#[derive(clap::Args)]
#[command(after_help = super::usage(PROSE, &SPEC, EXAMPLES))]
pub struct Args {
    #[command(flatten)]
    io: super::Io,
    /// The interface: contact K, between grains K and K + 1 (default: where
    /// the grains or the contact law change).
    #[arg(long, value_name = "K")]
    interface: Option<u32>,
    /// Grains of near zone on either side of the interface contact.
    #[arg(long, default_value_t = transmission::NEAR, value_name = "W")]
    near: u32,
    /// A grain carries a pulse when its energy is at least this share of E_0.
    #[arg(long, default_value_t = transmission::FLOOR, value_name = "F",
          allow_negative_numbers = true)]
    floor: f64,
    /// Read the fractions at the first sample at or after this time, µs.
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    at_us: Option<f64>,
}

impl super::Single for Args {
    const NAME: &'static str = "transmission";
    type Analysis = Transmission;
    fn io(&self) -> &super::Io {
        &self.io
    }
    fn analysis(&self, ctx: &Context, run: &RunRecord) -> Result<Transmission> {
        let opts = Options {
            interface: self.interface,
            near: self.near,
            floor: self.floor,
            at_us: self.at_us,
        };
        Transmission::new(ctx, run, opts)
    }
}
