//! Output folders that appear whole or not at all, and never take the place of what photonet
//! did not write or of what it reads.
//!
//! Every command that writes a folder stages it in a temporary folder beside the target
//! ([`StagedDir`]) and swaps it in at the end ([`replace_dir`]): the old folder is moved aside,
//! the new one renamed in, and only then is the old one deleted; when the rename fails the old
//! folder is moved back. A folder that exists is replaced only when it is empty or holds a file
//! that marks it as photonet's ([`MARKER`], or the marker its caller names, such as a frame's
//! `frame.json`), and [`check_apart`] refuses an output that is an input, holds one or lies
//! inside one, or that is the working directory or one of its parents.

use std::path::{Component, Path, PathBuf};

/// The file every output folder of photonet holds; an existing folder with it may be replaced.
pub const MARKER: &str = ".photonet-output";

/// Why an output could not be prepared or put in place. Every variant names the path.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The file system refused an operation.
    #[error("{path}: {message}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What was being done.
        message: &'static str,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The target exists, is not empty and was not written by photonet.
    #[error(
        "{path} exists and was not written by photonet (it holds files but no {marker}): \
         remove it or choose another output"
    )]
    NotOurs {
        /// The target.
        path: PathBuf,
        /// The file that would mark it as photonet's.
        marker: String,
    },
    /// The target exists and is a file, not a folder.
    #[error("{path} is a file, not a folder: choose another output")]
    NotAFolder {
        /// The target.
        path: PathBuf,
    },
    /// The target would replace or mix with something the command reads.
    #[error("output {out} {relation} the input {input}: choose an output outside the inputs")]
    OverlapsInput {
        /// The output.
        out: PathBuf,
        /// `is`, `holds` or `lies inside`.
        relation: &'static str,
        /// The input.
        input: PathBuf,
    },
    /// The target is the working directory or one of its parents.
    #[error(
        "output {out} is the working directory or one of its parents: choose a folder below it"
    )]
    HoldsWorkingDir {
        /// The output.
        out: PathBuf,
    },
}

fn io(path: &Path, message: &'static str) -> impl FnOnce(std::io::Error) -> OutputError {
    let path = path.to_path_buf();
    move |source| OutputError::Io {
        path,
        message,
        source,
    }
}

/// The folder that holds `target` (`.` for a bare name).
fn parent_of(target: &Path) -> PathBuf {
    match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Whether `target` may be replaced: it does not exist, is an empty folder, or holds one of
/// the files named in `marks`.
pub fn check_replaceable(target: &Path, marks: &[&str]) -> Result<(), OutputError> {
    let Ok(meta) = std::fs::symlink_metadata(target) else {
        return Ok(());
    };
    if !meta.is_dir() {
        return Err(OutputError::NotAFolder {
            path: target.to_path_buf(),
        });
    }
    if marks.iter().any(|m| target.join(m).is_file()) {
        return Ok(());
    }
    let mut entries = std::fs::read_dir(target).map_err(io(target, "cannot list"))?;
    if entries.next().is_none() {
        return Ok(());
    }
    Err(OutputError::NotOurs {
        path: target.to_path_buf(),
        marker: marks.join(" or "),
    })
}

/// `path` made absolute and free of `.`, `..` and symbolic links, whether or not it exists:
/// its longest existing ancestor is resolved by the file system, the rest lexically.
pub fn resolve(path: &Path) -> Result<PathBuf, OutputError> {
    let cwd =
        std::env::current_dir().map_err(io(Path::new("."), "cannot read the working directory"))?;
    let mut existing = cwd.join(path);
    // The parts below the longest existing ancestor, last first; `None` is `..`.
    let mut rest: Vec<Option<std::ffi::OsString>> = Vec::new();
    let mut real = loop {
        if let Ok(real) = existing.canonicalize() {
            break real;
        }
        match existing.components().next_back() {
            Some(Component::Normal(name)) => rest.push(Some(name.to_os_string())),
            Some(Component::ParentDir) => rest.push(None),
            Some(Component::CurDir) => {}
            _ => break existing,
        }
        existing.pop();
    };
    for part in rest.into_iter().rev() {
        match part {
            Some(name) => real.push(name),
            None => {
                real.pop();
            }
        }
    }
    Ok(real)
}

/// Refuses an output `out` that is one of `inputs`, holds one or lies inside one, or that is
/// the working directory or one of its parents.
pub fn check_apart(out: &Path, inputs: &[PathBuf]) -> Result<(), OutputError> {
    let target = resolve(out)?;
    let cwd = resolve(Path::new("."))?;
    if cwd.starts_with(&target) {
        return Err(OutputError::HoldsWorkingDir {
            out: out.to_path_buf(),
        });
    }
    for input in inputs {
        let real = resolve(input)?;
        let relation = if real == target {
            "is"
        } else if real.starts_with(&target) {
            "holds"
        } else if target.starts_with(&real) {
            "lies inside"
        } else {
            continue;
        };
        return Err(OutputError::OverlapsInput {
            out: out.to_path_buf(),
            relation,
            input: input.clone(),
        });
    }
    Ok(())
}

/// Puts the folder `staged` in the place of `target`: the old `target` (if any) is renamed
/// aside, `staged` renamed in, then the old one deleted. When `staged` cannot be renamed in,
/// the old folder is renamed back and the error returned, so `target` is never left half
/// written. Both must be on one file system (the stage is made beside the target).
pub fn replace_dir(staged: &Path, target: &Path) -> Result<(), OutputError> {
    let old = if std::fs::symlink_metadata(target).is_ok() {
        let aside = tempfile::Builder::new()
            .prefix(".photonet-old-")
            .tempdir_in(parent_of(target))
            .map_err(io(target, "cannot make room to replace"))?
            .keep();
        // The empty placeholder is replaced by the old folder itself.
        std::fs::remove_dir(&aside).map_err(io(&aside, "cannot make room to replace"))?;
        std::fs::rename(target, &aside).map_err(io(target, "cannot move the old output aside"))?;
        Some(aside)
    } else {
        None
    };
    if let Err(e) = std::fs::rename(staged, target) {
        if let Some(aside) = &old {
            // Best effort: the error of the rename in is the one to report.
            let _ = std::fs::rename(aside, target);
        }
        return Err(OutputError::Io {
            path: target.to_path_buf(),
            message: "cannot move the new output into place",
            source: e,
        });
    }
    if let Some(aside) = old {
        // The new output is in place; a failure here leaves only a hidden `.photonet-old-*`.
        let _ = std::fs::remove_dir_all(&aside);
    }
    Ok(())
}

/// Writes `bytes` to the file `path` whole or not at all: to a temporary file beside it, then
/// renamed onto it (the folder is created when missing).
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let parent = parent_of(path);
    std::fs::create_dir_all(&parent).map_err(io(&parent, "cannot create"))?;
    let mut tmp = tempfile::Builder::new()
        .prefix(".photonet-")
        .tempfile_in(&parent)
        .map_err(io(&parent, "cannot create a temporary file in"))?;
    std::io::Write::write_all(&mut tmp, bytes).map_err(io(path, "cannot write"))?;
    tmp.persist(path)
        .map_err(|e| io(path, "cannot write")(e.error))?;
    Ok(())
}

/// A temporary folder beside `target`, swapped onto it by [`StagedDir::commit`]; dropped
/// without a commit (on an error) it is removed, and nothing is left behind.
pub struct StagedDir {
    tmp: tempfile::TempDir,
    target: PathBuf,
    marks: Vec<String>,
}

impl StagedDir {
    /// Prepares to write `target`, which must be replaceable by `marks`
    /// ([`check_replaceable`]); the parent folder is created when missing.
    pub fn new(target: &Path, marks: &[&str]) -> Result<StagedDir, OutputError> {
        check_replaceable(target, marks)?;
        let parent = parent_of(target);
        std::fs::create_dir_all(&parent).map_err(io(&parent, "cannot create"))?;
        let tmp = tempfile::Builder::new()
            .prefix(".photonet-")
            .tempdir_in(&parent)
            .map_err(io(&parent, "cannot create a temporary folder in"))?;
        Ok(StagedDir {
            tmp,
            target: target.to_path_buf(),
            marks: marks.iter().map(|m| m.to_string()).collect(),
        })
    }

    /// Where to write meanwhile.
    pub fn path(&self) -> &Path {
        self.tmp.path()
    }

    /// Replaces `target` with what was written ([`replace_dir`]), checking again that what is
    /// there now may be replaced.
    pub fn commit(self) -> Result<PathBuf, OutputError> {
        let marks: Vec<&str> = self.marks.iter().map(String::as_str).collect();
        check_replaceable(&self.target, &marks)?;
        let staged = self.tmp.keep();
        replace_dir(&staged, &self.target).inspect_err(|_| {
            let _ = std::fs::remove_dir_all(&staged);
        })?;
        Ok(self.target)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(path: &Path, text: &str) {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    }

    #[test]
    fn a_failed_swap_leaves_the_old_output_whole() {
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("out");
        write(&target.join(MARKER), "");
        write(&target.join("summary.json"), "old");
        // The injected failure: the staged folder vanished before the swap.
        let err = replace_dir(&tmp.path().join("gone"), &target).unwrap_err();
        assert!(
            err.to_string()
                .contains("cannot move the new output into place"),
            "{err}"
        );
        assert_eq!(
            std::fs::read_to_string(target.join("summary.json")).unwrap(),
            "old"
        );
        let names: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().collect();
        assert_eq!(names.len(), 1, "nothing but the old output: {names:?}");
    }

    #[test]
    fn a_swap_replaces_the_old_output_and_leaves_nothing_aside() {
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("out");
        write(&target.join("old.txt"), "old");
        let stage = StagedDir::new(&target, &["old.txt"]).unwrap();
        write(&stage.path().join("new.txt"), "new");
        stage.commit().unwrap();
        assert!(!target.join("old.txt").exists());
        assert_eq!(
            std::fs::read_to_string(target.join("new.txt")).unwrap(),
            "new"
        );
        let names: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().collect();
        assert_eq!(names.len(), 1, "{names:?}");
    }

    #[test]
    fn a_folder_of_someone_else_is_not_replaced() {
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("thesis");
        write(&target.join("chapter1.tex"), "precious");
        let err = StagedDir::new(&target, &[MARKER]).err().unwrap();
        assert!(matches!(err, OutputError::NotOurs { .. }), "{err}");
        write(&tmp.path().join("file"), "x");
        let err = StagedDir::new(&tmp.path().join("file"), &[MARKER])
            .err()
            .unwrap();
        assert!(matches!(err, OutputError::NotAFolder { .. }), "{err}");
        std::fs::create_dir(tmp.path().join("empty")).unwrap();
        assert!(StagedDir::new(&tmp.path().join("empty"), &[MARKER]).is_ok());
    }

    #[test]
    fn outputs_overlapping_an_input_or_the_working_directory_are_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let data = tmp.path().join("data");
        write(&data.join("f1/frame.json"), "{}");
        let inputs = [data.join("f1")];
        let relation = |out: &Path| match check_apart(out, &inputs) {
            Err(OutputError::OverlapsInput { relation, .. }) => relation,
            other => panic!("{other:?}"),
        };
        assert_eq!(relation(&data), "holds");
        assert_eq!(relation(&data.join("f1")), "is");
        assert_eq!(relation(&data.join("f1/../f1/./sub/new")), "lies inside");
        assert!(check_apart(&data.join("f2"), &inputs).is_ok());
        assert!(matches!(
            check_apart(Path::new("."), &[]),
            Err(OutputError::HoldsWorkingDir { .. })
        ));
        assert!(matches!(
            check_apart(Path::new(".."), &[]),
            Err(OutputError::HoldsWorkingDir { .. })
        ));
        assert!(check_apart(Path::new("some/new/folder"), &[]).is_ok());
    }
}
