//! The Python peer (`shared/bench/python_ref`): its generator of triangular-lattice inputs and
//! its cluster sweep (scipy's per-level search and its own one-pass method), in a virtual
//! environment of its own.

use super::{last_line, PeerError};
use crate::analysis::network::{Network, DEFAULT_SIDE_TOL};
use crate::analysis::sweep::LevelStats;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The peer's scripts with the Python that runs them.
pub struct PythonPeer {
    python: PathBuf,
    scripts: PathBuf,
}

/// Runs `command`, returning its standard output, or why it could not run or failed.
fn output(command: &mut Command, program: &str) -> Result<String, PeerError> {
    let out = command.output().map_err(|source| PeerError::Start {
        program: program.to_string(),
        source,
    })?;
    if !out.status.success() {
        return Err(PeerError::Failed {
            program: program.to_string(),
            message: last_line(&out.stderr),
        });
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

impl PythonPeer {
    /// The peer in `scripts`, with numpy and scipy installed (by pip, with the peer's
    /// requirements as constraints) in a virtual environment under `work` on first use.
    pub fn setup(scripts: &Path, work: &Path) -> Result<PythonPeer, PeerError> {
        let venv = work.join("python-venv");
        let python = venv.join("bin/python");
        let ready = python.exists()
            && Command::new(&python)
                .args(["-c", "import numpy, scipy"])
                .status()
                .is_ok_and(|s| s.success());
        if !ready {
            eprintln!("setting up the Python peer in {} ...", venv.display());
            output(
                Command::new("python3").args(["-m", "venv"]).arg(&venv),
                "python3 -m venv",
            )?;
            output(
                Command::new(&python)
                    .args(["-m", "pip", "install", "-q", "numpy", "scipy", "-c"])
                    .arg(scripts.join("requirements.txt")),
                "pip install",
            )?;
        }
        Ok(PythonPeer {
            python,
            scripts: scripts.to_path_buf(),
        })
    }

    /// The peer's generator writes a `side` × `side` triangular lattice into `dir`; it is read
    /// back as a network.
    pub fn generate(&self, side: usize, dir: &Path) -> Result<Network, PeerError> {
        let side = side.to_string();
        output(
            Command::new(&self.python)
                .arg(self.scripts.join("gen_synthetic.py"))
                .args(["--nx", &side, "--ny", &side, "--out"])
                .arg(dir),
            "gen_synthetic.py",
        )?;
        read_input(dir)
    }

    /// The peer's sweep of the input in `dir` by `method` (`csgraph` or `nz`), `repeat` times,
    /// writing its statistics to `out` when given: its minimum time in seconds (`None` when
    /// its report is not understood) and the report.
    pub fn sweep(
        &self,
        dir: &Path,
        method: &str,
        repeat: usize,
        out: Option<&Path>,
    ) -> Result<(Option<f64>, String), PeerError> {
        let mut command = Command::new(&self.python);
        command
            .arg(self.scripts.join("clusters_ref.py"))
            .arg(dir.join("particles.csv"))
            .arg(dir.join("contacts.csv"))
            .args(["--method", method, "--repeat", &repeat.to_string()]);
        if let Some(out) = out {
            command.arg("--out").arg(out);
        }
        let text = output(&mut command, "clusters_ref.py")?;
        Ok((report_time(&text, method), text))
    }
}

/// The minimum time from the peer's report line `[method] 501 thresholds: min 0.223s ...`.
fn report_time(output: &str, method: &str) -> Option<f64> {
    let line = output
        .lines()
        .find(|l| l.starts_with(&format!("[{method:8}]")))?;
    let rest = line.split("min ").nth(1)?;
    rest.split('s').next()?.trim().parse().ok()
}

/// The generator's `particles.csv` (`id,x,y,r,force`) and `contacts.csv` (`i,j`) as a network.
fn read_input(dir: &Path) -> Result<Network, PeerError> {
    let bad = |path: &Path, message: String| PeerError::Output {
        path: path.to_path_buf(),
        message,
    };
    let rows = |path: &Path, columns: usize| -> Result<Vec<Vec<f64>>, PeerError> {
        let mut reader = csv::Reader::from_path(path).map_err(|e| bad(path, e.to_string()))?;
        reader
            .records()
            .map(|row| {
                let row = row.map_err(|e| bad(path, e.to_string()))?;
                (0..columns)
                    .map(|k| {
                        row.get(k)
                            .and_then(|v| v.parse::<f64>().ok())
                            .ok_or_else(|| bad(path, format!("row {row:?}: bad number")))
                    })
                    .collect()
            })
            .collect()
    };
    let particles = rows(&dir.join("particles.csv"), 5)?;
    let contacts = rows(&dir.join("contacts.csv"), 2)?;
    let mut p = crate::frame::Particles::default();
    for (k, row) in particles.iter().enumerate() {
        p.push(k as u64, row[1], row[2], row[3], row[4]);
    }
    let edges: Vec<(usize, usize)> = contacts
        .iter()
        .map(|c| (c[0] as usize, c[1] as usize))
        .collect();
    let domain = p.bounding_box();
    let force = p.force.clone();
    Network::new(p.x, p.y, p.r, &force, &edges, domain, DEFAULT_SIDE_TOL)
        .map_err(|e| bad(dir, e.to_string()))
}

/// Compares our sweep with the peer's statistics file (`S_F.csv`): the number of levels that
/// differ in kept particles, clusters, the largest, spanning clusters or S.
pub fn differing_levels(stats: &[LevelStats], path: &Path) -> Result<usize, PeerError> {
    let bad = |message: String| PeerError::Output {
        path: path.to_path_buf(),
        message,
    };
    let mut reader = csv::Reader::from_path(path).map_err(|e| bad(e.to_string()))?;
    let mut differ = 0;
    for (k, row) in reader.records().enumerate() {
        let row = row.map_err(|e| bad(e.to_string()))?;
        let int = |c: usize| {
            row.get(c)
                .and_then(|v| v.parse::<u32>().ok())
                .unwrap_or(u32::MAX)
        };
        let s: f64 = row.get(6).and_then(|v| v.parse().ok()).unwrap_or(f64::NAN);
        let ours = stats
            .get(k)
            .ok_or_else(|| bad("the peer has more levels".to_string()))?;
        let same = int(1) == ours.kept
            && int(2) == ours.clusters
            && int(3) == ours.largest
            && int(4) == ours.spanning
            && int(5) == ours.spanning_size
            && (s - ours.mean_cluster_size()).abs() <= 1e-9 * s.abs().max(1.0);
        differ += usize::from(!same);
    }
    Ok(differ)
}
