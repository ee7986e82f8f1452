//! `photonet demo` by default: the mission end to end on a built-in default. The simulator
//! compresses a small ensemble of the reference system, the renderer photographs each packing
//! (a realistic look: fringes, noise, blur, uneven light), the image pipeline reads the
//! pictures back with the fitted contact forces, and the analysis runs on the true frames and
//! on the image frames alike — by size, and cut into 4, 8 and 16 parts on the largest size.
//! One report, `index.html`, sets the two routes side by side.

use super::analyze::{self, fmt, AnalyzeArgs};
use super::output::OutputDir;
use super::progress;
use super::simulate::{self, SimulateArgs, SystemName};
use crate::analysis::Report;
use crate::detect::contacts::ContactRule;
use crate::detect::disks::{RadiusRange, Region};
use crate::detect::{DetectSettings, PictureKind};
use crate::frame::Frame;
use crate::pipeline::{self, Settings};
use crate::stress::StressSettings;
use anyhow::Context;
use photonet_sim::render::camera::{self, Camera};
use photonet_sim::render::optics::Optics;
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Pixels per mean diameter of the demo's pictures.
pub const PX_PER_D: f64 = 24.0;
/// Fringes at the centre of a disk carrying the mean force as a diametral pair.
pub const FRINGES: f64 = 1.5;
/// The packing fraction the ensemble is compressed to (and relaxed at).
pub const RHO: f64 = 0.86;
/// The wall speed, d_ave/τ_c: 40 times the paper's v0, with relaxation at the target.
pub const WALL_SPEED: f64 = 1e-3;
/// The subdomain cuts of the experiments' route.
pub const PARTS: [usize; 3] = [4, 8, 16];

/// One analysis route of the report.
struct Route {
    name: &'static str,
    title: &'static str,
    report: Report,
}

/// Runs the mission into `out`: `sizes` wall lengths, `realizations` each, from `seed`.
pub fn run(out: &Path, sizes: &[usize], realizations: usize, seed: u64) -> anyhow::Result<()> {
    let start = Instant::now();
    let stage = OutputDir::new(out, &[], "demo")?;
    let root = stage.path();
    let runs = root.join("runs");
    println!(
        "[1/5] simulating the reference system (r_p = 0.2, μ = 0.5): L = {sizes:?}, {realizations} \
         realizations each, compressed at {WALL_SPEED} d/τ_c to ρ = {RHO} and relaxed there"
    );
    simulate::run(&SimulateArgs {
        relax: true,
        relax_every: 1.0,
        vc: Some(WALL_SPEED),
        rho: vec![RHO],
        sizes: sizes.to_vec(),
        realizations,
        seed,
        out: runs.clone(),
        ..SimulateArgs::with_defaults(SystemName::Reference)?
    })?;
    let elapsed = || format!("{:.0} s", start.elapsed().as_secs_f64());
    println!("      simulated ({})", elapsed());
    let truths = analyze::find_frames(std::slice::from_ref(&runs))?;
    println!(
        "[2/5] photographing {} packings ({PX_PER_D} px per diameter, {FRINGES} fringes at the mean \
         force, noise, blur, uneven light) and reading them back with the fitted contact forces",
        truths.len()
    );
    let images = root.join("image-frames");
    let bar = progress::bar(truths.len(), "pictures");
    let counts: Vec<(usize, usize)> = truths
        .par_iter()
        .map(|dir| {
            let rel = dir.strip_prefix(&runs).unwrap_or(dir);
            let r = photograph(dir, &images.join(rel), &root.join("pictures"), seed);
            bar.inc(1);
            r.with_context(|| dir.display().to_string())
        })
        .collect::<anyhow::Result<_>>()?;
    bar.finish_and_clear();
    let (found, true_disks) = counts.iter().fold((0, 0), |(a, b), (f, t)| (a + f, b + t));
    println!("      {found} of {true_disks} disks found ({})", elapsed());
    let largest = format!("L{}", sizes.iter().max().copied().unwrap_or(0));
    let analyse = |frames: PathBuf, out: &str, parts: bool| -> anyhow::Result<Report> {
        let mut args = AnalyzeArgs::with_defaults(frames, root.join(out));
        if parts {
            args.subdomains = PARTS.to_vec();
        }
        Ok(analyze::run_quiet(&args)?.0)
    };
    println!("[3/5] analysing the true frames by size");
    let truth = analyse(runs.clone(), "truth", false)?;
    println!("[4/5] analysing the image frames by size");
    let imaged = analyse(images.clone(), "images", false)?;
    println!("      analysed ({})", elapsed());
    println!("[5/5] cutting the largest size ({largest}) into {PARTS:?} parts, both routes");
    let truth_parts = analyse(runs.join(&largest), "truth-subdomains", true)?;
    let image_parts = analyse(images.join(&largest), "images-subdomains", true)?;
    let routes = [
        Route {
            name: "truth",
            title: "true forces (simulator)",
            report: truth,
        },
        Route {
            name: "images",
            title: "forces read off the pictures",
            report: imaged,
        },
        Route {
            name: "truth-subdomains",
            title: "true forces, largest size cut into parts",
            report: truth_parts,
        },
        Route {
            name: "images-subdomains",
            title: "pictures, largest size cut into parts",
            report: image_parts,
        },
    ];
    let html = index(&routes, sizes, realizations, seed, found, true_disks);
    std::fs::write(root.join("index.html"), html).context("cannot write index.html")?;
    let dir = stage.commit()?;
    for r in &routes {
        println!(
            "{:>18}: phi = {}, f_c = {}, nu = {}, D_f = {}",
            r.name,
            fmt(r.report.phi.map(|p| p.phi), 3),
            fmt(r.report.collapse.as_ref().map(|c| c.f_c), 3),
            fmt(r.report.collapse.as_ref().map(|c| c.nu), 3),
            fmt(r.report.fractal.as_ref().map(|f| f.summary.mean), 3),
        );
    }
    println!(
        "done in {:.0} s; the report is {}",
        start.elapsed().as_secs_f64(),
        dir.join("index.html").display()
    );
    Ok(())
}

/// Renders the true frame in `truth_dir`, runs the pipeline on the pictures with the camera's
/// optics and writes the image frame to `target` (with the truth's `system`, so that sizes
/// group alike); the first realization's pictures and overlay go to `pictures/L<L>/`. Returns
/// the disks found and the true disks.
fn photograph(
    truth_dir: &Path,
    target: &Path,
    pictures: &Path,
    seed: u64,
) -> anyhow::Result<(usize, usize)> {
    let frame = Frame::read(truth_dir)?;
    let fringe_value = camera::one_fringe_value(&frame).context("a packing without forces")?;
    let cam = Camera {
        px_per_d: PX_PER_D,
        optics: Optics {
            fringe_value: fringe_value / FRINGES,
            ..Camera::DEFAULT.optics
        },
        ..Camera::DEFAULT
    };
    let noise_seed = seed ^ frame.meta.seed.unwrap_or(0);
    let r = camera::render(&frame, &cam, noise_seed);
    let bright = crate::validation::quantize(r.bright, r.width, r.height, cam.bits);
    let polar = crate::validation::quantize(r.polar, r.width, r.height, cam.bits);
    let radii = r.truth.particles.r.iter().copied();
    let (r_lo, r_hi) = radii.fold((f64::INFINITY, 0.0f64), |(a, b), r| (a.min(r), b.max(r)));
    let classes = vec![RadiusRange {
        min: 0.95 * r_lo,
        max: 1.05 * r_hi,
    }];
    let smallest = crate::detect::disks::smallest_diameter(&classes);
    let settings = Settings {
        detect: DetectSettings {
            contacts: ContactRule::defaults(&classes),
            classes,
            region: Region::LargestCluster,
            picture: PictureKind::BrightField,
        },
        stress: StressSettings {
            margin_px: crate::stress::default_margin_px(smallest),
            widen_to_rim_band: true,
            calibration: None,
            optics: Some(cam.pixel_optics()),
            optics_from_picture: None,
        },
    };
    let describe = |_: &_| {
        let mut m = serde_json::Map::new();
        m.insert(
            "rendered_from".into(),
            truth_dir.display().to_string().into(),
        );
        m
    };
    let analysed = pipeline::analyse(&bright, &polar, true, &settings, describe)?;
    let mut image_frame = analysed.frame;
    image_frame.meta.system = frame.meta.system.clone();
    image_frame.meta.seed = frame.meta.seed;
    image_frame.meta.realization = frame.meta.realization;
    image_frame.write(target)?;
    if frame.meta.realization == Some(0) {
        let l = frame.meta.system_size().unwrap_or(0.0);
        let dir = pictures.join(format!("L{l}"));
        std::fs::create_dir_all(&dir)?;
        for (name, image) in [("bright.png", &bright), ("polar.png", &polar)] {
            image.to_luma8().save(dir.join(name))?;
        }
        crate::detect::overlay::draw(
            &bright,
            &analysed.found.detection,
            &analysed.found.contacts,
            &image_frame.meta.domain,
        )
        .save(dir.join("overlay.png"))?;
    }
    Ok((analysed.found.detection.disks.len(), frame.particles.len()))
}

/// The report page: what was run, the two routes' numbers side by side, the figures, and the
/// commands that redo each step on one's own data. Self-contained: no network.
fn index(
    routes: &[Route],
    sizes: &[usize],
    realizations: usize,
    seed: u64,
    found: usize,
    true_disks: usize,
) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>photonet demo</title><style>\
         body{{font-family:sans-serif;max-width:72em;margin:2em auto;padding:0 1em;color:#222}}\
         table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #bbb;padding:.25em .6em;text-align:right}}\
         th{{background:#eee}}img{{max-width:48%;margin:.5%;border:1px solid #ccc}}code,pre{{background:#f4f4f4}}\
         </style></head><body>\n<h1>photonet: the force network of simulated packings, from the truth and from their pictures</h1>\n\
         <p>The reference system of Kovalcinova, Goullet &amp; Kondic (r<sub>p</sub> = 0.2, μ = 0.5): L = {sizes:?}, \
         {realizations} realizations each (seed {seed}), compressed at {WALL_SPEED} d/τ<sub>c</sub> to ρ = {RHO} and \
         relaxed there. Each packing was rendered at {PX_PER_D} px per diameter with {FRINGES} fringes at the mean force, \
         camera noise, blur and uneven light; the image pipeline found {found} of {true_disks} disks and fitted every \
         disk's contact forces to its fringes. The same analysis ran on the true frames and on the image frames.</p>\n"
    );
    h.push_str("<h2>Exponents and thresholds</h2>\n<table><tr><th>route</th><th>φ</th><th>95% CI (regression)</th><th>95% CI (bootstrap)</th><th>f<sub>c</sub></th><th>ν</th><th>err<sub>min</sub></th><th>D<sub>f</sub></th><th>τ</th></tr>\n");
    for r in routes {
        let rep = &r.report;
        let interval = |ci: Option<[f64; 2]>| {
            ci.map_or("—".to_string(), |[a, b]| format!("[{a:.3}, {b:.3}]"))
        };
        let ci = interval(rep.phi.and_then(|p| p.ci95));
        let boot = interval(rep.phi.and_then(|p| p.bootstrap_ci95));
        let c = rep.collapse.as_ref();
        let df = rep.fractal.as_ref().map(|f| {
            format!(
                "{:.3} ± {}",
                f.summary.mean,
                f.summary.se.map_or("—".into(), |s| format!("{s:.3}"))
            )
        });
        let _ = writeln!(
            h,
            "<tr><th><a href=\"{n}/summary.json\">{t}</a></th><td>{}</td><td>{ci}</td><td>{boot}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            fmt(rep.phi.map(|p| p.phi), 3),
            fmt(c.map(|c| c.f_c), 3),
            fmt(c.map(|c| c.nu), 3),
            fmt(c.map(|c| c.err_min), 3),
            df.unwrap_or_else(|| "—".into()),
            fmt(rep.fisher.as_ref().map(|f| f.tau), 3),
            n = r.name,
            t = r.title,
        );
    }
    h.push_str("</table>\n<h2>Per size</h2>\n<table><tr><th>route</th><th>size</th><th>frames</th><th>N</th><th>S<sub>max</sub></th><th>F̄ at S<sub>max</sub></th><th>f<sub>p</sub></th></tr>\n");
    for r in routes {
        for s in &r.report.sizes {
            let c = &s.curves;
            let _ = writeln!(
                h,
                "<tr><th>{}</th><td>{}</td><td>{}</td><td>{:.1}</td><td>{:.2}</td><td>{:.2}</td><td>{}</td></tr>",
                r.name,
                c.label,
                c.frames,
                c.mean_contacts,
                c.s_max,
                c.f_at_s_max,
                fmt(c.f_p, 3)
            );
        }
    }
    h.push_str("</table>\n<h2>Figures</h2>\n");
    for (figure, what) in [
        ("s_curves.png", "S(F̄) and P(F̄)"),
        ("phi_fit.png", "φ: S_max against N"),
        ("collapse.png", "the collapse"),
        ("boxcount.png", "box counting (D_f)"),
    ] {
        let _ = writeln!(
            h,
            "<h3>{what}: truth (left) and pictures (right)</h3>\n<img src=\"truth/{figure}\" alt=\"truth {what}\"><img src=\"images/{figure}\" alt=\"images {what}\">"
        );
    }
    let l = sizes.iter().max().copied().unwrap_or(0);
    let _ = writeln!(
        h,
        "<h3>A picture of L = {l} and what the pipeline found</h3>\n<img src=\"pictures/L{l}/polar.png\" alt=\"polarized picture\"><img src=\"pictures/L{l}/overlay.png\" alt=\"detection overlay\">"
    );
    let _ = write!(
        h,
        "<h2>Redo each step on your own data</h2>\n<pre>\
         photonet simulate --system reference --L {} --realizations {realizations} --vc {WALL_SPEED} --rho {RHO} --relax --relax-every 1 --seed {seed} --out runs\n\
         photonet render runs --px-per-d {PX_PER_D} --out rendered          # fringe value: one fringe at the mean force (see --fringe-value)\n\
         photonet detect rendered/L{l}/r000/rho{RHO:.3}/polar.png --bright bright.png --diameter-px {PX_PER_D} --optics rendered/L{l}/r000/rho{RHO:.3}/optics.json --out detected\n\
         photonet analyze runs --rho {RHO} --out truth\n\
         photonet analyze detected --subdomains 4,8,16 --out images-subdomains\n\
         </pre>\n<p>Folders: <code>runs/</code> (true frames), <code>image-frames/</code> (frames read off the pictures), \
         <code>truth/</code>, <code>images/</code>, <code>truth-subdomains/</code>, <code>images-subdomains/</code> \
         (the analyze format: <code>summary.json</code>, CSV tables, figures), <code>pictures/</code>.</p>\n</body></html>\n",
        sizes
            .iter()
            .map(|s| s.to_string())
            .collect::<Vec<_>>()
            .join(",")
    );
    h
}
