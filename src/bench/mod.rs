//! What the benchmarks (`photonet bench`) need besides our own code: timing, and the peers of
//! `shared/bench` they are measured against — the Python cluster sweep ([`python`]) and the
//! LAMMPS run of the same DEM system ([`lammps`]); and the scoring of the image pipeline on real
//! photographs against their references ([`photos`]), with how far a PeGS reference reproduces
//! from its own photo by its own recipe ([`pegs_recipe`]), and on variants of those photos
//! ([`variants`]).

pub mod lammps;
pub mod pegs_recipe;
pub mod photos;
pub mod python;
pub mod variants;

use std::path::PathBuf;
use std::time::Instant;

/// Why a peer could not be set up, run or understood. Every variant names what failed.
#[derive(Debug, thiserror::Error)]
pub enum PeerError {
    /// A program could not be started.
    #[error("cannot run {program}: {source}")]
    Start {
        /// The program or script.
        program: String,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// A program ran and failed.
    #[error("{program} failed: {message}")]
    Failed {
        /// The program or script.
        program: String,
        /// The last line of its error output.
        message: String,
    },
    /// A peer's output file or report could not be read.
    #[error("{path}: {message}")]
    Output {
        /// The file, or the program whose report it was.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// The last line of a program's error output.
fn last_line(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes)
        .lines()
        .last()
        .unwrap_or("")
        .to_string()
}

/// Minimum wall time of `repeat` runs of `f` (at least one), in seconds, and the last result.
pub fn time_min<T>(repeat: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut run = || {
        let t = Instant::now();
        let v = f();
        (t.elapsed().as_secs_f64(), v)
    };
    let (mut best, mut out) = run();
    for _ in 1..repeat {
        let (seconds, v) = run();
        best = best.min(seconds);
        out = v;
    }
    (best, out)
}
