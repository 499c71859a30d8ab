//! What damaged input must not do to a reader: panic inside the parquet
//! crate (contained, an error naming the file) or send it outside the file
//! (the footer's layout checked before anything is decoded).

use crate::error::{Error, Result, clip};

thread_local! {
    /// Whether this thread runs the Parquet decoder under [`contained`].
    static CONTAINED: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Runs `f` (the parquet crate's footer parser or decoder) so that a panic
/// in it, which damaged input can trigger (a missing dictionary, an
/// impossible length), becomes an error naming the file instead of ending
/// the process; its message is kept off stderr.
pub(super) fn contained<T>(name: &std::path::Path, f: impl FnOnce() -> T) -> Result<T> {
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !CONTAINED.with(|c| c.get()) {
                previous(info);
            }
        }));
    });
    let was = CONTAINED.with(|c| c.replace(true));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    CONTAINED.with(|c| c.set(was));
    result.map_err(|panic| {
        let msg = panic
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| panic.downcast_ref::<&str>().map(|s| (*s).to_owned()))
            .unwrap_or_default();
        Error::Invalid {
            path: name.to_path_buf(),
            problem: format!(
                "cannot decode Parquet data ({}); the file is damaged",
                clip(&msg)
            ),
        }
    })
}

/// Checks the footer's layout before anything is decoded: every column
/// chunk inside the file, every count non-negative (the parquet crate
/// panics on a negative offset or size instead of failing), and the
/// footer's row count that of its row groups.
pub(super) fn check_layout(
    name: &std::path::Path,
    meta: &parquet::file::metadata::ParquetMetaData,
    file_len: u64,
) -> Result<()> {
    let damaged = |what: String| Error::Invalid {
        path: name.to_path_buf(),
        problem: format!("{what}; the file is damaged"),
    };
    for (g, group) in meta.row_groups().iter().enumerate() {
        if group.num_rows() < 0 {
            return Err(damaged(format!(
                "row group {g} counts {} rows",
                group.num_rows()
            )));
        }
        for (c, col) in group.columns().iter().enumerate() {
            let start = col
                .dictionary_page_offset()
                .unwrap_or(col.data_page_offset());
            let inside = start >= 4
                && col.data_page_offset() >= start
                && col.compressed_size() >= 0
                && col.num_values() >= 0
                && (start as u64)
                    .checked_add(col.compressed_size() as u64)
                    .is_some_and(|end| end <= file_len);
            if !inside {
                return Err(damaged(format!(
                    "column chunk {c} of row group {g} lies outside the file"
                )));
            }
        }
    }
    let counted = meta.file_metadata().num_rows();
    let grouped: i64 = meta.row_groups().iter().map(|g| g.num_rows()).sum();
    if counted != grouped || counted < 0 {
        return Err(damaged(format!(
            "the footer counts {counted} rows but its row groups {grouped}"
        )));
    }
    Ok(())
}
