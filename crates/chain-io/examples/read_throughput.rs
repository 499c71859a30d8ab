//! The trajectory reader's throughput, with every check it makes: writes a
//! 10⁷-row trajectory (N = 38) under a chain-sim-like record, then streams
//! it reading the velocities only and both columns, three times each.
//!
//! `cargo run --release -p chain-io --example read_throughput [ROWS] [DIR]`

use std::time::Instant;

use chain_io::{EnergyRecord, OutputTarget, RunRecord, TrajectoryReader, TrajectoryWriter};

const N: usize = 38;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let rows: u64 = args.next().map_or(Ok(10_000_000), |a| a.parse())?;
    let dir = tempfile::tempdir_in(args.next().unwrap_or_else(|| ".".into()))?;
    let path = dir.path().join("throughput.parquet");
    let samples = rows / N as u64;
    let mut run = RunRecord::synthetic(&[7075.0; N], &[139.0; N + 1], 1.0);
    run.tool.name = "chain-sim".into();
    run.t_end_us = (samples - 1) as f64;
    run.summary.samples = samples;
    let chain = run.chain();
    let mut w = TrajectoryWriter::create(&OutputTarget::File(path.clone()), N)?;
    let (mut x, mut v) = ([0.0f64; N], [0.0f64; N]);
    for s in 0..samples {
        let t = s as f64;
        for i in 0..N {
            let ph = 0.013 * t * (1.0 + 0.07 * i as f64) + i as f64;
            x[i] = 1e-4 * ph.sin();
            v[i] = 1e-5 * ph.cos();
        }
        if s == 0 {
            let (k, p) = (chain.kinetic(&v), chain.potential(&x));
            run.initial_energy = EnergyRecord {
                kinetic_mg_mm2_per_us2: k,
                potential_mg_mm2_per_us2: p,
                total_mg_mm2_per_us2: k + p,
            };
        }
        w.push(t, &x, &v)?;
    }
    w.finish(vec![run.to_metadata()])?;
    let arg = path.to_str().expect("a UTF-8 path");
    for (need_x, what) in [(false, "v only"), (true, "x and v")] {
        for _ in 0..3 {
            let start = Instant::now();
            let mut sum = 0.0;
            TrajectoryReader::open(arg)?.for_each_frame(need_x, true, |f| {
                sum += f.v_mm_per_us[0];
                Ok(())
            })?;
            let s = start.elapsed().as_secs_f64();
            println!(
                "{what}: {rows} rows in {s:.3} s, {:.1} Mrows/s (checksum {sum:.3e})",
                rows as f64 / s / 1e6
            );
        }
    }
    Ok(())
}
