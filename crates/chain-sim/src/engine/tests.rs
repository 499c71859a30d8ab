//! Which engine a run takes and why, and the documented costs per
//! member count.

use super::*;
use cpu::ZEN4 as AVX512;

#[test]
fn one_member_runs_single_and_more_run_lanes() {
    for (k, kind) in [
        (1, EngineKind::Single),
        (2, EngineKind::Lanes),
        (33, EngineKind::Lanes),
    ] {
        for cpu in [AVX512, Cpu::portable()] {
            let s = select(&Needs::hertz(k), KernelRequest::Fastest, &cpu).unwrap();
            assert_eq!(s.id.kind, kind, "{k} members");
            assert_eq!(s.id.kernel, Kernel::fastest(&cpu));
        }
    }
}

#[test]
fn the_reason_names_the_engine_the_kernel_and_the_refusals() {
    let s = select(&Needs::hertz(8), KernelRequest::Fastest, &AVX512).unwrap();
    assert!(
        s.reason.starts_with("8 members: the lanes engine"),
        "{}",
        s.reason
    );
    assert!(
        s.reason.contains("single holds one member, not 8"),
        "{}",
        s.reason
    );
    assert!(
        s.reason.contains("kernel avx512: the fastest"),
        "{}",
        s.reason
    );
    let refused = select(&Needs::hertz(8), KernelRequest::Avx512, &Cpu::portable());
    assert!(refused.unwrap_err().contains("needs AVX-512F"));
    assert!(select(&Needs::hertz(0), KernelRequest::Exact, &AVX512).is_err());
}

#[test]
fn power_laws_take_the_general_engine_and_hertz_never_does() {
    let power = Needs {
        members: 3,
        law: ContactLaw::RealPowerLaw,
        beyond: None,
    };
    let forms = Needs {
        law: ContactLaw::PowerLaw,
        ..power.clone()
    };
    let s = select(&forms, KernelRequest::Fastest, &AVX512).unwrap();
    assert_eq!(s.id.kernel, Kernel::Exact);
    assert!(
        s.reason
            .contains("kernel exact: the general engine's fastest kernel here (it has no avx512)"),
        "{}",
        s.reason
    );
    for (cpu, kernel) in [(AVX512, Kernel::Avx2), (Cpu::portable(), Kernel::Exact)] {
        let s = select(&power, KernelRequest::Fastest, &cpu).unwrap();
        assert_eq!(
            s.id,
            EngineId {
                kind: EngineKind::General,
                kernel
            }
        );
        assert!(
            s.reason.starts_with(
                "3 members: the general engine, the cheapest per member that integrates power-law contacts (single integrates Hertz contacts (p = 3/2) only; lanes"
            ),
            "{}",
            s.reason
        );
    }
    let s = select(&power, KernelRequest::Fastest, &AVX512).unwrap();
    assert!(
        s.reason
            .contains("kernel avx2: the general engine's fastest kernel here (it has no avx512)"),
        "{}",
        s.reason
    );
    let refused = select(&power, KernelRequest::Avx512, &AVX512).unwrap_err();
    assert!(
        refused.contains("general has no kernel avx512"),
        "{refused}"
    );
    // Hertz: the general engine is dearer and never named.
    for members in [1, 8, 33] {
        for request in [
            KernelRequest::Fastest,
            KernelRequest::Exact,
            KernelRequest::Avx512,
        ] {
            let s = select(&Needs::hertz(members), request, &AVX512).unwrap();
            assert_ne!(s.id.kind, EngineKind::General);
            assert!(!s.reason.contains("general"), "{}", s.reason);
        }
    }
    for kernel in Kernel::ALL {
        let lanes = EngineId::for_members(8, kernel);
        let general = EngineId {
            kind: EngineKind::General,
            kernel: Kernel::Exact,
        };
        assert!(general.ns_per_member_grain_step(8) > lanes.ns_per_member_grain_step(8));
        assert!(general.ns_per_grain_step() > EngineId::for_members(1, kernel).ns_per_grain_step());
    }
}

#[test]
fn documented_costs_per_member_count_whole_groups() {
    let lanes = EngineId::for_members(5, Kernel::Avx512);
    assert_eq!(lanes.slots(5), 8);
    assert_eq!(lanes.ns_per_member_grain_step(5), 0.5 * 8.0 / 5.0);
    assert_eq!(EngineId::for_members(1, Kernel::Exact).slots(1), 1);
}
