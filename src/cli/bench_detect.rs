//! `photonet bench detect`: the image pipeline on 1, 4 and 16 Mpx pictures of one packing.
//!
//! A frictional packing of about 1000 disks (L = 36, ρ = 0.86, [`crate::detect::validate`]'s
//! protocol) is rendered with the validation camera at the resolution that gives each image
//! size. Timed: detection with refinement, G² and contacts on one picture with all threads
//! (the minimum of the repeats), then a batch of four pictures processed in parallel, as
//! `photonet detect` does. Decoding and writing files are timed apart, and the same picture is
//! analysed once more with every disk's contact forces fitted (`photonet detect --optics`), up to
//! 4 Mpx.

use crate::bench::time_min;
use crate::picture;
use crate::pipeline::analyse;
use crate::validation::{self as validate, Case, Pictures};
use anyhow::Context;
use clap::Args;
use rayon::prelude::*;
use std::time::Instant;

/// Arguments of `photonet bench detect`.
#[derive(Debug, Args)]
pub struct DetectBench {
    /// Image sizes, megapixels.
    #[arg(long, value_delimiter = ',', default_value = "1,4,16")]
    pub mpx: Vec<f64>,
    /// Timing repeats; the minimum is reported.
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
}

/// The largest picture whose contact forces are fitted too, megapixels (the fit's cost grows
/// with the pixels per disk).
const FIT_MPX: f64 = 4.0;

/// Wall length of the benchmark packing (about 1000 disks).
const L: usize = 36;

/// Runs the benchmark.
pub fn run(args: &DetectBench) -> anyhow::Result<()> {
    if let Some(bad) = args.mpx.iter().find(|m| !(**m >= 0.01 && **m <= 100.0)) {
        anyhow::bail!("--mpx {bad}: picture sizes must lie in [0.01, 100] megapixels");
    }
    let frame = validate::packing(1.0, L, validate::RHO, 11)?;
    let disks = frame.particles.len();
    let side = frame.meta.domain.width().max(frame.meta.domain.height());
    let margin = photonet_sim::render::camera::Camera::default().margin;
    for &mpx in &args.mpx {
        let case = Case {
            px_per_d: (mpx * 1e6).sqrt() / (side + 2.0 * margin),
            size_ratio: 1.0,
            l: L,
            seed: 1,
            fringes: 0.5,
            margin_px: None,
            rho: validate::RHO,
            face_inset_px: 0.0,
            jpeg_quality: None,
            texture: 0.0,
            texture_px: None,
            pictures: Pictures::TwoPictures,
        };
        let trial = validate::render_and_analyse(&frame, &case, 1, None)?;
        let settings = validate::settings(&case, None, None);
        let (seconds, found) = time_min(args.repeat, || {
            analyse(
                &trial.pictures.bright,
                &trial.pictures.polar,
                true,
                &settings,
                |_| Default::default(),
            )
        });
        let found = found?;
        let batch = 4;
        let start = Instant::now();
        let all: Vec<_> = (0..batch)
            .into_par_iter()
            .map(|_| {
                analyse(
                    &trial.pictures.bright,
                    &trial.pictures.polar,
                    true,
                    &settings,
                    |_| Default::default(),
                )
            })
            .collect();
        let per_image = start.elapsed().as_secs_f64() / batch as f64;
        for a in all {
            a?;
        }
        let dir = tempfile::tempdir()?;
        let png = dir.path().join("bright.png");
        trial
            .write(dir.path())
            .context("writing the benchmark images")?;
        let (read_seconds, _) = time_min(args.repeat, || picture::read(&png).map(|_| ()));
        // The same picture with every disk's contact forces fitted (`detect --optics`), once, up
        // to FIT_MPX.
        let fitting = if mpx <= FIT_MPX {
            let cam = validate::camera(&case, &frame)?;
            let settings = validate::settings(&case, None, Some(cam.pixel_optics()));
            let start = Instant::now();
            let fitted = analyse(
                &trial.pictures.bright,
                &trial.pictures.polar,
                true,
                &settings,
                |_| Default::default(),
            )?;
            format!(
                "; with the contact forces of {} disks fitted: {:.2} s",
                fitted.forces.fits.iter().flatten().flatten().count(),
                start.elapsed().as_secs_f64()
            )
        } else {
            String::new()
        };
        println!(
            "detect: {:.1} Mpx ({} x {} px, {:.0} px/d), {} of {disks} disks found, {} contacts: \
             {seconds:.3} s per picture on {} threads; batch of {batch}: {per_image:.3} s per \
             picture; decoding one PNG: {read_seconds:.3} s{fitting}",
            (trial.pictures.bright.width * trial.pictures.bright.height) as f64 / 1e6,
            trial.pictures.bright.width,
            trial.pictures.bright.height,
            case.px_per_d,
            found.found.detection.disks.len(),
            found.found.contacts.len(),
            rayon::current_num_threads(),
        );
    }
    Ok(())
}
