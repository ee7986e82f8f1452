//! `photonet demo`: the built-in default runs.
//!
//! By default the mission end to end ([`super::mission`]): simulate, photograph, read back,
//! analyse both routes. With `--lattice`, ensembles of triangular-lattice packings of several
//! sizes ([`crate::synthetic`]), written as frames and analysed; with the default site forces the
//! network is random site percolation, whose exact exponents are printed beside the measured ones.

use super::analyze::{self, AnalyzeArgs};
use super::output::OutputDir;
use super::progress;
use crate::synthetic::{self, ForceModel, Triangular};
use anyhow::{bail, Context};
use clap::Args;
use photonet_sim::protocol::realization_seed;
use rayon::prelude::*;
use std::path::PathBuf;

/// Arguments of `photonet demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Report directory: index.html with the truth/, images/ and subdomain analyses; with
    /// --lattice frames/ (the generated packings) and analysis/ (the report and figures).
    #[arg(long, default_value = "report")]
    pub out: PathBuf,
    /// Analyse generated triangular-lattice packings instead of the mission (seconds; with
    /// --forces site a known percolation answer).
    #[arg(long)]
    pub lattice: bool,
    /// Wall lengths L of the simulated sizes (default 12,16,24), or with --lattice lattice sides
    /// in particles (default 24,48,96,192); one system size each.
    #[arg(long, value_delimiter = ',')]
    pub sizes: Option<Vec<usize>>,
    /// Realizations per size (default 4, or 40 with --lattice).
    #[arg(long)]
    pub realizations: Option<usize>,
    /// With --lattice: how particle forces are drawn: site (independent, a known percolation
    /// answer) or contact (sums of independent contact forces, spatially correlated).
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

/// Generates the ensemble and analyses it.
pub fn run(args: &DemoArgs) -> anyhow::Result<()> {
    let default_sizes = if args.lattice {
        vec![24, 48, 96, 192]
    } else {
        vec![12, 16, 24]
    };
    let sizes = args.sizes.clone().unwrap_or(default_sizes);
    let realizations = args
        .realizations
        .unwrap_or(if args.lattice { 40 } else { 4 });
    if sizes.iter().any(|&n| n < 4) || sizes.is_empty() {
        bail!("--sizes takes sides of at least 4, got {sizes:?}");
    }
    if realizations == 0 {
        bail!("--realizations must be at least 1");
    }
    if !args.lattice {
        return super::mission::run(&args.out, &sizes, realizations, args.seed);
    }
    // Every frame is read back at once by the analysis: about 512 bytes per disk.
    let disks: f64 = sizes.iter().map(|&n| (n as f64).powi(2)).sum::<f64>() * realizations as f64;
    photonet_sim::memory::check(
        || format!("{realizations} lattices of sides {sizes:?} ({disks:.3e} disks)"),
        512.0 * disks,
    )?;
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
