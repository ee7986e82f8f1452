//! `photonet calibrate RENDERED... --out calibration.json`: G² against the known forces of
//! rendered images.

use crate::frame::Frame;
use crate::layout::ContactLayout;
use crate::picture::Channel;
use crate::picture::GreyImage;
use crate::stress::calibration::{self, DiskSample, MeasureSettings};
use crate::stress::shares;
use anyhow::{bail, Context};
use clap::Args;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Arguments of `photonet calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// Folders written by `photonet render` (polar.png, truth/, render.json), or roots searched
    /// recursively for them.
    #[arg(required = true, value_name = "RENDERED")]
    pub rendered: Vec<PathBuf>,
    /// The calibration file to write (JSON).
    #[arg(long, default_value = "calibration.json")]
    pub out: PathBuf,
    /// Pixels next to the rim left out of each disk's G² (the rim's own gradient; default, as
    /// `photonet detect`'s: 2.5% of the smallest true diameter, at least 1 px). The file
    /// records it, and `photonet detect --calibration` uses it.
    #[arg(long)]
    pub margin_px: Option<f64>,
}

/// True force, G² shares (at the true contacts) and radius of every disk of one rendered folder,
/// whose truth frame is `truth`, that lies wholly inside the image.
pub fn samples(dir: &Path, truth: &Frame, margin_px: f64) -> anyhow::Result<Vec<DiskSample>> {
    let image = GreyImage::read(&dir.join("polar.png"))?;
    let p = &truth.particles;
    let points = ContactLayout::of_frame(truth).points();
    Ok((0..p.len())
        .filter(|&k| image.holds_disk(p.x[k], p.y[k], p.r[k]))
        .map(|k| DiskSample {
            force: p.force[k],
            shares: shares::shares(&image, p.x[k], p.y[k], p.r[k] - margin_px, &points[k]).sums,
            radius_px: p.r[k],
        })
        .collect())
}

/// [`crate::stress::default_margin_px`] of the smallest disk of a rendered truth frame.
fn default_margin(truth: &Frame) -> f64 {
    let smallest = truth
        .particles
        .r
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    crate::stress::default_margin_px(2.0 * smallest)
}

/// Fits and writes the calibration.
pub fn run(args: &CalibrateArgs) -> anyhow::Result<()> {
    if let Some(m) = args.margin_px.filter(|m| !(*m >= 0.0 && m.is_finite())) {
        bail!("--margin-px must be a number ≥ 0, got {m}");
    }
    let dirs = super::discover::find_marked(&args.rendered, "render.json", "rendered images")?;
    let truths: Vec<Frame> = dirs
        .par_iter()
        .map(|d| Frame::read(&d.join("truth")).with_context(|| d.display().to_string()))
        .collect::<anyhow::Result<_>>()?;
    // One margin for every folder: the one given, or the default of the smallest disk of all.
    let margin_px = args.margin_px.unwrap_or_else(|| {
        truths
            .iter()
            .map(default_margin)
            .fold(f64::INFINITY, f64::min)
    });
    let per_dir: Vec<Vec<DiskSample>> = dirs
        .par_iter()
        .zip(&truths)
        .map(|(d, truth)| samples(d, truth, margin_px).with_context(|| d.display().to_string()))
        .collect::<anyhow::Result<_>>()?;
    let all: Vec<DiskSample> = per_dir.into_iter().flatten().collect();
    let Some(c) = calibration::calibrate(&all, MeasureSettings::new(margin_px, Channel::Gray))
    else {
        bail!(
            "{} disks are too few to calibrate (at least {})",
            all.len(),
            3 * calibration::BINS
        );
    };
    photonet_sim::output::write_file(&args.out, serde_json::to_string_pretty(&c)?.as_bytes())?;
    println!(
        "(r^{} Σ_c S_c^{})^{} = {:.4e} · F + {:.4e} (S_c the G² of the pixels nearest contact c, r in px, margin {:.2} px) for F in [{:.4}, {:.4}] ({} disks from {} images); Spearman {:.3}; {}",
        c.beta,
        c.alpha,
        c.gamma,
        c.slope,
        c.intercept,
        c.settings.margin_px,
        c.linear_range[0],
        c.linear_range[1],
        c.disks,
        dirs.len(),
        c.spearman,
        match c.saturation {
            Some(f) => format!("G² saturates above F = {f:.4}"),
            None => "no saturation in the data".to_string(),
        }
    );
    println!("wrote {}", args.out.display());
    Ok(())
}
