//! `photonet simulate`: ensembles of the paper's compression, in parallel, resumable, shardable.

use super::progress;
use anyhow::{bail, Context};
use clap::{Args, ValueEnum};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use photonet_sim::frame::{Frame, FrameMeta};
use photonet_sim::memory;
use photonet_sim::params::{NamedSystem, Params};
use photonet_sim::protocol::{realization_seed, Observer, Run, SimError};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The paper's four systems.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SystemName {
    /// r_p = 0.2, μ = 0.5.
    Reference,
    /// r_p = 0, μ = 0.5.
    MonoFrictional,
    /// r_p = 0.2, μ = 0.
    PolyFrictionless,
    /// r_p = 0, μ = 0.
    MonoFrictionless,
}

impl SystemName {
    /// The four, in the paper's order.
    pub(super) const ALL: [SystemName; 4] = [
        SystemName::Reference,
        SystemName::MonoFrictional,
        SystemName::PolyFrictionless,
        SystemName::MonoFrictionless,
    ];

    /// The simulator's name of the system.
    pub(super) fn named(self) -> NamedSystem {
        match self {
            SystemName::Reference => NamedSystem::Reference,
            SystemName::MonoFrictional => NamedSystem::MonoFrictional,
            SystemName::PolyFrictionless => NamedSystem::PolyFrictionless,
            SystemName::MonoFrictionless => NamedSystem::MonoFrictionless,
        }
    }
    /// The name on the command line and in frames.
    pub(super) fn label(self) -> &'static str {
        match self {
            SystemName::Reference => "reference",
            SystemName::MonoFrictional => "mono-frictional",
            SystemName::PolyFrictionless => "poly-frictionless",
            SystemName::MonoFrictionless => "mono-frictionless",
        }
    }
}

/// Arguments of `photonet simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Named system: its r_p and μ (the flags below override any parameter).
    #[arg(long, value_enum, default_value_t = SystemName::Reference)]
    pub system: SystemName,
    /// Wall lengths L, in mean diameters (N_p ≈ 0.8 L²).
    #[arg(long = "L", value_delimiter = ',', default_value = "50")]
    pub sizes: Vec<usize>,
    /// Realizations per size, each from its own seed.
    #[arg(long, default_value_t = 1)]
    pub realizations: usize,
    /// Output root: OUT/L<L>/r<index>/rho<target>/ holds one frame.
    #[arg(long, default_value = "runs")]
    pub out: PathBuf,
    /// Packing fractions at which frames are written.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0.80,0.82,0.84,0.86,0.88,0.885,0.89,0.895,0.90"
    )]
    pub rho: Vec<f64>,
    /// Ensemble seed; realization r of size L uses a seed mixed from it, L and r.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Width of the flat diameter distribution (diameters in [1 − rp/2, 1 + rp/2] d_ave).
    #[arg(long)]
    pub rp: Option<f64>,
    /// Bidisperse mixture, half small and half large disks with this diameter ratio (for
    /// example 1.4); replaces the flat distribution (needs --rp 0 for the reference system).
    #[arg(long)]
    pub size_ratio: Option<f64>,
    /// Friction coefficient.
    #[arg(long)]
    pub mu: Option<f64>,
    /// Normal spring constant, in m g / d_ave.
    #[arg(long)]
    pub kn: Option<f64>,
    /// Normal restitution coefficient of two average disks.
    #[arg(long)]
    pub en: Option<f64>,
    /// Tangential to normal spring constant ratio k_t / k_n.
    #[arg(long)]
    pub kt_ratio: Option<f64>,
    /// Wall speed, in d_ave / τ_c (the paper's v0 = 2.5e-5).
    #[arg(long)]
    pub vc: Option<f64>,
    /// Time step, in τ_c.
    #[arg(long)]
    pub dt: Option<f64>,
    /// Stop every Δρ = --relax-every (and at each frame) until the kinetic energy per disk is
    /// below --relax-ke.
    #[arg(long)]
    pub relax: bool,
    /// With --relax: the packing-fraction interval between stops (1 or more: at the frames only).
    #[arg(long, default_value_t = 0.02, value_name = "DRHO")]
    pub relax_every: f64,
    /// Relaxation ends below this kinetic energy per disk, in m d_ave² / τ_c².
    #[arg(long, default_value_t = 1e-8)]
    pub relax_ke: f64,
    /// Run only the realizations with index ≡ i (mod n), as "i/n": one slice of a SLURM array.
    #[arg(long, value_name = "i/n")]
    pub shard: Option<String>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Minutes of wall time between checkpoints of a running realization.
    #[arg(long, default_value_t = 5.0)]
    pub checkpoint_minutes: f64,
}

impl SimulateArgs {
    /// The arguments of `photonet simulate --system <system>` with every other flag at its
    /// default (the flags' own defaults, parsed).
    pub fn with_defaults(system: SystemName) -> anyhow::Result<SimulateArgs> {
        use clap::{Args as _, FromArgMatches as _};
        let command = SimulateArgs::augment_args(clap::Command::new("simulate"));
        let matches = command.try_get_matches_from(["simulate"])?;
        let mut args = SimulateArgs::from_arg_matches(&matches)?;
        args.system = system;
        Ok(args)
    }

    /// The checked parameters for wall length `l`.
    fn params(&self, l: usize) -> anyhow::Result<Params> {
        let mut p = Params::named(self.system.named(), l);
        let set = |field: &mut f64, value: Option<f64>| {
            if let Some(v) = value {
                *field = v;
            }
        };
        set(&mut p.rp, self.rp);
        set(&mut p.size_ratio, self.size_ratio);
        set(&mut p.mu, self.mu);
        set(&mut p.kn, self.kn);
        set(&mut p.en, self.en);
        set(&mut p.kt_ratio, self.kt_ratio);
        set(&mut p.vc, self.vc);
        set(&mut p.dt, self.dt);
        p.rho_end = self.rho.iter().copied().fold(f64::MIN, f64::max);
        if self.relax {
            if !(self.relax_every > 0.0 && self.relax_every.is_finite()) {
                bail!("--relax-every {}: must be a number > 0", self.relax_every);
            }
            p.relax_every = self.relax_every;
        }
        p.relax_ke = self.relax_ke;
        if !(self.relax_ke > 0.0 && self.relax_ke.is_finite()) {
            bail!("--relax-ke {}: must be a number > 0", self.relax_ke);
        }
        p.check()?;
        if p.vc <= 0.0 {
            bail!("--vc must be > 0");
        }
        let threads = self
            .threads
            .unwrap_or_else(rayon::current_num_threads)
            .min(self.realizations);
        memory::check(
            || {
                format!(
                    "simulating L = {l} ({} disks, {threads} at a time)",
                    p.particle_count()
                )
            },
            threads as f64 * p.memory_bytes(),
        )?;
        Ok(p)
    }

    /// The checked, sorted targets; two that would share a frame folder are refused.
    fn targets(&self) -> anyhow::Result<Vec<f64>> {
        let mut targets = self.rho.clone();
        if let Some(bad) = targets.iter().find(|r| !(**r > 0.0 && **r < 1.0)) {
            bail!("--rho {bad}: a packing fraction lies in (0, 1)");
        }
        targets.sort_by(f64::total_cmp);
        targets.dedup();
        for pair in targets.windows(2) {
            if frame_dir(Path::new(""), pair[0]) == frame_dir(Path::new(""), pair[1]) {
                bail!(
                    "--rho {} and {} would both be written to {}: targets must differ in the \
                     third decimal",
                    pair[0],
                    pair[1],
                    frame_dir(Path::new(""), pair[0]).display()
                );
            }
        }
        Ok(targets)
    }

    fn checkpoint_every(&self) -> anyhow::Result<Duration> {
        let m = self.checkpoint_minutes;
        if !(0.0..=1e6).contains(&m) {
            bail!("--checkpoint-minutes {m}: must be a number of minutes in [0, 1e6]");
        }
        Ok(Duration::from_secs_f64(m * 60.0))
    }

    fn shard(&self) -> anyhow::Result<(usize, usize)> {
        let Some(text) = &self.shard else {
            return Ok((0, 1));
        };
        let parsed = text
            .split_once('/')
            .and_then(|(i, n)| Some((i.parse::<usize>().ok()?, n.parse::<usize>().ok()?)));
        match parsed {
            Some((i, n)) if n > 0 && i < n => Ok((i, n)),
            _ => bail!("--shard takes i/n with 0 ≤ i < n, got `{text}`"),
        }
    }
}

/// Most realizations per size one run takes (the paper uses 120).
const MAX_REALIZATIONS: usize = 100_000;
/// Most worker threads (more than any machine's cores only costs memory).
const MAX_THREADS: usize = 1024;

/// Directory of one frame.
pub fn frame_dir(realization_dir: &Path, rho: f64) -> PathBuf {
    realization_dir.join(format!("rho{rho:.3}"))
}

/// One realization to run.
struct Job {
    l: usize,
    index: usize,
    dir: PathBuf,
}

/// Writes frames and checkpoints of one realization, and keeps its bar.
struct Writer<'a> {
    dir: &'a Path,
    targets: &'a [f64],
    name: &'static str,
    bar: ProgressBar,
    last_checkpoint: Instant,
    every: Duration,
    rho_range: (f64, f64),
    started: Instant,
    steps_at_start: u64,
}

impl Observer for Writer<'_> {
    fn frame(&mut self, index: usize, mut frame: Frame) -> Result<(), SimError> {
        frame.meta.system.insert("name".into(), self.name.into());
        // Named after the target, not the measured ρ (a hair above it).
        let dir = frame_dir(self.dir, self.targets[index]);
        frame
            .write(&dir)
            .map_err(|e| SimError::Output(e.to_string()))
    }

    fn progress(&mut self, run: &Run) {
        let (lo, hi) = self.rho_range;
        let f = ((run.system.rho() - lo) / (hi - lo)).clamp(0.0, 1.0);
        self.bar.set_position((1000.0 * f) as u64);
        let rate = (run.system.steps - self.steps_at_start) as f64
            / self.started.elapsed().as_secs_f64().max(1e-9);
        let state = if run.relaxing.is_some() {
            " relaxing"
        } else {
            ""
        };
        self.bar.set_message(format!(
            "ρ = {:.4}, {:.0} steps/s{state}",
            run.system.rho(),
            rate
        ));
    }

    fn checkpoint(&mut self, run: &Run) -> Result<(), SimError> {
        if self.last_checkpoint.elapsed() < self.every {
            return Ok(());
        }
        self.last_checkpoint = Instant::now();
        write_checkpoint(self.dir, run).map_err(|e| SimError::Output(super::error_text(&e)))
    }
}

const CHECKPOINT: &str = "checkpoint.json";

fn write_checkpoint(dir: &Path, run: &Run) -> anyhow::Result<()> {
    let json = serde_json::to_vec(run).context("cannot serialise the checkpoint")?;
    photonet_sim::output::write_file(&dir.join(CHECKPOINT), &json)?;
    Ok(())
}

/// Whether every frame of a realization exists.
fn finished(dir: &Path, targets: &[f64]) -> bool {
    targets.iter().all(|&t| {
        frame_dir(dir, t)
            .join(photonet_sim::frame::files::META)
            .is_file()
    })
}

/// `system` keys of a frame that are not simulation parameters: the system's name, the disk
/// count (derived from them) and where the compression stopped.
const NOT_PARAMETERS: [&str; 3] = ["name", "N_p", "rho_end"];

/// Refuses a realization folder holding frames of other parameters or another seed: a second
/// run into one `--out` must not mix systems.
fn check_existing(args: &SimulateArgs, job: &Job, targets: &[f64]) -> anyhow::Result<()> {
    let params = args.params(job.l)?;
    let want = match serde_json::to_value(params)? {
        serde_json::Value::Object(map) => map,
        _ => unreachable!("parameters serialise to an object"),
    };
    let seed = realization_seed(args.seed, job.l as u64, job.index as u64);
    for &t in targets {
        let path = frame_dir(&job.dir, t).join(photonet_sim::frame::files::META);
        if !path.is_file() {
            continue;
        }
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("{}: cannot read", path.display()))?;
        let meta: FrameMeta = serde_json::from_str(&text)
            .with_context(|| format!("{}: not a frame's metadata", path.display()))?;
        let mut differing: Vec<String> = want
            .iter()
            .filter(|(k, _)| !NOT_PARAMETERS.contains(&k.as_str()))
            .filter(|(k, v)| meta.system.get(*k) != Some(v))
            .map(|(k, v)| {
                let had = meta
                    .system
                    .get(k)
                    .map_or("absent".to_string(), |h| h.to_string());
                format!("{k} = {had} there, {v} now")
            })
            .collect();
        if meta.seed != Some(seed) {
            differing.push(format!(
                "seed {} there, {seed} now",
                meta.seed.map_or("absent".to_string(), |s| s.to_string())
            ));
        }
        if !differing.is_empty() {
            bail!(
                "{} was simulated with other parameters ({}): choose another --out, or rerun \
                 with the same options to resume",
                path.parent().unwrap_or(&path).display(),
                differing.join(", ")
            );
        }
    }
    Ok(())
}

/// Runs (or resumes) one realization.
fn run_job(
    args: &SimulateArgs,
    job: &Job,
    targets: &[f64],
    bar: ProgressBar,
) -> anyhow::Result<()> {
    let params = args.params(job.l)?;
    let seed = realization_seed(args.seed, job.l as u64, job.index as u64);
    let checkpoint = job.dir.join(CHECKPOINT);
    let mut run = if checkpoint.is_file() {
        let text = std::fs::read_to_string(&checkpoint)
            .with_context(|| checkpoint.display().to_string())?;
        let run: Run = serde_json::from_str(&text).with_context(|| {
            format!("{}: not a checkpoint of this version", checkpoint.display())
        })?;
        if run.system.params != params || run.targets != targets || run.seed != seed {
            bail!(
                "{}: the checkpoint was written with other parameters, targets or seed; \
                 delete it or rerun with the same options",
                checkpoint.display()
            );
        }
        run
    } else {
        Run::new(params, targets, seed, job.index as u64)?
    };
    let mut writer = Writer {
        dir: &job.dir,
        targets,
        name: args.system.label(),
        bar,
        last_checkpoint: Instant::now(),
        every: args.checkpoint_every()?,
        rho_range: (params.rho_start, params.rho_end),
        started: Instant::now(),
        steps_at_start: run.system.steps,
    };
    run.advance(&mut writer)
        .with_context(|| format!("L = {}, realization {} (seed {seed})", job.l, job.index))?;
    if checkpoint.exists() {
        std::fs::remove_file(&checkpoint).with_context(|| checkpoint.display().to_string())?;
    }
    writer.bar.finish_and_clear();
    Ok(())
}

/// Runs the ensemble.
pub fn run(args: &SimulateArgs) -> anyhow::Result<()> {
    let targets = args.targets()?;
    if !(1..=MAX_REALIZATIONS).contains(&args.realizations) {
        bail!(
            "--realizations {}: must be 1 to {MAX_REALIZATIONS}",
            args.realizations
        );
    }
    if let Some(t) = args.threads.filter(|&t| t > MAX_THREADS) {
        bail!("--threads {t}: must be at most {MAX_THREADS}");
    }
    if args.sizes.is_empty() {
        bail!("--L: give at least one wall length");
    }
    for &l in &args.sizes {
        args.params(l)?;
    }
    args.checkpoint_every()?;
    let (shard, shards) = args.shard()?;
    let jobs: Vec<Job> = args
        .sizes
        .iter()
        .flat_map(|&l| (0..args.realizations).map(move |index| (l, index)))
        .enumerate()
        .filter(|(k, _)| k % shards == shard)
        .map(|(_, (l, index))| Job {
            l,
            index,
            dir: args.out.join(format!("L{l}")).join(format!("r{index:03}")),
        })
        .collect();
    for job in &jobs {
        check_existing(args, job, &targets)?;
    }
    let (done, mut todo): (Vec<&Job>, Vec<&Job>) =
        jobs.iter().partition(|j| finished(&j.dir, &targets));
    // Largest first: the long runs start at once instead of trailing at the end.
    todo.sort_by_key(|j| (std::cmp::Reverse(j.l), j.index));
    println!(
        "{} realizations in this shard: {} already finished, {} to run; frames under {}",
        jobs.len(),
        done.len(),
        todo.len(),
        args.out.display()
    );
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()
        .context("cannot start the worker threads")?;
    let bars = MultiProgress::new();
    let overall = bars.add(progress::bar(todo.len(), "realizations"));
    let style = ProgressStyle::with_template("{prefix:>14} [{bar:30}] {msg}")
        .expect("the template is valid")
        .progress_chars("=> ");
    let failures: Vec<String> = pool.install(|| {
        todo.par_iter()
            .filter_map(|job| {
                let bar = bars.insert_before(&overall, ProgressBar::new(1000));
                bar.set_style(style.clone());
                bar.set_prefix(format!("L{} r{:03}", job.l, job.index));
                let result = run_job(args, job, &targets, bar.clone());
                bar.finish_and_clear();
                overall.inc(1);
                result.err().map(|e| {
                    let message = super::error_text(&e);
                    bars.suspend(|| eprintln!("error: {message}"));
                    message
                })
            })
            .collect()
    });
    overall.finish_and_clear();
    if !failures.is_empty() {
        bail!(
            "{} of {} realizations failed (the others finished)",
            failures.len(),
            todo.len()
        );
    }
    println!(
        "all {} realizations finished; frames under {}",
        jobs.len(),
        args.out.display()
    );
    Ok(())
}
