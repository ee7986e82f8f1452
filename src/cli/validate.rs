//! `photonet validate`: the image pipeline against rendered packings with known truth.

use crate::validation::{self as validate, Case, Metrics};
use anyhow::Context;
use clap::Args;
use rayon::prelude::*;
use std::path::PathBuf;
use validate::misses;

/// Arguments of `photonet validate`.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// Resolutions, pixels per mean diameter.
    #[arg(long, value_delimiter = ',', default_value = "20,40,60")]
    pub px_per_d: Vec<f64>,
    /// Size ratios: 1 is monodisperse, above 1 the bidisperse mixture.
    #[arg(long, value_delimiter = ',', default_value = "1,1.4")]
    pub size_ratio: Vec<f64>,
    /// Wall length of the simulated packings, mean diameters.
    #[arg(long = "L", default_value_t = 16)]
    pub l: usize,
    /// Seed of packings and camera noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Fringes at the centre of a disk carrying the packing's mean force as a diametral pair
    /// (the material's fringe value; more fringes saturate G² sooner at low resolution).
    #[arg(long, default_value_t = 0.5)]
    pub fringes: f64,
    /// Packing fraction of the rendered packings (the frictional disks jam at 0.789).
    #[arg(long, default_value_t = validate::RHO)]
    pub rho: f64,
    /// G² margin, pixels (default: `photonet detect`'s, 2.5% of the diameter, at least 1 px).
    #[arg(long)]
    pub margin_px: Option<f64>,
    /// Write each case's measured images, overlay, true and detected frames below this folder
    /// (one folder per case, such as px40_q1.4).
    #[arg(long)]
    pub keep: Option<PathBuf>,
    /// Also write every figure to this JSON file.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs every case and prints the report; fails when a case misses a target.
pub fn run(args: &ValidateArgs) -> anyhow::Result<()> {
    if !(args.fringes > 0.0 && args.fringes.is_finite()) {
        anyhow::bail!("--fringes {}: must be > 0", args.fringes);
    }
    if let Some(m) = args.margin_px {
        if !(m >= 0.0 && m.is_finite()) {
            anyhow::bail!("--margin-px {m}: must be ≥ 0");
        }
    }
    let cases: Vec<Case> = args
        .size_ratio
        .iter()
        .flat_map(|&q| {
            args.px_per_d.iter().map(move |&s| Case {
                px_per_d: s,
                size_ratio: q,
                l: args.l,
                seed: args.seed,
                fringes: args.fringes,
                margin_px: args.margin_px,
                rho: args.rho,
            })
        })
        .collect();
    let mut needed = 0.0;
    for c in &cases {
        needed += validate::check_case(c)
            .with_context(|| format!("case {} px/d, size ratio {}", c.px_per_d, c.size_ratio))?;
    }
    photonet_sim::memory::check(|| format!("{} validation cases", cases.len()), needed)?;
    if cases.is_empty() {
        anyhow::bail!("no cases: give --px-per-d and --size-ratio values");
    }
    let results: Vec<Metrics> = cases
        .par_iter()
        .map(|c| {
            let keep = args
                .keep
                .as_ref()
                .map(|k| k.join(format!("px{}_q{}", c.px_per_d, c.size_ratio)));
            validate::run_case(c, keep.as_deref())
                .with_context(|| format!("case {} px/d, size ratio {}", c.px_per_d, c.size_ratio))
        })
        .collect::<anyhow::Result<_>>()?;
    println!(
        "{:>5} {:>5} {:>6} {:>8} {:>9} {:>8} {:>8} {:>8} {:>8} {:>8} {:>7} {:>7} {:>7} {:>11} {:>11}",
        "px/d",
        "q",
        "disks",
        "recall",
        "precision",
        "centre",
        "radius",
        "Spearman",
        "(G²)",
        "fitted",
        "c.fit",
        "c.rec",
        "c.prec",
        "F_span t/i",
        "S_max t/i"
    );
    let mut failed = 0;
    for m in &results {
        println!(
            "{:>5} {:>5} {:>6} {:>8.4} {:>9.4} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>7.3} {:>7.3} {:>7.3} {:>5.2}/{:<5.2} {:>5.1}/{:<5.1}",
            m.case.px_per_d,
            m.case.size_ratio,
            m.true_disks,
            m.recall,
            m.precision,
            m.centre_rms_px,
            m.radius_rms_px,
            m.spearman,
            m.spearman_g2,
            m.spearman_fitted,
            m.contact_spearman_fitted,
            m.contact_recall,
            m.contact_precision,
            m.f_span[0],
            m.f_span[1],
            m.s_max[0],
            m.s_max[1],
        );
        let miss = misses(m);
        if !miss.is_empty() {
            failed += 1;
            println!("      misses: {}", miss.join(", "));
        }
    }
    if let Some(path) = &args.out {
        let json = serde_json::to_string_pretty(&results)?;
        photonet_sim::output::write_file(path, json.as_bytes())?;
        println!("wrote {}", path.display());
    }
    if failed > 0 {
        anyhow::bail!("{failed} of {} cases miss a target", results.len());
    }
    println!("all {} cases meet every target", results.len());
    Ok(())
}
