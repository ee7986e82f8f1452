//! `photonet detect IMAGES... --out DIR`: a frame per picture (disks, G², contacts, overlay).

use super::output::OutputDir;
use super::progress;
use crate::detect::contacts::{self, ContactRule};
use crate::detect::disks::{RadiusRange, Region};
use crate::detect::parallax::Parallax;
use crate::detect::track::{self, TrackSettings};
use crate::detect::{overlay, sizes, DetectSettings, Found, PictureKind};
use crate::frame::{Column, Domain};
use crate::picture::{self, Channel};
use crate::pipeline::{self, Settings};
use crate::stress::calibration::{Calibration, MeasureSettings};
use crate::stress::inversion::Optics;
use crate::stress::StressSettings;
use anyhow::{bail, Context};
use clap::Args;
use indicatif::ProgressBar;
use photonet_sim::output;
use photonet_sim::render::optics::Polariscope;
use rayon::prelude::*;
use serde_json::json;
use std::path::{Path, PathBuf};

/// Arguments of `photonet detect`.
#[derive(Debug, Args)]
pub struct DetectArgs {
    /// Pictures (PNG, JPEG, TIFF), folders of pictures, or quoted glob patterns such as
    /// 'images/*.png'.
    #[arg(required = true, value_name = "IMAGES")]
    pub images: Vec<String>,
    /// Output root: DIR/<image stem>/ holds frame.json, particles.csv, contacts.csv, walls.csv,
    /// rejected.csv (circles left out, and why) and overlay.png (pictures from several folders
    /// keep their folders below DIR).
    #[arg(long, default_value = "detected")]
    pub out: PathBuf,
    /// Radius range of a size class, pixels, as MIN:MAX; repeat for a bidisperse packing.
    /// Without it (and without --diameter-px) the sizes are estimated from each picture: a scan
    /// of radius bins finds the size whose disks cover the most of the packing, one detection
    /// around it gives the radii, and they are split into one or two classes (reported, and
    /// written to frame.json).
    #[arg(long, value_name = "MIN:MAX")]
    pub radius: Vec<String>,
    /// Disk diameter in pixels, instead of --radius (repeatable); see --diameter-tol.
    #[arg(long)]
    pub diameter_px: Vec<f64>,
    /// Relative tolerance of --diameter-px.
    #[arg(long, default_value_t = 0.1)]
    pub diameter_tol: f64,
    /// Channel of the detection image.
    #[arg(long, value_enum, default_value_t = Channel::Gray)]
    pub channel: Channel,
    /// Channel of the stress (polarized) image (default: --channel).
    #[arg(long, value_enum)]
    pub stress_channel: Option<Channel>,
    /// Bright-field picture of the same packing to detect the disks on, as a pattern: {stem}
    /// is the polarized picture's name without extension, {ext} its extension, and a relative
    /// pattern is taken from the polarized picture's folder (for example '{stem}_bright.png').
    /// Without it, or when the file is missing, the disks are found on the polarized picture.
    #[arg(long, value_name = "PATTERN")]
    pub bright: Option<String>,
    /// What the detection picture shows: bright-field (disks bright, gaps dark), light-field
    /// (bright background, darker disks), polarized (dark background, disks glowing or
    /// fringed), or auto (each model tried, the one finding the most disks kept and recorded in
    /// frame.json; bright-field when a --bright partner is used).
    #[arg(long, value_enum, default_value_t = PictureKind::Auto)]
    pub picture: PictureKind,
    /// Only disks with centres inside this rectangle, pixels, as x0,y0,x1,y1 (it becomes the
    /// frame's domain).
    #[arg(long, value_delimiter = ',', value_name = "X0,Y0,X1,Y1")]
    pub roi: Option<Vec<f64>>,
    /// Keep every disk found, instead of only the largest cluster of touching disks (the
    /// packing inside its container).
    #[arg(long, conflicts_with = "roi")]
    pub no_mask: bool,
    /// Pixels next to the rim left out of each disk's G² (default: the calibration's with
    /// --calibration, else 2.5% of the smallest class's diameter, at least 1 px).
    #[arg(long)]
    pub margin_px: Option<f64>,
    /// Two disks touch when their centres are closer than r_i + r_j + the contact gap + this,
    /// pixels (default: 2% of the smallest class's diameter, at least 1.5 px).
    #[arg(long)]
    pub contact_tol_px: Option<f64>,
    /// The apparent gap between touching disks' outlines, pixels, where the disks' faces show
    /// inset from their edges (a dark band at each rim). Default: measured on the disks, as the
    /// peak of each disk's nearest gap when it lies above 0, is narrow and is under 0.15 of the
    /// smallest radius (else 0); written to frame.json
    #[arg(long)]
    pub contact_gap_px: Option<f64>,
    /// A disk touches a side of the container (walls.csv) when its rim is closer than half the
    /// contact gap + this, pixels (default: the contact tolerance plus a quarter of the smallest
    /// class's diameter).
    #[arg(long)]
    pub wall_tol_px: Option<f64>,
    /// A contact must not show a gap darker than this in the detection image: 0 where the two
    /// disks merge, 1 for a gap as dark as a wide one. Default 0.1 when the disks are found on
    /// a bright-field picture (see --picture) whose contact gap is under half the tolerance;
    /// off otherwise, since fringes make a polarized disk's inside uneven and inset faces show
    /// a dark line at every contact.
    #[arg(long)]
    pub contact_darkness_max: Option<f64>,
    /// Also require at least this G² on both disks' faces at the contact, (full scale)² per px²:
    /// the mean over a patch a quarter of the disk's radius across, just inside its rim band on
    /// the line of centres (contacts.csv's g2_i, g2_j).
    #[arg(long)]
    pub contact_g2_min: Option<f64>,
    /// Calibration file from `photonet calibrate`: force = (r^β Σ_c S_c^α − intercept)/slope,
    /// S_c the disk's G² shared among its contacts, r its radius in pixels (without it,
    /// force = G²).
    #[arg(long)]
    pub calibration: Option<PathBuf>,
    /// Optics file (optics.json, as `photonet render` writes it): fit each disk's contact forces
    /// to its fringe pattern; force = the fitted total normal force, and contacts.csv and
    /// walls.csv get the fitted fn, ft.
    #[arg(long)]
    pub optics: Option<PathBuf>,
    /// Fit each disk's contact forces with optics measured on the picture itself (polariscope,
    /// the level between the disks, the range of levels in them; 1 px blur), for pictures
    /// without an optics file. Forces are in fringe units (f_σ × px: multiply by the material's
    /// fringe value in N/m and divide by the pixels per metre for newtons) unless
    /// --fringe-value and --px-per-m are given.
    #[arg(long, conflicts_with = "optics")]
    pub fit_forces: bool,
    /// The material's fringe value f_σ, N/m per fringe (with --px-per-m; implies --fit-forces):
    /// the fitted forces are then in newtons.
    #[arg(long, requires = "px_per_m", conflicts_with = "optics")]
    pub fringe_value: Option<f64>,
    /// The picture's scale, pixels per metre (with --fringe-value).
    #[arg(long, requires = "fringe_value")]
    pub px_per_m: Option<f64>,
    /// The pictures are one experiment's frames, in the order of their names: link each
    /// frame's disks to the frames before it and write each disk's series-wide id as the
    /// `track` column of particles.csv (`id` stays the frame's own numbering).
    #[arg(long)]
    pub track: bool,
    /// With --track: the largest step of a disk from one frame to the next, in radii.
    #[arg(long, default_value_t = TrackSettings::default().max_step, requires = "track")]
    pub max_step: f64,
}

/// Parses "MIN:MAX".
fn parse_range(text: &str) -> anyhow::Result<RadiusRange> {
    let bad = || anyhow::anyhow!("--radius {text}: expected MIN:MAX in pixels, 0 < MIN ≤ MAX");
    let (a, b) = text.split_once(':').ok_or_else(bad)?;
    let (min, max): (f64, f64) = (
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    );
    if !(min > 0.0 && min <= max && max.is_finite()) {
        return Err(bad());
    }
    Ok(RadiusRange { min, max })
}

impl DetectArgs {
    /// The checked settings, with the size classes of --radius and --diameter-px (refused
    /// without).
    pub fn settings(&self) -> anyhow::Result<Settings> {
        self.settings_with(self.classes()?)
    }

    /// The checked settings when the sizes are given; `None` when they are to be estimated
    /// from each picture (the other settings are checked here all the same).
    fn given_settings(&self) -> anyhow::Result<Option<Settings>> {
        let classes = self.classes()?;
        if classes.is_empty() {
            // Checked with a stand-in size: only the sizes are missing.
            self.settings_with(vec![RadiusRange {
                min: 10.0,
                max: 10.0,
            }])?;
            return Ok(None);
        }
        self.settings_with(classes).map(Some)
    }

    /// The size classes of --radius and --diameter-px (none when neither is given).
    fn classes(&self) -> anyhow::Result<Vec<RadiusRange>> {
        let mut classes: Vec<RadiusRange> = self
            .radius
            .iter()
            .map(|r| parse_range(r))
            .collect::<anyhow::Result<_>>()?;
        if !(0.0..0.5).contains(&self.diameter_tol) {
            bail!("--diameter-tol {}: must lie in [0, 0.5)", self.diameter_tol);
        }
        for &d in &self.diameter_px {
            if !(d > 2.0 && d.is_finite()) {
                bail!("--diameter-px {d}: must be more than 2 pixels");
            }
            classes.push(RadiusRange {
                min: 0.5 * d * (1.0 - self.diameter_tol),
                max: 0.5 * d * (1.0 + self.diameter_tol),
            });
        }
        Ok(classes)
    }

    /// The checked settings with these size classes.
    fn settings_with(&self, mut classes: Vec<RadiusRange>) -> anyhow::Result<Settings> {
        if classes.is_empty() {
            bail!("give the disk size: --radius MIN:MAX or --diameter-px D (pixels)");
        }
        classes.sort_by(|a, b| a.min.total_cmp(&b.min));
        for pair in classes.windows(2) {
            // Classes may touch, as the size estimate's do (its report can be given back).
            if pair[1].min < pair[0].max {
                bail!(
                    "size classes {}:{} and {}:{} overlap",
                    pair[0].min,
                    pair[0].max,
                    pair[1].min,
                    pair[1].max
                );
            }
        }
        let region = match &self.roi {
            Some(v) if v.len() != 4 => bail!("--roi: expected x0,y0,x1,y1, got {v:?}"),
            Some(v) => {
                let roi = Domain {
                    x0: v[0],
                    y0: v[1],
                    x1: v[2],
                    y1: v[3],
                };
                if !(v.iter().all(|c| c.is_finite()) && roi.x1 > roi.x0 && roi.y1 > roi.y0) {
                    bail!("--roi {v:?}: needs finite x0 < x1 and y0 < y1");
                }
                Region::Roi(roi)
            }
            None if self.no_mask => Region::Everything,
            None => Region::LargestCluster,
        };
        let tol_px = self
            .contact_tol_px
            .unwrap_or_else(|| contacts::default_tol_px(&classes));
        if !(tol_px >= 0.0 && tol_px.is_finite()) {
            bail!("--contact-tol-px {tol_px}: must be ≥ 0");
        }
        if let Some(gap) = self.contact_gap_px {
            if !(gap >= 0.0 && gap.is_finite()) {
                bail!("--contact-gap-px {gap}: must be ≥ 0");
            }
        }
        let wall_tol_px = self
            .wall_tol_px
            .unwrap_or_else(|| contacts::default_wall_tol_px(&classes));
        if !(wall_tol_px >= 0.0 && wall_tol_px.is_finite()) {
            bail!("--wall-tol-px {wall_tol_px}: must be ≥ 0");
        }
        let calibration = match &self.calibration {
            Some(path) => Some(Calibration::load(path)?),
            None => None,
        };
        let optics = match &self.optics {
            Some(path) => Some(Optics::load(path)?),
            None => None,
        };
        let optics_from_picture = match (self.fringe_value, self.px_per_m) {
            (Some(f), Some(scale)) => {
                for (name, v) in [("--fringe-value", f), ("--px-per-m", scale)] {
                    if !(v > 0.0 && v.is_finite()) {
                        bail!("{name} {v}: must be > 0");
                    }
                }
                Some(f / scale)
            }
            _ => self.fit_forces.then_some(1.0),
        };
        // A calibration defines its measure: its margin unless another is asked for (refused
        // then, as is another channel).
        let stress_channel = self.stress_channel.unwrap_or(self.channel);
        let margin_px = match (self.margin_px, &calibration) {
            (Some(m), _) => m,
            (None, Some(cal)) => cal.settings.margin_px,
            (None, None) => {
                crate::stress::default_margin_px(crate::detect::disks::smallest_diameter(&classes))
            }
        };
        if !(margin_px >= 0.0 && margin_px.is_finite()) {
            bail!("--margin-px {margin_px}: must be ≥ 0");
        }
        if let (Some(cal), Some(path)) = (&calibration, &self.calibration) {
            cal.check_applies(path, &MeasureSettings::new(margin_px, stress_channel))?;
        }
        Ok(Settings {
            detect: DetectSettings {
                classes,
                region,
                picture: self.picture,
                contacts: ContactRule {
                    tol_px,
                    wall_tol_px,
                    gap_px: self.contact_gap_px,
                    g2_min: self.contact_g2_min,
                    darkness_max: self.contact_darkness_max,
                },
            },
            stress: StressSettings {
                margin_px,
                widen_to_rim_band: self.margin_px.is_none() && calibration.is_none(),
                calibration,
                optics,
                optics_from_picture,
            },
        })
    }
}

/// Picture file extensions looked for in folders.
const EXTENSIONS: [&str; 5] = ["png", "jpg", "jpeg", "tif", "tiff"];

fn is_picture(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()))
}

/// The pictures an argument names: a file, the pictures of a folder, or a glob's matches.
fn expand(arg: &str) -> anyhow::Result<Vec<PathBuf>> {
    let path = Path::new(arg);
    if path.is_dir() {
        let mut found: Vec<PathBuf> = std::fs::read_dir(path)
            .with_context(|| format!("cannot list {arg}"))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_file() && is_picture(p))
            .collect();
        if found.is_empty() {
            bail!("{arg}: no PNG, JPEG or TIFF pictures in this folder");
        }
        found.sort();
        return Ok(found);
    }
    if path.exists() || !arg.contains(['*', '?', '[']) {
        return Ok(vec![path.to_path_buf()]);
    }
    let mut found: Vec<PathBuf> = glob::glob(arg)
        .with_context(|| format!("{arg}: not a valid pattern"))?
        .filter_map(Result::ok)
        .filter(|p| p.is_file())
        .collect();
    if found.is_empty() {
        bail!("{arg}: the pattern matches no file");
    }
    found.sort();
    Ok(found)
}

/// The bright-field partner of `polar` by `pattern`.
fn bright_path(polar: &Path, pattern: &str) -> PathBuf {
    let stem = polar.file_stem().and_then(|s| s.to_str()).unwrap_or("");
    let ext = polar.extension().and_then(|s| s.to_str()).unwrap_or("");
    let name = pattern.replace("{stem}", stem).replace("{ext}", ext);
    let p = PathBuf::from(name);
    if p.is_absolute() {
        p
    } else {
        polar.parent().unwrap_or(Path::new("")).join(p)
    }
}

/// The output folder of each picture: its stem, below the folders that set it apart from the
/// others (nothing when all share one folder); pictures that would share a folder (`a.png` and
/// `a.tif`) keep their extension in it (`a_png`, `a_tif`). Two pictures never share a folder.
fn output_names(pictures: &[PathBuf]) -> anyhow::Result<Vec<PathBuf>> {
    let parents: Vec<Vec<_>> = pictures
        .iter()
        .map(|p| {
            p.parent()
                .map(|d| d.components().collect())
                .unwrap_or_default()
        })
        .collect();
    let shortest = parents.iter().map(Vec::len).min().unwrap_or(0);
    let common = (0..shortest)
        .take_while(|&k| parents.iter().all(|p| p[k] == parents[0][k]))
        .count();
    let name = |k: usize, with_extension: bool| {
        let p = &pictures[k];
        let mut name: PathBuf = parents[k][common..].iter().collect();
        let mut leaf = p.file_stem().unwrap_or_default().to_os_string();
        if with_extension {
            if let Some(ext) = p.extension() {
                leaf.push("_");
                leaf.push(ext);
            }
        }
        name.push(leaf);
        name
    };
    let stems: Vec<PathBuf> = (0..pictures.len()).map(|k| name(k, false)).collect();
    let names: Vec<PathBuf> = (0..pictures.len())
        .map(|k| {
            let shared = stems.iter().filter(|s| **s == stems[k]).count() > 1;
            name(k, shared)
        })
        .collect();
    for (k, n) in names.iter().enumerate() {
        if let Some(j) = names[..k].iter().position(|m| m == n) {
            bail!(
                "{} and {} would both be written to {}: rename one of them",
                pictures[j].display(),
                pictures[k].display(),
                n.display()
            );
        }
    }
    Ok(names)
}

/// One picture analysed, with the picture its disks were found on (for the overlay).
struct Analysed {
    analysed: pipeline::Analysed,
    detect_on: picture::GreyImage,
    /// The size classes estimated from the picture, when none were given.
    estimated: Option<Vec<RadiusRange>>,
    /// Seconds from reading the picture to its disks and contacts (the sizes' estimate
    /// included, the forces not).
    detect_seconds: f64,
}

/// What was written of one picture.
struct Written {
    disks: usize,
    contacts: usize,
    estimated: Option<Vec<RadiusRange>>,
    /// The optics the forces were fitted with.
    fit_optics: Option<Optics>,
    /// The picture model that found the disks.
    picture: PictureKind,
    /// The parallax between the disks' faces, where the picture shows one.
    parallax: Option<Parallax>,
    /// Seconds the disks and contacts took ([`Analysed::detect_seconds`]).
    detect_seconds: f64,
}

/// "MIN:MAX" of each class, as --radius takes them.
pub(super) fn ranges_text(classes: &[RadiusRange]) -> String {
    classes
        .iter()
        .map(|c| format!("{:.1}:{:.1}", c.min, c.max))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Analyses one picture and writes its frame folder.
fn process(
    polar: &Path,
    bright: Option<&Path>,
    target: &Path,
    args: &DetectArgs,
    settings: Option<&Settings>,
    inputs: &[PathBuf],
) -> anyhow::Result<Written> {
    write(&analyse(polar, bright, args, settings)?, target, inputs)
}

/// Analyses one picture; without `settings`, with the sizes estimated from the picture.
fn analyse(
    polar: &Path,
    bright: Option<&Path>,
    args: &DetectArgs,
    settings: Option<&Settings>,
) -> anyhow::Result<Analysed> {
    let start = std::time::Instant::now();
    let polar_image = picture::read(polar)?;
    let stress = picture::channel(&polar_image, args.stress_channel.unwrap_or(args.channel));
    let detect_on = match bright {
        Some(b) => {
            let image = picture::read(b)?;
            if (image.width(), image.height()) != (polar_image.width(), polar_image.height()) {
                bail!(
                    "{} is {} × {} pixels but its bright-field image {} is {} × {}",
                    polar.display(),
                    polar_image.width(),
                    polar_image.height(),
                    b.display(),
                    image.width(),
                    image.height()
                );
            }
            picture::channel(&image, args.channel)
        }
        None => picture::channel(&polar_image, args.channel),
    };
    let (estimate, settings) = match settings {
        Some(s) => (None, s.clone()),
        None => {
            let models = args.picture.candidates(bright.is_some());
            let estimate = sizes::estimate(&detect_on, &models)
                .with_context(|| polar.display().to_string())?;
            let settings = args.settings_with(estimate.classes.clone())?;
            (Some(estimate), settings)
        }
    };
    let settings = &settings;
    let describe = |found: &Found| {
        let mut describe = serde_json::Map::new();
        describe.insert("image".into(), json!(polar.display().to_string()));
        describe.insert(
            "bright_image".into(),
            json!(bright.map(|b| b.display().to_string())),
        );
        describe.insert(
            "detection".into(),
            json!({
                "radius_px": settings.detect.classes.iter().map(|c| [c.min, c.max]).collect::<Vec<_>>(),
                "radius_estimated": estimate.as_ref().map(|e| json!({
                    "best_scan_radius_px": e.best_radius,
                    "scan_picture": e.picture.name(),
                    "disks": e.radii.len(),
                })),
                "channel": args.channel,
                "stress_channel": args.stress_channel.unwrap_or(args.channel),
                "picture": found.picture.name(),
                "foreground": found.foreground,
                "parallax": found.detection.parallax,
                "contacts": found.rule,
                "calibration": args.calibration.as_ref().map(|p| p.display().to_string()),
                "optics": settings.stress.optics,
                "optics_from_picture": settings.stress.optics_from_picture.map(|f| json!({
                    "fringe_value_per_px": f,
                    "force_units": if args.fringe_value.is_some() { "N" } else { "fringe value × px" },
                })),
            }),
        );
        describe
    };
    let found = crate::detect::find(&detect_on, &stress, bright.is_some(), &settings.detect)
        .with_context(|| polar.display().to_string())?;
    let detect_seconds = start.elapsed().as_secs_f64();
    let describe = describe(&found);
    let mut analysed = pipeline::measure(found, &stress, &settings.stress, describe);
    if let Some(chroma) = picture::chromaticity(&polar_image, Channel::Green) {
        pipeline::add_chromatic_g2(&mut analysed, &chroma);
    }
    Ok(Analysed {
        analysed,
        detect_on,
        estimated: estimate.map(|e| e.classes),
        detect_seconds,
    })
}

/// Writes an analysed picture's frame folder; returns the numbers of disks and contacts.
fn write(done: &Analysed, target: &Path, inputs: &[PathBuf]) -> anyhow::Result<Written> {
    let (analysed, detect_on) = (&done.analysed, &done.detect_on);
    let out = OutputDir::new(target, inputs, "detect")?;
    analysed.frame.write_files(out.path())?;
    let found = &analysed.found;
    write_rejected(&found.detection, &out.path().join("rejected.csv"))?;
    overlay::draw(
        detect_on,
        &found.detection,
        &found.contacts,
        &analysed.frame.meta.domain,
    )
    .save(out.path().join("overlay.png"))
    .context("cannot write overlay.png")?;
    out.commit()?;
    Ok(Written {
        disks: found.detection.disks.len(),
        contacts: found.contacts.len(),
        estimated: done.estimated.clone(),
        fit_optics: analysed.forces.optics,
        picture: found.picture,
        parallax: found.detection.parallax,
        detect_seconds: done.detect_seconds,
    })
}

/// Links the disks of the analysed frames, in their order (frames that failed are skipped),
/// and adds each disk's series-wide id to its frame as the `track` column.
fn add_tracks(frames: &mut [anyhow::Result<Analysed>], max_step: f64) {
    let disks: Vec<Vec<[f64; 3]>> = frames
        .iter()
        .flatten()
        .map(|a| {
            let p = &a.analysed.frame.particles;
            (0..p.len()).map(|k| [p.x[k], p.y[k], p.r[k]]).collect()
        })
        .collect();
    let settings = TrackSettings {
        max_step,
        ..TrackSettings::default()
    };
    let ids = track::link(&disks, &settings);
    for (a, ids) in frames.iter_mut().flatten().zip(ids) {
        a.analysed.frame.particles.extra.push(Column {
            name: "track".into(),
            values: ids.into_iter().map(|id| id as f64).collect(),
        });
    }
}

/// Writes the circles left out, with the reason, as CSV (x, y, r in pixels).
fn write_rejected(detection: &crate::detect::disks::Detection, path: &Path) -> anyhow::Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("cannot write {}", path.display()))?;
    w.write_record(["x", "y", "r", "reason"])?;
    for r in &detection.rejected {
        let reason = serde_json::to_value(r.reason)?;
        w.write_record([
            format!("{:.3}", r.circle.x),
            format!("{:.3}", r.circle.y),
            format!("{:.3}", r.circle.r),
            reason.as_str().unwrap_or_default().to_string(),
        ])?;
    }
    w.flush()?;
    Ok(())
}

/// Runs `photonet detect` on its one picture (the first of `args.images`) into `args.out`,
/// quietly; returns the frame's folder and the seconds its disks and contacts took.
pub fn run_one(args: &DetectArgs) -> anyhow::Result<(PathBuf, f64)> {
    let settings = args.given_settings()?;
    let polar = PathBuf::from(args.images.first().context("no picture given")?);
    let bright = args
        .bright
        .as_ref()
        .map(|b| bright_path(&polar, b))
        .filter(|b| b.is_file());
    let inputs: Vec<PathBuf> = std::iter::once(polar.clone())
        .chain(bright.clone())
        .collect();
    output::check_apart(&args.out, &inputs)?;
    let written = process(
        &polar,
        bright.as_deref(),
        &args.out,
        args,
        settings.as_ref(),
        &inputs,
    )?;
    Ok((args.out.clone(), written.detect_seconds))
}

/// Runs `photonet detect --track` on the pictures of `args.images` (files, in that order,
/// without bright-field partners) into `args.out/<stem>/`, quietly; returns the frames'
/// folders.
pub fn run_series(args: &DetectArgs) -> anyhow::Result<Vec<PathBuf>> {
    let settings = args.given_settings()?;
    let pictures: Vec<PathBuf> = args.images.iter().map(PathBuf::from).collect();
    output::check_apart(&args.out, &pictures)?;
    let names = output_names(&pictures)?;
    let series: Vec<(PathBuf, Option<PathBuf>)> =
        pictures.iter().map(|p| (p.clone(), None)).collect();
    let analysed = analyse_series(&series, args, settings.as_ref(), &ProgressBar::hidden());
    let mut dirs = Vec::new();
    for (a, name) in analysed.into_iter().zip(names) {
        let dir = args.out.join(name);
        write(&a?, &dir, &pictures)?;
        dirs.push(dir);
    }
    Ok(dirs)
}

/// Analyses the pictures of a series (each with its bright-field partner, if any) and links
/// their disks ([`add_tracks`]): every frame is held until all are analysed.
fn analyse_series(
    pictures: &[(PathBuf, Option<PathBuf>)],
    args: &DetectArgs,
    settings: Option<&Settings>,
    bar: &ProgressBar,
) -> Vec<anyhow::Result<Analysed>> {
    let mut analysed: Vec<anyhow::Result<Analysed>> = pictures
        .par_iter()
        .map(|(p, b)| {
            let r = analyse(p, b.as_deref(), args, settings);
            bar.inc(1);
            r
        })
        .collect();
    add_tracks(&mut analysed, args.max_step);
    analysed
}

/// Runs `photonet detect`.
pub fn run(args: &DetectArgs) -> anyhow::Result<()> {
    let settings = args.given_settings()?;
    if !(args.max_step.is_finite() && args.max_step > 0.0) {
        bail!(
            "--max-step {} is not a positive number of radii",
            args.max_step
        );
    }
    let mut failures: Vec<String> = Vec::new();
    // Each picture with its real path: the same file named twice (`a.png ./a.png`) is one.
    let mut pictures: Vec<(PathBuf, PathBuf)> = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for arg in &args.images {
        match expand(arg) {
            Ok(found) => {
                for p in found {
                    let real = output::resolve(&p)?;
                    if seen.insert(real.clone()) {
                        pictures.push((p, real));
                    }
                }
            }
            Err(e) => failures.push(super::error_text(&e)),
        }
    }
    pictures.sort();
    // A picture that is another's bright-field partner is not a polarized picture of its own.
    let partners: Vec<Option<(PathBuf, PathBuf)>> = pictures
        .iter()
        .map(|(p, _)| {
            let b = bright_path(p, args.bright.as_ref()?);
            let real = output::resolve(&b).ok()?;
            Some((b, real))
        })
        .collect();
    let partner_reals: std::collections::HashSet<&PathBuf> =
        partners.iter().flatten().map(|(_, real)| real).collect();
    let mut polar: Vec<(PathBuf, Option<PathBuf>)> = Vec::new();
    for ((p, real), b) in pictures.iter().zip(&partners) {
        if b.as_ref().is_some_and(|(_, b)| b == real) {
            failures.push(format!(
                "{}: --bright {} names the picture itself",
                p.display(),
                args.bright.as_deref().unwrap_or_default()
            ));
        } else if !partner_reals.contains(real) {
            let partner = b.as_ref().map(|(b, _)| b.clone()).filter(|b| b.is_file());
            polar.push((p.clone(), partner));
        }
    }
    if polar.is_empty() {
        bail!("no picture to analyse: {}", failures.join("; "));
    }
    let inputs: Vec<PathBuf> = polar
        .iter()
        .flat_map(|(p, b)| std::iter::once(p.clone()).chain(b.clone()))
        .collect();
    output::check_apart(&args.out, &inputs)?;
    let names = output_names(&polar.iter().map(|p| p.0.clone()).collect::<Vec<_>>())?;
    let bar = progress::bar(polar.len(), "images");
    let results: Vec<anyhow::Result<Written>> = if args.track {
        analyse_series(&polar, args, settings.as_ref(), &bar)
            .into_iter()
            .zip(&names)
            .map(|(a, name)| a.and_then(|a| write(&a, &args.out.join(name), &inputs)))
            .collect()
    } else {
        polar
            .par_iter()
            .zip(&names)
            .map(|((p, b), name)| {
                let r = process(
                    p,
                    b.as_deref(),
                    &args.out.join(name),
                    args,
                    settings.as_ref(),
                    &inputs,
                );
                bar.inc(1);
                r
            })
            .collect()
    };
    bar.finish_and_clear();
    if args.track {
        println!(
            "linked the frames in this order: {} (ids in the `track` column)",
            polar
                .iter()
                .map(|p| p.0.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let mut written = 0;
    for ((p, b), r) in polar.iter().zip(results) {
        match r {
            Ok(w) => {
                written += 1;
                let on = b
                    .as_ref()
                    .map_or("itself".to_string(), |b| b.display().to_string());
                let sizes = w.estimated.as_ref().map_or(String::new(), |c| {
                    format!(" (radii estimated from the picture: {} px)", ranges_text(c))
                });
                // Optics of the picture itself, not of a file.
                let measured = w.fit_optics.filter(|_| args.optics.is_none());
                let optics = measured.map_or(String::new(), |o| {
                    format!(
                        " (optics measured on the picture: {}, background {:.3}, light leak {:.3}, I₀ {:.3})",
                        match o.polariscope {
                            Polariscope::DarkField => "dark field",
                            Polariscope::BrightField => "light field",
                        },
                        o.background,
                        o.light_leak,
                        o.intensity
                    )
                });
                let parallax = w.parallax.map_or(String::new(), |v| {
                    format!(
                        ", parallax {:.4} px/px about ({:.0}, {:.0})",
                        v.per_px, v.centre[0], v.centre[1]
                    )
                });
                println!(
                    "{}: {} disks (detected on {on} as {}{parallax}), {} contacts{sizes}{optics}",
                    p.display(),
                    w.disks,
                    w.picture.name(),
                    w.contacts
                );
            }
            Err(e) => failures.push(super::error_text(&e)),
        }
    }
    if written > 0 {
        let plural = if written == 1 { "" } else { "s" };
        println!("wrote {written} frame{plural} under {}", args.out.display());
    }
    match failures.as_slice() {
        [] => Ok(()),
        // A lone picture refused: its own message is the error.
        [only] if written == 0 => bail!("{only}"),
        _ => {
            for f in &failures {
                eprintln!("error: {f}");
            }
            bail!("{} of the inputs failed", failures.len())
        }
    }
}
