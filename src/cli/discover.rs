//! Finding the folders a command works on: those holding a marker file, at or below roots.

use anyhow::{bail, Context};
use std::collections::HashSet;
use std::path::{Path, PathBuf};

/// Every directory at or below the `roots` that holds `marker` (not looking inside such a
/// directory), sorted, each once: a folder reached twice — given twice, below two roots, or
/// through a symbolic link — counts once, a link back up the tree is not followed round, and
/// folders whose names start with a dot are not searched;
/// `what` names them in the error when a root holds none.
pub fn find_marked(roots: &[PathBuf], marker: &str, what: &str) -> anyhow::Result<Vec<PathBuf>> {
    let mut real_found: HashSet<PathBuf> = HashSet::new();
    let mut found = Vec::new();
    for root in roots {
        let below = walk(root, marker)?;
        if below.is_empty() {
            bail!(
                "{}: no {what} found (no directory below it holds {marker})",
                root.display()
            );
        }
        for (path, real) in below {
            if real_found.insert(real) {
                found.push(path);
            }
        }
    }
    found.sort();
    Ok(found)
}

/// The marked folders at or below `root`, each with its real path, each real folder once.
fn walk(root: &Path, marker: &str) -> anyhow::Result<Vec<(PathBuf, PathBuf)>> {
    if !root.exists() {
        bail!("{}: no such file or directory", root.display());
    }
    if !root.is_dir() {
        bail!("{}: not a directory holding {marker}", root.display());
    }
    let mut visited: HashSet<PathBuf> = HashSet::new();
    let mut found = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let real = dir
            .canonicalize()
            .with_context(|| format!("cannot resolve {}", dir.display()))?;
        if !visited.insert(real.clone()) {
            continue;
        }
        if dir.join(marker).is_file() {
            found.push((dir, real));
            continue;
        }
        let entries =
            std::fs::read_dir(&dir).with_context(|| format!("cannot list {}", dir.display()))?;
        for entry in entries {
            let path = entry
                .with_context(|| format!("cannot list {}", dir.display()))?
                .path();
            // Hidden folders are skipped: among them the staging and set-aside folders
            // (`.photonet-*`) that a killed run may leave beside its outputs.
            let hidden = path
                .file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with('.'));
            if path.is_dir() && !hidden {
                stack.push(path);
            }
        }
    }
    Ok(found)
}
