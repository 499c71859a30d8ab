//! The run presets of the paper's systems, from `pipelines/presets/`.

include!(concat!(env!("OUT_DIR"), "/presets.rs"));

/// The JSON of a preset by name.
pub fn get(name: &str) -> Option<&'static str> {
    PRESETS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, json)| *json)
}

/// Names, for error messages.
pub fn names() -> Vec<&'static str> {
    PRESETS.iter().map(|(n, _)| *n).collect()
}
