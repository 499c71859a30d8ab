// local dev only (not committed): CPU-time of the fast lanes kernel
use chain_sim::integrator::ensemble::{EnsembleKernel, EnsembleState};
use chain_sim::{Chain, Plan, RunConfig};
fn cpu() -> f64 {
    let mut t = libc_timespec { s: 0, ns: 0 };
    unsafe { clock_gettime(3, &mut t) };
    t.s as f64 + t.ns as f64 * 1e-9
}
#[repr(C)]
struct libc_timespec {
    s: i64,
    ns: i64,
}
unsafe extern "C" {
    fn clock_gettime(c: i32, t: *mut libc_timespec) -> i32;
}
fn main() {
    for (n, all) in [(38usize, false), (1000, true)] {
        let kicks: Vec<String> = if all {
            (1..=n)
                .map(|i| {
                    format!(
                        "{{\"grain\": {i}, \"v_mm_per_us\": {}}}",
                        if i % 2 == 1 { 9.899e-5 } else { -9.899e-5 }
                    )
                })
                .collect()
        } else {
            vec!["{\"grain\": 1, \"v_mm_per_us\": 9.899e-5}".into()]
        };
        let json = format!(
            r#"{{"grains": [{{"count": {n}, "radius_mm": 6.0, "material": "stainless-steel"}}],
        "walls": {{"left": {{"material": "stainless-steel"}}, "right": {{"d_w": 19.0}}}},
        "kicks": [{}], "t_end_us": 10000.0, "sample_every_us": 10.0}}"#,
            kicks.join(",")
        );
        let config = RunConfig::from_json(&json, "bench").unwrap();
        let chain = Chain::from_config(&config, "bench").unwrap();
        let plan = Plan::from_config(&config, &chain, "bench").unwrap();
        let k = 32;
        let v0: Vec<Vec<f64>> = (0..k).map(|_| chain.v0.clone()).collect();
        let physics = chain.physics();
        let mut state = EnsembleState::new(physics.masses(), physics.prefactors(), &v0);
        state.advance(EnsembleKernel::Fast, plan.dt_us, 20_000);
        let steps = (1e9 as u64 / (n * k) as u64).max(1000);
        let t0 = cpu();
        let mut done = 0;
        while done < steps {
            state.advance(EnsembleKernel::Fast, plan.dt_us, 1000);
            done += 1000;
        }
        let ns = (cpu() - t0) * 1e9 / (done as f64 * (n * k) as f64);
        println!("N={n}: {ns:.3} ns CPU per member-grain-step");
    }
}
