//! The paper's tables from analysis reports: one row per packing fraction of one system, with the
//! multi-size route (Tables I–II: f_c, ν, D_f, φ, err) and the experiments' route (the largest
//! size cut into parts) side by side.

use crate::analysis::Report;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// One packing fraction of one system.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// Packing fraction ρ.
    pub rho: f64,
    /// Realizations per size.
    pub realizations: usize,
    /// f_c from the collapse (units of the mean force).
    pub f_c: Option<f64>,
    /// ν from the collapse.
    pub nu: Option<f64>,
    /// The collapse's err at its minimum.
    pub err: Option<f64>,
    /// φ, the slope of ln S_max against ln N over sizes.
    pub phi: Option<f64>,
    /// Its 95% regression interval.
    pub phi_ci95: Option<[f64; 2]>,
    /// Its 95% bootstrap interval over realizations.
    pub phi_bootstrap_ci95: Option<[f64; 2]>,
    /// D_f of the largest size, mean over realizations.
    pub d_f: Option<f64>,
    /// Its standard error.
    pub d_f_se: Option<f64>,
    /// f_p of the largest size.
    pub f_p: Option<f64>,
    /// S_max of the largest size.
    pub s_max: Option<f64>,
    /// Wall pressure of the largest size (force per length, m g / d_ave).
    pub pressure: Option<f64>,
    /// Its standard error.
    pub pressure_se: Option<f64>,
    /// φ of the experiments' route: the largest size cut into parts.
    pub parts_phi: Option<f64>,
    /// Its 95% bootstrap interval.
    pub parts_phi_bootstrap_ci95: Option<[f64; 2]>,
    /// f_c of that route.
    pub parts_f_c: Option<f64>,
    /// ν of that route.
    pub parts_nu: Option<f64>,
}

impl Row {
    /// The row of `sizes` (the analysis by size) and `parts` (the largest size cut into parts).
    pub fn new(rho: f64, realizations: usize, sizes: &Report, parts: Option<&Report>) -> Row {
        let largest = sizes.sizes.last();
        let collapse = sizes.collapse.as_ref();
        let fractal = sizes.fractal.as_ref();
        Row {
            rho,
            realizations,
            f_c: collapse.map(|c| c.f_c),
            nu: collapse.map(|c| c.nu),
            err: collapse.map(|c| c.err_min),
            phi: sizes.phi.map(|p| p.phi),
            phi_ci95: sizes.phi.and_then(|p| p.ci95),
            phi_bootstrap_ci95: sizes.phi.and_then(|p| p.bootstrap_ci95),
            d_f: fractal.map(|f| f.summary.mean),
            d_f_se: fractal.and_then(|f| f.summary.se),
            f_p: largest.and_then(|s| s.curves.f_p),
            s_max: largest.map(|s| s.curves.s_max),
            pressure: largest.and_then(|s| s.pressure.map(|p| p.mean)),
            pressure_se: largest.and_then(|s| s.pressure.and_then(|p| p.se)),
            parts_phi: parts.and_then(|r| r.phi.map(|p| p.phi)),
            parts_phi_bootstrap_ci95: parts.and_then(|r| r.phi.and_then(|p| p.bootstrap_ci95)),
            parts_f_c: parts.and_then(|r| r.collapse.as_ref().map(|c| c.f_c)),
            parts_nu: parts.and_then(|r| r.collapse.as_ref().map(|c| c.nu)),
        }
    }
}

/// `v` with `digits` decimals, or `—`.
fn num(v: Option<f64>, digits: usize) -> String {
    v.filter(|x| x.is_finite())
        .map_or_else(|| "—".to_string(), |x| format!("{x:.digits$}"))
}

/// `[lo, hi]` with `digits` decimals, or `—`.
fn interval(v: Option<[f64; 2]>, digits: usize) -> String {
    v.map_or_else(
        || "—".to_string(),
        |[lo, hi]| format!("[{lo:.digits$}, {hi:.digits$}]"),
    )
}

/// One system's rows as a Markdown table, the paper's Table I–II layout turned on its side
/// (a row per ρ), with the intervals and the experiments' route.
pub fn markdown(system: &str, rows: &[Row]) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "### {system}\n\n| ρ | realizations | f_c | ν | D_f | φ | φ 95% (regression) | φ 95% (bootstrap) \
         | err | f_p (largest) | S_max (largest) | P (largest) | φ cut into parts | f_c, ν cut into parts |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in rows {
        let _ = writeln!(
            t,
            "| {:.3} | {} | {} | {} | {} ± {} | {} | {} | {} | {} | {} | {} | {} | {} {} | {}, {} |",
            r.rho,
            r.realizations,
            num(r.f_c, 2),
            num(r.nu, 2),
            num(r.d_f, 3),
            num(r.d_f_se, 3),
            num(r.phi, 2),
            interval(r.phi_ci95, 2),
            interval(r.phi_bootstrap_ci95, 2),
            num(r.err, 3),
            num(r.f_p, 3),
            num(r.s_max, 1),
            num(r.pressure, 3),
            num(r.parts_phi, 2),
            interval(r.parts_phi_bootstrap_ci95, 2),
            num(r.parts_f_c, 2),
            num(r.parts_nu, 2),
        );
    }
    t
}

/// Writes `rows` as CSV to `path` (atomically).
pub fn write_csv(rows: &[Row], path: &Path) -> Result<(), crate::report::ReportError> {
    let fail = |message: String| crate::report::ReportError {
        path: path.to_path_buf(),
        message,
    };
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "rho",
        "realizations",
        "f_c",
        "nu",
        "err",
        "phi",
        "phi_lo",
        "phi_hi",
        "phi_boot_lo",
        "phi_boot_hi",
        "D_f",
        "D_f_se",
        "f_p",
        "S_max",
        "pressure",
        "pressure_se",
        "parts_phi",
        "parts_phi_boot_lo",
        "parts_phi_boot_hi",
        "parts_f_c",
        "parts_nu",
    ])
    .map_err(|e| fail(e.to_string()))?;
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
    for r in rows {
        let lo_hi = |v: Option<[f64; 2]>| [opt(v.map(|c| c[0])), opt(v.map(|c| c[1]))];
        let [phi_lo, phi_hi] = lo_hi(r.phi_ci95);
        let [boot_lo, boot_hi] = lo_hi(r.phi_bootstrap_ci95);
        let [parts_lo, parts_hi] = lo_hi(r.parts_phi_bootstrap_ci95);
        w.write_record([
            r.rho.to_string(),
            r.realizations.to_string(),
            opt(r.f_c),
            opt(r.nu),
            opt(r.err),
            opt(r.phi),
            phi_lo,
            phi_hi,
            boot_lo,
            boot_hi,
            opt(r.d_f),
            opt(r.d_f_se),
            opt(r.f_p),
            opt(r.s_max),
            opt(r.pressure),
            opt(r.pressure_se),
            opt(r.parts_phi),
            parts_lo,
            parts_hi,
            opt(r.parts_f_c),
            opt(r.parts_nu),
        ])
        .map_err(|e| fail(e.to_string()))?;
    }
    let bytes = w.into_inner().map_err(|e| fail(e.to_string()))?;
    photonet_sim::output::write_file(path, &bytes).map_err(|e| fail(e.to_string()))
}
