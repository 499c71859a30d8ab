//! What this CPU can run: the one place that asks it.
//!
//! The kernels are compiled for every x86-64 and pick their instructions
//! at run time ([`Cpu::this`]); nothing is built with `target-cpu=native`.
//! Elsewhere than x86-64 every feature reads as absent and only the
//! portable exact kernel runs.
//!
//! ```
//! use chain_sim::engine::cpu::Cpu;
//! let cpu = Cpu::this();
//! // AVX-512F implies AVX2 on every CPU that has it.
//! assert!(!cpu.avx512f || cpu.avx2);
//! assert!(!Cpu::portable().avx2);
//! ```

use std::sync::OnceLock;

/// The instruction-set extensions the kernels use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cpu {
    /// AVX-512 Foundation: the fast kernels' `vrsqrt14pd` series and
    /// 8-wide lanes.
    pub avx512f: bool,
    /// AVX2: the exact kernels compiled 4-wide, and with FMA the AVX2
    /// kernels' `vrsqrtps` series and 4-wide vectors.
    pub avx2: bool,
    /// Fused multiply-add (used by the fast kernels, not by the exact
    /// kernels, which must not fuse).
    pub fma: bool,
}

impl Cpu {
    /// This machine's CPU, detected once per process.
    pub fn this() -> Cpu {
        static DETECTED: OnceLock<Cpu> = OnceLock::new();
        *DETECTED.get_or_init(detect)
    }

    /// A CPU with none of the extensions (the portable build).
    pub const fn portable() -> Cpu {
        Cpu {
            avx512f: false,
            avx2: false,
            fma: false,
        }
    }

    /// The extensions present, for records and messages:
    /// `AVX-512F, AVX2, FMA` or `none of AVX-512F, AVX2, FMA`.
    pub fn describe(&self) -> String {
        let present: Vec<&str> = [
            (self.avx512f, "AVX-512F"),
            (self.avx2, "AVX2"),
            (self.fma, "FMA"),
        ]
        .iter()
        .filter(|(has, _)| *has)
        .map(|(_, name)| *name)
        .collect();
        if present.is_empty() {
            "none of AVX-512F, AVX2, FMA".into()
        } else {
            present.join(", ")
        }
    }
}

/// This machine's CPU model as the system names it, with its family and
/// model numbers where known (Linux: /proc/cpuinfo), e.g. `AMD EPYC
/// (family 25, model 1)`; `unknown` elsewhere. For `chain-sim kernels`
/// and the benchmarks' records, never for a decision (that is [`Cpu`]'s).
pub fn model_name() -> String {
    let Ok(info) = std::fs::read_to_string("/proc/cpuinfo") else {
        return "unknown".into();
    };
    let field = |key: &str| {
        info.lines()
            .filter_map(|l| l.split_once(':'))
            .find(|(k, _)| k.trim() == key)
            .map(|(_, v)| v.trim().to_owned())
    };
    match (field("model name"), field("cpu family"), field("model")) {
        (Some(name), Some(family), Some(model)) => {
            format!("{name} (family {family}, model {model})")
        }
        (Some(name), _, _) => name,
        _ => "unknown".into(),
    }
}

#[cfg(target_arch = "x86_64")]
fn detect() -> Cpu {
    Cpu {
        avx512f: std::arch::is_x86_feature_detected!("avx512f"),
        avx2: std::arch::is_x86_feature_detected!("avx2"),
        fma: std::arch::is_x86_feature_detected!("fma"),
    }
}

#[cfg(not(target_arch = "x86_64"))]
fn detect() -> Cpu {
    Cpu::portable()
}

/// A CPU with AVX-512F, AVX2 and FMA (AMD Zen 4), for tests.
#[cfg(test)]
pub(crate) const ZEN4: Cpu = Cpu {
    avx512f: true,
    avx2: true,
    fma: true,
};

/// A CPU with AVX2 and FMA but no AVX-512 (AMD Zen 3), for tests.
#[cfg(test)]
pub(crate) const ZEN3: Cpu = Cpu {
    avx512f: false,
    avx2: true,
    fma: true,
};

/// AVX-512F on this CPU (the kernels' dispatch).
pub(crate) fn has_avx512() -> bool {
    Cpu::this().avx512f
}

/// AVX2 on this CPU (the exact kernels' 4-wide build).
pub(crate) fn has_avx2() -> bool {
    Cpu::this().avx2
}

/// AVX2 and FMA on this CPU (the AVX2 kernels' dispatch).
pub(crate) fn has_avx2_fma() -> bool {
    let cpu = Cpu::this();
    cpu.avx2 && cpu.fma
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detection_is_stable_and_described() {
        assert_eq!(Cpu::this(), Cpu::this());
        assert_eq!(Cpu::portable().describe(), "none of AVX-512F, AVX2, FMA");
        assert_eq!(ZEN4.describe(), "AVX-512F, AVX2, FMA");
        assert_eq!(ZEN3.describe(), "AVX2, FMA");
    }
}
