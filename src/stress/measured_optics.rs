//! The optics the force fit needs, measured on a photograph itself when no `optics.json` comes
//! with it: which polariscope, the level between the disks, and the range of levels inside them.
//! The fit's per-disk gain absorbs lighting that varies across the picture; the blur is taken
//! as one pixel (a focused camera's), and the material's fringe value is an input.

use super::inversion::Optics;
use crate::picture::GreyImage;
use photonet_sim::render::optics::Polariscope;

/// The blur (standard deviation of the point-spread function) and the spread of a point load
/// assumed for a photograph, pixels.
pub const PHOTO_BLUR_PX: f64 = 1.0;

/// Percentiles of the disks' inner pixels taken as the darkest and brightest fringe levels
/// (percent): the extremes themselves are noise and specks.
const LEVEL_PERCENTILES: (f64, f64) = (2.0, 98.0);

/// The optics of `stress` with the disks (x, y, r) found on it, for a material of fringe value
/// `fringe_value` (f_σ per pixel: the load units follow from it). In either polariscope a disk's
/// level runs from I_leak (a dark fringe) to I_leak + I₀ (a bright one), so I_leak and I₀ are read
/// off the darkest and brightest of the pixels well inside the disks (within 0.8 r of a centre);
/// I_bg is the median level of the pixels more than 1.15 r from every centre. The polariscope is
/// dark-field when the level between the disks lies in the lower half of the disks' range (a dark
/// field shows an unloaded disk as dark as the gaps) and bright-field (light field) otherwise.
/// `None` without disks or without pixels between them.
pub fn from_picture(stress: &GreyImage, disks: &[[f64; 3]], fringe_value: f64) -> Option<Optics> {
    let mut near = vec![false; stress.width * stress.height];
    let mut inside = Vec::new();
    for &[x, y, r] in disks {
        for (col, row) in stress.pixels_within(x, y, 1.15 * r) {
            near[row * stress.width + col] = true;
        }
        inside.extend(
            stress
                .pixels_within(x, y, 0.8 * r)
                .map(|(col, row)| stress.data[row * stress.width + col]),
        );
    }
    let mut between: Vec<f32> = stress
        .data
        .iter()
        .zip(&near)
        .filter(|(_, &n)| !n)
        .map(|(&v, _)| v)
        .collect();
    if inside.is_empty() || between.is_empty() {
        return None;
    }
    let background = f64::from(percentile(&mut between, 50.0));
    let dark = f64::from(percentile(&mut inside, LEVEL_PERCENTILES.0));
    let bright = f64::from(percentile(&mut inside, LEVEL_PERCENTILES.1));
    let intensity = (bright - dark).max(f64::EPSILON);
    let polariscope = if background < dark + 0.5 * intensity {
        Polariscope::DarkField
    } else {
        Polariscope::BrightField
    };
    Some(Optics {
        fringe_value,
        polariscope,
        intensity: intensity.min(1.0),
        light_leak: dark.clamp(0.0, 1.0),
        background: background.clamp(0.0, 1.0),
        blur_px: PHOTO_BLUR_PX,
        contact_blur_px: PHOTO_BLUR_PX,
        supersample: 1,
    })
}

/// The `p`-th percentile of `values` (reordered), nearest rank.
fn percentile(values: &mut [f32], p: f64) -> f32 {
    let k = ((p / 100.0) * (values.len() - 1) as f64).round() as usize;
    *values.select_nth_unstable_by(k, f32::total_cmp).1
}
