//! `photonet study`: the paper reproduced. The four systems are compressed at the paper's
//! packing fractions, each ρ is analysed by size (Tables I–II) and, on the largest size, cut into
//! 4, 8 and 16 parts (the experiments' route); the tables and figures are rewritten after every
//! batch of realizations, so a run stopped at any time leaves a smaller but whole study, and a
//! rerun resumes it (finished frames are skipped, running ones resume from their checkpoints).

use super::analyze::{self, AnalyzeArgs};
use super::simulate::{self, SimulateArgs, SystemName};
use crate::analysis::Report;
use crate::study::{self, Row};
use anyhow::{bail, Context};
use clap::{Args, ValueEnum};
use photonet_sim::params::{NamedSystem, Params};
use photonet_sim::protocol::{Observer, Run, SimError};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How much to compute.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Profile {
    /// The paper's: v0, 120 realizations of L = 25, 50, 75, 100 (a cluster's work: see --plan).
    Paper,
    /// Hours on a workstation: L = 16, 24, 32, 48, 64, 24 realizations, 10 v0 with relaxation
    /// at every frame, in batches of 8.
    Quick,
}

/// What a profile computes for every system.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// Wall lengths L.
    pub sizes: Vec<usize>,
    /// Realizations per size.
    pub realizations: usize,
    /// Realizations added per batch; results are rewritten after each.
    pub batch: usize,
    /// Wall speed (d_ave/τ_c); `None`: the paper's v0.
    pub vc: Option<f64>,
    /// Relax at every frame before writing it.
    pub relax: bool,
}

impl Profile {
    /// The profile's plan.
    pub fn plan(self) -> Plan {
        match self {
            Profile::Paper => Plan {
                sizes: vec![25, 50, 75, 100],
                realizations: 120,
                batch: 20,
                vc: None,
                relax: false,
            },
            Profile::Quick => Plan {
                sizes: vec![16, 24, 32, 48, 64],
                realizations: 24,
                batch: 8,
                vc: Some(2.5e-4),
                relax: true,
            },
        }
    }

    fn label(self) -> &'static str {
        match self {
            Profile::Paper => "paper",
            Profile::Quick => "quick",
        }
    }
}

/// The paper's packing fractions for each system: Table I (frictional) and Table II
/// (frictionless; the monodisperse one only above its jamming point ρ_J = 0.861).
pub fn paper_rhos(system: SystemName) -> &'static [f64] {
    match system {
        SystemName::Reference | SystemName::MonoFrictional => &[0.82, 0.84, 0.86, 0.88, 0.90],
        SystemName::PolyFrictionless => &[0.84, 0.86, 0.88, 0.90],
        SystemName::MonoFrictionless => &[0.88, 0.885, 0.89, 0.895, 0.90],
    }
}

/// Arguments of `photonet study`.
#[derive(Debug, Args)]
pub struct StudyArgs {
    /// How much to compute.
    #[arg(long, value_enum, default_value_t = Profile::Quick)]
    pub profile: Profile,
    /// Systems to run, in this order (default: all four).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub systems: Vec<SystemName>,
    /// Results: OUT/<system>/rho<ρ>/ (the analyze format), OUT/<system>/subdomains/rho<ρ>/,
    /// OUT/<system>/table.csv (and batches/table-r<realizations>.csv) and figures, OUT/tables.md
    /// (default results/<profile>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Frames and checkpoints: RUNS/<system>/L<L>/r<index>/rho<ρ>/ (default study-runs/<profile>).
    #[arg(long)]
    pub runs: Option<PathBuf>,
    /// Print the cost table (core-hours per system, measured on this machine) and stop.
    #[arg(long)]
    pub plan: bool,
    /// Override the profile's sizes.
    #[arg(long = "L", value_delimiter = ',')]
    pub sizes: Option<Vec<usize>>,
    /// Override the profile's realizations per size.
    #[arg(long)]
    pub realizations: Option<usize>,
    /// Override the profile's batch size.
    #[arg(long)]
    pub batch: Option<usize>,
    /// Override the profile's wall speed (d_ave/τ_c).
    #[arg(long)]
    pub vc: Option<f64>,
    /// Ensemble seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// The subdomain cuts of the experiments' route.
const PARTS: [usize; 3] = [4, 8, 16];

impl StudyArgs {
    fn plan_checked(&self) -> anyhow::Result<Plan> {
        let mut plan = self.profile.plan();
        if let Some(s) = &self.sizes {
            plan.sizes = s.clone();
        }
        if let Some(r) = self.realizations {
            plan.realizations = r;
        }
        if let Some(b) = self.batch {
            plan.batch = b;
        }
        if self.vc.is_some() {
            plan.vc = self.vc;
        }
        plan.sizes.sort_unstable();
        plan.sizes.dedup();
        if plan.sizes.len() < 2 {
            bail!(
                "--L: the study needs at least two sizes for φ, got {:?}",
                plan.sizes
            );
        }
        if plan.realizations < 2 || plan.batch == 0 {
            bail!(
                "--realizations must be at least 2 and --batch at least 1, got {} and {}",
                plan.realizations,
                plan.batch
            );
        }
        Ok(plan)
    }

    fn systems(&self) -> Vec<SystemName> {
        if self.systems.is_empty() {
            SystemName::ALL.to_vec()
        } else {
            self.systems.clone()
        }
    }

    fn out(&self) -> PathBuf {
        self.out
            .clone()
            .unwrap_or_else(|| Path::new("results").join(self.profile.label()))
    }

    fn runs(&self) -> PathBuf {
        self.runs
            .clone()
            .unwrap_or_else(|| Path::new("study-runs").join(self.profile.label()))
    }

    /// The simulation of `system` with `realizations` per size.
    fn simulate_args(
        &self,
        plan: &Plan,
        system: SystemName,
        realizations: usize,
    ) -> anyhow::Result<SimulateArgs> {
        let mut args = SimulateArgs::with_defaults(system)?;
        args.sizes = plan.sizes.clone();
        args.realizations = realizations;
        args.rho = paper_rhos(system).to_vec();
        args.out = self.runs().join(system.label());
        args.seed = self.seed;
        args.vc = plan.vc;
        args.threads = self.threads;
        if plan.relax {
            args.relax = true;
            args.relax_every = 1.0;
        }
        Ok(args)
    }
}

/// An observer that keeps nothing: the cost measurement's run.
struct Discard;

impl Observer for Discard {
    fn frame(&mut self, _: usize, _: photonet_sim::frame::Frame) -> Result<(), SimError> {
        Ok(())
    }
}

/// Disk-steps per core-second on this machine: one short compression of the reference system
/// (L = 16 at 2·10⁻³ d/τ_c to ρ = 0.90, about 7·10⁶ disk-steps).
fn measure_rate() -> anyhow::Result<f64> {
    let mut params = Params::named(NamedSystem::Reference, 16);
    params.vc = 2e-3;
    let disks = params.particle_count() as f64;
    let steps = params.compression_steps();
    let mut run = Run::new(params, &[0.9], 1, 0)?;
    let start = Instant::now();
    run.advance(&mut Discard)?;
    Ok(disks * steps / start.elapsed().as_secs_f64())
}

/// The cost table: per system and size, disks, steps and core-hours of the compression.
fn cost_table(args: &StudyArgs, plan: &Plan, rate: f64) -> anyhow::Result<String> {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "profile {}: L = {:?}, {} realizations each, v_c = {}, {}; {rate:.3e} disk-steps per \
         core-second measured here (compression only: relaxation stops add to it)",
        args.profile.label(),
        plan.sizes,
        plan.realizations,
        plan.vc
            .map_or("v0 = 2.5e-5".to_string(), |v| format!("{v:e}")),
        if plan.relax {
            "relaxed at every frame"
        } else {
            "no relaxation"
        }
    );
    let _ = writeln!(
        t,
        "{:>18} {:>5} {:>7} {:>12} {:>12}",
        "system", "L", "disks", "steps", "core-hours"
    );
    let mut total = 0.0;
    for system in args.systems() {
        let mut hours = 0.0;
        for &l in &plan.sizes {
            let mut p = Params::named(system.named(), l);
            if let Some(v) = plan.vc {
                p.vc = v;
            }
            p.rho_end = 0.9;
            let h = p.particle_count() as f64 * p.compression_steps() * plan.realizations as f64
                / rate
                / 3600.0;
            hours += h;
            let _ = writeln!(
                t,
                "{:>18} {:>5} {:>7} {:>12.3e} {:>12.2}",
                system.label(),
                l,
                p.particle_count(),
                p.compression_steps(),
                h
            );
        }
        let _ = writeln!(
            t,
            "{:>18} {:>5} {:>7} {:>12} {:>12.1}",
            "", "all", "", "", hours
        );
        total += hours;
    }
    let _ = writeln!(
        t,
        "total {total:.1} core-hours; on a cluster: scripts/simulate.sbatch runs one shard of a \
         system per array task (SYSTEM=…, L=…, REALIZATIONS=…), then `photonet study --runs <that \
         root>` analyses what is there"
    );
    Ok(t)
}

/// Analyses the frames of `system` at every ρ into `out/<system>/`; returns its rows.
fn analyse_system(
    system: SystemName,
    runs: &Path,
    out: &Path,
    plan: &Plan,
    realizations: usize,
) -> anyhow::Result<Vec<Row>> {
    let dir = out.join(system.label());
    // The batch's realizations only: a resumed run may find more of them on disk.
    let batch = |l: usize| -> Vec<PathBuf> {
        (0..realizations)
            .map(|k| runs.join(format!("L{l}")).join(format!("r{k:03}")))
            .collect()
    };
    let largest = batch(*plan.sizes.last().expect("two sizes or more"));
    let mut rows = Vec::new();
    for &rho in paper_rhos(system) {
        let name = format!("rho{rho:.3}");
        let by_size = AnalyzeArgs {
            rho: Some(rho),
            frames: plan.sizes.iter().flat_map(|&l| batch(l)).collect(),
            ..AnalyzeArgs::with_defaults(runs.to_path_buf(), dir.join(&name))
        };
        let sizes: Report = analyze::run_quiet(&by_size)
            .with_context(|| format!("{}, ρ = {rho}", system.label()))?
            .0;
        let cut = AnalyzeArgs {
            rho: Some(rho),
            subdomains: PARTS.to_vec(),
            frames: largest.clone(),
            ..AnalyzeArgs::with_defaults(runs.to_path_buf(), dir.join("subdomains").join(&name))
        };
        let parts = analyze::run_quiet(&cut)
            .with_context(|| format!("{}, ρ = {rho}, cut into parts", system.label()))?
            .0;
        let row = Row::new(rho, realizations, &sizes, Some(&parts));
        println!(
            "    ρ = {rho:.3}: φ = {} (bootstrap 95% {}), D_f = {}, f_c = {}, ν = {}; cut into \
             parts φ = {}",
            analyze::fmt(row.phi, 3),
            row.phi_bootstrap_ci95
                .map_or("—".into(), |[a, b]| format!("[{a:.2}, {b:.2}]")),
            analyze::fmt(row.d_f, 3),
            analyze::fmt(row.f_c, 2),
            analyze::fmt(row.nu, 2),
            analyze::fmt(row.parts_phi, 3),
        );
        rows.push(row);
    }
    study::write_csv(&rows, &dir.join("table.csv"))?;
    // Each batch's table is kept: how the intervals narrow as realizations are added.
    study::write_csv(
        &rows,
        &dir.join("batches")
            .join(format!("table-r{realizations:03}.csv")),
    )?;
    crate::plot::draw_study(system.label(), &rows, &dir)?;
    Ok(rows)
}

/// Runs the study.
pub fn run(args: &StudyArgs) -> anyhow::Result<()> {
    let plan = args.plan_checked()?;
    println!("measuring this machine's simulation speed …");
    let rate = measure_rate()?;
    print!("{}", cost_table(args, &plan, rate)?);
    if args.plan {
        return Ok(());
    }
    let (out, runs) = (args.out(), args.runs());
    photonet_sim::output::check_apart(&out, std::slice::from_ref(&runs))?;
    let start = Instant::now();
    let mut tables: Vec<(SystemName, Vec<Row>)> = Vec::new();
    let mut target = 0;
    while target < plan.realizations {
        target = (target + plan.batch).min(plan.realizations);
        for system in args.systems() {
            println!(
                "[{:.0} min] {}: {target} of {} realizations per size",
                start.elapsed().as_secs_f64() / 60.0,
                system.label(),
                plan.realizations
            );
            let sim = args.simulate_args(&plan, system, target)?;
            simulate::run(&sim)?;
            let rows = analyse_system(system, &sim.out, &out, &plan, target)?;
            match tables.iter_mut().find(|(s, _)| *s == system) {
                Some(entry) => entry.1 = rows,
                None => tables.push((system, rows)),
            }
            write_tables(args, &plan, &tables, &out)?;
        }
    }
    println!(
        "done in {:.1} h; the tables are {}",
        start.elapsed().as_secs_f64() / 3600.0,
        out.join("tables.md").display()
    );
    Ok(())
}

/// `out/<system>/table.md` for the systems of this run, and `out/tables.md`: every system's
/// table found under `out` (this run's and earlier runs'), with how it was computed.
fn write_tables(
    args: &StudyArgs,
    plan: &Plan,
    tables: &[(SystemName, Vec<Row>)],
    out: &Path,
) -> anyhow::Result<()> {
    let mut md = format!(
        "# photonet study, profile `{}`\n\nL = {:?}; up to {} realizations per size (each row says \
         how many went in); v_c = {}{}; seed {}. φ intervals: the regression's Student-t interval \
         and the bootstrap over realizations. The experiments' route cuts each realization of the \
         largest size into {PARTS:?} parts. Written by `photonet study`; rerun it to resume.\n\n",
        args.profile.label(),
        plan.sizes,
        plan.realizations,
        plan.vc.map_or("v0 = 2.5e-5 d/τ_c".to_string(), |v| format!("{v:e} d/τ_c")),
        if plan.relax {
            ", relaxed at every frame"
        } else {
            ""
        },
        args.seed
    );
    for (system, rows) in tables {
        let table = study::markdown(system.label(), rows);
        let path = out.join(system.label()).join("table.md");
        photonet_sim::output::write_file(&path, table.as_bytes())?;
    }
    for system in SystemName::ALL {
        let path = out.join(system.label()).join("table.md");
        if let Ok(table) = std::fs::read_to_string(&path) {
            md.push_str(&table);
            md.push('\n');
        }
    }
    photonet_sim::output::write_file(&out.join("tables.md"), md.as_bytes())?;
    Ok(())
}
