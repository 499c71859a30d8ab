//! A chain from a table (`{"table": "beads.csv"}` in `grains`,
//! `chain_table.rs`): the same chain, records and trajectory as its
//! segments written out, from CSV and from Parquet; every bad table one
//! line naming the file, the grain or line and the column.

use std::sync::Arc;

use chain_sim::{Chain, RunConfig, Simulation};

/// A fresh folder under the system's temporary one.
fn folder(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("chain-table-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn config(grains: &str) -> String {
    format!(
        r#"{{"grains": {grains}, "walls": {{"left": {{"material": "stainless-steel"}}, "right": {{"d_w": 19.0}}}},
            "kicks": [{{"grain": 1, "v_mm_per_us": 9.899e-5}}], "t_end_us": 60.0, "sample_every_us": 2.0}}"#
    )
}

/// Three steel 6 mm grains, a boron-carbide intruder of 4.5 mm, two
/// grains of an inline material, one of them 50 mg: as a table and as
/// segments.
const CSV: &str = "# beads\ngrain,radius_mm,material,youngs_gpa,poisson,density_mg_per_mm3,mass_mg\n\
1,6.0,stainless-steel,,,,\n2,6.0,stainless-steel,,,,\n3, 6.0 ,stainless-steel,,,,\n\n\
4,4.5,boron-carbide,,,,\n5,3.0,,2.0,0.45,1.2,\n6,3.0,,2.0,0.45,1.2,50.0\n";

const SEGMENTS: &str = r#"[
  {"count": 3, "radius_mm": 6.0, "material": "stainless-steel"},
  {"count": 1, "radius_mm": 4.5, "material": "boron-carbide"},
  {"count": 1, "radius_mm": 3.0, "material": {"youngs_gpa": 2.0, "poisson": 0.45, "density_mg_per_mm3": 1.2}},
  {"count": 1, "radius_mm": 3.0, "material": {"youngs_gpa": 2.0, "poisson": 0.45, "density_mg_per_mm3": 1.2}, "mass_mg": 50.0}
]"#;

fn parse(text: &str) -> Result<RunConfig, String> {
    RunConfig::from_json(text, "test.json").map_err(|e| e.to_string())
}

fn same_chain_and_trajectory(table: &RunConfig, written: &RunConfig) {
    let (a, b) = (
        Chain::from_config(table, "a").unwrap(),
        Chain::from_config(written, "b").unwrap(),
    );
    assert_eq!(a.len(), 6);
    assert_eq!(a.masses(), b.masses());
    assert_eq!(a.prefactors(), b.prefactors());
    assert_eq!(a.grains, b.grains);
    let (mut sa, mut sb) = (
        Simulation::new(table, "a").unwrap(),
        Simulation::new(written, "b").unwrap(),
    );
    let (mut xa, mut xb) = (vec![0.0; 6], vec![0.0; 6]);
    while sa.has_next() {
        sa.advance_to_next_sample("a").unwrap();
        sb.advance_to_next_sample("b").unwrap();
        sa.member_x(0, &mut xa);
        sb.member_x(0, &mut xb);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&xa), bits(&xb), "t = {} µs", sa.t_us());
    }
    assert!(xa.iter().any(|&x| x != 0.0), "the kick moved the chain");
}

#[test]
fn a_csv_table_is_the_chain_of_its_rows_bit_for_bit() {
    let dir = folder("csv");
    let path = dir.join("beads.csv");
    std::fs::write(&path, CSV).unwrap();
    let grains = format!(
        "[{{\"table\": {}}}]",
        serde_json::json!(path.to_str().unwrap())
    );
    let table = parse(&config(&grains)).unwrap();
    let written = parse(&config(SEGMENTS)).unwrap();
    same_chain_and_trajectory(&table, &written);
    // A table beside segments: its grains follow theirs.
    let mixed = format!(
        "[{{\"count\": 2, \"radius_mm\": 5.0, \"material\": \"pyrex\"}}, {{\"table\": {}}}]",
        serde_json::json!(path.to_str().unwrap())
    );
    let chain = Chain::from_config(&parse(&config(&mixed)).unwrap(), "m").unwrap();
    assert_eq!(chain.len(), 8);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_parquet_table_is_the_same_chain() {
    use arrow_array::{Float64Array, Int64Array, RecordBatch, StringArray};
    use arrow_schema::{DataType, Field, Schema};
    let dir = folder("parquet");
    let path = dir.join("beads.parquet");
    let schema = Arc::new(Schema::new(vec![
        Field::new("grain", DataType::Int64, false),
        Field::new("radius_mm", DataType::Float64, false),
        Field::new("material", DataType::Utf8, true),
        Field::new("youngs_gpa", DataType::Float64, true),
        Field::new("poisson", DataType::Float64, true),
        Field::new("density_mg_per_mm3", DataType::Float64, true),
        Field::new("mass_mg", DataType::Float64, true),
    ]));
    let steel = Some("stainless-steel");
    let batch = RecordBatch::try_new(
        schema.clone(),
        vec![
            Arc::new(Int64Array::from(vec![1, 2, 3, 4, 5, 6])),
            Arc::new(Float64Array::from(vec![6.0, 6.0, 6.0, 4.5, 3.0, 3.0])),
            Arc::new(StringArray::from(vec![
                steel,
                steel,
                steel,
                Some("boron-carbide"),
                None,
                None,
            ])),
            Arc::new(Float64Array::from(vec![
                None,
                None,
                None,
                None,
                Some(2.0),
                Some(2.0),
            ])),
            Arc::new(Float64Array::from(vec![
                None,
                None,
                None,
                None,
                Some(0.45),
                Some(0.45),
            ])),
            Arc::new(Float64Array::from(vec![
                None,
                None,
                None,
                None,
                Some(1.2),
                Some(1.2),
            ])),
            Arc::new(Float64Array::from(vec![
                None,
                None,
                None,
                None,
                None,
                Some(50.0),
            ])),
        ],
    )
    .unwrap();
    let mut writer =
        parquet::arrow::ArrowWriter::try_new(std::fs::File::create(&path).unwrap(), schema, None)
            .unwrap();
    writer.write(&batch).unwrap();
    writer.close().unwrap();
    let grains = format!(
        "[{{\"table\": {}}}]",
        serde_json::json!(path.to_str().unwrap())
    );
    let table = parse(&config(&grains)).unwrap();
    same_chain_and_trajectory(&table, &parse(&config(SEGMENTS)).unwrap());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_bad_table_is_one_line_naming_the_file_the_grain_and_the_column() {
    let dir = folder("bad");
    let cases: [(&str, &str); 11] = [
        (
            "grain,radius_mm,material\n1,6,stainless-steel\n3,6,stainless-steel\n",
            "row 2: grain: expected 2",
        ),
        (
            "grain,radius_mm,material\n1,-6,stainless-steel\n",
            "grain 1: radius_mm: expected a number > 0, got -6",
        ),
        (
            "grain,radius_mm,material\n1,6,steel-ish\n",
            "grain 1: material: unknown material",
        ),
        ("grain,radius_mm\n1,6\n", "grain 1: material: missing"),
        (
            "grain,radius_mm,material,youngs_gpa\n1,6,stainless-steel,200\n",
            "not both",
        ),
        (
            "grain,radius_mm,youngs_gpa,poisson,density_mg_per_mm3\n1,6,200,0.7,8\n",
            "grain 1: material: poisson must be in (-1, 0.5]",
        ),
        (
            "grain,radius_mm,material,mass_mg\n1,6,stainless-steel,0\n",
            "grain 1: mass_mg: expected a number > 0, got 0",
        ),
        (
            "grain,radius,material\n1,6,stainless-steel\n",
            "column `radius` is none of grain, radius_mm",
        ),
        (
            "grain,radius_mm,material\n1,6\n",
            "line 2: 2 cells, the header has 3",
        ),
        (
            "grain,radius_mm,material\n1,six,stainless-steel\n",
            "line 2: radius_mm: expected a number, got `six`",
        ),
        ("# nothing\n", "empty"),
    ];
    for (i, (text, expected)) in cases.iter().enumerate() {
        let path = dir.join(format!("bad{i}.csv"));
        std::fs::write(&path, text).unwrap();
        let grains = format!(
            "[{{\"table\": {}}}]",
            serde_json::json!(path.to_str().unwrap())
        );
        let e = parse(&config(&grains)).unwrap_err();
        assert!(e.contains(expected), "case {i}: {e}");
        assert!(
            e.contains(&format!("bad{i}.csv")) && e.contains("grains[0].table"),
            "case {i}: {e}"
        );
        assert!(!e.contains('\n') && e.len() <= 300, "case {i}: {e}");
    }
    let e = parse(&config(r#"[{"table": "/no/such/beads.csv"}]"#)).unwrap_err();
    assert!(
        e.contains("/no/such/beads.csv") && e.contains("No such file"),
        "{e}"
    );
    let e = parse(&config(r#"[{"table": "x.csv", "count": 3}]"#)).unwrap_err();
    assert!(e.contains("unknown field `count`"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
