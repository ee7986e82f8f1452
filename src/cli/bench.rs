//! `photonet bench analysis`: the 501-level sweep and the collapse grid, timed, beside the Python
//! peer of `shared/bench/python_ref` on the same input.
//!
//! The peer is set up here (a virtual environment under `--work`, its pinned requirements), makes
//! the input with its own generator, and is run with its naive per-level method (scipy
//! `connected_components` at every level) and its one-pass method. The input's domain is the
//! disks' bounding box and the side tolerance 1.5 mean radii, the peer's rule, so both programs
//! must give identical integer columns and S(F̄); the bench checks that before it prints a ratio.

use crate::analysis::collapse::{self, CollapseCurve, CollapseParams};
use crate::analysis::ensemble::SizeCurves;
use crate::analysis::fit::LinearFit;
use crate::analysis::network::{Network, SideRule, SpanRule, DEFAULT_SIDE_TOL};
use crate::analysis::sweep::{self, LevelStats, Levels};
use crate::bench::python::{self, PythonPeer};
use crate::bench::{lammps, time_min};
use crate::synthetic::{self, ForceModel, Triangular};
use anyhow::Context;
use clap::{Args, Subcommand};
use photonet_sim::render::optics::Optics;
use rayon::prelude::*;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `photonet bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Which benchmark.
    #[command(subcommand)]
    pub which: Which,
}

/// The benchmarks.
#[derive(Debug, Subcommand)]
pub enum Which {
    /// Threshold sweep on 10⁴ and 10⁵ particles and the collapse grid for 4 sizes, with the Python peer.
    Analysis(AnalysisBench),
    /// DEM throughput near ρ = 0.85 on one core, with LAMMPS on the same packing protocol.
    Dem(DemBench),
    /// Rendering a 2000-disk packing at 40 px per diameter (about 4 Mpx): seconds per frame.
    Render(RenderBench),
    /// The image pipeline (detection, refinement, G², contacts) on 1, 4 and 16 Mpx pictures.
    Detect(super::bench_detect::DetectBench),
    /// The image pipeline on real photographs listed in DIR/cases.csv, scored against their
    /// references (disks, contacts, G² and force ranks, time), with a floor not to fall below.
    Photos(super::bench_photos::PhotosBench),
    /// Each photo of DIR/cases.csv with a reference, rotated 12°, halved, vignetted and softened
    /// (blur, noise, JPEG), written with its moved reference and a cases.csv for `bench photos`
    /// (pictures no setting was tuned to).
    Variants(super::bench_variants::VariantsBench),
}

/// Arguments of `photonet bench render`.
#[derive(Debug, Args)]
pub struct RenderBench {
    /// Pixels per diameter.
    #[arg(long, default_value_t = 40.0)]
    pub px_per_d: f64,
    /// Timing repeats; the minimum is reported.
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
}

/// Arguments of `photonet bench dem`.
#[derive(Debug, Args)]
pub struct DemBench {
    /// Wall length L (50 → 1999 disks, 100 → 7995).
    #[arg(long = "L", default_value_t = 50)]
    pub l: usize,
    /// Steps of the timed run, for photonet and the peer alike (default 150000 (50/L)², the
    /// peer's own default: about 10 s for photonet at any L).
    #[arg(long)]
    pub steps: Option<u64>,
    /// The LAMMPS peer (shared/bench/lammps); its run.sh installs LAMMPS when missing.
    #[arg(long, default_value = "../shared/bench/lammps")]
    pub peer: PathBuf,
    /// Skip the peer.
    #[arg(long)]
    pub no_peer: bool,
    /// Verlet-list skin for photonet and the peer, mean diameters (default: photonet's).
    #[arg(long)]
    pub skin: Option<f64>,
    /// Rounds, each timing photonet and then the peer; the best of each is compared.
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
}

/// Arguments of `photonet bench analysis`.
#[derive(Debug, Args)]
pub struct AnalysisBench {
    /// The Python peer (shared/bench/python_ref).
    #[arg(long, default_value = "../shared/bench/python_ref")]
    pub peer: PathBuf,
    /// Skip the peer.
    #[arg(long)]
    pub no_peer: bool,
    /// Timing repeats; the minimum is reported.
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
    /// Working directory for the peer's environment and inputs.
    #[arg(long, default_value = "target/bench")]
    pub work: PathBuf,
}

/// Runs the chosen benchmark.
pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    match &args.which {
        Which::Analysis(a) => analysis(a),
        Which::Dem(d) => dem(d),
        Which::Render(r) => render(r),
        Which::Detect(d) => super::bench_detect::run(d),
        Which::Photos(p) => super::bench_photos::run(p),
        Which::Variants(v) => super::bench_variants::run(v),
    }
}

fn analysis(args: &AnalysisBench) -> anyhow::Result<()> {
    let levels = Levels::default();
    std::fs::create_dir_all(&args.work).with_context(|| args.work.display().to_string())?;
    let python = if args.no_peer {
        None
    } else {
        match PythonPeer::setup(&args.peer, &args.work) {
            Ok(p) => Some(p),
            Err(e) => {
                println!("peer unavailable: {e}");
                None
            }
        }
    };
    println!("threads: {}", rayon::current_num_threads());
    for side in [100usize, 316] {
        let data = args.work.join(format!("tri{side}"));
        let net = match &python {
            Some(py) => py.generate(side, &data)?,
            None => {
                let frame =
                    synthetic::triangular(&Triangular::square(side, ForceModel::Site, 12345));
                Network::from_frame(&frame, SideRule::tolerance(DEFAULT_SIDE_TOL))?
            }
        };
        let n = net.len();
        let (t_sweep, stats) = time_min(args.repeat, || sweep::sweep(&net, &levels, SpanRule::Any));
        let (t_naive, _) = time_min(1, || {
            (0..levels.count)
                .map(|k| {
                    sweep::clusters_at(&net, levels.value(k), SpanRule::Any)
                        .size
                        .len()
                })
                .sum::<usize>()
        });
        println!(
            "sweep, {n} particles, {} contacts, {} levels: one pass {:.2} ms per frame; \
             per-level search (Rust) {:.1} ms, ratio {:.0}x",
            net.contacts(),
            levels.count,
            1e3 * t_sweep,
            1e3 * t_naive,
            t_naive / t_sweep
        );
        if let Some(py) = &python {
            let out_csv = data.join("S_F.csv");
            let (cs, text) = py.sweep(&data, "csgraph", args.repeat, Some(&out_csv))?;
            let (nz, nz_text) = py.sweep(&data, "nz", args.repeat, None)?;
            let differ = python::differing_levels(&stats, &out_csv)?;
            match (cs, nz) {
                (Some(cs), Some(nzt)) => println!(
                    "  peer (Python) on the same input: per-level scipy {:.1} ms ({:.0}x slower), \
                     one-pass {:.1} ms ({:.0}x slower); levels that differ: {differ} of {}",
                    1e3 * cs,
                    cs / t_sweep,
                    1e3 * nzt,
                    nzt / t_sweep,
                    levels.count
                ),
                _ => println!("  peer output not understood:\n{text}{nz_text}"),
            }
        }
    }

    // Collapse grid: 4 sizes of site-percolation curves, 10 realizations each.
    let sides = [24usize, 48, 96, 192];
    let curves: Vec<SizeCurves> = sides
        .iter()
        .map(|&side| {
            let nets: Vec<Network> = (0..10u64)
                .into_par_iter()
                .map(|r| {
                    let frame =
                        synthetic::triangular(&Triangular::square(side, ForceModel::Site, r));
                    Network::from_frame(&frame, SideRule::tolerance(DEFAULT_SIDE_TOL))
                })
                .collect::<Result<_, _>>()?;
            let sweeps: Vec<Vec<LevelStats>> = nets
                .iter()
                .map(|n| sweep::sweep(n, &levels, SpanRule::Any))
                .collect();
            let contacts: Vec<usize> = nets.iter().map(Network::contacts).collect();
            let particles: Vec<usize> = nets.iter().map(Network::len).collect();
            Ok(SizeCurves::new(
                &format!("L{side}"),
                &sweeps,
                &contacts,
                &particles,
                &levels,
            ))
        })
        .collect::<anyhow::Result<_>>()?;
    let input: Vec<CollapseCurve> = curves
        .iter()
        .map(|c| CollapseCurve {
            s: &c.s,
            contacts: c.mean_contacts,
        })
        .collect();
    let params = CollapseParams::default();
    let ln_n: Vec<f64> = curves.iter().map(|c| c.mean_contacts.ln()).collect();
    let ln_s: Vec<f64> = curves.iter().map(|c| c.s_max.ln()).collect();
    let phi = LinearFit::new(&ln_n, &ln_s).context("no φ fit")?.slope;
    let (t_collapse, result) = time_min(args.repeat, || {
        collapse::collapse(&input, &levels, phi, &params)
    });
    let result = result.context("the collapse found no overlap")?;
    println!(
        "collapse grid, 4 sizes, {} x {} points, M = {}: {:.3} s on {} threads (minimum at f_c = {:.2}, nu = {:.2})",
        result.f_c_grid.len(),
        result.nu_grid.len(),
        params.points,
        t_collapse,
        rayon::current_num_threads(),
        result.f_c,
        result.nu
    );
    Ok(())
}

/// The peer's protocol on our code: walls close in at 0.02 d/τ_c to ρ = 0.85, 5000 steps at rest,
/// then the timed run at v_c = 2.5·10⁻⁵ d/τ_c on one thread.
fn dem(args: &DemBench) -> anyhow::Result<()> {
    use photonet_sim::params::{NamedSystem, Params};
    use photonet_sim::system::{Scratch, System};
    let l = args.l;
    let mut params = Params::named(NamedSystem::Reference, l);
    if let Some(skin) = args.skin {
        params.skin = skin;
    }
    params.check()?;
    let steps = args
        .steps
        .unwrap_or((150_000 * 2500 / (l * l)).max(100) as u64);
    let mut system = System::new(params, 12345);
    let mut scratch = Scratch::default();
    let tau = params.tau_c();
    system.wall_speed = 0.02 / tau;
    while system.rho() < 0.85 {
        system.step(&mut scratch);
    }
    system.wall_speed = 0.0;
    for _ in 0..5000 {
        system.step(&mut scratch);
    }
    system.wall_speed = params.vc / tau;
    let n = system.len();
    let repeat = args.repeat.max(1);
    // Rounds interleave photonet and the peer, so that a busy spell of a shared machine slows
    // both; each round times photonet from the same prepared state.
    let mut ours = Vec::with_capacity(repeat);
    let mut peer = Vec::with_capacity(repeat);
    let mut timed = system.clone();
    for round in 1..=repeat {
        if round > 1 {
            timed = system.clone();
        }
        let builds = timed.list.builds;
        let mut scratch = Scratch::default();
        let start = Instant::now();
        for _ in 0..steps {
            timed.step(&mut scratch);
        }
        let seconds = start.elapsed().as_secs_f64();
        let rate = n as f64 * steps as f64 / seconds;
        println!(
            "round {round}: photonet {steps} steps in {seconds:.2} s on one thread, {} list builds: \
             {rate:.0} particle-steps/s",
            timed.list.builds - builds
        );
        ours.push(rate);
        if !args.no_peer {
            match lammps::run(&args.peer, l, steps, params.skin) {
                Ok((rate, report)) => {
                    if round == 1 {
                        for line in report.lines() {
                            println!("  LAMMPS peer: {line}");
                        }
                    }
                    println!("round {round}: LAMMPS {rate:.0} particle-steps/s");
                    peer.push(rate);
                }
                Err(e) => println!("LAMMPS peer: {e}"),
            }
        }
    }
    let m = timed.measure();
    let mut per_disk = vec![0u32; n];
    for c in &m.contacts {
        per_disk[c.i] += 1;
        if c.j < n {
            per_disk[c.j] += 1;
        }
    }
    let z = per_disk.iter().sum::<u32>() as f64 / n as f64;
    println!(
        "photonet DEM, L = {l}: {n} disks at the end of the run: rho {:.4}, Z = {z:.2} contacts \
         per disk (walls included), {:.2} listed pairs per disk",
        timed.rho(),
        timed.list.pairs.len() as f64 / n as f64,
    );
    // Ensemble throughput: one independent copy per core, as `photonet simulate` runs them.
    let cores = rayon::current_num_threads();
    let copies: Vec<System> = (0..cores).map(|_| system.clone()).collect();
    let start = Instant::now();
    copies.into_par_iter().for_each(|mut copy| {
        let mut scratch = Scratch::default();
        for _ in 0..steps {
            copy.step(&mut scratch);
        }
    });
    let ensemble = (cores * n) as f64 * steps as f64 / start.elapsed().as_secs_f64();
    println!("ensemble throughput, {cores} realizations on {cores} cores: {ensemble:.0} particle-steps/s");
    let best = |rates: &[f64]| rates.iter().copied().fold(0.0, f64::max);
    let spread = |rates: &[f64]| {
        let lo = rates.iter().copied().fold(f64::INFINITY, f64::min);
        format!("{:.1}–{:.1} M", lo / 1e6, best(rates) / 1e6)
    };
    let ours_best = best(&ours);
    println!(
        "photonet best of {}: {ours_best:.0} particle-steps/s (rounds {})",
        ours.len(),
        spread(&ours)
    );
    if !peer.is_empty() {
        println!(
            "LAMMPS best of {}: {:.0} particle-steps/s (rounds {})",
            peer.len(),
            best(&peer),
            spread(&peer)
        );
        let rounds: Vec<String> = ours
            .iter()
            .zip(&peer)
            .map(|(a, b)| format!("{:.2}", a / b))
            .collect();
        println!(
            "ratio photonet / LAMMPS: {:.2} (best against best; per round {})",
            ours_best / best(&peer),
            rounds.join(", ")
        );
    }
    let ours = ours_best;
    println!("particle-steps/s: {ours:.0}");
    Ok(())
}

/// A reference packing of L = 50 (1999 disks) compressed quickly to ρ = 0.9, rendered with the
/// default camera (noise, blur, supersampling 2).
fn render(args: &RenderBench) -> anyhow::Result<()> {
    use photonet_sim::params::{NamedSystem, Params};
    use photonet_sim::render::camera::{self, Camera};
    use photonet_sim::system::{Scratch, System};
    let cam = Camera {
        px_per_d: args.px_per_d,
        optics: Optics {
            fringe_value: 1e3,
            ..Camera::DEFAULT.optics
        },
        ..Camera::DEFAULT
    };
    cam.check()?;
    let params = Params::named(NamedSystem::Reference, 50);
    let mut system = System::new(params, 7);
    let mut scratch = Scratch::default();
    system.wall_speed = 0.02 / params.tau_c();
    while system.rho() < 0.9 {
        system.step(&mut scratch);
    }
    let frame = system.to_frame(7, 0);
    photonet_sim::memory::check(
        || format!("rendering at {} px per diameter", cam.px_per_d),
        camera::memory_bytes(&frame.meta.domain, &cam),
    )?;
    let (seconds, image) = time_min(args.repeat, || camera::render(&frame, &cam, 1));
    println!(
        "render: {} disks, {} x {} px ({:.1} Mpx), supersampling {}, on {} threads: {seconds:.3} s per frame",
        frame.particles.len(),
        image.width,
        image.height,
        (image.width * image.height) as f64 / 1e6,
        cam.optics.supersample,
        rayon::current_num_threads()
    );
    Ok(())
}
