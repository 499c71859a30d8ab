//! Opening an input and the label it shows. What an input says about
//! itself (its run record, results and stages) is a
//! [`chain_io::pick::Source`]; one number of it is a
//! [`chain_io::pick::ValueSpec`]. This module adds what only the report
//! needs: a table opened by path, and the legend or panel label of an input.

use std::path::Path;

use chain_io::TableReader;
use chain_io::numfmt::short_number;
use chain_io::pick::Source;
use chain_physics::Side;

use crate::error::{Error, Result};

/// The largest JSON document read (a fit result, the paper's values, a
/// sidecar): far above any the toolkit writes.
pub const MAX_JSON_BYTES: u64 = 64 << 20;

/// Checks that `path` is a regular file (not a folder, a pipe or a device,
/// which could block or never end) of at most `max_bytes`, before it is
/// opened. `-` (standard input, for tables) passes.
pub fn regular_file(path: &Path, max_bytes: Option<u64>) -> Result<()> {
    if path.as_os_str() == "-" {
        return Ok(());
    }
    let meta = std::fs::metadata(path).map_err(|e| Error::file(path, e))?;
    if !meta.is_file() {
        return Err(Error::input(
            path,
            "not a regular file (a folder, a pipe or a device); expected a file",
        ));
    }
    if let Some(max) = max_bytes.filter(|&m| meta.len() > m) {
        return Err(Error::input(
            path,
            format!(
                "{} bytes: more than the {} MiB a JSON document of the toolkit can be",
                meta.len(),
                max >> 20
            ),
        ));
    }
    Ok(())
}

/// Opens a Parquet table with `chain_io`, naming the file on error.
pub fn open_table(path: &Path) -> Result<TableReader> {
    regular_file(path, None)?;
    let arg = path
        .to_str()
        .ok_or_else(|| Error::input(path, "file name is not UTF-8"))?;
    Ok(TableReader::open(arg)?)
}

/// What an input (a table, or a `.json` fit result) says about itself,
/// once it is known to be a regular file of a sane size.
pub fn open_source(path: &Path) -> Result<Source> {
    let json = path.extension().is_some_and(|e| e == "json");
    regular_file(path, json.then_some(MAX_JSON_BYTES))?;
    Ok(Source::open(path)?)
}

/// Where a default legend or panel label comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LabelFrom {
    /// `chain.run` → `name`.
    Name,
    /// The grain material (Table I name).
    Material,
    /// "D_w = …" of the right wall.
    Dw,
    /// "ρD = …" of the grains.
    RhoD,
    /// "N = …".
    N,
    /// The file name without extension.
    File,
}

/// The label a legend or panel shows for an input: what `from` asks for,
/// else the run's name, else the file stem.
pub fn label(source: &Source, from: LabelFrom) -> String {
    let stem = || {
        source
            .path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| source.path.display().to_string())
    };
    let run = source.run.as_ref();
    let name = || run.and_then(|r| r.name.clone());
    let got = match from {
        LabelFrom::File => return stem(),
        LabelFrom::Name => name(),
        LabelFrom::Material => run
            .and_then(|r| r.grains.first())
            .and_then(|g| g.material.name.clone()),
        LabelFrom::Dw => run
            .and_then(|r| r.d_w(Side::Right))
            .filter(|v| v.is_finite())
            .map(|v| format!("D_w = {}", short_number(v))),
        LabelFrom::RhoD => run
            .and_then(|r| r.rho_d())
            .filter(|v| v.is_finite())
            .map(|v| format!("ρD = {}", short_number(v))),
        LabelFrom::N => run.map(|r| format!("N = {}", short_number(f64::from(r.grain_count)))),
    };
    got.or_else(name).unwrap_or_else(stem)
}

#[cfg(test)]
mod tests {
    use super::*;
    use chain_io::RunRecord;

    #[test]
    fn labels_come_from_the_run_record() {
        let mut run = RunRecord::synthetic(&[1.0, 1.0], &[1.0, 1.0, 1.0], 1.0);
        run.name = Some("steel-dw19".into());
        for c in &mut run.contacts {
            c.d_mm_us2_per_mg = Some(0.0071);
        }
        run.contacts[2].d_mm_us2_per_mg = Some(19.0);
        for g in &mut run.grains {
            g.material.name = Some("stainless-steel".into());
            g.material.density_mg_per_mm3 = 8.0;
        }
        let src = Source::from_parts("out/ke-dw19.parquet", Some(run), None);
        assert_eq!(label(&src, LabelFrom::Dw), "D_w = 19");
        assert_eq!(label(&src, LabelFrom::RhoD), "ρD = 0.0568");
        assert_eq!(label(&src, LabelFrom::N), "N = 2");
        assert_eq!(label(&src, LabelFrom::Material), "stainless-steel");
        assert_eq!(label(&src, LabelFrom::Name), "steel-dw19");
        assert_eq!(label(&src, LabelFrom::File), "ke-dw19");
        let bare = Source::from_parts("out/ke-dw19.parquet", None, None);
        assert_eq!(label(&bare, LabelFrom::Dw), "ke-dw19");
    }
}
