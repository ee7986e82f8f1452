//! `photonet validate`: the image pipeline against rendered packings with known truth.

use super::analyze::fmt;
use super::progress;
use crate::validation::ensemble::{self, EnsembleCase, EnsembleMetrics, EnsembleTargets};
use crate::validation::{self as validate, Case, Metrics, Pictures};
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
    /// (the material's fringe value; more fringes saturate G² sooner at low resolution); one
    /// case per value (default 0.5, or 1.5 with --ensemble).
    #[arg(long, value_delimiter = ',')]
    pub fringes: Vec<f64>,
    /// Compare what the analysis sees instead (S_max and f_p per size, φ, D_f), truth against
    /// the image route with fitted forces and with G² alone, on an ensemble of packings of
    /// --sizes × --realizations; targets with the fitted forces at ≥ 40 px/d and ≤ 2 fringes.
    #[arg(long)]
    pub ensemble: bool,
    /// With --ensemble: the wall lengths L of the sizes.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "12,16,24",
        requires = "ensemble"
    )]
    pub sizes: Vec<usize>,
    /// With --ensemble: realizations per size.
    #[arg(long, default_value_t = 4, requires = "ensemble")]
    pub realizations: usize,
    /// How each rendering reaches the pipeline.
    #[arg(long, value_enum, default_value = "two-pictures")]
    pub pictures: Pictures,
    /// Packing fraction of the rendered packings (the frictional disks jam at 0.789).
    #[arg(long, default_value_t = validate::RHO)]
    pub rho: f64,
    /// The bright field shows each disk's face inset from its edge by this, pixels, as real
    /// disks' chamfered or rough sides do: touching disks stand twice this apart.
    #[arg(long, default_value_t = 0.0)]
    pub face_inset_px: f64,
    /// Save the pictures as 8-bit JPEG files of this quality (1–100) and read them back, as
    /// most cameras deliver them (default: lossless, at the camera's bit depth).
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=100))]
    pub jpeg_quality: Option<u8>,
    /// The disks' texture, as real disks' scratches and mottling show it: every level inside a
    /// disk times 1 + a ξ, ξ a Gaussian random field of unit variance correlated over
    /// --texture-px (`photonet look` measures a and its length on a photo); a, this.
    #[arg(long, default_value_t = 0.0)]
    pub texture: f64,
    /// The texture's correlation length ℓ, pixels (default: the renderer's, 2 px).
    #[arg(long, requires = "texture")]
    pub texture_px: Option<f64>,
    /// G² margin, pixels (default: `photonet detect`'s, 2.5% of the diameter, at least 1 px).
    #[arg(long)]
    pub margin_px: Option<f64>,
    /// Write each case's measured images, overlay, true and detected frames below this folder
    /// (one folder per case, such as px40_q1.4_fringes1.5); with --ensemble, each packing's pictures,
    /// optics.json and true, fitted and G² frames (px40_q1.4_fringes1.5/L24/r000/), from which
    /// a rerun of the same case takes every complete packing instead of reading it again.
    #[arg(long)]
    pub keep: Option<PathBuf>,
    /// Also write every figure to this JSON file.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The folder of a case below --keep: px40_q1.4_fringes1.5, with _texture0.1 when textured
/// (_texture0.1_l1.2 at a correlation length of its own).
fn kept_name(case: &Case) -> String {
    let name = format!(
        "px{}_q{}_fringes{}",
        case.px_per_d, case.size_ratio, case.fringes
    );
    match (case.texture, case.texture_px) {
        (t, Some(l)) if t > 0.0 => format!("{name}_texture{t}_l{l}"),
        (t, None) if t > 0.0 => format!("{name}_texture{t}"),
        _ => name,
    }
}

/// Runs every case and prints the report; fails when a case misses a target.
pub fn run(args: &ValidateArgs) -> anyhow::Result<()> {
    let fringes = if args.fringes.is_empty() {
        vec![if args.ensemble { 1.5 } else { 0.5 }]
    } else {
        args.fringes.clone()
    };
    if let Some(f) = fringes.iter().find(|f| !(**f > 0.0 && f.is_finite())) {
        anyhow::bail!("--fringes {f}: must be > 0");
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
            let fringes = &fringes;
            args.px_per_d.iter().flat_map(move |&s| {
                fringes.iter().map(move |&n| Case {
                    px_per_d: s,
                    size_ratio: q,
                    l: args.l,
                    seed: args.seed,
                    fringes: n,
                    margin_px: args.margin_px,
                    rho: args.rho,
                    face_inset_px: args.face_inset_px,
                    jpeg_quality: args.jpeg_quality,
                    texture: args.texture,
                    texture_px: args.texture_px,
                    pictures: args.pictures,
                })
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
    if args.ensemble {
        return run_ensembles(args, &cases);
    }
    let results: Vec<Metrics> = cases
        .par_iter()
        .map(|c| {
            let keep = args.keep.as_ref().map(|k| k.join(kept_name(c)));
            validate::run_case(c, keep.as_deref())
                .with_context(|| format!("case {} px/d, size ratio {}", c.px_per_d, c.size_ratio))
        })
        .collect::<anyhow::Result<_>>()?;
    println!(
        "{:>5} {:>5} {:>7} {:>6} {:>8} {:>9} {:>8} {:>8} {:>8} {:>8} {:>8} {:>7} {:>7} {:>7} {:>11} {:>11}",
        "px/d",
        "q",
        "fringes",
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
            "{:>5} {:>5} {:>7} {:>6} {:>8.4} {:>9.4} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>7.3} {:>7.3} {:>7.3} {:>5.2}/{:<5.2} {:>5.1}/{:<5.1}",
            m.case.px_per_d,
            m.case.size_ratio,
            m.case.fringes,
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
    finish(args, &results, failed)?;
    println!("all {} cases meet every target", results.len());
    Ok(())
}

/// Writes `results` to `--out` when given, and fails when `failed` cases missed a target.
fn finish<T: serde::Serialize>(
    args: &ValidateArgs,
    results: &[T],
    failed: usize,
) -> anyhow::Result<()> {
    if let Some(path) = &args.out {
        let json = serde_json::to_string_pretty(results)?;
        photonet_sim::output::write_file(path, json.as_bytes())?;
        println!("wrote {}", path.display());
    }
    if failed > 0 {
        anyhow::bail!("{failed} of {} cases miss a target", results.len());
    }
    Ok(())
}

/// `--ensemble`: every case's three routes, their agreement with the truth, and the verdict.
fn run_ensembles(args: &ValidateArgs, cases: &[Case]) -> anyhow::Result<()> {
    if args.sizes.len() < 2 || args.sizes.iter().any(|&l| l < 4) {
        anyhow::bail!(
            "--sizes takes two wall lengths or more, each at least 4, got {:?}",
            args.sizes
        );
    }
    if !(1..=1000).contains(&args.realizations) {
        anyhow::bail!("--realizations {}: must be 1 to 1000", args.realizations);
    }
    let packings = cases.len() * args.sizes.len() * args.realizations;
    let bar = progress::bar(packings, "packings");
    let mut results: Vec<EnsembleMetrics> = Vec::new();
    let mut failed = 0;
    for case in cases {
        let ensemble_case = EnsembleCase {
            look: *case,
            sizes: args.sizes.clone(),
            realizations: args.realizations,
            keep: args.keep.as_ref().map(|k| k.join(kept_name(case))),
        };
        let m = ensemble::run_ensemble(&ensemble_case, &|| bar.inc(1)).with_context(|| {
            format!(
                "case {} px/d, size ratio {}, {} fringes",
                case.px_per_d, case.size_ratio, case.fringes
            )
        })?;
        failed += usize::from(bar.suspend(|| print_ensemble(&m)));
        results.push(m);
    }
    bar.finish_and_clear();
    finish(args, &results, failed)?;
    println!("{} cases compared", results.len());
    Ok(())
}

/// One comparison's table of routes and its spanning-threshold shifts.
fn print_comparison(c: &ensemble::Comparison) {
    let list = |v: &[f64], digits: usize| {
        v.iter()
            .map(|x| format!("{x:.digits$}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let list_opt = |v: &[Option<f64>]| v.iter().map(|x| fmt(*x, 2)).collect::<Vec<_>>().join(" ");
    println!(
        "  {:>8} {:>22} {:>22} {:>7} {:>7}   against the truth",
        "route", "S_max per size", "f_p per size", "φ", "D_f"
    );
    for (name, route, agreement) in [
        ("truth", &c.truth, None),
        ("fitted", &c.fitted, Some(&c.fitted_agreement)),
        ("G²", &c.g2, Some(&c.g2_agreement)),
        (
            "fit/true",
            &c.fitted_on_truth,
            Some(&c.fitted_on_truth_agreement),
        ),
    ] {
        let against = agreement.map_or(String::new(), |a| {
            format!(
                "f_p {:.3}, S_max {:.0}%, φ {:.3}, D_f {:.3}",
                a.f_p,
                100.0 * a.s_max,
                a.phi,
                a.d_f
            )
        });
        println!(
            "  {:>8} {:>22} {:>22} {:>7} {:>7}   {against}",
            name,
            list(&route.s_max, 1),
            list_opt(&route.f_p),
            fmt(route.phi, 3),
            fmt(route.d_f, 3),
        );
    }
    let listed = |v: &[f64]| {
        v.iter()
            .map(|d| format!("{d:+.2}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    for s in &c.span_shifts {
        println!(
            "  L = {}: each realization's spanning threshold minus the truth's, fitted {} | G² {}",
            s.size,
            listed(&s.fitted),
            listed(&s.g2)
        );
        println!(
            "          its mean fitted force over the true mean {}",
            s.mean_force_ratio
                .iter()
                .map(|r| format!("{r:.3}"))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
}

/// Prints one ensemble case's comparisons and verdict; true when it misses a target.
fn print_ensemble(m: &EnsembleMetrics) -> bool {
    let mut missed = false;
    let c = &m.case.look;
    println!(
        "px/d {} q {} fringes {} ({:?}): L = {:?} × {} realizations, {} of {} disks found",
        c.px_per_d,
        c.size_ratio,
        c.fringes,
        m.case.look.pictures,
        m.case.sizes,
        m.case.realizations,
        m.found_disks,
        m.true_disks
    );
    for (heading, comparison) in [
        ("every disk", &m.all),
        (
            "the pinched corner disks (on two perpendicular walls) left out",
            &m.corners_left_out,
        ),
    ] {
        println!("  {heading}:");
        print_comparison(comparison);
    }
    println!(
        "  per disk: {:.1}% of the true disks without a fitted force, median |Δf| {:.3} ⟨f⟩",
        100.0 * m.unfitted_fraction,
        m.median_force_error
    );
    if EnsembleTargets::apply(c) {
        let miss = m.all.fitted_agreement.misses();
        if miss.is_empty() {
            println!("  the fitted forces meet every target");
        } else {
            missed = true;
            println!("  misses: {}", miss.join(", "));
        }
    } else {
        println!("  (no targets below 40 px/d or above 2 fringes)");
    }
    missed
}
