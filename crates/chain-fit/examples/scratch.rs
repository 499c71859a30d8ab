// Scratch (not committed): fits a vmax file with default and reference tolerances.
use chain_fit::{FitOptions, fit, models::Erfc, solver::SolverOptions, table::Table};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    if std::env::var_os("GRID").is_some() { for p in &args[1..] { grid_check(p, None); grid_check(p, Some(200000.0)); } return; }
    if std::env::var_os("ERFC").is_some() { erfc_bench(); return; }
    if std::env::var_os("LOOPGRID").is_some() { loop_grid(&args[1]); return; }
    if std::env::var_os("DOT").is_some() { dot_bench(); return; }
    if std::env::var_os("LOOP").is_some() { loop_fit(&args[1]); return; }
    if std::env::var_os("TIMING").is_some() { for p in &args[1..] { println!("{p}"); timing(p); } return; }
    for path in &args[1..] {
        let t = Table::read(path, &["t_us", "vmax_mm_per_us"], &[]).unwrap();
        let rows: Vec<usize> = (0..t.loaded.rows).collect();
        let d = t.data("t_us", "vmax_mm_per_us", &rows).unwrap();
        let m = Erfc::new("t_us", "vmax_mm_per_us");
        let t0 = std::time::Instant::now();
        let mut oa = FitOptions::default();
        if let Ok(g) = std::env::var("GTOL") { oa.solver.gtol = g.parse().unwrap(); }
        let a = fit(&m, &d, "t_us", "vmax_mm_per_us", &oa).unwrap();
        let ta = t0.elapsed();
        let mut o = FitOptions::default();
        o.solver = SolverOptions { max_iters: 3000, gtol: 1e-14, ftol: 0.0, xtol: 0.0, setol: 0.0, coarse: false };
        let b = fit(&m, &d, "t_us", "vmax_mm_per_us", &o).unwrap();
        let worst = a.parameters.iter().map(|(k, v)| ((v.value - b.parameters[k].value) / b.parameters[k].value).abs()).fold(0.0, f64::max);
        let it: Vec<String> = a.solver.starts.iter().map(|s| format!("{}:{}:{}", s.name, s.iterations, &s.termination[..4])).collect();
        let itb: Vec<String> = b.solver.starts.iter().map(|s| format!("{}:{}:{}", s.name, s.iterations, &s.termination[..4])).collect();
        if std::env::var_os("DETAIL").is_some() { for (k, v) in &a.parameters { println!("   {k}: {:.12e} ref {:.12e} rel {:.2e} se/|v| {:.2e}", v.value, b.parameters[k].value, (v.value/b.parameters[k].value-1.0).abs(), v.stderr/v.value.abs()); } }
        println!("{path}: n={} {:?} ref {:?} worst {worst:.2e} time {:.1} ms chosen {}", d.len(), it, itb, ta.as_secs_f64()*1e3, a.solver.starts.iter().find(|s| s.chosen).unwrap().name);
    }
}
#[allow(dead_code)]
pub fn timing(path: &str) {
    use chain_fit::models::erfc::{data_start, grid_start};
    use chain_fit::Model;
    let min_of = |name: &str, f: &mut dyn FnMut()| {
        let mut best = f64::INFINITY;
        for _ in 0..30 {
            let t0 = std::time::Instant::now();
            f();
            best = best.min(t0.elapsed().as_secs_f64());
        }
        println!("  {name}: {:.3} ms", best * 1e3);
    };
    let mut t = None;
    min_of("Table::read", &mut || { t = Some(Table::read(path, &["t_us", "vmax_mm_per_us"], &[]).unwrap()); });
    let t = t.unwrap();
    let rows: Vec<usize> = (0..t.loaded.rows).collect();
    let mut d = None;
    min_of("table.data", &mut || { d = Some(t.data("t_us", "vmax_mm_per_us", &rows).unwrap()); });
    let d = d.unwrap();
    let m = Erfc::new("t_us", "vmax_mm_per_us");
    min_of("prepare", &mut || { std::hint::black_box(m.prepare(&d, "t_us", "vmax_mm_per_us").unwrap()); });
    let pd = m.prepare(&d, "t_us", "vmax_mm_per_us").unwrap();
    min_of("data_start", &mut || { std::hint::black_box(data_start(&pd)); });
    min_of("grid_start", &mut || { std::hint::black_box(grid_start(&pd)); });
    let p = data_start(&pd);
    min_of("accumulate", &mut || { std::hint::black_box(chain_fit::solver::accumulate(&m, &pd.x, &pd.y, None, &p, None)); });
    min_of("starts()", &mut || { std::hint::black_box(m.starts(&pd).unwrap()); });
    let starts = m.starts(&pd).unwrap();
    min_of("solve", &mut || { std::hint::black_box(chain_fit::solver::solve(&m, &pd, None, &starts, &Default::default()).unwrap()); });
    min_of("fit (all)", &mut || { std::hint::black_box(fit(&m, &d, "t_us", "vmax_mm_per_us", &FitOptions::default()).unwrap()); });
}
#[allow(dead_code)]
pub fn loop_fit(path: &str) {
    let t = Table::read(path, &["t_us", "vmax_mm_per_us"], &[]).unwrap();
    let rows: Vec<usize> = (0..t.loaded.rows).collect();
    let d = t.data("t_us", "vmax_mm_per_us", &rows).unwrap();
    let m = Erfc::new("t_us", "vmax_mm_per_us");
    for _ in 0..200 { std::hint::black_box(fit(&m, &d, "t_us", "vmax_mm_per_us", &FitOptions::default()).unwrap()); }
}
#[allow(dead_code)]
pub fn erfc_bench() {
    let xs: Vec<f64> = (0..100_000).map(|i| -3.0 + 26.0 * i as f64 / 1e5).collect();
    let xs2: Vec<f64> = (0..100_000).map(|i| -2.0 + 4.0 * i as f64 / 1e5).collect();
    for (name, xs) in [("[-3,23]", &xs), ("[-2,2]", &xs2)] {
    let time = |label: &str, f: &dyn Fn(f64) -> f64| {
        let mut best = f64::INFINITY; let mut s = 0.0;
        for _ in 0..20 { let t0 = std::time::Instant::now(); for &x in xs.iter() { s += f(x); } best = best.min(t0.elapsed().as_secs_f64()); }
        println!("  {name} {label}: {:.2} ns/call ({s:.3})", best * 1e9 / xs.len() as f64);
    };
    time("libm::erfc", &|x| libm::erfc(x));
    time("special::erfc", &|x| chain_fit::special::erfc(x));
    time("special::erfc_and_slope", &|x| { let (a, b) = chain_fit::special::erfc_and_slope(x); a + b });
    time("f64::exp", &|x| (-x * x).exp());
    }
}

#[allow(dead_code)]
pub fn grid_check(path: &str, range: Option<f64>) {
    use chain_fit::models::erfc::{grid_start, grid_start_exhaustive};
    use chain_fit::Model;
    let t = Table::read(path, &["t_us", "vmax_mm_per_us"], &[]).unwrap();
    let rows: Vec<usize> = (0..t.loaded.rows).filter(|&i| range.is_none_or(|r| t.data("t_us", "vmax_mm_per_us", &[i]).unwrap().x[0] <= r)).collect();
    let d = t.data("t_us", "vmax_mm_per_us", &rows).unwrap();
    let m = Erfc::new("t_us", "vmax_mm_per_us");
    let pd = m.prepare(&d, "t_us", "vmax_mm_per_us").unwrap();
    let a = grid_start(&pd).unwrap();
    let b = grid_start_exhaustive(&pd).unwrap();
    println!("{} n={} same cell {}", path, pd.len(), (a[1], a[2]) == (b[1], b[2]));
}
#[allow(dead_code)]
pub fn loop_grid(path: &str) {
    use chain_fit::Model;
    let t = Table::read(path, &["t_us", "vmax_mm_per_us"], &[]).unwrap();
    let rows: Vec<usize> = (0..t.loaded.rows).collect();
    let d = t.data("t_us", "vmax_mm_per_us", &rows).unwrap();
    let m = Erfc::new("t_us", "vmax_mm_per_us");
    let pd = m.prepare(&d, "t_us", "vmax_mm_per_us").unwrap();
    for _ in 0..2000 { std::hint::black_box(chain_fit::models::erfc::grid_start(&pd)); }
}
#[inline(never)]
fn dot8(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..8 { acc[k] += x[k] * y[k]; }
    }
    let mut s = ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
    for (x, y) in ra.iter().zip(rb) { s += x * y; }
    s
}
#[inline(never)]
fn dot_sse(a: &[f64], b: &[f64]) -> f64 {
    use std::arch::x86_64::*;
    let n = a.len().min(b.len());
    unsafe {
        let (mut s0, mut s1, mut s2, mut s3) = (_mm_setzero_pd(), _mm_setzero_pd(), _mm_setzero_pd(), _mm_setzero_pd());
        let mut i = 0;
        let (pa, pb) = (a.as_ptr(), b.as_ptr());
        while i + 8 <= n {
            s0 = _mm_add_pd(s0, _mm_mul_pd(_mm_loadu_pd(pa.add(i)), _mm_loadu_pd(pb.add(i))));
            s1 = _mm_add_pd(s1, _mm_mul_pd(_mm_loadu_pd(pa.add(i + 2)), _mm_loadu_pd(pb.add(i + 2))));
            s2 = _mm_add_pd(s2, _mm_mul_pd(_mm_loadu_pd(pa.add(i + 4)), _mm_loadu_pd(pb.add(i + 4))));
            s3 = _mm_add_pd(s3, _mm_mul_pd(_mm_loadu_pd(pa.add(i + 6)), _mm_loadu_pd(pb.add(i + 6))));
            i += 8;
        }
        let mut t = [0.0f64; 8];
        _mm_storeu_pd(t.as_mut_ptr(), s0); _mm_storeu_pd(t.as_mut_ptr().add(2), s1);
        _mm_storeu_pd(t.as_mut_ptr().add(4), s2); _mm_storeu_pd(t.as_mut_ptr().add(6), s3);
        let mut s = ((t[0] + t[1]) + (t[2] + t[3])) + ((t[4] + t[5]) + (t[6] + t[7]));
        while i < n { s += a[i] * b[i]; i += 1; }
        s
    }
}
#[allow(dead_code)]
pub fn dot_bench() {
    let a: Vec<f64> = (0..2000).map(|i| (i as f64).sin()).collect();
    let b: Vec<f64> = (0..2000).map(|i| (i as f64).cos()).collect();
    for (name, f) in [("dot4", chain_fit::solver::dot as fn(&[f64], &[f64]) -> f64), ("dot8", dot8), ("sse", dot_sse)] {
        let mut best = f64::INFINITY; let mut s = 0.0;
        for _ in 0..50 { let t0 = std::time::Instant::now(); for _ in 0..1000 { s += f(std::hint::black_box(&a), std::hint::black_box(&b)); } best = best.min(t0.elapsed().as_secs_f64()); }
        println!("{name}: {:.3} ns per element ({s})", best * 1e9 / 2e6);
    }
}
