//! Output folders that appear whole or not at all ([`photonet_sim::output`]), marked as
//! photonet's so that a later run may replace them and nothing else.

use photonet_sim::output::{self, StagedDir, MARKER};
use std::path::{Path, PathBuf};

/// A staged output folder holding [`MARKER`]; dropped without a commit (on an error), it is
/// removed and nothing is left behind.
pub struct OutputDir {
    stage: StagedDir,
}

impl OutputDir {
    /// Prepares to write `target` for `command` (named in the marker file), refusing a target
    /// that overlaps one of `inputs` or the working directory, or that holds files photonet
    /// did not write.
    pub fn new(target: &Path, inputs: &[PathBuf], command: &str) -> anyhow::Result<OutputDir> {
        output::check_apart(target, inputs)?;
        let stage = StagedDir::new(target, &[MARKER])?;
        let marker = stage.path().join(MARKER);
        std::fs::write(&marker, format!("written by photonet {command}\n"))
            .map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", marker.display()))?;
        Ok(OutputDir { stage })
    }

    /// Where to write meanwhile.
    pub fn path(&self) -> &Path {
        self.stage.path()
    }

    /// Replaces `target` with what was written.
    pub fn commit(self) -> anyhow::Result<PathBuf> {
        Ok(self.stage.commit()?)
    }
}
