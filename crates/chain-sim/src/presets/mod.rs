//! The run presets: the paper's systems, ready to run as `preset:NAME`.
//!
//! They are built in code ([`generate`]; the next study's physics in
//! [`study`]) from the study's constants and
//! Table I, with D and the clock factor from `chain_physics::elastic`, so
//! there is no second copy of Eq. (2). `pipelines/presets/*.json` holds the
//! same configs as files for readers and scripts; `chain-sim presets
//! --write-to pipelines/presets` rewrites them, and a test checks that the
//! committed files are exactly what the generator builds.
//!
//! ```
//! use chain_sim::presets;
//!
//! let teflon = presets::get("homogeneous-n38-teflon").unwrap();
//! assert_eq!(teflon.config.grains[0].segment().unwrap().count, 38);
//! // On the Teflon clock: the steel sampling interval of 10 µs stretched.
//! assert_eq!(teflon.config.sample_every_us, 39.94325872);
//! assert!(presets::get("fig1-steel-dw19").is_none());
//! ```

pub mod generate;
pub mod study;

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use chain_io::OutputTarget;

use crate::config::RunConfig;
use crate::error::SimError;

/// One preset: its name (`preset:NAME`, `NAME.json`) and its config.
#[derive(Debug, Clone, PartialEq)]
pub struct Preset {
    /// `steel-n38-dw-19`: `preset:NAME` on a command line.
    pub name: String,
    /// The run description it stands for.
    pub config: RunConfig,
}

impl Preset {
    /// The config as the JSON file holds it (two-space indents, a final
    /// newline).
    pub fn json(&self) -> String {
        serde_json::to_string_pretty(&self.config).expect("a config serialises") + "\n"
    }

    /// The config's `name`, a one-line title.
    pub fn title(&self) -> &str {
        self.config.name.as_deref().unwrap_or("")
    }

    /// The file name under a presets folder.
    pub fn file_name(&self) -> String {
        format!("{}.json", self.name)
    }
}

/// Every preset, sorted by name.
pub fn all() -> &'static [Preset] {
    static ALL: OnceLock<Vec<Preset>> = OnceLock::new();
    ALL.get_or_init(|| {
        let mut presets = generate::presets();
        presets.extend(study::presets());
        presets.sort_by(|a, b| a.name.cmp(&b.name));
        presets
    })
}

/// A preset by name.
pub fn get(name: &str) -> Option<&'static Preset> {
    all().iter().find(|p| p.name == name)
}

/// The names, sorted, for error messages.
pub fn names() -> Vec<&'static str> {
    all().iter().map(|p| p.name.as_str()).collect()
}

/// Writes every preset to `dir/NAME.json` (each file atomically; the folder
/// is created if missing). Returns the files written and the `*.json` files
/// already in `dir` that are not presets (left alone, for the caller to
/// report).
pub fn write_all(dir: &Path) -> Result<(Vec<PathBuf>, Vec<PathBuf>), SimError> {
    std::fs::create_dir_all(dir).map_err(|e| SimError::io(dir, e))?;
    let mut written = Vec::new();
    for preset in all() {
        let path = dir.join(preset.file_name());
        let mut out = OutputTarget::File(path.clone()).open()?;
        out.write_all(preset.json().as_bytes())
            .map_err(|e| SimError::io(&path, e))?;
        out.commit()?;
        written.push(path);
    }
    let mut strangers: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| SimError::io(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json") && !written.contains(p))
        .collect();
    strangers.sort();
    Ok((written, strangers))
}
