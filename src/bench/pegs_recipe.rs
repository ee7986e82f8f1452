//! PeGS's own G² and neighbour rule, restated from the steps its MATLAB scripts take
//! (Joe-Lin2002/PEGS: `image_process.m`, `PeGSDiskPrep.m`, `PeGSNeighbourFind.m`) and run at a
//! PeGS reference's own disks on its own photo. How closely that reproduces the reference's
//! `g2` column and neighbour list bounds what any method can reach when it is scored against
//! them: no code of PeGS is used, and MATLAB's semantics (1-based pixel coordinates, `gradient`,
//! `stretchlim`, `imadjust`) are written out here because no Rust library mimics them.

use super::photos::{best_threshold, Reference};
use crate::stress::calibration::spearman;
use image::DynamicImage;

/// Saturation factor of PeGS's colour preprocessing (`image_process.m`).
const SATURATION_GAIN: f64 = 1.3;
/// Exposure factor of the same.
const EXPOSURE_GAIN: f64 = 1.2;
/// PeGS's `dtol`: disks whose outlines stand closer than this, pixels, are candidate neighbours.
const NEIGHBOUR_TOL_PX: f64 = 5.0;
/// PeGS's `CR`: radius of the patch whose G² validates a contact, pixels.
const CONTACT_PATCH_PX: f64 = 20.0;

/// How far the reference's recipe reproduces the reference.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RecipeScore {
    /// Spearman of the recipe's per-disk G² with the reference's `g2`.
    pub g2_spearman: Option<f64>,
    /// The best min(recall, precision) against the reference's neighbour list that a threshold
    /// on the recipe's contact G² (the smaller of the two patches', as PeGS asks both to pass)
    /// gives over the candidate pairs ([`best_threshold`]).
    pub contact_ceiling: Option<f64>,
}

/// A picture of values in row-major order.
struct Plane {
    width: usize,
    height: usize,
    data: Vec<f64>,
}

/// PeGS's force image of a colour photo: RGB in [0, 1] → HSV, saturation × 1.3 (not clamped),
/// back to RGB, × 1.2, inverted (1 − v); then G − R/2, negative values set to 0, stretched
/// linearly from its 1st to its 99th percentile and clamped to [0, 1] (`imadjust` with
/// `stretchlim`).
fn force_image(photo: &DynamicImage) -> Plane {
    let rgb = photo.to_rgb8();
    let (width, height) = (rgb.width() as usize, rgb.height() as usize);
    let raw: Vec<f64> = rgb
        .pixels()
        .map(|p| {
            let [r, g, b] = p.0.map(|v| v as f64 / 255.0);
            let [r, g, _] = saturated(r, g, b);
            let invert = |v: f64| 1.0 - EXPOSURE_GAIN * v;
            (invert(g) - 0.5 * invert(r)).max(0.0)
        })
        .collect();
    let (low, high) = stretch_limits(&raw);
    let data = raw
        .iter()
        .map(|v| ((v - low) / (high - low)).clamp(0.0, 1.0))
        .collect();
    Plane {
        width,
        height,
        data,
    }
}

/// The colour with its HSV saturation multiplied by [`SATURATION_GAIN`], hue and value kept:
/// every channel's distance below the largest grows by the same factor (the HSV round trip
/// written out; a saturation past 1 takes the smallest channel below 0).
fn saturated(r: f64, g: f64, b: f64) -> [f64; 3] {
    let max = r.max(g).max(b);
    [r, g, b].map(|c| max - SATURATION_GAIN * (max - c))
}

/// MATLAB's `stretchlim` at its default 1% and 99%: the values are binned to 256 levels in
/// [0, 1]; low is the first level whose cumulative share exceeds 1%, high the first that
/// reaches 99%; (0, 1) when they coincide.
fn stretch_limits(values: &[f64]) -> (f64, f64) {
    let mut counts = [0usize; 256];
    for v in values {
        counts[(v.clamp(0.0, 1.0) * 255.0).round() as usize] += 1;
    }
    let n = values.len() as f64;
    let mut cumulative = 0.0;
    let (mut low, mut high) = (None, None);
    for (level, count) in counts.iter().enumerate() {
        cumulative += *count as f64 / n;
        if low.is_none() && cumulative > 0.01 {
            low = Some(level);
        }
        if high.is_none() && cumulative >= 0.99 {
            high = Some(level);
        }
    }
    match (low, high) {
        (Some(l), Some(h)) if h > l => (l as f64 / 255.0, h as f64 / 255.0),
        _ => (0.0, 1.0),
    }
}

/// Σ |∇f|² over the pixels of a `size`² crop `f` where `keep` holds, with MATLAB's `gradient`:
/// half the difference of the two neighbours inside, the one-sided difference on the border.
fn gradient_squared_sum(f: &[f64], size: usize, keep: impl Fn(usize, usize) -> bool) -> f64 {
    let diff = |prev: usize, next: usize, at_edge: bool| {
        if at_edge {
            f[next] - f[prev]
        } else {
            0.5 * (f[next] - f[prev])
        }
    };
    let mut sum = 0.0;
    for row in 0..size {
        for col in 0..size {
            if !keep(row, col) {
                continue;
            }
            let k = row * size + col;
            let (l, r) = (k - col.min(1), k + usize::from(col + 1 < size));
            let (u, d) = (
                k - size * row.min(1),
                k + size * usize::from(row + 1 < size),
            );
            let gx = diff(l, r, col == 0 || col + 1 == size);
            let gy = diff(u, d, row == 0 || row + 1 == size);
            sum += gx * gx + gy * gy;
        }
    }
    sum
}

impl Plane {
    /// The `size`² crop whose first pixel is at MATLAB's 1-based (`x0`, `y0`), each pixel
    /// multiplied by `mask(row, col)`; `None` past the picture's edge.
    fn masked_crop(
        &self,
        x0: i64,
        y0: i64,
        size: usize,
        mask: impl Fn(usize, usize) -> bool,
    ) -> Option<Vec<f64>> {
        let (x0, y0) = (x0 - 1, y0 - 1);
        let fits = |start: i64, extent: usize| start >= 0 && start as usize + size <= extent;
        if !fits(x0, self.width) || !fits(y0, self.height) {
            return None;
        }
        let mut crop = Vec::with_capacity(size * size);
        for row in 0..size {
            for col in 0..size {
                let v = self.data[(y0 as usize + row) * self.width + x0 as usize + col];
                crop.push(if mask(row, col) { v } else { 0.0 });
            }
        }
        Some(crop)
    }

    /// `PeGSDiskPrep.m`'s G² of the disk at 1-based (x, y) of radius r: the crop from
    /// round(x − r), masked to the disk (offsets −r, −r + 1, … from the centre), Σ |∇|² within
    /// r − 1.
    fn disk_g2(&self, x: f64, y: f64, r: f64) -> Option<f64> {
        let size = (2.0 * r).floor() as usize + 1;
        let distance = |row: usize, col: usize| (row as f64 - r).hypot(col as f64 - r);
        let crop = self.masked_crop(
            (x - r).round() as i64,
            (y - r).round() as i64,
            size,
            |a, b| distance(a, b) <= r,
        )?;
        Some(gradient_squared_sum(&crop, size, |a, b| {
            distance(a, b) <= r - 1.0
        }))
    }

    /// `PeGSNeighbourFind.m`'s contact G² of the patch centred at 1-based (x, y): the
    /// (2 CR + 1)² crop masked within CR − 1, Σ |∇|² over the whole crop (the mask's own edge
    /// included, as there).
    fn patch_g2(&self, x: f64, y: f64) -> Option<f64> {
        let cr = CONTACT_PATCH_PX;
        let size = 2 * cr as usize + 1;
        let crop = self.masked_crop(
            (x - cr).round() as i64,
            (y - cr).round() as i64,
            size,
            |a, b| (a as f64 - cr).hypot(b as f64 - cr) <= cr - 1.0,
        )?;
        Some(gradient_squared_sum(&crop, size, |_, _| true))
    }
}

/// PeGS's recipe run at the reference's disks on its colour `photo`, scored against the
/// reference's `g2` and neighbour list.
pub fn score(photo: &DynamicImage, reference: &Reference) -> RecipeScore {
    let image = force_image(photo);
    let disks = &reference.disks;
    let (theirs, ours): (Vec<f64>, Vec<f64>) = disks
        .iter()
        .filter_map(|d| Some((d.g2?, image.disk_g2(d.x, d.y, d.r)?)))
        .unzip();
    let g2_spearman = (theirs.len() >= 5).then(|| spearman(&theirs, &ours));
    let contact_ceiling = reference.contacts.as_ref().and_then(|listed| {
        let mut scored = Vec::new();
        for (i, a) in disks.iter().enumerate() {
            for (j, b) in disks.iter().enumerate().skip(i + 1) {
                let d = (b.x - a.x).hypot(b.y - a.y);
                if d >= a.r + b.r + NEIGHBOUR_TOL_PX || d == 0.0 {
                    continue;
                }
                let (ux, uy) = ((b.x - a.x) / d, (b.y - a.y) / d);
                let (sa, sb) = (a.r - CONTACT_PATCH_PX, b.r - CONTACT_PATCH_PX);
                let evidence = [
                    image.patch_g2(a.x + sa * ux, a.y + sa * uy),
                    image.patch_g2(b.x - sb * ux, b.y - sb * uy),
                ];
                let weaker = evidence
                    .iter()
                    .map(|e| e.unwrap_or(0.0))
                    .fold(f64::INFINITY, f64::min);
                scored.push((weaker, listed.contains(&(i, j))));
            }
        }
        (!scored.is_empty() && !listed.is_empty()).then(|| best_threshold(scored, listed.len()))
    });
    RecipeScore {
        g2_spearman,
        contact_ceiling,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matlab_gradient_is_central_inside_and_one_sided_on_the_border() {
        // f = x² along a row of 4: gradient 1, 2, 4, 5 (one-sided, central, central, one-sided).
        let size = 4;
        let f: Vec<f64> = (0..size * size)
            .map(|k| ((k % size) as f64).powi(2))
            .collect();
        let first_row = gradient_squared_sum(&f, size, |row, _| row == 0);
        assert_eq!(first_row, 1.0 + 4.0 + 16.0 + 25.0);
    }

    #[test]
    fn stretch_limits_are_the_1st_and_99th_percentile_levels() {
        // 1000 values: ten at 0, ten at 1, the rest spread over 0.2–0.8.
        let mut values = vec![0.0; 10];
        values.extend(vec![1.0; 10]);
        values.extend((0..980).map(|k| 0.2 + 0.6 * k as f64 / 979.0));
        let (low, high) = stretch_limits(&values);
        assert!((low - 0.2).abs() < 0.01, "{low}");
        assert!((high - 0.8).abs() < 0.01, "{high}");
        assert_eq!(stretch_limits(&[0.5; 10]), (0.0, 1.0));
    }

    #[test]
    fn saturation_scales_each_channel_below_the_largest() {
        let [r, g, b] = saturated(1.0, 0.5, 0.0);
        assert_eq!(r, 1.0);
        assert!(
            (g - 0.35).abs() < 1e-12 && (b + 0.3).abs() < 1e-12,
            "{g} {b}"
        );
        assert_eq!(saturated(0.4, 0.4, 0.4), [0.4, 0.4, 0.4]);
    }

    #[test]
    fn a_disk_with_a_linear_ramp_has_the_ramps_g2_over_its_inner_pixels() {
        // I = 0.01 x over a 40 × 40 picture: |∇I|² = 1e-4 at every inner pixel of the disk
        // r = 10 at (20, 20) (1-based), so G² = 1e-4 × the pixels within r − 1.
        let plane = Plane {
            width: 40,
            height: 40,
            data: (0..1600).map(|k| 0.01 * (k % 40) as f64).collect(),
        };
        let inner = (0..21 * 21)
            .filter(|k| ((k / 21) as f64 - 10.0).hypot((k % 21) as f64 - 10.0) <= 9.0)
            .count();
        let g2 = plane.disk_g2(20.0, 20.0, 10.0).unwrap();
        assert!((g2 - 1e-4 * inner as f64).abs() < 1e-9, "{g2}");
        assert_eq!(plane.disk_g2(5.0, 20.0, 10.0), None);
    }

    #[test]
    fn the_contact_whose_patches_hold_fringes_is_the_one_the_threshold_keeps() {
        // Four disks of radius 25 in a row, each touching the next, on a grey photo with
        // stripes (period 4 px) only across the first contact: a reference listing that contact
        // alone is reproduced exactly, one listing the quiet last contact is not.
        use super::super::photos::RefDisk;
        let photo = image::RgbImage::from_fn(220, 100, |x, _| {
            let striped = (46..=64).contains(&x) && x % 4 < 2;
            image::Rgb([if striped { 200 } else { 120 }; 3])
        });
        let photo = DynamicImage::ImageRgb8(photo);
        let disks: Vec<RefDisk> = (0..4)
            .map(|k| RefDisk {
                x: 30.0 + 50.0 * k as f64,
                y: 50.0,
                r: 25.0,
                ..RefDisk::default()
            })
            .collect();
        let ceiling = |listed: (usize, usize)| {
            let reference = Reference {
                disks: disks.clone(),
                contacts: Some([listed].into_iter().collect()),
                ..Reference::default()
            };
            score(&photo, &reference).contact_ceiling.unwrap()
        };
        assert_eq!(ceiling((0, 1)), 1.0);
        assert!(ceiling((2, 3)) < 0.5);
    }
}
