//! Figures that cannot mislead: a per-member table is
//! drawn only as asked (`--member M`, `--mean`, `--members`; series draws
//! the mean ± 1 sd by default, the other kinds refuse), a table of several
//! grains per x only with `--grain G`, a heatmap of an ensemble only with
//! `--member M`; a fitted curve carries its run's label and colour, and a
//! `label:` that names no file is an error.

mod common;

use std::path::Path;

use chain_io::tables::{fluctuation, ke_density, vmax};
use chain_testkit::{Tool, WorkDir};
use common::*;

/// A vmax table of `k` members (rows sorted by time, then member), member
/// m at (1 + m/10) times a relaxing series.
fn vmax_members(path: &Path, k: u32) {
    let mut rows = vmax::Rows::default();
    for i in 0..400 {
        let t = f64::from(i) * 50.0;
        for m in 0..k {
            let step = 0.5 * (1.0 - ((t - 8000.0) / 3000.0).tanh());
            rows.push(vmax::Row {
                member: m,
                t_us: t,
                vmax_mm_per_us: 1e-4 * (step + 0.1) * (1.0 + 0.1 * f64::from(m)),
                grain: 1,
            });
        }
    }
    write_batch(
        path,
        rows.take_batch().unwrap(),
        metadata(&run_record("ens", 38, 19.0), None),
    );
}

fn fluctuation_members(path: &Path, k: u32) {
    let mut rows = fluctuation::Rows::default();
    for w in 1..=100u64 {
        let t = w as f64 * 100.0;
        for m in 0..k {
            rows.push(fluctuation::Row {
                member: m,
                window: w,
                t_start_us: t - 100.0,
                t_end_us: t,
                samples: 10,
                sigma_k: 0.2,
                kappa: 0.15 + 10.0 / t + 0.01 * f64::from(m),
            });
        }
    }
    write_batch(
        path,
        rows.take_batch().unwrap(),
        metadata(&run_record("ens", 38, 19.0), None),
    );
}

fn ke_members(path: &Path, k: u32) {
    let mut rows = ke_density::Rows::default();
    for s in 0..200u32 {
        for grain in 1..=10u32 {
            for member in 0..k {
                let ke = 1e-3 * f64::from(grain + member) + 1e-6 * f64::from(s);
                rows.push(ke_density::Row {
                    t_us: f64::from(s) * 2.0,
                    grain,
                    member,
                    kinetic_mg_mm2_per_us2: ke,
                    ke_norm: ke,
                });
            }
        }
    }
    write_batch(
        path,
        rows.take_batch().unwrap(),
        metadata(
            &run_record("ens", 10, 19.0),
            Some(serde_json::json!({"normalize": "total"})),
        ),
    );
}

#[test]
fn per_member_tables_are_drawn_only_as_asked() {
    let dir = WorkDir::new();
    let vm = dir.path("vm.parquet");
    vmax_members(&vm, 3);
    let fig = dir.path("fig");
    // series: the mean ± 1 sd by default, and the legend says so.
    Tool::Report.run(&["series", s(&vm), "-o", s(&fig)]).ok();
    check_figure(&fig, &["ens, mean of 3 members ± 1 sd"], 3);
    // One member, every member.
    Tool::Report
        .run(&["series", s(&vm), "--member", "2", "-o", s(&fig)])
        .ok();
    let svg = check_figure(&fig, &["ens"], 3);
    assert!(!svg.contains("mean of"), "one member is not the mean");
    Tool::Report
        .run(&["series", s(&vm), "--members", "-o", s(&fig)])
        .ok();
    check_figure(
        &fig,
        &["ens, member 0", "ens, member 1", "ens, member 2"],
        4,
    );
    Tool::Report
        .run(&["series", s(&vm), "--member", "7", "-o", s(&fig)])
        .one_line_error(Tool::Report, &["vm.parquet", "no rows of member 7"]);
    // The other kinds refuse a per-member table without a choice.
    let fl = dir.path("fl.parquet");
    fluctuation_members(&fl, 4);
    let bad = dir.path("bad");
    let ran = Tool::Report.run(&["kappa", s(&fl), "-o", s(&bad)]);
    ran.one_line_error(
        Tool::Report,
        &[
            "fl.parquet",
            "a table of 4 members (0..3)",
            "--member M, --mean",
            "--members",
        ],
    );
    assert_eq!(ran.code(), Some(1));
    assert!(!dir.path("bad.svg").exists());
    Tool::Report
        .run(&["kappa", s(&fl), "--mean", "-o", s(&fig)])
        .ok();
    check_figure(&fig, &["ens, mean of 4 members ± 1 sd"], 3);
    // Contradictory choices are a command-line error.
    let ran = Tool::Report.run(&["kappa", s(&fl), "--mean", "--members", "-o", s(&bad)]);
    assert_eq!(ran.code(), Some(2), "{}", ran.stderr());
}

#[test]
fn grains_and_heatmaps_of_ensembles_need_a_choice() {
    let dir = WorkDir::new();
    let ke = dir.path("ke.parquet");
    ke_members(&ke, 2);
    let (fig, bad) = (dir.path("fig"), dir.path("bad"));
    // A heatmap of two members would mix them in every cell.
    Tool::Report
        .run(&["heatmap", s(&ke), "-o", s(&bad)])
        .one_line_error(
            Tool::Report,
            &["ke.parquet", "a table of 2 members", "--member M"],
        );
    Tool::Report
        .run(&["heatmap", s(&ke), "--member", "1", "-o", s(&fig)])
        .ok();
    Tool::Report
        .run(&["heatmap", s(&ke), "--member", "5", "-o", s(&bad)])
        .one_line_error(Tool::Report, &["no rows of member 5"]);
    // A line through every grain at each time would zig-zag.
    Tool::Report
        .run(&[
            "series",
            s(&ke),
            "--y-col",
            "ke_norm",
            "--member",
            "0",
            "-o",
            s(&bad),
        ])
        .one_line_error(Tool::Report, &["ke.parquet", "several grains", "--grain G"]);
    Tool::Report
        .run(&[
            "series",
            s(&ke),
            "--y-col",
            "ke_norm",
            "--member",
            "0",
            "--grain",
            "3",
            "-o",
            s(&fig),
        ])
        .ok();
    check_figure(&fig, &["ens"], 3);
    // --grain where there are no grains.
    let vm = dir.path("vm.parquet");
    vmax_table(&vm, "one", 19.0, 8000.0, 3000.0, 200);
    let ran = Tool::Report.run(&["kappa", s(&vm), "--grain", "3", "-o", s(&bad)]);
    assert_ne!(ran.code(), Some(0));
    assert!(!dir.path("bad.svg").exists());
}

/// A fit of a run drawn over that run's curve carries its label and its
/// colour; `label:` before `fit:` (where it would have been dropped) is an
/// error.
#[test]
fn fits_carry_their_runs_label_and_colour() {
    let dir = WorkDir::new();
    let vm = dir.path("vm.parquet");
    vmax_table(&vm, "steel-dw19", 19.0, 8000.0, 3000.0, 400);
    let other = dir.path("other.parquet");
    vmax_table(&other, "steel-dw5", 5.0, 6000.0, 2000.0, 400);
    let json = dir.path("fit.json");
    let r = fit("erfc", &vm, &[], &json);
    let fig = dir.path("fig");
    Tool::Report
        .run(&[
            "series",
            s(&other),
            s(&vm),
            &format!("fit:{}", s(&json)),
            "-o",
            s(&fig),
        ])
        .ok();
    let svg = check_figure(&fig, &[&format!("steel-dw19: {}", r.legend())], 3);
    // (Its colour, that of its run's curve: plot::overlay's unit test.)
    assert!(!svg.contains(&xml_text(&format!("steel-dw5: {}", r.legend()))));
    // With a label of its own the run's curve lends that label to its fit.
    Tool::Report
        .run(&[
            "series",
            "label:soft walls",
            s(&vm),
            &format!("fit:{}", s(&json)),
            "-o",
            s(&fig),
        ])
        .ok();
    check_figure(&fig, &[&format!("soft walls: {}", r.legend())], 3);
    let ran = Tool::Report.run(&[
        "series",
        s(&vm),
        "label:soft walls",
        &format!("fit:{}", s(&json)),
        "-o",
        s(&dir.path("bad")),
    ]);
    ran.one_line_error(Tool::Report, &["`label:soft walls` is followed by `fit:"]);
    assert_eq!(ran.code(), Some(2));
}
