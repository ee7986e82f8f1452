//! `photonet analyze FRAMES... [--out DIR] [--subdomains 4,8,16]`.

use super::output::OutputDir;
use super::progress;
use crate::analysis::collapse::CollapseParams;
use crate::analysis::network::{Network, SideRule, SpanRule};
use crate::analysis::sweep::Levels;
use crate::analysis::{self, corners, subdomain, AnalysisOptions, Report, SizeGroup};
use crate::frame::{files, Frame};
use anyhow::{bail, Context};
use clap::Args;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The analysis's defaults, which the flags show.
fn defaults() -> AnalysisOptions {
    AnalysisOptions::default()
}

/// Arguments of `photonet analyze`.
#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    /// Frame directories, or roots searched recursively for them (a frame is a directory with
    /// frame.json). Frames are grouped into sizes by system.L.
    #[arg(required = true, value_name = "FRAMES")]
    pub frames: Vec<PathBuf>,
    /// Output directory (replaced whole when the run succeeds; untouched when it fails).
    #[arg(long, default_value = "analysis")]
    pub out: PathBuf,
    /// Cut each frame's domain into these numbers of equal parts (4 = 2×2, 8 = the most nearly
    /// square grid, 16 = 4×4); each part is a system of its own size. Example: 4,8,16.
    #[arg(long, value_delimiter = ',', value_name = "N,N,...")]
    pub subdomains: Vec<usize>,
    /// With --subdomains: leave the whole domain out of the sizes.
    #[arg(long, requires = "subdomains")]
    pub no_full: bool,
    /// Percolation rule: a cluster must connect left–right (x), bottom–top (y), either (any) or both.
    #[arg(long, value_enum, default_value_t = defaults().span)]
    pub span: SpanRule,
    /// A disk touches a side of the domain when its edge comes within this many mean radii of it
    /// (where the frame has no wall contacts, at subdomain cuts, or with --ignore-walls).
    #[arg(long, default_value_t = defaults().sides.tol, value_name = "RADII")]
    pub side_tol: f64,
    /// Find the sides by --side-tol even where the frame has wall contacts (walls.csv); by
    /// default a particle touches a wall's side when it presses on that wall.
    #[arg(long)]
    pub ignore_walls: bool,
    /// Leave out the disks pressed by two perpendicular walls at once (pinched where two wall
    /// rows cross at a corner), with their contacts, to measure what the corners do.
    #[arg(long)]
    pub drop_corners: bool,
    /// Number of force thresholds F̄ (dimensionless, units of the mean force).
    #[arg(long, default_value_t = defaults().levels.count)]
    pub levels: usize,
    /// Largest force threshold F̄ (units of the mean force).
    #[arg(long, default_value_t = defaults().levels.max)]
    pub f_max: f64,
    /// Collapse window: the thresholds where S ≥ S_max × this fraction.
    #[arg(long, default_value_t = defaults().collapse.window_fraction)]
    pub window_fraction: f64,
    /// Collapse sample points M.
    #[arg(long, default_value_t = defaults().collapse.points)]
    pub points: usize,
    /// Box-counting raster resolution, pixels per mean particle diameter.
    #[arg(long, default_value_t = defaults().boxcount.px_per_diameter)]
    pub boxcount_px_per_d: f64,
    /// Use only the frames whose packing fraction is within 0.001 of this (frame.json `rho`);
    /// without it, frames of one size must all share one ρ.
    #[arg(long)]
    pub rho: Option<f64>,
    /// Do not draw the PNG figures.
    #[arg(long)]
    pub no_plots: bool,
}

impl AnalyzeArgs {
    /// The analysis of the frames below `frames` into `out` with every default.
    pub fn with_defaults(frames: PathBuf, out: PathBuf) -> AnalyzeArgs {
        let d = defaults();
        AnalyzeArgs {
            frames: vec![frames],
            out,
            subdomains: Vec::new(),
            no_full: false,
            span: d.span,
            side_tol: d.sides.tol,
            ignore_walls: !d.sides.walls,
            drop_corners: false,
            levels: d.levels.count,
            f_max: d.levels.max,
            window_fraction: d.collapse.window_fraction,
            points: d.collapse.points,
            boxcount_px_per_d: d.boxcount.px_per_diameter,
            rho: None,
            no_plots: false,
        }
    }

    /// The checked library options.
    fn options(&self) -> anyhow::Result<AnalysisOptions> {
        if self.levels < 2 {
            bail!("--levels must be at least 2, got {}", self.levels);
        }
        if !(self.f_max > 0.0 && self.f_max.is_finite()) {
            bail!("--f-max must be a positive number, got {}", self.f_max);
        }
        if !(self.side_tol >= 0.0 && self.side_tol.is_finite()) {
            bail!("--side-tol must be a number ≥ 0, got {}", self.side_tol);
        }
        if !(self.window_fraction > 0.0 && self.window_fraction < 1.0) {
            bail!(
                "--window-fraction must lie in (0, 1), got {}",
                self.window_fraction
            );
        }
        if self.points < 2 {
            bail!("--points must be at least 2, got {}", self.points);
        }
        if !(self.boxcount_px_per_d >= 1.0 && self.boxcount_px_per_d <= 64.0) {
            bail!(
                "--boxcount-px-per-d must lie in [1, 64], got {}",
                self.boxcount_px_per_d
            );
        }
        if let Some(&n) = self.subdomains.iter().find(|&&n| n < 2) {
            bail!("--subdomains takes part counts ≥ 2, got {n}");
        }
        let mut options = AnalysisOptions {
            levels: Levels {
                max: self.f_max,
                count: self.levels,
            },
            span: self.span,
            sides: SideRule {
                walls: !self.ignore_walls,
                tol: self.side_tol,
            },
            collapse: CollapseParams {
                points: self.points,
                window_fraction: self.window_fraction,
                ..CollapseParams::default()
            },
            ..AnalysisOptions::default()
        };
        options.boxcount.px_per_diameter = self.boxcount_px_per_d;
        Ok(options)
    }
}

/// Every frame directory at or below the `roots`, sorted, each once.
pub fn find_frames(roots: &[PathBuf]) -> anyhow::Result<Vec<PathBuf>> {
    super::discover::find_marked(roots, files::META, "frames")
}

/// Reads all frames, naming the first that fails.
fn read_frames(paths: &[PathBuf]) -> anyhow::Result<Vec<Frame>> {
    let bar = progress::bar(paths.len(), "reading");
    let frames: Vec<anyhow::Result<Frame>> = paths
        .par_iter()
        .enumerate()
        .map(|(k, path)| {
            let frame =
                Frame::read(path).with_context(|| format!("frame {} of {}", k + 1, paths.len()));
            bar.inc(1);
            frame
        })
        .collect();
    bar.finish_and_clear();
    frames.into_iter().collect()
}

/// Frames of one size with packing fractions further apart than 0.005 are an error: they would
/// be averaged as realizations of one system.
fn check_one_rho(frames: &[Frame], paths: &[PathBuf]) -> anyhow::Result<()> {
    let mut range: BTreeMap<String, (f64, usize, f64, usize)> = BTreeMap::new();
    for (k, f) in frames.iter().enumerate() {
        let (Some(rho), key) = (f.meta.rho, format!("{:?}", f.meta.system_size())) else {
            continue;
        };
        let e = range.entry(key).or_insert((rho, k, rho, k));
        if rho < e.0 {
            (e.0, e.1) = (rho, k);
        }
        if rho > e.2 {
            (e.2, e.3) = (rho, k);
        }
    }
    for (lo, a, hi, b) in range.into_values() {
        if hi - lo > 0.005 {
            bail!(
                "frames of one size have different packing fractions ({} has rho {lo:.4}, {} has \
                 {hi:.4}); choose one with --rho",
                paths[a].display(),
                paths[b].display()
            );
        }
    }
    Ok(())
}

/// `system` keys that may differ between realizations of one system: where the compression
/// stopped (a run to ρ = 0.90 passes ρ = 0.86 exactly as a run to 0.86 does).
const RUN_ONLY_KEYS: [&str; 1] = ["rho_end"];

/// Frames grouped into one size (one `system.L`, or all frames with `--subdomains`) must share
/// every system parameter: realizations of different systems must not be averaged.
fn check_one_system(frames: &[Frame], paths: &[PathBuf], by_size: bool) -> anyhow::Result<()> {
    let mut first: BTreeMap<String, usize> = BTreeMap::new();
    for (k, f) in frames.iter().enumerate() {
        let key = if by_size {
            format!("{:?}", f.meta.system_size())
        } else {
            String::new()
        };
        let a = *first.entry(key).or_insert(k);
        let (sa, sb) = (&frames[a].meta.system, &f.meta.system);
        let differing: Vec<String> = sa
            .keys()
            .chain(sb.keys())
            .filter(|key| !RUN_ONLY_KEYS.contains(&key.as_str()))
            .filter(|key| sa.get(*key) != sb.get(*key))
            .map(|key| {
                let show = |v: Option<&serde_json::Value>| {
                    v.map_or("absent".to_string(), |v| v.to_string())
                };
                format!(
                    "{key} = {} against {}",
                    show(sa.get(key)),
                    show(sb.get(key))
                )
            })
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        if !differing.is_empty() {
            bail!(
                "{} and {} are frames of different systems ({}) grouped into one size; analyse \
                 them separately",
                paths[a].display(),
                paths[k].display(),
                differing.join(", ")
            );
        }
    }
    Ok(())
}

/// The size groups: by `system.L`, or by part count with `--subdomains`.
fn groups(
    frames: &[Frame],
    paths: &[PathBuf],
    args: &AnalyzeArgs,
    options: &AnalysisOptions,
) -> anyhow::Result<Vec<SizeGroup>> {
    let sides = options.sides;
    let whole = |k: usize| {
        Network::from_frame(&frames[k], sides)
            .and_then(|net| analysis::check_memory(&net, options).map(|()| net))
            .with_context(|| format!("{}", paths[k].display()))
    };
    if args.subdomains.is_empty() {
        let mut by_size: BTreeMap<String, Vec<Network>> = BTreeMap::new();
        for (k, frame) in frames.iter().enumerate() {
            let label = match frame.meta.system_size() {
                Some(l) => format!("L{l}"),
                None => "all".to_string(),
            };
            by_size.entry(label).or_default().push(whole(k)?);
        }
        return Ok(by_size
            .into_iter()
            .map(|(label, systems)| SizeGroup { label, systems })
            .collect());
    }
    let mut out = Vec::new();
    for &parts in &args.subdomains {
        let mut systems = Vec::new();
        let mut without_force = 0;
        for k in 0..frames.len() {
            let cut = subdomain::split(&frames[k], parts, sides)
                .with_context(|| format!("{}: cut into {parts}", paths[k].display()))?;
            systems.extend(cut.systems);
            without_force += cut.without_force;
        }
        if without_force > 0 {
            println!(
                "cut into {parts}: {without_force} of {} parts carry no force and are left out",
                parts * frames.len()
            );
        }
        if systems.is_empty() {
            bail!("cut into {parts}: no part of any frame carries force");
        }
        out.push(SizeGroup {
            label: format!("1/{parts}"),
            systems,
        });
    }
    if !args.no_full {
        out.push(SizeGroup {
            label: "full".to_string(),
            systems: (0..frames.len())
                .map(whole)
                .collect::<anyhow::Result<_>>()?,
        });
    }
    Ok(out)
}

/// Runs the analysis, writes the report to `args.out` and prints the headline numbers.
pub fn run(args: &AnalyzeArgs) -> anyhow::Result<()> {
    let (report, dir, figures) = run_quiet(args)?;
    print_summary(&report, &dir, &figures);
    Ok(())
}

/// Runs the analysis and writes the report to `args.out`; returns the report, where it went and
/// the figures drawn.
pub fn run_quiet(args: &AnalyzeArgs) -> anyhow::Result<(Report, PathBuf, Vec<String>)> {
    let options = args.options()?;
    let out = OutputDir::new(&args.out, &args.frames, "analyze")?;
    let mut paths = find_frames(&args.frames)?;
    let mut frames = read_frames(&paths)?;
    if let Some(rho) = args.rho {
        let (kept_paths, kept_frames): (Vec<PathBuf>, Vec<Frame>) = paths
            .into_iter()
            .zip(frames)
            .filter(|(_, f)| f.meta.rho.is_some_and(|r| (r - rho).abs() <= 1e-3))
            .unzip();
        if kept_frames.is_empty() {
            bail!("no frame has rho within 0.001 of {rho}");
        }
        (paths, frames) = (kept_paths, kept_frames);
    }
    if args.drop_corners {
        for frame in &mut frames {
            *frame = corners::without(frame, &corners::corner_disks(frame));
        }
    }
    check_one_rho(&frames, &paths)?;
    check_one_system(&frames, &paths, args.subdomains.is_empty())?;
    let groups = groups(&frames, &paths, args, &options)?;
    let systems: usize = groups.iter().map(|g| g.systems.len()).sum();
    let bar = progress::bar(systems, "sweeping");
    let report = analysis::analyze(groups, &options, &|| bar.inc(1))?;
    bar.finish_and_clear();

    let inputs = serde_json::json!({
        "frames": paths.len(),
        "roots": args.frames.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        "subdomains": args.subdomains,
        "full_domain": args.subdomains.is_empty() || !args.no_full,
        "corner_disks_dropped": args.drop_corners,
    });
    crate::report::write(&report, inputs, out.path())
        .with_context(|| format!("cannot write the report in {}", out.path().display()))?;
    let figures = if args.no_plots {
        Vec::new()
    } else {
        crate::plot::draw_all(&report, out.path())?
    };
    let dir = out.commit()?;
    Ok((report, dir, figures))
}

/// `v` with `digits` decimals, or a dash when it is missing or not finite.
pub(super) fn fmt(v: Option<f64>, digits: usize) -> String {
    v.filter(|x| x.is_finite())
        .map_or_else(|| "—".to_string(), |x| format!("{x:.digits$}"))
}

/// The headline numbers and where the outputs went.
pub fn print_summary(report: &Report, dir: &Path, figures: &[String]) {
    println!(
        "{:>10} {:>7} {:>10} {:>9} {:>10} {:>7}",
        "size", "frames", "N", "S_max", "F(S_max)", "f_p"
    );
    for s in &report.sizes {
        let c = &s.curves;
        println!(
            "{:>10} {:>7} {:>10.1} {:>9.2} {:>10.2} {:>7}",
            c.label,
            c.frames,
            c.mean_contacts,
            c.s_max,
            c.f_at_s_max,
            fmt(c.f_p, 3)
        );
    }
    let phi = report.phi;
    let interval = |ci: Option<[f64; 2]>| {
        ci.map_or("—".to_string(), |[lo, hi]| format!("[{lo:.3}, {hi:.3}]"))
    };
    println!(
        "phi = {}  95% CI {} (regression), {} (bootstrap over systems)",
        fmt(phi.map(|p| p.phi), 3),
        interval(phi.and_then(|p| p.ci95)),
        interval(phi.and_then(|p| p.bootstrap_ci95))
    );
    let c = report.collapse.as_ref();
    println!(
        "f_c = {}  nu = {}  err_min = {}",
        fmt(c.map(|c| c.f_c), 2),
        fmt(c.map(|c| c.nu), 2),
        fmt(c.map(|c| c.err_min), 4)
    );
    let f = report.fractal.as_ref();
    println!(
        "D_f = {} ± {} ({} systems)",
        fmt(f.map(|f| f.summary.mean), 3),
        fmt(f.and_then(|f| f.summary.se), 3),
        f.map_or(0, |f| f.summary.n)
    );
    println!(
        "tau = {}  nu from f_p drift = {}  f_p(inf) = {}  Q6 = {}",
        fmt(report.fisher.as_ref().map(|f| f.tau), 2),
        fmt(report.drift.map(|d| d.nu), 2),
        fmt(report.drift.map(|d| d.f_p_inf), 3),
        fmt(report.structure.as_ref().map(|s| s.q6), 3)
    );
    println!("wrote {}/summary.json, curves.csv, ns.csv", dir.display());
    if !figures.is_empty() {
        println!("figures: {}", figures.join(", "));
    }
}
