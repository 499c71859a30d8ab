use chain_sim::SimError;
use chain_sim::engine::cpu::{self, Cpu};
use chain_sim::engine::kernel::{Kernel, KernelRequest};
use chain_sim::engine::{self, ContactLaw, EngineKind, Needs};

/// Print this CPU, the features the kernels use, and the kernel each
/// engine runs here.
#[derive(clap::Args)]
#[command(after_help = "\
The kernels pick their instructions at run time (nothing is built for one CPU):
`exact` runs everywhere, bit-identical on every machine; `portable` is its
arithmetic built for the baseline ISA alone (SSE2, NEON: vectorised by the
compiler, no run-time dispatch), bit-identical to it; `avx2` needs AVX2 and
FMA; `avx512` needs AVX-512F. `--kernel fastest` (the default of `chain-sim
run`) takes the last of these the CPU has, for every engine that has it (so
that an ensemble's members are bit-identical to their single runs): the table.
The general engine has `exact`, and `avx2` for an exponent p without a closed
form of δ^p (not 1, 3/2, 2, 5/2 or an integer up to 16), where `exact` calls
`powf`. `variant` is what `chain.run.kernel` records; ns is the documented
cost per (member-)grain-step a plan prices.

Examples:
  chain-sim kernels")]
pub struct Args {}

pub fn run(_args: Args) -> Result<(), SimError> {
    let cpu = Cpu::this();
    let mut out = format!("CPU: {}\n", cpu::model_name());
    let missing: Vec<&str> = [
        (cpu.avx512f, "AVX-512F"),
        (cpu.avx2, "AVX2"),
        (cpu.fma, "FMA"),
    ]
    .iter()
    .filter(|(has, _)| !has)
    .map(|(_, name)| *name)
    .collect();
    out += &format!(
        "features: {}{}\n",
        cpu.describe(),
        if missing.is_empty() || missing.len() == 3 {
            String::new()
        } else {
            format!(" (no {})", missing.join(", "))
        }
    );
    out += "kernels:\n";
    for k in Kernel::ALL {
        out += &match k.unavailable(&cpu) {
            None => format!("  {:<8} runs here as {}\n", k.name(), k.variant(&cpu)),
            Some(why) => format!("  {:<8} not here: {why}\n", k.name()),
        };
    }
    out += &format!(
        "{:<8} {:<18} {:<8} {:<11} {:>4}\n",
        "engine", "runs", "kernel", "variant", "ns"
    );
    let power = |law| Needs {
        law,
        ..Needs::hertz(1)
    };
    for (kind, needs, what) in [
        (EngineKind::Single, Needs::hertz(1), "1 member, Hertz"),
        (EngineKind::Lanes, Needs::hertz(8), "members, Hertz"),
        (
            EngineKind::General,
            power(ContactLaw::PowerLaw),
            "any, p with a form",
        ),
        (
            EngineKind::General,
            power(ContactLaw::RealPowerLaw),
            "any, other p",
        ),
    ] {
        let s = engine::select(&needs, KernelRequest::Fastest, &cpu).map_err(|problem| {
            SimError::Run {
                path: "kernels".into(),
                problem,
            }
        })?;
        debug_assert_eq!(s.id.kind, kind);
        // The general engine is scalar, built without target features,
        // but for the avx2 kernel's powers.
        let variant = if kind == EngineKind::General && s.id.kernel == Kernel::Exact {
            "exact"
        } else {
            s.id.kernel.variant(&cpu)
        };
        out += &format!(
            "{:<8} {:<18} {:<8} {:<11} {:>4.1}\n",
            kind.name(),
            what,
            s.id.kernel.name(),
            variant,
            s.id.ns_per_grain_step()
        );
    }
    super::print_out(&out)
}
