//! The kernels: the arithmetic an engine's steps are made of.
//!
//! | kernel | needs | δ^{3/2} | reproducible |
//! |---|---|---|---|
//! | `portable` | any CPU, no run-time dispatch: the baseline ISA alone (SSE2 on x86-64, NEON on aarch64), vectorised by the compiler | the exact kernel's arithmetic | bit-identical to `exact` on every machine |
//! | `exact` | any CPU (built 4-wide for AVX2 where present) | δ·√δ, correctly rounded root, no fused multiply-add | bit-identical on every machine |
//! | `avx2` | AVX2 and FMA | `vrsqrtps` of δ (scaled by a power of four where the block's floor is below single precision's range) and a series, within 2.5·10⁻¹³ of the force ([`crate::integrator`]'s `avx2`) | bit-identical on AVX2 + FMA machines whose `vrsqrtps` agree (the ISA bounds its error, not its bits: one vendor's CPUs) |
//! | `avx512` | AVX-512F | `vrsqrt14pd` and a series, within 5.7·10⁻¹³ of the force ([`crate::integrator`]'s `avx512`) | bit-identical on AVX-512 machines |
//!
//! A run names what it wants with a [`KernelRequest`] (`--kernel NAME`;
//! `--exact` is `--kernel exact`); [`KernelRequest::resolve`] turns it into
//! the kernel that runs on this CPU, with the reason.
//!
//! ```
//! use chain_sim::engine::cpu::Cpu;
//! use chain_sim::engine::kernel::{Kernel, KernelRequest};
//! let (k, why) = KernelRequest::Fastest.resolve(&Cpu::portable()).unwrap();
//! assert_eq!(k, Kernel::Exact);
//! assert!(why.contains("AVX-512F"));
//! assert!(KernelRequest::Avx512.resolve(&Cpu::portable()).is_err());
//! assert!(KernelRequest::Avx2.resolve(&Cpu::portable()).is_err());
//! ```

use super::cpu::Cpu;

/// The arithmetic of a step. Results are bit-identical for the same
/// kernel, scheme, time step and initial state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Kernel {
    /// The exact kernel's code built for the baseline ISA alone, without
    /// intrinsics or target features: the plain-Rust lane loops, which the
    /// compiler vectorises for whatever the build targets (SSE2 on x86-64,
    /// NEON on aarch64). Its arithmetic is the exact kernel's (correctly
    /// rounded roots, no fused multiply-add), so its results are
    /// bit-identical to [`Kernel::Exact`]'s; it is the kernel a CPU
    /// without the x86 extensions gets vectors from, and on x86-64 the
    /// yardstick of what the compiler makes of plain code.
    Portable,
    /// Plain IEEE operations, correctly rounded square roots, no fused
    /// multiply-add: the same bits on every machine.
    Exact,
    /// AVX2 and FMA: δ^{3/2} from `vrsqrtps` refined by a series, fused
    /// multiply-adds, 4-wide. On a CPU without both the kernels run the
    /// exact arithmetic instead ([`Kernel::variant`] says so); a run never
    /// asks for it there ([`KernelRequest::resolve`]).
    Avx2,
    /// AVX-512F: δ^{3/2} from `vrsqrt14pd` refined by a series, fused
    /// multiply-adds. On a CPU without AVX-512F the kernels run the exact
    /// arithmetic instead ([`Kernel::variant`] says so); a run never asks
    /// for it there ([`KernelRequest::resolve`]).
    Avx512,
}

impl Kernel {
    /// Every kernel, slowest first.
    pub const ALL: [Kernel; 4] = [
        Kernel::Portable,
        Kernel::Exact,
        Kernel::Avx2,
        Kernel::Avx512,
    ];

    /// The name `--kernel` takes and the plan prints.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Portable => "portable",
            Kernel::Exact => "exact",
            Kernel::Avx2 => "avx2",
            Kernel::Avx512 => "avx512",
        }
    }

    /// The fastest kernel `cpu` runs: AVX-512, else AVX2 (with FMA), else
    /// exact.
    pub fn fastest(cpu: &Cpu) -> Kernel {
        if cpu.avx512f {
            Kernel::Avx512
        } else if cpu.avx2 && cpu.fma {
            Kernel::Avx2
        } else {
            Kernel::Exact
        }
    }

    /// The kernels `cpu` runs, slowest first.
    pub fn available(cpu: &Cpu) -> Vec<Kernel> {
        Kernel::ALL
            .into_iter()
            .filter(|k| k.unavailable(cpu).is_none())
            .collect()
    }

    /// Why `cpu` cannot run this kernel, if it cannot.
    pub fn unavailable(self, cpu: &Cpu) -> Option<String> {
        match self {
            Kernel::Exact | Kernel::Portable => None,
            Kernel::Avx512 if cpu.avx512f => None,
            Kernel::Avx2 if cpu.avx2 && cpu.fma => None,
            Kernel::Avx2 => Some(format!(
                "kernel avx2 needs AVX2 and FMA; this CPU has {}",
                cpu.describe()
            )),
            Kernel::Avx512 => Some(format!(
                "kernel avx512 needs AVX-512F; this CPU has {}",
                cpu.describe()
            )),
        }
    }

    /// The compiled variant that runs on `cpu`, as `chain.run.kernel`
    /// records it: `avx512`, `avx2`, `exact-avx2`, `exact` or `portable`.
    /// Every member of an ensemble is bit-identical to a single run of this
    /// variant (and the last three to each other).
    pub fn variant(self, cpu: &Cpu) -> &'static str {
        match self {
            Kernel::Portable => "portable",
            Kernel::Avx512 if cpu.avx512f => "avx512",
            Kernel::Avx2 if cpu.avx2 && cpu.fma => "avx2",
            _ if cpu.avx2 => "exact-avx2",
            _ => "exact",
        }
    }
}

/// The kernel a run asks for (`--kernel NAME`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum KernelRequest {
    /// The fastest this CPU has.
    #[default]
    Fastest,
    /// The bit-reproducible kernel (`--exact`).
    Exact,
    /// The exact kernel built for the baseline ISA alone (no intrinsics,
    /// no run-time dispatch), bit-identical to `exact`.
    Portable,
    /// The AVX2 kernel (an error where the CPU lacks AVX2 or FMA).
    Avx2,
    /// The AVX-512 kernel (an error where the CPU lacks AVX-512F).
    Avx512,
}

impl KernelRequest {
    /// `--exact` as a request.
    pub fn from_exact(exact: bool) -> KernelRequest {
        if exact {
            KernelRequest::Exact
        } else {
            KernelRequest::Fastest
        }
    }

    /// The name `--kernel` takes.
    pub fn name(self) -> &'static str {
        match self {
            KernelRequest::Fastest => "fastest",
            KernelRequest::Exact => "exact",
            KernelRequest::Portable => "portable",
            KernelRequest::Avx2 => "avx2",
            KernelRequest::Avx512 => "avx512",
        }
    }

    /// The kernel this request runs on `cpu`, and why; an error line
    /// when the CPU cannot run the kernel asked for.
    pub fn resolve(self, cpu: &Cpu) -> Result<(Kernel, String), String> {
        match self {
            KernelRequest::Fastest => {
                let k = Kernel::fastest(cpu);
                let why = match k {
                    Kernel::Avx512 => "the fastest kernel this CPU has (AVX-512F)".to_owned(),
                    Kernel::Avx2 => {
                        "the fastest kernel this CPU has (AVX2 and FMA, no AVX-512F)".to_owned()
                    }
                    Kernel::Exact | Kernel::Portable => format!(
                        "the fastest kernel this CPU has (no AVX-512F, nor AVX2 with FMA; it has {})",
                        cpu.describe()
                    ),
                };
                Ok((k, why))
            }
            KernelRequest::Exact => Ok((
                Kernel::Exact,
                "asked for (--kernel exact): bit-identical on every machine".to_owned(),
            )),
            KernelRequest::Portable => Ok((
                Kernel::Portable,
                "asked for (--kernel portable): the baseline ISA alone, bit-identical to exact"
                    .to_owned(),
            )),
            KernelRequest::Avx2 | KernelRequest::Avx512 => {
                let k = if self == KernelRequest::Avx2 {
                    Kernel::Avx2
                } else {
                    Kernel::Avx512
                };
                match k.unavailable(cpu) {
                    Some(problem) => Err(problem),
                    None => Ok((k, format!("asked for (--kernel {})", k.name()))),
                }
            }
        }
    }

    /// The kernel whose documented speed prices this request in a plan
    /// for another machine: `fastest` is priced as the fastest kernel
    /// there is.
    pub fn documented(self) -> Kernel {
        match self {
            KernelRequest::Exact => Kernel::Exact,
            KernelRequest::Portable => Kernel::Portable,
            KernelRequest::Avx2 => Kernel::Avx2,
            KernelRequest::Fastest | KernelRequest::Avx512 => Kernel::Avx512,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::cpu::{ZEN3 as AVX2, ZEN4 as AVX512};

    #[test]
    fn requests_resolve_per_cpu() {
        assert_eq!(
            KernelRequest::Fastest.resolve(&AVX512).unwrap().0,
            Kernel::Avx512
        );
        assert_eq!(
            KernelRequest::Fastest.resolve(&AVX2).unwrap().0,
            Kernel::Avx2
        );
        assert_eq!(
            KernelRequest::Fastest.resolve(&Cpu::portable()).unwrap().0,
            Kernel::Exact
        );
        assert_eq!(
            KernelRequest::Avx2.resolve(&AVX512).unwrap().0,
            Kernel::Avx2
        );
        let no_fma = Cpu { fma: false, ..AVX2 };
        assert_eq!(
            KernelRequest::Fastest.resolve(&no_fma).unwrap().0,
            Kernel::Exact
        );
        assert_eq!(
            KernelRequest::Avx2.resolve(&no_fma).unwrap_err(),
            "kernel avx2 needs AVX2 and FMA; this CPU has AVX2"
        );
        assert_eq!(
            KernelRequest::Exact.resolve(&AVX512).unwrap().0,
            Kernel::Exact
        );
        let refused = KernelRequest::Avx512.resolve(&AVX2).unwrap_err();
        assert_eq!(
            refused,
            "kernel avx512 needs AVX-512F; this CPU has AVX2, FMA"
        );
    }

    #[test]
    fn variants_name_the_compiled_code() {
        assert_eq!(Kernel::Avx512.variant(&AVX512), "avx512");
        assert_eq!(Kernel::Exact.variant(&AVX512), "exact-avx2");
        assert_eq!(Kernel::Exact.variant(&AVX2), "exact-avx2");
        assert_eq!(Kernel::Avx2.variant(&AVX2), "avx2");
        assert_eq!(Kernel::Avx2.variant(&AVX512), "avx2");
        assert_eq!(Kernel::Avx512.variant(&AVX2), "exact-avx2");
        assert_eq!(Kernel::Avx2.variant(&Cpu::portable()), "exact");
        assert_eq!(Kernel::Exact.variant(&Cpu::portable()), "exact");
        for cpu in [AVX512, AVX2, Cpu::portable()] {
            assert_eq!(Kernel::Portable.variant(&cpu), "portable");
            assert_eq!(
                KernelRequest::Portable.resolve(&cpu).unwrap().0,
                Kernel::Portable
            );
        }
    }
}
