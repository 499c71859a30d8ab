//! Checkpoints: a long run survives being killed at any moment, and
//! `chain-sim resume` finishes it bit for bit as if it had never stopped.
//!
//! With `--checkpoint-every 60s` (wall time) or `--checkpoint-every 1000`
//! (samples), `chain-sim run … -o NAME` keeps a folder `NAME.checkpoint/`:
//!
//! * `part-000001.parquet`, … — the trajectory so far, cut at each
//!   checkpoint into complete Parquet files (each written through a
//!   temporary name and renamed, like every output);
//! * `state-000003.f64` — every member's displacements and velocities at
//!   the checkpoint's sample, raw little-endian f64 (exact);
//! * `checkpoint.json` — the header: the config as given and the options,
//!   the plan it must reproduce, the sample, the energy monitor and the
//!   wall impulses of every member, and the parts written so far. It is
//!   written last, through a temporary name and a rename: the rename is the
//!   commit point, so at any moment the folder holds one consistent
//!   checkpoint (files it does not name are leftovers of a kill and are
//!   removed by the resume).
//!
//! The state at a sample boundary is all a velocity-Verlet block needs
//! (every kernel recomputes the forces from the displacements at the start
//! of a block, and blocks never span a sample), so the resumed run takes
//! the same steps in the same blocks as the uninterrupted one. At the end
//! the parts are read back in order and written as `NAME` through the same
//! writer an uninterrupted run uses, with the same record: the file is
//! byte-identical to the one a run without checkpoints writes. The folder
//! is then removed.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::simulation::SimulationState;

/// The header's format tag.
pub const FORMAT: &str = "chain-sim-checkpoint/1";
/// The header's file name inside the folder.
pub const HEADER: &str = "checkpoint.json";

/// When to take a checkpoint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Every {
    /// After at least this much wall time since the last one.
    Seconds(f64),
    /// Every this many samples.
    Samples(u64),
}

impl Every {
    /// Parses `60s`, `5m`, `2h` (wall time) or `1000` (samples).
    pub fn parse(text: &str) -> Result<Every, String> {
        let t = text.trim();
        let bad = || {
            format!(
                "expected a wall time such as 60s, 5m or 1h, or a number of samples, got `{}`",
                chain_io::clip(text)
            )
        };
        let (num, scale) = if let Some(v) = t.strip_suffix('s') {
            (v, Some(1.0))
        } else if let Some(v) = t.strip_suffix('m') {
            (v, Some(60.0))
        } else if let Some(v) = t.strip_suffix('h') {
            (v, Some(3600.0))
        } else {
            (t, None)
        };
        match scale {
            Some(scale) => {
                let v: f64 = num.parse().map_err(|_| bad())?;
                if v.is_finite() && v > 0.0 {
                    Ok(Every::Seconds(v * scale))
                } else {
                    Err(bad())
                }
            }
            None => match num.parse::<u64>() {
                Ok(n) if n > 0 => Ok(Every::Samples(n)),
                _ => Err(bad()),
            },
        }
    }
}

/// The checkpoint folder of an output file.
pub fn folder_of(output: &Path) -> PathBuf {
    let mut name = output.file_name().unwrap_or_default().to_os_string();
    name.push(".checkpoint");
    output.with_file_name(name)
}

/// What a run needs to be rebuilt.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub format: String,
    pub tool_version: String,
    /// The final output.
    pub output: PathBuf,
    /// Where the config came from, and the config as given (overrides
    /// applied): the resumed run rebuilds its chain from this.
    pub source: String,
    pub config: serde_json::Value,
    pub exact: bool,
    pub only_members: Option<(u32, u32)>,
    pub allow_large: bool,
    pub every: EveryRecord,
    /// The plan the resumed run must reproduce exactly.
    pub plan: PlanRecord,
    /// `None` until the first checkpoint: nothing kept yet.
    pub at: Option<At>,
}

/// [`Every`] as stored.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EveryRecord {
    Seconds(f64),
    Samples(u64),
}

impl From<Every> for EveryRecord {
    fn from(e: Every) -> Self {
        match e {
            Every::Seconds(s) => EveryRecord::Seconds(s),
            Every::Samples(n) => EveryRecord::Samples(n),
        }
    }
}

impl From<EveryRecord> for Every {
    fn from(e: EveryRecord) -> Self {
        match e {
            EveryRecord::Seconds(s) => Every::Seconds(s),
            EveryRecord::Samples(n) => Every::Samples(n),
        }
    }
}

/// The plan's numbers that decide every step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanRecord {
    pub dt_us: f64,
    pub steps_per_sample: u64,
    pub samples: u64,
    pub grains: usize,
    pub members: Vec<u32>,
}

impl PlanRecord {
    /// What differs between two plans, one short clause per field (the
    /// member lists by count and first difference: they can be thousands).
    pub fn differences(&self, other: &PlanRecord) -> String {
        let mut out = Vec::new();
        if self.dt_us.to_bits() != other.dt_us.to_bits() {
            out.push(format!("dt {} µs vs {} µs", self.dt_us, other.dt_us));
        }
        if self.steps_per_sample != other.steps_per_sample {
            out.push(format!(
                "{} vs {} steps per sample",
                self.steps_per_sample, other.steps_per_sample
            ));
        }
        if self.samples != other.samples {
            out.push(format!("{} vs {} samples", self.samples, other.samples));
        }
        if self.grains != other.grains {
            out.push(format!("{} vs {} grains", self.grains, other.grains));
        }
        if self.members != other.members {
            let first = self
                .members
                .iter()
                .zip(&other.members)
                .position(|(a, b)| a != b)
                .unwrap_or(self.members.len().min(other.members.len()));
            out.push(format!(
                "{} vs {} members (first difference at position {first})",
                self.members.len(),
                other.members.len()
            ));
        }
        out.join(", ")
    }
}

/// One checkpoint: the state at a sample, and the parts holding every
/// sample up to it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct At {
    pub state: SimulationState,
    /// The state file (`state-NNNNNN.f64`).
    pub state_file: String,
    /// Rows of each part, part 1 first.
    pub part_rows: Vec<u64>,
    /// True once every sample is in the parts (only the assembly is left).
    pub complete: bool,
}

/// The name of part `i` (1-based).
pub fn part_name(i: usize) -> String {
    format!("part-{i:06}.parquet")
}

fn io_err(path: &Path, e: std::io::Error) -> SimError {
    SimError::Io(chain_io::Error::Io {
        path: path.to_path_buf(),
        source: e,
    })
}

/// Writes `bytes` to `path` atomically (temporary, fsync, rename).
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SimError> {
    let tmp = path.with_file_name(format!(
        ".{}.tmp-{}",
        path.file_name().unwrap_or_default().to_string_lossy(),
        std::process::id()
    ));
    let mut f = std::fs::File::create(&tmp).map_err(|e| io_err(&tmp, e))?;
    f.write_all(bytes)
        .and_then(|_| f.sync_all())
        .map_err(|e| io_err(&tmp, e))?;
    drop(f);
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io_err(path, e)
    })
}

/// Saves a checkpoint: the state file, then the header naming it.
pub fn save(dir: &Path, header: &Header, state: &SimulationState) -> Result<(), SimError> {
    let at = header.at.as_ref().expect("a checkpoint has a state");
    let mut raw = Vec::with_capacity(state.xv.len() * 16 * header.plan.grains);
    for (x, v) in &state.xv {
        for value in x.iter().chain(v) {
            raw.extend_from_slice(&value.to_le_bytes());
        }
    }
    write_atomic(&dir.join(&at.state_file), &raw)?;
    write_header(dir, header)?;
    // Older state files are no longer named by the header.
    remove_unnamed(dir, header);
    Ok(())
}

/// Writes the header alone (the commit point).
pub fn write_header(dir: &Path, header: &Header) -> Result<(), SimError> {
    let text = serde_json::to_vec_pretty(header).expect("headers serialise");
    write_atomic(&dir.join(HEADER), &text)
}

/// Removes every file of the folder the header does not name (parts past
/// the checkpoint, temporaries, old state files): leftovers of a kill.
pub fn remove_unnamed(dir: &Path, header: &Header) {
    let mut keep = vec![HEADER.to_owned()];
    if let Some(at) = &header.at {
        keep.push(at.state_file.clone());
        keep.extend((1..=at.part_rows.len()).map(part_name));
    }
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if !keep.contains(&name) {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

/// Reads a checkpoint folder's header (then [`load_state`] for the state).
pub fn load(dir: &Path) -> Result<Header, SimError> {
    let bad = |problem: String| SimError::Run {
        path: dir.display().to_string(),
        problem,
    };
    let path = dir.join(HEADER);
    let text = std::fs::read(&path).map_err(|e| {
        bad(format!(
            "no readable {HEADER} ({e}): not a checkpoint folder of chain-sim run --checkpoint-every"
        ))
    })?;
    let header: Header = serde_json::from_slice(&text).map_err(|e| {
        bad(format!(
            "{HEADER} is not a checkpoint header ({})",
            chain_io::clip(&e.to_string())
        ))
    })?;
    if header.format != FORMAT {
        return Err(bad(format!(
            "{HEADER} has format `{}`, expected `{FORMAT}`",
            chain_io::clip(&header.format)
        )));
    }
    Ok(header)
}

/// Reads the state file and checks the parts a header names.
pub fn load_state(dir: &Path, header: &mut Header) -> Result<(), SimError> {
    let bad = |problem: String| SimError::Run {
        path: dir.display().to_string(),
        problem,
    };
    if let Some(at) = &mut header.at {
        let state_path = dir.join(&at.state_file);
        let raw = std::fs::read(&state_path).map_err(|e| io_err(&state_path, e))?;
        let n = header.plan.grains;
        let k = header.plan.members.len();
        if raw.len() != k * 2 * n * 8 {
            return Err(bad(format!(
                "{} holds {} bytes, expected {} ({k} members × 2 × {n} grains × 8)",
                at.state_file,
                raw.len(),
                k * 2 * n * 8
            )));
        }
        let values: Vec<f64> = raw
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect();
        at.state.xv = values
            .chunks_exact(2 * n)
            .map(|c| (c[..n].to_vec(), c[n..].to_vec()))
            .collect();
        for (i, rows) in at.part_rows.iter().enumerate() {
            let part = dir.join(part_name(i + 1));
            if !part.is_file() {
                return Err(bad(format!(
                    "{} ({rows} rows) named by the checkpoint is missing",
                    part_name(i + 1)
                )));
            }
        }
    }
    Ok(())
}

/// Removes a finished run's folder: the header first, so that a kill in
/// the middle leaves a folder that is no longer a checkpoint.
pub fn remove(dir: &Path) {
    let _ = std::fs::remove_file(dir.join(HEADER));
    let _ = std::fs::remove_dir_all(dir);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plan_differences_are_short_for_any_ensemble() {
        let plan = |members: Vec<u32>, samples| PlanRecord {
            dt_us: 0.01,
            steps_per_sample: 100,
            samples,
            grains: 38,
            members,
        };
        let a = plan((0..4096).collect(), 10);
        let mut members: Vec<u32> = (0..4096).collect();
        members[7] = 9999;
        let b = plan(members, 11);
        let why = a.differences(&b);
        assert_eq!(
            why,
            "10 vs 11 samples, 4096 vs 4096 members (first difference at position 7)"
        );
        assert_eq!(a.differences(&a), "");
    }

    #[test]
    fn intervals_parse() {
        assert_eq!(Every::parse("60s"), Ok(Every::Seconds(60.0)));
        assert_eq!(Every::parse("5m"), Ok(Every::Seconds(300.0)));
        assert_eq!(Every::parse("0.5h"), Ok(Every::Seconds(1800.0)));
        assert_eq!(Every::parse("1000"), Ok(Every::Samples(1000)));
        for bad in ["", "0", "-1s", "xs", "1.5", "infs"] {
            assert!(Every::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn folder_beside_the_output() {
        assert_eq!(
            folder_of(Path::new("out/t/x.parquet")),
            PathBuf::from("out/t/x.parquet.checkpoint")
        );
    }
}
