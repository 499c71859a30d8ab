//! `make bench-fit`'s chain-fit side (bench/fit_scipy.py): reads a vmax
//! table, then times the erfc fit alone, the data already in memory, as
//! the scipy side times `curve_fit` alone. Prints one JSON line: the
//! milliseconds of the call, the four parameters, every start.
//!
//!     fit_timed VMAX.parquet
use chain_fit::{FitOptions, Table, fit, models::Erfc};
use chain_io::tables::vmax;

fn main() {
    let path = std::env::args()
        .nth(1)
        .expect("usage: fit_timed VMAX.parquet");
    let (x, y) = (vmax::col::t_us, vmax::col::vmax_mm_per_us);
    let table = Table::read(&path, &[x, y], &[]).unwrap_or_else(|e| panic!("{e}"));
    let rows: Vec<usize> = (0..table.loaded.rows).collect();
    let data = table.data(x, y, &rows).unwrap_or_else(|e| panic!("{e}"));
    let model = Erfc::new(x, y);
    let t0 = std::time::Instant::now();
    let r = fit(&model, &data, x, y, &FitOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let ms = t0.elapsed().as_secs_f64() * 1e3;
    let params: serde_json::Map<String, serde_json::Value> = r
        .parameters
        .iter()
        .map(|(k, v)| (k.clone(), v.value.into()))
        .collect();
    let starts: Vec<String> = r
        .solver
        .starts
        .iter()
        .map(|s| {
            let coarse = s.coarse.as_ref().map_or(0, |c| c.iterations);
            format!("{}:{}+{}", s.name, coarse, s.iterations)
        })
        .collect();
    println!(
        "{}",
        serde_json::json!({"ms": ms, "parameters": params, "starts": starts,
                           "converged": r.solver.converged})
    );
}
