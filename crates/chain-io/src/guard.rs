//! No tool overwrites its input: every tool hands its inputs and outputs
//! to [`check`] before any work.
//!
//! An output is refused, with one line naming both, when it resolves to an
//! input: the same name, `./x` against `x`, a hard link, a symlink either
//! way (an existing file is compared by device and inode, a new one by its
//! absolute path), or standard output redirected into an input file
//! (`-o - >> t.parquet`); and when two outputs are the same file. It is
//! also refused when it cannot be created: a folder, a name ending in `/`,
//! a folder that does not exist, one that cannot be written to (a
//! temporary is created and removed to find out). `-` as an input is
//! standard input, compared when it is a redirected file.
//!
//! ```
//! let dir = tempfile::tempdir()?;
//! let input = dir.path().join("t.parquet");
//! std::fs::write(&input, b"data")?;
//! let same = dir.path().join(".").join("t.parquet");
//! let err = chain_io::guard::check([&input], [&same]).unwrap_err();
//! assert!(err.to_string().contains("would destroy"), "{err}");
//! chain_io::guard::check([&input], [dir.path().join("vmax.parquet")])?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::path::{Component, Path, PathBuf};

use crate::error::{Error, Result, clip};
use crate::sink::{OutputTarget, creatable};

/// What a path is, for comparing: an existing regular file by device and
/// inode, a name that does not exist (yet) by its absolute path.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Identity {
    File(u64, u64),
    Name(PathBuf),
}

/// Refuses outputs that resolve to an input or to another output, or
/// that cannot be created. `-` is standard input or output.
pub fn check<I, O>(inputs: I, outputs: O) -> Result<()>
where
    I: IntoIterator,
    I::Item: AsRef<Path>,
    O: IntoIterator,
    O::Item: AsRef<Path>,
{
    let inputs: Vec<(PathBuf, Option<Identity>)> = inputs
        .into_iter()
        .map(|p| {
            let p = p.as_ref().to_path_buf();
            let id = if p.as_os_str() == "-" {
                stdio_identity(Stdio::In)
            } else {
                identity(&p)
            };
            (p, id)
        })
        .collect();
    let mut seen: Vec<(PathBuf, Identity)> = Vec::new();
    for out in outputs {
        let out = out.as_ref();
        if out.as_os_str() == "-" {
            if let Some(id) = stdio_identity(Stdio::Out) {
                refuse_inputs(out, &id, &inputs, true)?;
            }
            continue;
        }
        creatable(out)?;
        let existing = std::fs::metadata(out).ok();
        if existing.as_ref().is_some_and(|m| !m.is_file()) {
            // A device or a FIFO, written in place: nothing is replaced.
            continue;
        }
        let Some(id) = identity(out) else { continue };
        refuse_inputs(out, &id, &inputs, false)?;
        if let Some((other, _)) = seen.iter().find(|(_, o)| *o == id) {
            return Err(Error::Invalid {
                path: out.to_path_buf(),
                problem: format!(
                    "is also the output {}; give each output its own name",
                    clip(&other.display().to_string())
                ),
            });
        }
        seen.push((out.to_path_buf(), id));
        // Can it be created? The temporary the output will use, made and
        // removed now (this also clears stale ones of killed runs).
        drop(OutputTarget::File(out.to_path_buf()).open()?);
    }
    Ok(())
}

fn refuse_inputs(
    out: &Path,
    id: &Identity,
    inputs: &[(PathBuf, Option<Identity>)],
    stdout: bool,
) -> Result<()> {
    let Some((input, _)) = inputs.iter().find(|(_, i)| i.as_ref() == Some(id)) else {
        return Ok(());
    };
    let input = clip(&input.display().to_string());
    let what = if stdout {
        format!("standard output is redirected to the input {input}")
    } else if Path::new(&input) == out {
        "the output is also an input".to_owned()
    } else {
        format!("the output is the same file as the input {input}")
    };
    Err(Error::Invalid {
        path: out.to_path_buf(),
        problem: format!("{what}: writing it would destroy that input; choose another output"),
    })
}

fn identity(path: &Path) -> Option<Identity> {
    match std::fs::metadata(path) {
        Ok(meta) if meta.is_file() => Some(file_identity(&meta, path)),
        // A folder or a device is read, never replaced by an output.
        Ok(_) => None,
        Err(_) => Some(Identity::Name(absolute(path))),
    }
}

#[cfg(unix)]
fn file_identity(meta: &std::fs::Metadata, _path: &Path) -> Identity {
    use std::os::unix::fs::MetadataExt;
    Identity::File(meta.dev(), meta.ino())
}

#[cfg(not(unix))]
fn file_identity(_meta: &std::fs::Metadata, path: &Path) -> Identity {
    Identity::Name(absolute(path))
}

enum Stdio {
    In,
    Out,
}

/// The regular file standard input or output is redirected to, if any.
#[cfg(unix)]
fn stdio_identity(which: Stdio) -> Option<Identity> {
    use std::os::fd::AsFd;
    let fd = match which {
        Stdio::In => std::io::stdin().as_fd().try_clone_to_owned(),
        Stdio::Out => std::io::stdout().as_fd().try_clone_to_owned(),
    }
    .ok()?;
    let meta = std::fs::File::from(fd).metadata().ok()?;
    meta.is_file().then(|| file_identity(&meta, Path::new("-")))
}

#[cfg(not(unix))]
fn stdio_identity(_which: Stdio) -> Option<Identity> {
    None
}

/// `path` made absolute: its folder resolved when it exists, `.` and `..`
/// taken out by name otherwise.
fn absolute(path: &Path) -> PathBuf {
    let joined = std::env::current_dir()
        .map(|cwd| cwd.join(path))
        .unwrap_or_else(|_| path.to_path_buf());
    if let (Some(parent), Some(name)) = (joined.parent(), joined.file_name())
        && let Ok(parent) = parent.canonicalize()
    {
        return parent.join(name);
    }
    let mut out = PathBuf::new();
    for c in joined.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problem(r: Result<()>) -> String {
        r.unwrap_err().to_string()
    }

    #[test]
    fn every_way_of_naming_the_input_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let input = d.join("t.parquet");
        std::fs::write(&input, b"data").unwrap();
        std::fs::hard_link(&input, d.join("hard.parquet")).unwrap();
        std::fs::create_dir(d.join("sub")).unwrap();
        #[cfg(unix)]
        std::os::unix::fs::symlink(&input, d.join("soft.parquet")).unwrap();
        let cwd_relative = {
            // `./x` against `x`, relative to the current folder.
            let rel = pathdiff(&input);
            (rel.clone(), PathBuf::from(".").join(rel))
        };
        let cases: Vec<(PathBuf, PathBuf)> = vec![
            (input.clone(), input.clone()),
            (input.clone(), d.join("./t.parquet")),
            (input.clone(), d.join("sub/../t.parquet")),
            (input.clone(), d.join("hard.parquet")),
            #[cfg(unix)]
            (input.clone(), d.join("soft.parquet")),
            #[cfg(unix)]
            (d.join("soft.parquet"), input.clone()),
            cwd_relative,
        ];
        for (i, o) in cases {
            let err = problem(check([&i], [&o]));
            assert!(
                err.contains("would destroy that input"),
                "{i:?} {o:?}: {err}"
            );
            assert_eq!(err.lines().count(), 1);
        }
        assert_eq!(std::fs::read(&input).unwrap(), b"data");
        // Another name in the same folder is fine, and leaves nothing.
        check([&input], [d.join("vmax.parquet")]).unwrap();
        assert!(!d.join("vmax.parquet").exists());
    }

    /// A path relative to the current folder naming `p` (the absolute path
    /// when there is none).
    fn pathdiff(p: &Path) -> PathBuf {
        let cwd = std::env::current_dir().unwrap().canonicalize().unwrap();
        let p = p.canonicalize().unwrap();
        match p.strip_prefix(&cwd) {
            Ok(rel) => rel.to_path_buf(),
            Err(_) => {
                let depth = cwd.components().count() - 1;
                let mut rel = PathBuf::new();
                for _ in 0..depth {
                    rel.push("..");
                }
                rel.join(p.strip_prefix("/").unwrap())
            }
        }
    }

    #[test]
    fn two_outputs_that_are_one_file_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let err = problem(check(
            Vec::<PathBuf>::new(),
            [d.join("a.json"), d.join("./a.json")],
        ));
        assert!(err.contains("is also the output"), "{err}");
    }

    #[test]
    fn outputs_that_cannot_be_created_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let none: [&str; 0] = [];
        assert!(problem(check(none, [d])).contains("is a folder"));
        assert!(problem(check(none, [d.join("no/x.parquet")])).contains("does not exist"));
        std::fs::write(d.join("file"), b"").unwrap();
        assert!(problem(check(none, [d.join("file/x.parquet")])).contains("is not a folder"));
        // Devices are written in place, and stdin/stdout pass.
        check(["-"], ["/dev/null", "-"]).unwrap();
    }
}
