//! Writing an analysis [`Report`] as files: `summary.json` and the CSV tables behind the figures.
//!
//! `summary.json`'s top-level keys `phi`, `phi_ci95`, `f_c`, `nu`, `err_min`, `D_f`, `D_f_se`, `tau`
//! and `sizes` (objects with `label`, `N`, `frames`, `S_max`, `F_at_S_max`, `f_p`) are fixed: scripts
//! read them. A value that could not be computed (too few sizes, no percolation) is `null`.

use crate::analysis::Report;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// The summary as JSON; `inputs` is stored under `inputs`.
pub fn summary(report: &Report, inputs: Value) -> Value {
    let sizes: Vec<Value> = report
        .sizes
        .iter()
        .map(|s| {
            let c = &s.curves;
            json!({
                "label": c.label,
                "N": c.mean_contacts,
                "particles": c.mean_particles,
                "frames": c.frames,
                "S_max": c.s_max,
                "F_at_S_max": c.f_at_s_max,
                "f_p": c.f_p,
                "pressure": s.pressure.map(|p| p.mean),
                "pressure_se": s.pressure.and_then(|p| p.se),
                "sides_from_walls": s.sides_from_walls,
                "corner_share": s.corner_share.map(|c| c.mean),
            })
        })
        .collect();
    let col = report.collapse.as_ref();
    json!({
        "phi": report.phi.map(|p| p.phi),
        "phi_ci95": report.phi.and_then(|p| p.ci95),
        "phi_se": report.phi.and_then(|p| p.fit.slope_se),
        "phi_bootstrap_ci95": report.phi.and_then(|p| p.bootstrap_ci95),
        "f_c": col.map(|c| c.f_c),
        "nu": col.map(|c| c.nu),
        "err_min": col.map(|c| c.err_min),
        "D_f": report.fractal.as_ref().map(|f| f.summary.mean),
        "D_f_se": report.fractal.as_ref().and_then(|f| f.summary.se),
        "D_f_systems": report.fractal.as_ref().map_or(0, |f| f.summary.n),
        "tau": report.fisher.as_ref().map(|f| f.tau),
        "tau_se": report.fisher.as_ref().and_then(|f| f.tau_se),
        "nu_fp": report.drift.map(|d| d.nu),
        "f_p_inf": report.drift.map(|d| d.f_p_inf),
        "Q6": report.structure.as_ref().map(|s| s.q6),
        "sizes": sizes,
        "options": report.options,
        "inputs": inputs,
    })
}

/// A report file that could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{path}: cannot write: {message}")]
pub struct ReportError {
    /// The file.
    pub path: PathBuf,
    /// Why.
    pub message: String,
}

/// One CSV table of the report, written through the csv crate (quoting, errors with the path).
struct Table {
    path: PathBuf,
    writer: csv::Writer<std::fs::File>,
}

impl Table {
    fn create(dir: &Path, name: &str, header: &[&str]) -> Result<Table, ReportError> {
        let path = dir.join(name);
        let writer = csv::Writer::from_path(&path).map_err(|e| ReportError {
            path: path.clone(),
            message: e.to_string(),
        })?;
        let mut table = Table { path, writer };
        table.row(header.iter().map(|h| h.to_string()))?;
        Ok(table)
    }

    fn row(&mut self, fields: impl IntoIterator<Item = String>) -> Result<(), ReportError> {
        let record: Vec<String> = fields.into_iter().collect();
        self.writer.write_record(&record).map_err(|e| self.error(e))
    }

    fn finish(mut self) -> Result<(), ReportError> {
        self.writer.flush().map_err(|e| self.error(e))
    }

    fn error(&self, e: impl std::fmt::Display) -> ReportError {
        ReportError {
            path: self.path.clone(),
            message: e.to_string(),
        }
    }
}

/// Writes `summary.json` and the CSV tables into `dir`.
pub fn write(report: &Report, inputs: Value, dir: &Path) -> Result<(), ReportError> {
    let summary_path = dir.join("summary.json");
    let failed = |message: String| ReportError {
        path: summary_path.clone(),
        message,
    };
    let text = serde_json::to_string_pretty(&summary(report, inputs))
        .map_err(|e| failed(e.to_string()))?;
    std::fs::write(&summary_path, text + "\n").map_err(|e| failed(e.to_string()))?;
    let levels = report.options.levels;

    let mut out = Table::create(dir, "curves.csv", &["size", "F", "S", "P"])?;
    for s in &report.sizes {
        for k in 0..levels.count {
            let c = &s.curves;
            out.row([
                c.label.clone(),
                levels.value(k).to_string(),
                c.s[k].to_string(),
                c.p[k].to_string(),
            ])?;
        }
    }
    out.finish()?;

    let mut out = Table::create(dir, "ns.csv", &["size", "F", "s", "n_s", "n_s_spanning"])?;
    for s in &report.sizes {
        let Some(k) = s.ns_level else { continue };
        let systems = s.curves.frames as f64;
        let mut all: Vec<u32> = s.ns.keys().chain(s.ns_spanning.keys()).copied().collect();
        all.sort_unstable();
        all.dedup();
        for size in all {
            let per = |h: &std::collections::BTreeMap<u32, u64>| {
                h.get(&size).copied().unwrap_or(0) as f64 / systems
            };
            out.row([
                s.curves.label.clone(),
                levels.value(k).to_string(),
                size.to_string(),
                per(&s.ns).to_string(),
                per(&s.ns_spanning).to_string(),
            ])?;
        }
    }
    out.finish()?;

    if let Some(c) = &report.collapse {
        let mut out = Table::create(dir, "err_min.csv", &["f_c", "err_min", "nu"])?;
        for (f_c, (e, nu)) in c.f_c_grid.iter().zip(&c.profile) {
            out.row([f_c.to_string(), e.to_string(), nu.to_string()])?;
        }
        out.finish()?;
    }
    if let Some(f) = &report.fractal {
        let mut out = Table::create(dir, "boxcount.csv", &["eps", "N"])?;
        for (e, n) in f.example.eps.iter().zip(&f.example.count) {
            out.row([e.to_string(), n.to_string()])?;
        }
        out.finish()?;
    }
    if let Some(st) = &report.structure {
        let mut out = Table::create(dir, "structure.csv", &["r", "g", "g_f"])?;
        for k in 0..st.r.len() {
            out.row([
                st.r[k].to_string(),
                st.g[k].to_string(),
                st.g_f[k].to_string(),
            ])?;
        }
        out.finish()?;
    }
    Ok(())
}
