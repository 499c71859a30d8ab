//! A consumer reading the outputs with polars, as chain-fit and users do:
//! the contract's columns and types (chain_io::tables), the provenance in
//! the key-value metadata, and a lazy query over a table. Needs `--features polars`
//! (polars is minutes of build, so it is kept out of the default test run).
#![cfg(feature = "polars")]

mod common;

use std::path::{Path, PathBuf};

use chain_io::{ColumnType, tables};
use chain_testkit::synthetic::{Sample, kick, run};
use chain_testkit::{Tool, WorkDir};
use common::*;
use polars::prelude::*;

fn sample_trajectory() -> (WorkDir, PathBuf) {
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

/// The options each analysis needs on the sample trajectory.
fn args_for(analysis: &str) -> Vec<&'static str> {
    match analysis {
        "velocities" => vec!["--bins", "11"],
        "spectrum" => vec!["--grain", "1", "--cut-hz", "0"],
        "fluctuation" => vec!["--tau-us", "20"],
        _ => vec![],
    }
}

/// The polars type a contract's column type reads as.
fn polars_type(ty: ColumnType) -> DataType {
    match ty {
        ColumnType::F64 => DataType::Float64,
        ColumnType::U32 => DataType::UInt32,
        ColumnType::U64 => DataType::UInt64,
        ColumnType::Bool => DataType::Boolean,
    }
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
fn polars_reads_every_output_with_the_contract_columns() {
    let (dir, traj) = sample_trajectory();
    for spec in tables::ALL {
        let analysis = spec.name;
        let out = dir.path(&format!("{analysis}.parquet"));
        let mut args = vec![
            analysis,
            traj.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend(args_for(analysis));
        Tool::Analyze.run(&args).ok();
        let (df, kv) = read(&out);
        let got: Vec<(String, DataType)> = df
            .schema()
            .iter()
            .map(|(n, t)| (n.to_string(), t.clone()))
            .collect();
        let want: Vec<(String, DataType)> = spec
            .columns
            .iter()
            .map(|c| (c.name.to_string(), polars_type(c.ty)))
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
    let out = dir.path("vmax.parquet");
    Tool::Analyze
        .run(&["vmax", traj.to_str().unwrap(), "-o", out.to_str().unwrap()])
        .ok();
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
