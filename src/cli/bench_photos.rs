//! `photonet bench photos DIR`: the image pipeline on real photographs, scored against their
//! references ([`crate::bench::photos`]), each photo detected as a user would (`photonet detect`
//! with the arguments of `DIR/cases.csv`), with a floor file that a later change must not fall
//! below.

use super::analyze::fmt;
use super::detect::{self, DetectArgs};
use crate::bench::pegs_recipe;
use crate::bench::photos::{self, PhotoScore};
use crate::detect::disks::RadiusRange;
use crate::frame::Frame;
use anyhow::Context;
use clap::Args;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `photonet bench photos`.
#[derive(Debug, Args)]
pub struct PhotosBench {
    /// Folder holding cases.csv and the photos it names (read only).
    pub dir: PathBuf,
    /// Fail when a photo's recall or precision falls below this floor file (name,recall,precision).
    #[arg(long)]
    pub floor: Option<PathBuf>,
    /// Write the recall and precision reached as a floor file.
    #[arg(long)]
    pub write_floor: Option<PathBuf>,
    /// Leave out the cases' --radius and --diameter-px: the sizes are estimated from each
    /// photo (the estimate is printed in the note column).
    #[arg(long)]
    pub estimate_sizes: bool,
}

/// The case's arguments without the sizes (--radius V, --diameter-px V).
fn without_sizes(args: &str) -> String {
    let mut kept = Vec::new();
    let mut words = args.split_whitespace();
    while let Some(w) = words.next() {
        if w == "--radius" || w == "--diameter-px" {
            words.next();
        } else if !(w.starts_with("--radius=") || w.starts_with("--diameter-px=")) {
            kept.push(w);
        }
    }
    kept.join(" ")
}

/// The size classes a detected frame folder records, as "MIN:MAX, …" pixels.
fn recorded_sizes(dir: &std::path::Path) -> Option<String> {
    let text = std::fs::read_to_string(dir.join("frame.json")).ok()?;
    let meta: serde_json::Value = serde_json::from_str(&text).ok()?;
    let classes: Vec<RadiusRange> = meta["detection"]["radius_px"]
        .as_array()?
        .iter()
        .filter_map(|r| {
            Some(RadiusRange {
                min: r[0].as_f64()?,
                max: r[1].as_f64()?,
            })
        })
        .collect();
    Some(detect::ranges_text(&classes))
}

/// The detect arguments of a case, parsed as the command line would.
fn detect_args(image: &str, args: &str, out: &std::path::Path) -> anyhow::Result<DetectArgs> {
    use clap::{Args as _, FromArgMatches as _};
    let command = DetectArgs::augment_args(clap::Command::new("detect").no_binary_name(true));
    let mut argv: Vec<String> = vec![image.to_string()];
    argv.extend(args.split_whitespace().map(str::to_string));
    argv.extend(["--out".to_string(), out.display().to_string()]);
    let matches = command.try_get_matches_from(argv)?;
    Ok(DetectArgs::from_arg_matches(&matches)?)
}

/// The series among the cases: the cases of a folder that holds a `particle_positions.txt`
/// (PeGS2's tracking), detected as one series with `--track` in the order of their names and
/// the first case's arguments, scored as `series:<folder>`.
fn series(
    args: &PhotosBench,
    cases: &[photos::PhotoCase],
    work: &std::path::Path,
) -> anyhow::Result<Vec<(String, photos::TrackScore)>> {
    let mut folders: std::collections::BTreeMap<PathBuf, Vec<&photos::PhotoCase>> =
        Default::default();
    for case in cases {
        let folder = PathBuf::from(&case.image)
            .parent()
            .map(PathBuf::from)
            .unwrap_or_default();
        folders.entry(folder).or_default().push(case);
    }
    let mut scores = Vec::new();
    for (folder, mut members) in folders {
        let positions = args.dir.join(&folder).join("particle_positions.txt");
        if members.len() < 2 || !positions.is_file() {
            continue;
        }
        members.sort_by(|a, b| a.image.cmp(&b.image));
        let reference = photos::read_positions(&positions)?;
        let out = work.join(format!("series-{}", scores.len()));
        let case_args = if args.estimate_sizes {
            without_sizes(&members[0].args)
        } else {
            members[0].args.clone()
        };
        let mut detect_args = detect_args(&members[0].image, &case_args, &out)?;
        detect_args.images = members
            .iter()
            .map(|c| args.dir.join(&c.image).display().to_string())
            .collect();
        detect_args.track = true;
        let frames = detect::run_series(&detect_args)?
            .iter()
            .map(|dir| Frame::read(dir))
            .collect::<Result<Vec<_>, _>>()?;
        let name = format!("series:{}", folder.display());
        scores.push((name, photos::score_tracks(&reference, &frames)));
    }
    Ok(scores)
}

/// Runs the benchmark.
pub fn run(args: &PhotosBench) -> anyhow::Result<()> {
    let cases_path = args.dir.join("cases.csv");
    let cases = photos::read_cases(&cases_path)?;
    let floor = args
        .floor
        .as_ref()
        .map(|f| photos::read_floor(f))
        .transpose()?;
    let work = tempfile::tempdir().context("cannot create a temporary folder")?;
    println!(
        "{:>18} {:>9} {:>7} {:>9} {:>8} {:>7} {:>7} {:>10} {:>9} {:>6} {:>6} {:>6} {:>10} {:>8} {:>7} {:>7}  note",
        "photo",
        "found/ref",
        "recall",
        "precision",
        "centre",
        "c.rec",
        "c.prec",
        "c.best l/c",
        "gap σ r/o",
        "G² ρ",
        "G²c ρ",
        "F ρ",
        "2-side o/r",
        "detect s",
        "time s",
        "s/disk"
    );
    let mut below = Vec::new();
    let mut reached = Vec::new();
    let mut recipes = Vec::new();
    for (k, case) in cases.iter().enumerate() {
        let image = args.dir.join(&case.image);
        let out = work.path().join(format!("case{k}"));
        let start = Instant::now();
        let reference = photos::read_reference(case, &args.dir)?;
        let mut case_args = if args.estimate_sizes {
            without_sizes(&case.args)
        } else {
            case.args.clone()
        };
        // Where the reference gives the material and the scale, the forces are fitted in newtons.
        if let Some((fringe_value, px_per_m)) = reference.as_ref().and_then(|r| r.fringe) {
            case_args += &format!(" --fringe-value {fringe_value} --px-per-m {px_per_m}");
        }
        let mut sizes = None;
        let mut detect_seconds = None;
        let detected = detect_args(&image.display().to_string(), &case_args, &out)
            .and_then(|a| detect::run_one(&a))
            .and_then(|(dir, seconds)| {
                sizes = args.estimate_sizes.then(|| recorded_sizes(&dir)).flatten();
                detect_seconds = Some(seconds);
                Ok(Frame::read(&dir)?)
            });
        let seconds = start.elapsed().as_secs_f64();
        let (score, note) = match (&detected, &reference) {
            (Ok(frame), Some(r)) => (photos::score(r, frame), String::new()),
            (Ok(frame), None) => (
                PhotoScore {
                    found: frame.particles.len(),
                    ..PhotoScore::default()
                },
                "no reference".to_string(),
            ),
            (Err(e), r) => (
                PhotoScore {
                    reference: r.as_ref().map_or(0, |r| r.disks.len()),
                    ..PhotoScore::default()
                },
                super::error_text(e),
            ),
        };
        let note = match sizes {
            Some(sizes) => format!("radii {sizes} px {note}"),
            None => note,
        };
        let note = match score.unlabelled_region {
            0 => note,
            n => format!(
                "{note}{n} unmatched beyond the reference's centres (precision without them {:.3})",
                score.matched as f64 / (score.found - n).max(1) as f64
            ),
        };
        if let Some(r) = reference.as_ref().filter(|_| case.reference_kind == "pegs") {
            // A photo that does not decode is reported by the detection's note above.
            if let Ok(photo) = crate::picture::read(&image) {
                recipes.push((
                    case.name.clone(),
                    pegs_recipe::score(&photo, r),
                    r.self_force_rank,
                ));
            }
        }
        let has_reference = reference.is_some();
        println!(
            "{:>18} {:>9} {:>7} {:>9} {:>8} {:>7} {:>7} {:>10} {:>9} {:>6} {:>6} {:>6} {:>10} {:>8} {:>7.1} {:>7.3}  {}",
            case.name,
            format!("{}/{}", score.found, score.reference),
            if has_reference {
                format!("{:.3}", score.recall)
            } else {
                "—".into()
            },
            if has_reference {
                format!("{:.3}", score.precision)
            } else {
                "—".into()
            },
            fmt(score.centre_rms_px, 2),
            fmt(score.contact_recall, 2),
            fmt(score.contact_precision, 2),
            match (score.contact_ceiling, score.contact_ceiling_chroma) {
                (ours, None) => fmt(ours, 2),
                (ours, chroma) => format!("{}/{}", fmt(ours, 2), fmt(chroma, 2)),
            },
            score
                .contact_gap_sd_px
                .map_or("—".into(), |[r, o]| format!("{r:.1}/{o:.1}")),
            fmt(score.g2_spearman, 2),
            fmt(score.g2_chroma_spearman, 2),
            fmt(score.force_spearman, 2),
            match (score.two_sided, score.reference_two_sided) {
                (None, None) => "—".to_string(),
                (ours, theirs) => format!("{}/{}", fmt(ours, 2), fmt(theirs, 2)),
            },
            fmt(detect_seconds, 1),
            seconds,
            seconds / score.found.max(1) as f64,
            note
        );
        if has_reference {
            if let Some(f) = &floor {
                below.extend(photos::below_floor(&case.name, &score, f));
            }
            reached.push((case.name.clone(), score.recall, score.precision));
        }
    }
    if !recipes.is_empty() {
        println!(
            "PeGS against itself, the bound of a method scored against it (G² ρ, c.best: its recipe at its own disks; F ρ: its fits on each disk against its neighbours' of the same contacts):\n{:>18} {:>6} {:>6} {:>6}",
            "photo", "G² ρ", "c.best", "F ρ"
        );
        for (name, recipe, self_force_rank) in &recipes {
            println!(
                "{:>18} {:>6} {:>6} {:>6}",
                name,
                fmt(recipe.g2_spearman, 2),
                fmt(recipe.contact_ceiling, 2),
                fmt(*self_force_rank, 2)
            );
        }
    }
    for (name, score) in series(args, &cases, work.path())? {
        println!(
            "{:>18} {} of {} links kept (ids kept {:.3}), {} of our {} links right ({:.3})",
            name,
            score.kept,
            score.links,
            score.recall(),
            score.right,
            score.ours,
            score.precision()
        );
        if let Some(f) = &floor {
            let as_photo = PhotoScore {
                recall: score.recall(),
                precision: score.precision(),
                ..PhotoScore::default()
            };
            below.extend(photos::below_floor(&name, &as_photo, f));
        }
        reached.push((name, score.recall(), score.precision()));
    }
    if let Some(path) = &args.write_floor {
        let mut text = String::from("name,recall,precision\n");
        for (name, r, p) in &reached {
            text.push_str(&format!("{name},{r:.3},{p:.3}\n"));
        }
        photonet_sim::output::write_file(path, text.as_bytes())?;
        println!("wrote the floor {}", path.display());
    }
    if !below.is_empty() {
        anyhow::bail!("below the floor: {}", below.join("; "));
    }
    Ok(())
}
