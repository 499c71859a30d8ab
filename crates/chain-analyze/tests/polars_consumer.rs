//! A consumer reading the outputs with polars, as chain-fit and users do:
//! the documented columns and types, the provenance in the key-value
//! metadata, and a lazy query over a table. Needs `--features polars`
//! (polars is minutes of build, so it is kept out of the default test run).
#![cfg(feature = "polars")]

mod common;

use std::path::Path;
use std::process::Command;

use common::*;
use polars::prelude::*;

fn sample_trajectory() -> (tempfile::TempDir, std::path::PathBuf) {
    let mut r = run(&[2.0, 3.0], &[40.0, 20.0, 60.0], 1.0, 200.0, None);
    kick(&mut r, 1, 0.1);
    let samples: Vec<Sample> = (0..=200)
        .map(|i| {
            let w = 2.0 * std::f64::consts::PI * i as f64 / 50.0;
            (
                i as f64,
                vec![-0.001 * w.cos(), 0.001 * w.sin()],
                vec![0.1 * w.sin(), 0.1 * w.cos()],
            )
        })
        .collect();
    traj(&r, &samples)
}

/// An analysis, its extra arguments, and its columns with their polars types.
type Expected = (
    &'static str,
    Vec<&'static str>,
    Vec<(&'static str, DataType)>,
);

fn expected() -> Vec<Expected> {
    use DataType::{Float64 as F, UInt32 as U, UInt64 as L};
    vec![
        (
            "energy",
            vec![],
            vec![
                ("t_us", F),
                ("kinetic_mg_mm2_per_us2", F),
                ("potential_mg_mm2_per_us2", F),
                ("total_mg_mm2_per_us2", F),
                ("rel_energy_error", F),
                ("kinetic_fraction", F),
            ],
        ),
        (
            "ke-density",
            vec![],
            vec![
                ("t_us", F),
                ("grain", U),
                ("kinetic_mg_mm2_per_us2", F),
                ("ke_norm", F),
            ],
        ),
        (
            "vmax",
            vec![],
            vec![("t_us", F), ("vmax_mm_per_us", F), ("grain", U)],
        ),
        (
            "fluctuation",
            vec!["--tau-us", "20"],
            vec![
                ("window", L),
                ("t_start_us", F),
                ("t_end_us", F),
                ("samples", L),
                ("sigma_k", F),
                ("kappa", F),
            ],
        ),
        (
            "velocities",
            vec!["--bins", "11"],
            vec![
                ("bin", U),
                ("v_lo_mm_per_us", F),
                ("v_hi_mm_per_us", F),
                ("v_mid_mm_per_us", F),
                ("count", L),
                ("density_per_mm_per_us", F),
                ("mass_ref_mg", F),
                ("mean_kinetic_mg_mm2_per_us2", F),
            ],
        ),
        (
            "contacts",
            vec![],
            vec![("t_us", F), ("grain_grain", U), ("grain_wall", U)],
        ),
        (
            "impulse",
            vec![],
            vec![
                ("t_us", F),
                ("force_left_mg_mm_per_us2", F),
                ("force_right_mg_mm_per_us2", F),
                ("impulse_left_mg_mm_per_us", F),
                ("impulse_right_mg_mm_per_us", F),
            ],
        ),
        (
            "spectrum",
            vec!["--grain", "1", "--cut-hz", "0"],
            vec![
                ("k", U),
                ("frequency_hz", F),
                ("dct_mm2_per_us2", F),
                ("power", F),
            ],
        ),
    ]
}

fn read(path: &Path) -> (DataFrame, Vec<(String, String)>) {
    let file = std::fs::File::open(path).unwrap();
    let mut reader = ParquetReader::new(file);
    let kv = reader
        .get_metadata()
        .unwrap()
        .key_value_metadata()
        .clone()
        .unwrap_or_default()
        .into_iter()
        .map(|kv| (kv.key, kv.value.unwrap_or_default()))
        .collect();
    (reader.finish().unwrap(), kv)
}

#[test]
fn polars_reads_every_output_with_the_documented_columns() {
    let (dir, traj) = sample_trajectory();
    for (analysis, extra, columns) in expected() {
        let out = dir.path().join(format!("{analysis}.parquet"));
        let o = Command::new(env!("CARGO_BIN_EXE_chain-analyze"))
            .args([
                analysis,
                traj.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
            ])
            .args(&extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let (df, kv) = read(&out);
        let got: Vec<(String, DataType)> = df
            .schema()
            .iter()
            .map(|(n, t)| (n.to_string(), t.clone()))
            .collect();
        let want: Vec<(String, DataType)> = columns
            .iter()
            .map(|(n, t)| (n.to_string(), t.clone()))
            .collect();
        assert_eq!(got, want, "{analysis}");
        assert!(df.height() > 0, "{analysis}: empty");
        let keys: Vec<&str> = kv.iter().map(|(k, _)| k.as_str()).collect();
        for key in ["chain.run", "chain.stages", "chain.analyze.result"] {
            assert!(keys.contains(&key), "{analysis}: no {key} in {keys:?}");
        }
    }
}

#[test]
fn a_lazy_query_agrees_with_the_arrow_reading() {
    let (dir, traj) = sample_trajectory();
    let out = dir.path().join("vmax.parquet");
    let o = Command::new(env!("CARGO_BIN_EXE_chain-analyze"))
        .args(["vmax", traj.to_str().unwrap(), "-o", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success());
    let arrow = read_table(&out).f64("vmax_mm_per_us");
    let mean_arrow = arrow.iter().sum::<f64>() / arrow.len() as f64;
    let df = LazyFrame::scan_parquet(
        PlRefPath::new(out.to_str().unwrap()),
        ScanArgsParquet::default(),
    )
    .unwrap()
    .select([
        col("vmax_mm_per_us").mean().alias("mean"),
        col("grain").max().alias("gmax"),
    ])
    .collect()
    .unwrap();
    let mean = df.column("mean").unwrap().f64().unwrap().get(0).unwrap();
    assert_close(mean, mean_arrow, 1e-12);
    assert!(df.column("gmax").unwrap().u32().unwrap().get(0).unwrap() <= 2);
}
