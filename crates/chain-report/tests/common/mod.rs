//! What the integration tests share: run records, analysis tables written
//! with chain-io's table contracts, fit results made by the real chain-fit
//! binary, and the checks of a written figure.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use arrow_array::RecordBatch;
use chain_io::tables::{fluctuation, ke_density, velocities, vmax};
use chain_io::{ANALYSIS_RESULT_KEY, OutputTarget, RunRecord, TableWriter, writer_properties};
use chain_testkit::{Tool, WorkDir};
use serde_json::Value;

/// Density of the grains of every test record (steel-like), mg/mm³.
pub const RHO: f64 = 7.82;

/// A run record for `n` grains of density [`RHO`] with grain–grain
/// D = 0.0071 and wall D_w = `dw`.
pub fn run_record(name: &str, n: usize, dw: f64) -> RunRecord {
    let mut r = RunRecord::synthetic(&vec![1.0; n], &vec![1.0; n + 1], 1.0);
    r.name = Some(name.to_owned());
    for g in &mut r.grains {
        g.material.name = Some("stainless-steel".into());
        g.material.density_mg_per_mm3 = RHO;
    }
    let last = r.contacts.len() - 1;
    for (k, c) in r.contacts.iter_mut().enumerate() {
        c.d_mm_us2_per_mg = Some(if k == 0 || k == last { dw } else { 0.0071 });
    }
    r
}

/// The metadata of an analysis table: `chain.run` and, optionally,
/// `chain.analyze.result`.
pub fn metadata(run: &RunRecord, result: Option<Value>) -> Vec<(String, String)> {
    let mut meta = vec![run.to_metadata()];
    if let Some(r) = result {
        meta.push((ANALYSIS_RESULT_KEY.to_owned(), r.to_string()));
    }
    meta
}

/// Writes one record batch (a contract's `Rows::take_batch`) as a table.
pub fn write_batch(path: &Path, batch: RecordBatch, meta: Vec<(String, String)>) {
    let mut w = TableWriter::create(
        &OutputTarget::File(path.into()),
        batch.schema(),
        writer_properties(batch.num_rows().max(1)),
    )
    .unwrap();
    w.write(&batch).unwrap();
    w.finish(meta).unwrap();
}

/// A ke-density table: a pulse bouncing between the walls of `n` grains.
pub fn ke_density(path: &Path, n: usize, samples: usize, name: &str, dw: f64) {
    let mut rows = ke_density::Rows::default();
    for s in 0..samples {
        let phase = (s as f64 / 50.0) % (2.0 * (n as f64 - 1.0));
        let pos = if phase < n as f64 - 1.0 {
            phase
        } else {
            2.0 * (n as f64 - 1.0) - phase
        } + 1.0;
        for i in 1..=n {
            let d = i as f64 - pos;
            let ke = (-(d * d)).exp() * 0.5 + 1e-7;
            rows.push(ke_density::Row {
                member: 0,
                t_us: s as f64 * 2.0,
                grain: i as u32,
                kinetic_mg_mm2_per_us2: ke,
                ke_norm: ke,
            });
        }
    }
    write_batch(
        path,
        rows.take_batch().unwrap(),
        metadata(
            &run_record(name, n, dw),
            Some(serde_json::json!({"normalize": "total"})),
        ),
    );
}

/// A vmax table relaxing like Eq. (4) (a tanh step from 1.1e-4 to 1e-5
/// mm/µs at τ* with width σ) with a 20 % ripple, `samples` rows 50 µs apart.
pub fn vmax_table(path: &Path, name: &str, dw: f64, tau: f64, sigma: f64, samples: usize) {
    let mut rows = vmax::Rows::default();
    for i in 0..samples {
        let t = i as f64 * 50.0;
        let step = 0.5 * (1.0 - ((t - tau) / sigma).tanh());
        rows.push(vmax::Row {
            member: 0,
            t_us: t,
            vmax_mm_per_us: 1e-4 * (step + 0.1) * (1.0 + 0.2 * (t / 300.0).sin()),
            grain: (i % 38) as u32 + 1,
        });
    }
    write_batch(
        path,
        rows.take_batch().unwrap(),
        metadata(&run_record(name, 38, dw), None),
    );
}

/// A fluctuation table: κ(t) = 0.15 + c/t over 500 windows of 100 µs.
pub fn fluctuation_table(path: &Path, name: &str, dw: f64, c: f64) {
    let mut rows = fluctuation::Rows::default();
    let mut kappa_final = 0.0;
    for m in 1..=500u64 {
        let t = m as f64 * 100.0;
        let kappa = 0.15 + c / t;
        kappa_final = kappa;
        rows.push(fluctuation::Row {
            member: 0,
            window: m,
            t_start_us: t - 100.0,
            t_end_us: t,
            samples: 10,
            sigma_k: kappa * 1.1,
            kappa,
        });
    }
    write_batch(
        path,
        rows.take_batch().unwrap(),
        metadata(
            &run_record(name, 38, dw),
            Some(serde_json::json!({
                "kappa_final": kappa_final,
                "sigma_k_rms_late": kappa_final,
                "sigma_k_mean_late": kappa_final
            })),
        ),
    );
}

/// A velocities table: a zero-mean Gaussian histogram of width `s_v`.
pub fn velocities_table(path: &Path, name: &str, s_v: f64) {
    let mut rows = velocities::Rows::default();
    let width = 2e-6;
    let total = 100_000.0;
    for k in 0..61u32 {
        let mid = (f64::from(k) - 30.0) * width;
        let density =
            (-(mid * mid) / (2.0 * s_v * s_v)).exp() / ((2.0 * std::f64::consts::PI).sqrt() * s_v);
        rows.push(velocities::Row {
            member: 0,
            bin: k,
            v_lo_mm_per_us: mid - width / 2.0,
            v_hi_mm_per_us: mid + width / 2.0,
            v_mid_mm_per_us: mid,
            count: (density * total * width).round() as u64,
            density_per_mm_per_us: density,
            mass_ref_mg: 7.0,
            mean_kinetic_mg_mm2_per_us2: 38.0 * 7.0 * s_v * s_v / 2.0,
        });
    }
    write_batch(
        path,
        rows.take_batch().unwrap(),
        metadata(
            &run_record(name, 38, 19.0),
            Some(serde_json::json!({"mean_u2_mm2_per_us2": s_v * s_v})),
        ),
    );
}

/// Runs the real `chain-fit MODEL INPUT ARGS… -o OUT` and reads the result
/// back with chain-fit's library, so that a change of its schema fails here.
pub fn fit(model: &str, input: &Path, args: &[&str], out: &Path) -> chain_fit::FitResult {
    let mut all = vec![model, input.to_str().unwrap()];
    all.extend_from_slice(args);
    all.extend(["-o", out.to_str().unwrap()]);
    Tool::Fit.run(&all).ok();
    chain_fit::FitResult::read(out).unwrap()
}

/// Per-run tables whose metadata carry the point: D_w in `chain.run`, the
/// values in `chain.analyze.result` (as chain-analyze contacts and impulse
/// write them).
pub fn sweep(dir: &WorkDir) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for dw in [0.05, 0.5, 5.0, 10.0, 19.0, 30.0, 75.0] {
        let p = dir.path(&format!("contacts-dw{dw}.parquet"));
        let rho_dw = RHO * dw;
        chain_testkit::synthetic::write_f64_table(
            &p,
            &[("t_us", vec![0.0, 1.0])],
            metadata(
                &run_record(&format!("steel-dw{dw}"), 38, dw),
                Some(serde_json::json!({
                    "grain_grain_mean": 30.0 - dw.ln(), "grain_grain_std": 1.5,
                    "grain_wall_mean": 2.0, "grain_wall_std": 0.1,
                    "delta32_right_mm3_2": 1e-6 * rho_dw.powf(0.6),
                    "impulse_slope_right_mg_mm_per_us2": -1e-3 / dw,
                })),
            ),
        );
        out.push(p);
    }
    out
}

/// Decodes a PNG: (width, height, number of distinct colours).
pub fn png_info(path: &Path) -> (u32, u32, usize) {
    let dec = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let bytes = &buf[..info.buffer_size()];
    let step = info.color_type.samples();
    let mut colours: Vec<&[u8]> = bytes.chunks(step).collect();
    colours.sort();
    colours.dedup();
    (info.width, info.height, colours.len())
}

/// Checks STEM.{png,svg,json}: the PNG decodes with at least
/// `min_colours` colours, the SVG holds every label and the provenance
/// comment, the sidecar lists its inputs, no temporary is left. Returns
/// the SVG text.
#[track_caller]
pub fn check_figure(stem: &Path, labels: &[&str], min_colours: usize) -> String {
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    let json = stem.with_extension("json");
    assert!(
        png.is_file() && svg.is_file() && json.is_file(),
        "{}",
        stem.display()
    );
    let (w, h, colours) = png_info(&png);
    assert!(w >= 400 && h >= 300, "{w}×{h}");
    assert!(
        colours >= min_colours,
        "{}: only {colours} colours",
        png.display()
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("<svg") && text.trim_end().ends_with("</svg>"));
    assert!(text.contains("<!-- chain-report"), "provenance comment");
    for l in labels {
        assert!(
            text.contains(&xml_text(l)),
            "{} lacks label {l:?}",
            svg.display()
        );
    }
    let side: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(side["tool"], "chain-report");
    assert!(!side["inputs"].as_array().unwrap().is_empty());
    for e in std::fs::read_dir(stem.parent().unwrap()).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains(".tmp-"), "left {name}");
    }
    text
}

/// Text as the SVG writes it.
pub fn xml_text(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The sidecar of a figure.
pub fn sidecar(stem: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(stem.with_extension("json")).unwrap()).unwrap()
}

/// A path as a command-line argument.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs the tool like [`Tool::run`], but kills it and fails the test if
/// it has not finished after `secs` seconds (a hang).
#[track_caller]
pub fn run_timeout(tool: Tool, args: &[&str], secs: u64) -> chain_testkit::Ran {
    use std::time::{Duration, Instant};
    let out = tempfile::tempdir().unwrap();
    let (o, e) = (out.path().join("stdout"), out.path().join("stderr"));
    let mut child = tool
        .command()
        .args(args)
        .stdout(std::fs::File::create(&o).unwrap())
        .stderr(std::fs::File::create(&e).unwrap())
        .spawn()
        .expect("the tool starts");
    let what = format!("{} {}", tool.name(), args.join(" "));
    let deadline = Instant::now() + Duration::from_secs(secs);
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("`{what}` did not finish within {secs} s: a hang");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    chain_testkit::Ran {
        what,
        output: std::process::Output {
            status,
            stdout: std::fs::read(&o).unwrap(),
            stderr: std::fs::read(&e).unwrap(),
        },
    }
}

/// The names of the files in `dir` that a failed figure must not leave:
/// `stem.*` and temporaries.
pub fn litter(dir: &Path, stem: &str) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&format!("{stem}.")) || n.contains(".tmp-"))
        .collect()
}
