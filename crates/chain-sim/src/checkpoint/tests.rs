//! The checkpoint header, names and intervals against their definitions.

use super::*;

/// A resume asks for the kernel the run asked for: `avx512` stays
/// `avx512` (not `fastest`), and a header without the field falls back
/// on `exact`.
#[test]
fn the_kernel_asked_for_survives_a_checkpoint() {
    use crate::engine::kernel::KernelRequest;
    let header = |kernel: Option<&str>, exact: bool| Header {
        format: FORMAT.into(),
        tool_version: "0".into(),
        id: String::new(),
        output: PathBuf::new(),
        source: String::new(),
        config: serde_json::Value::Null,
        exact,
        kernel: kernel.map(Into::into),
        only_members: None,
        allow_large: false,
        every: EveryRecord::Samples(1),
        plan: PlanRecord {
            dt_us: 1.0,
            steps_per_sample: 1,
            samples: 2,
            grains: 1,
            members: vec![0],
        },
        at: None,
    };
    for request in [
        KernelRequest::Fastest,
        KernelRequest::Exact,
        KernelRequest::Avx512,
    ] {
        let h = header(Some(request.name()), request == KernelRequest::Exact);
        let back: Header = serde_json::from_str(&serde_json::to_string(&h).unwrap()).unwrap();
        assert_eq!(back.kernel_request(), request);
    }
    assert_eq!(header(None, true).kernel_request(), KernelRequest::Exact);
    assert_eq!(header(None, false).kernel_request(), KernelRequest::Fastest);
}

#[test]
fn plan_differences_are_short_for_any_ensemble() {
    let plan = |members: Vec<u32>, samples| PlanRecord {
        dt_us: 0.01,
        steps_per_sample: 100,
        samples,
        grains: 38,
        members,
    };
    let a = plan((0..4096).collect(), 10);
    let mut members: Vec<u32> = (0..4096).collect();
    members[7] = 9999;
    let b = plan(members, 11);
    let why = a.differences(&b);
    assert_eq!(
        why,
        "10 vs 11 samples, 4096 vs 4096 members (first difference at position 7)"
    );
    assert_eq!(a.differences(&a), "");
}

#[test]
fn intervals_parse() {
    assert_eq!(Every::parse("60s"), Ok(Every::Seconds(60.0)));
    assert_eq!(Every::parse("5m"), Ok(Every::Seconds(300.0)));
    assert_eq!(Every::parse("0.5h"), Ok(Every::Seconds(1800.0)));
    assert_eq!(Every::parse("1000"), Ok(Every::Samples(1000)));
    for bad in ["", "0", "-1s", "xs", "1.5", "infs"] {
        assert!(Every::parse(bad).is_err(), "{bad}");
    }
}

#[test]
fn only_the_writers_names_are_its_own() {
    for ours in [
        HEADER,
        MARKER,
        LOCK,
        "part-000001.parquet",
        "part-1234567.parquet",
        "state-000012.f64",
        ".part-000003.parquet.tmp-4242",
        ".checkpoint.json.tmp-7",
        ".state-000001.f64.tmp-99",
        "..chain-sim-checkpoint.tmp-1",
    ] {
        assert!(is_ours(ours), "{ours}");
    }
    for theirs in [
        "thesis.tex",
        "part-1.parquet",
        "part-00001a.parquet",
        "part-000001.parquet.bak",
        "PART-000001.parquet",
        "state-000001.f64x",
        "state-.f64",
        ".checkpoint.json.tmp-",
        ".checkpoint.json.tmp-12x",
        ".thesis.tex.tmp-12",
        "checkpoint.json~",
        ".chain-sim-checkpoint.tmp-1",
        "sub",
        "",
    ] {
        assert!(!is_ours(theirs), "{theirs}");
    }
}

#[test]
fn ids_differ() {
    let (a, b) = (new_id(), new_id());
    assert_eq!(a.len(), 32);
    assert_ne!(a, b);
}

#[test]
fn folder_beside_the_output() {
    assert_eq!(
        folder_of(Path::new("out/t/x.parquet")),
        PathBuf::from("out/t/x.parquet.checkpoint")
    );
}
