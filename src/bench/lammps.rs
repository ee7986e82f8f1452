//! The LAMMPS peer (`shared/bench/lammps`): the paper's compression in gran/hooke/history.

use super::{last_line, PeerError};
use std::path::Path;
use std::process::Command;

/// One run of the peer's `run.sh` at wall length `l` with Verlet skin `skin`, timing `steps`
/// steps: its particle-steps per second and its report.
pub fn run(peer: &Path, l: usize, steps: u64, skin: f64) -> Result<(f64, String), PeerError> {
    let script = peer.join("run.sh");
    let program = script.display().to_string();
    let out = Command::new("bash")
        .arg(&script)
        .arg(l.to_string())
        .env("NBENCH", steps.to_string())
        .env("SKIN", skin.to_string())
        .output()
        .map_err(|source| PeerError::Start {
            program: program.clone(),
            source,
        })?;
    if !out.status.success() {
        return Err(PeerError::Failed {
            program,
            message: last_line(&out.stderr),
        });
    }
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    let rate = text
        .lines()
        .rev()
        .find_map(|l| l.strip_prefix("particle-steps/s: "))
        .and_then(|v| v.trim().parse::<f64>().ok())
        .ok_or_else(|| PeerError::Output {
            path: script.clone(),
            message: "printed no particle-steps/s line".to_string(),
        })?;
    Ok((rate, text))
}
