//! `photonet demo`: the built-in default run.
//!
//! Generates ensembles of triangular-lattice packings of several sizes ([`crate::synthetic`]),
//! writes them as frames and runs the whole analysis on them. With the default site forces the
//! network is random site percolation, whose exact exponents are printed beside the measured ones.

use super::analyze::{self, AnalyzeArgs};
use super::output::OutputDir;
use super::progress;
use super::simulate::{self, SimulateArgs, SystemName};
use crate::synthetic::{self, ForceModel, Triangular};
use anyhow::{bail, Context};
use clap::Args;
use photonet_sim::protocol::realization_seed;
use rayon::prelude::*;
use std::path::PathBuf;

/// Arguments of `photonet demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Report directory: frames/ (the generated packings) and analysis/ (the report and figures).
    #[arg(long, default_value = "report")]
    pub out: PathBuf,
    /// Simulate the reference system (small boxes, 40× faster compression than the paper's v0)
    /// and analyse its frames at ρ = 0.86, instead of generating lattice packings.
    #[arg(long)]
    pub simulated: bool,
    /// Lattice sides in particles (default 24,48,96,192), or with --simulated wall lengths L
    /// (default 12,16,24,32); one system size each.
    #[arg(long, value_delimiter = ',')]
    pub sizes: Option<Vec<usize>>,
    /// Realizations per size (default 40, or 16 with --simulated).
    #[arg(long)]
    pub realizations: Option<usize>,
    /// How particle forces are drawn: site (independent, a known percolation answer) or contact
    /// (sums of independent contact forces, spatially correlated).
    #[arg(long, value_enum, default_value_t = ForceModel::Site)]
    pub forces: ForceModel,
    /// Seed of the whole ensemble.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// The analysis of the demo's frames.
fn analyze_args(frames: PathBuf, out: PathBuf, rho: Option<f64>) -> AnalyzeArgs {
    AnalyzeArgs {
        rho,
        ..AnalyzeArgs::with_defaults(frames, out)
    }
}

/// Simulates a small reference ensemble and analyses it at ρ = 0.86.
fn simulated(args: &DemoArgs, sizes: Vec<usize>, realizations: usize) -> anyhow::Result<()> {
    let out = OutputDir::new(&args.out, &[], "demo")?;
    let frames_dir = out.path().join("frames");
    let rho = 0.86;
    simulate::run(&SimulateArgs {
        system: SystemName::Reference,
        sizes,
        realizations,
        out: frames_dir.clone(),
        rho: vec![rho],
        seed: args.seed,
        rp: None,
        size_ratio: None,
        mu: None,
        kn: None,
        en: None,
        kt_ratio: None,
        vc: Some(1e-3),
        dt: None,
        relax: false,
        relax_ke: 1e-8,
        shard: None,
        threads: None,
        checkpoint_minutes: 5.0,
    })?;
    let (report, _, figures) = analyze::run_quiet(&analyze_args(
        frames_dir,
        out.path().join("analysis"),
        Some(rho),
    ))?;
    let dir = out.commit()?;
    analyze::print_summary(&report, &dir.join("analysis"), &figures);
    println!(
        "report in {}/analysis, frames in {}/frames",
        dir.display(),
        dir.display()
    );
    Ok(())
}

/// Generates the ensemble and analyses it.
pub fn run(args: &DemoArgs) -> anyhow::Result<()> {
    let default_sizes = if args.simulated {
        vec![12, 16, 24, 32]
    } else {
        vec![24, 48, 96, 192]
    };
    let sizes = args.sizes.clone().unwrap_or(default_sizes);
    let realizations = args
        .realizations
        .unwrap_or(if args.simulated { 16 } else { 40 });
    if sizes.iter().any(|&n| n < 4) || sizes.is_empty() {
        bail!("--sizes takes sides of at least 4, got {sizes:?}");
    }
    if realizations == 0 {
        bail!("--realizations must be at least 1");
    }
    if !args.simulated {
        // Every frame is read back at once by the analysis: about 512 bytes per disk.
        let disks: f64 =
            sizes.iter().map(|&n| (n as f64).powi(2)).sum::<f64>() * realizations as f64;
        photonet_sim::memory::check(
            || format!("{realizations} lattices of sides {sizes:?} ({disks:.3e} disks)"),
            512.0 * disks,
        )?;
    }
    if args.simulated {
        return simulated(args, sizes, realizations);
    }
    let out = OutputDir::new(&args.out, &[], "demo")?;
    let frames_dir = out.path().join("frames");
    let jobs: Vec<(usize, usize)> = sizes
        .iter()
        .flat_map(|&n| (0..realizations).map(move |r| (n, r)))
        .collect();
    let bar = progress::bar(jobs.len(), "generating");
    jobs.par_iter().try_for_each(|&(n, r)| {
        let mut frame = synthetic::triangular(&Triangular::square(
            n,
            args.forces,
            realization_seed(args.seed, n as u64, r as u64),
        ));
        frame.meta.realization = Some(r as u64);
        let dir = frames_dir.join(format!("L{n}")).join(format!("r{r:03}"));
        bar.inc(1);
        frame
            .write(&dir)
            .with_context(|| format!("cannot write {}", dir.display()))
    })?;
    bar.finish_and_clear();
    println!(
        "generated {} triangular-lattice frames ({} forces), sizes {:?}, {} realizations each",
        jobs.len(),
        match args.forces {
            ForceModel::Site => "site",
            ForceModel::Contact => "contact",
        },
        sizes,
        realizations
    );
    let (report, _, figures) =
        analyze::run_quiet(&analyze_args(frames_dir, out.path().join("analysis"), None))?;
    let dir = out.commit()?;
    analyze::print_summary(&report, &dir.join("analysis"), &figures);
    if args.forces == ForceModel::Site {
        println!(
            "for comparison, exact 2D site percolation on the triangular lattice (infinite size): \
             f_c = ln 2 = 0.693, nu = 4/3, D_f = 91/48 = 1.896, tau = 187/91 = 2.055, \
             phi = gamma/(2 nu) = 43/48 = 0.896"
        );
    }
    println!(
        "report in {}/analysis, frames in {}/frames",
        dir.display(),
        dir.display()
    );
    Ok(())
}
