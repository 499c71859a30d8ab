//! Single-pass throughput of the analyses, in rows per second, on a
//! synthetic N = 38 trajectory (`cargo bench -p chain-analyze`).
//!
//! `CHAIN_ANALYZE_BENCH_ROWS` sets the size (default 2·10⁷ rows; `make
//! bench` uses 10⁸); `CHAIN_ANALYZE_BENCH_FILE` names the trajectory: reused
//! if it exists, else written there and kept. Each figure is one pass over the
//! whole file, decoding included, output written to a temporary folder.

use std::time::Instant;

use chain_analyze::Contacts;
use chain_analyze::Energy;
use chain_analyze::Fluctuation;
use chain_analyze::Impulse;
use chain_analyze::Vmax;
use chain_analyze::{Analysis, Context, RangeSpec, run_to_table};
use chain_analyze::{Scale, Velocities};
use chain_analyze::{SummaryOptions, summarize};
use chain_io::{EnergyRecord, OutputTarget, RunRecord, TrajectoryReader, TrajectoryWriter};

const N: usize = 38;

fn write_trajectory(path: &std::path::Path, rows: u64) {
    let samples = rows / N as u64;
    let mut run = RunRecord::synthetic(&[7075.0; N], &[139.0; N + 1], 1.0);
    run.t_end_us = (samples - 1) as f64;
    run.summary.samples = samples;
    let mut w = TrajectoryWriter::create(&OutputTarget::File(path.to_path_buf()), N).unwrap();
    let mut x = [0.0f64; N];
    let mut v = [0.0f64; N];
    for s in 0..samples {
        let t = s as f64;
        for i in 0..N {
            let ph = 0.013 * t * (1.0 + 0.07 * i as f64) + i as f64;
            x[i] = 1e-4 * ph.sin();
            v[i] = 1e-5 * ph.cos();
        }
        if s == 0 {
            // The reader checks the recorded E(0) against the first sample.
            let k = run.chain().kinetic(&v);
            let p = run.chain().potential(&x);
            run.initial_energy = EnergyRecord {
                kinetic_mg_mm2_per_us2: k,
                potential_mg_mm2_per_us2: p,
                total_mg_mm2_per_us2: k + p,
            };
        }
        w.push(t, &x, &v).unwrap();
    }
    w.finish(vec![run.to_metadata()]).unwrap();
}

/// CPU seconds (user + system) of this process so far, from /proc (Linux);
/// the machine is shared, so CPU time is the steadier figure.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn time<F: FnOnce()>(label: &str, rows: u64, f: F) {
    let c0 = cpu_seconds();
    let start = Instant::now();
    f();
    let s = start.elapsed().as_secs_f64();
    let cpu = match (c0, cpu_seconds()) {
        (Some(a), Some(b)) if b > a => format!("{:>8.1} M rows/CPU-s", rows as f64 / (b - a) / 1e6),
        _ => String::new(),
    };
    println!(
        "{label:<28} {:>8.3} s  {:>8.1} M rows/s {cpu}",
        s,
        rows as f64 / s / 1e6
    );
}

fn table<A: Analysis>(path: &str, out: &std::path::Path, make: impl FnOnce(&Context) -> A) {
    let r = TrajectoryReader::open(path).unwrap();
    let ctx = Context::new(path, r.run(), r.samples());
    let mut a = make(&ctx);
    run_to_table(r, &mut a, &OutputTarget::File(out.to_path_buf())).unwrap();
}

/// The same questions asked of polars' lazy engine (feature `polars`):
/// v_max and K per sample as group-bys over the tidy table.
#[cfg(feature = "polars")]
fn polars_queries(p: &str, rows: u64) {
    use polars::prelude::*;
    let scan = || LazyFrame::scan_parquet(PlRefPath::new(p), ScanArgsParquet::default()).unwrap();
    time("polars: vmax group_by", rows, || {
        let df = scan()
            .group_by([col("t_us")])
            .agg([col("v_mm_per_us").abs().max().alias("vmax")])
            .collect()
            .unwrap();
        std::hint::black_box(df.height());
    });
    time("polars: K group_by", rows, || {
        let df = scan()
            .group_by([col("t_us")])
            .agg([(col("v_mm_per_us") * col("v_mm_per_us")).sum().alias("v2")])
            .collect()
            .unwrap();
        std::hint::black_box(df.height());
    });
    time("polars: mean |v| (no group)", rows, || {
        let df = scan()
            .select([col("v_mm_per_us").abs().mean()])
            .collect()
            .unwrap();
        std::hint::black_box(df.height());
    });
}

fn main() {
    // `cargo bench` passes `--bench`; a filter argument is not supported.
    let rows: u64 = std::env::var("CHAIN_ANALYZE_BENCH_ROWS")
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .map(|f| f as u64)
        .unwrap_or(20_000_000);
    let dir = tempfile::tempdir().unwrap();
    let path = match std::env::var("CHAIN_ANALYZE_BENCH_FILE") {
        Ok(p) if std::path::Path::new(&p).exists() => std::path::PathBuf::from(p),
        given => {
            // A named file that does not exist yet is written and kept.
            let p = given
                .map(std::path::PathBuf::from)
                .unwrap_or_else(|_| dir.path().join("bench.parquet"));
            let start = Instant::now();
            write_trajectory(&p, rows);
            println!(
                "wrote {rows} rows (N = {N}) in {:.1} s, {:.0} MB",
                start.elapsed().as_secs_f64(),
                std::fs::metadata(&p).unwrap().len() as f64 / 1e6
            );
            p
        }
    };
    let p = path.to_str().unwrap();
    let rows = TrajectoryReader::open(p).unwrap().table().num_rows();
    let out = dir.path().join("out.parquet");

    time("decode t, grain, v", rows, || {
        let mut acc = 0.0;
        TrajectoryReader::open(p)
            .unwrap()
            .for_each_frame(false, true, |f| {
                acc += f.v_mm_per_us[0];
                Ok(())
            })
            .unwrap();
        std::hint::black_box(acc);
    });
    time("decode t, grain, x, v", rows, || {
        let mut acc = 0.0;
        TrajectoryReader::open(p)
            .unwrap()
            .for_each_frame(true, true, |f| {
                acc += f.v_mm_per_us[0] + f.x_mm[0];
                Ok(())
            })
            .unwrap();
        std::hint::black_box(acc);
    });
    time("vmax", rows, || table(p, &out, |_| Vmax::new()));
    time("energy", rows, || table(p, &out, Energy::new));
    time("fluctuation", rows, || {
        table(p, &out, |c| Fluctuation::new(c, 100.0).unwrap())
    });
    time("velocities (last 10 %)", rows, || {
        table(p, &out, |c| {
            let r = RangeSpec::LastFraction(0.1).resolve(c).unwrap();
            Velocities::new(c, r, 61, Scale::Mass, None).unwrap()
        })
    });
    time("contacts", rows, || {
        table(p, &out, |c| {
            let r = RangeSpec::LastFraction(0.1).resolve(c).unwrap();
            Contacts::new(c, r)
        })
    });
    time("impulse", rows, || {
        table(p, &out, |c| {
            let r = RangeSpec::LastFraction(0.1).resolve(c).unwrap();
            Impulse::new(c, r)
        })
    });
    time("summary (4 analyses)", rows, || {
        let r = TrajectoryReader::open(p).unwrap();
        std::hint::black_box(summarize(r, &SummaryOptions::default()).unwrap());
    });
    #[cfg(feature = "polars")]
    polars_queries(p, rows);
    #[cfg(not(feature = "polars"))]
    println!("(polars figures: cargo bench -p chain-analyze --features polars)");
}
