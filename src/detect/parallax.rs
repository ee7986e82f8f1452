//! The parallax of a lens that is not telecentric, measured on the picture's own disks.
//!
//! Seen from height H, the faces of a disk of thickness t appear offset by
//! **u** = k (**c** − **p**₀) pixels, k = t/H, where **c** is the disk's centre in the picture and
//! **p**₀ the principal point. Each disk's offset is fitted to its outline
//! ([`super::refine::face_offset`]); k and **p**₀ follow from u_x = k x − a, u_y = k y − b
//! (**p**₀ = (a, b)/k), solved by least squares with Tukey's biweight on the residuals' lengths,
//! each disk's **u** taken with the sign that points away from **p**₀ (the fit cannot tell **u**
//! from −**u**). Hand-written: a three-parameter robust regression.

use super::hough::Circle;
use super::refine;
use crate::picture::GreyImage;
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The offset between a disk's near and far faces: **u** = k (**c** − **p**₀) pixels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Parallax {
    /// k: pixels of offset per pixel of distance from the principal point (t/H).
    pub per_px: f64,
    /// **p**₀, the principal point, pixels.
    pub centre: [f64; 2],
}

/// Fewest disks with a fitted offset to measure the parallax from.
const MIN_DISKS: usize = 8;
/// The parallax is used where it moves the outline of a tenth of the disks by at least this
/// many pixels (|**u**|/2): below it, a sharp rim's tolerance (≥ 1 px) covers it.
const MIN_BULGE_PX: f64 = 1.0;
/// The principal point must lie within the picture widened by this fraction of its size on each
/// side (a cropped picture moves it off the centre, not far outside).
const CENTRE_SLACK: f64 = 0.5;
/// The fit must explain this fraction of the offsets' variance.
const MIN_EXPLAINED: f64 = 0.3;

impl Parallax {
    /// A telecentric view: the faces coincide.
    pub const NONE: Parallax = Parallax {
        per_px: 0.0,
        centre: [0.0, 0.0],
    };

    /// **u** at a disk centred at (x, y), pixels.
    pub fn offset(&self, x: f64, y: f64) -> [f64; 2] {
        [
            self.per_px * (x - self.centre[0]),
            self.per_px * (y - self.centre[1]),
        ]
    }

    /// The most the outline of a disk at (x, y) lies outside its mid-plane circle, along **u**:
    /// |**u**|/2, pixels.
    pub fn largest_bulge(&self, x: f64, y: f64) -> f64 {
        let [ux, uy] = self.offset(x, y);
        0.5 * ux.hypot(uy)
    }

    /// How far the outline of a disk at (x, y) lies outside its mid-plane circle along the
    /// unit direction **n** = (cos θ, sin θ): |**u**·**n**|/2, pixels.
    pub fn bulge(&self, x: f64, y: f64, (cos, sin): (f64, f64)) -> f64 {
        let [ux, uy] = self.offset(x, y);
        0.5 * (ux * cos + uy * sin).abs()
    }
}

/// The parallax of `image` from its disks (`neighbours[k]`: the disks near disk k), rim points
/// falling at least `min_fall`; `None` where it is too small to matter or the offsets do not
/// follow the model.
pub fn measure(
    image: &GreyImage,
    disks: &[Circle],
    neighbours: &[Vec<Circle>],
    min_fall: f64,
) -> Option<Parallax> {
    let offsets: Vec<(Circle, [f64; 2])> = disks
        .par_iter()
        .zip(neighbours.par_iter())
        .filter_map(|(&c, n)| refine::face_offset(image, c, n, min_fall).map(|u| (c, u)))
        .collect();
    let fit = regress(&offsets, [image.width as f64, image.height as f64])?;
    let mut bulges: Vec<f64> = disks.iter().map(|c| fit.largest_bulge(c.x, c.y)).collect();
    bulges.sort_unstable_by(f64::total_cmp);
    (bulges[(bulges.len() * 9) / 10] >= MIN_BULGE_PX).then_some(fit)
}

/// u = k (c − p₀) through the disks' offsets, robustly; `None` without a positive k, with the
/// principal point far outside the picture (`size`, pixels) or a fit that explains too little.
fn regress(offsets: &[(Circle, [f64; 2])], size: [f64; 2]) -> Option<Parallax> {
    if offsets.len() < MIN_DISKS {
        return None;
    }
    let n = offsets.len() as f64;
    let mut centre = [
        offsets.iter().map(|o| o.0.x).sum::<f64>() / n,
        offsets.iter().map(|o| o.0.y).sum::<f64>() / n,
    ];
    let mut fit = None;
    let mut scale = f64::INFINITY;
    for _ in 0..20 {
        let aligned: Vec<(Circle, [f64; 2])> = offsets
            .iter()
            .map(|&(c, u)| (c, away_from(centre, c, u)))
            .collect();
        let mut a = Matrix3::<f64>::zeros();
        let mut b = Vector3::<f64>::zeros();
        for o in &aligned {
            let w = match &fit {
                Some(p) => {
                    let e = misfit(p, o) / (refine::TUKEY_C * scale);
                    if e >= 1.0 {
                        continue;
                    }
                    (1.0 - e * e).powi(2)
                }
                None => 1.0,
            };
            let (c, u) = o;
            for (row, value) in [
                (Vector3::new(c.x, -1.0, 0.0), u[0]),
                (Vector3::new(c.y, 0.0, -1.0), u[1]),
            ] {
                a += w * row * row.transpose();
                b += w * row * value;
            }
        }
        let p = a.lu().solve(&b)?;
        let mut residuals: Vec<f64> = aligned.iter().map(|o| misfit(&p, o)).collect();
        residuals.sort_unstable_by(f64::total_cmp);
        scale = (1.4826 * residuals[residuals.len() / 2]).max(0.1);
        if p[0] <= 0.0 {
            return None;
        }
        let moved = (p[1] / p[0] - centre[0]).hypot(p[2] / p[0] - centre[1]);
        centre = [p[1] / p[0], p[2] / p[0]];
        fit = Some(p);
        if moved < 0.01 {
            break;
        }
    }
    let p = fit?;
    let inside = (0..2)
        .all(|k| centre[k] > -CENTRE_SLACK * size[k] && centre[k] < (1.0 + CENTRE_SLACK) * size[k]);
    // The variance explained, over the offsets the fit keeps (|e| < 3 scales).
    let (mut total, mut left) = (0.0, 0.0);
    for &(c, u) in offsets {
        let u = away_from(centre, c, u);
        let e = misfit(&p, &(c, u));
        if e < 3.0 * scale {
            total += u[0] * u[0] + u[1] * u[1];
            left += e * e;
        }
    }
    (inside && total > 0.0 && left <= (1.0 - MIN_EXPLAINED) * total).then_some(Parallax {
        per_px: p[0],
        centre,
    })
}

/// The offset `u` of the disk `c`, or −`u`, whichever points away from `centre`.
fn away_from(centre: [f64; 2], c: Circle, u: [f64; 2]) -> [f64; 2] {
    if u[0] * (c.x - centre[0]) + u[1] * (c.y - centre[1]) < 0.0 {
        [-u[0], -u[1]]
    } else {
        u
    }
}

/// |**u** − (k **c** − (a, b))| for the parameters p = (k, a, b).
fn misfit(p: &Vector3<f64>, (c, u): &(Circle, [f64; 2])) -> f64 {
    (u[0] - (p[0] * c.x - p[1])).hypot(u[1] - (p[0] * c.y - p[2]))
}

#[cfg(test)]
mod tests {
    use super::super::disks::{detect, RadiusRange, Region};
    use super::super::hough::Foreground;
    use super::super::test_pictures::covered;
    use super::*;

    /// A 7 × 5 grid of separate disks of radius 20, 56 px apart, each seen as the hull of its
    /// two faces offset by k (c − p₀) with p₀ = (180, 140), off the picture's centre: the mid-
    /// planes' centres and the picture.
    fn grid_in_parallax(k: f64) -> (Vec<[f64; 2]>, GreyImage) {
        let centres: Vec<[f64; 2]> = (0..35)
            .map(|n| [42.0 + 56.0 * (n % 7) as f64, 38.0 + 56.0 * (n / 7) as f64])
            .collect();
        let truth = Parallax {
            per_px: k,
            centre: [180.0, 140.0],
        };
        let image = covered(420, 300, 4, |x, y| {
            centres.iter().any(|c| {
                let [ux, uy] = truth.offset(c[0], c[1]);
                let (hx, hy) = (0.5 * ux, 0.5 * uy);
                let (dx, dy) = (x - c[0], y - c[1]);
                let len2 = hx * hx + hy * hy;
                let t = if len2 > 0.0 {
                    ((dx * hx + dy * hy) / len2).clamp(-1.0, 1.0)
                } else {
                    0.0
                };
                (dx - t * hx).hypot(dy - t * hy) <= 20.0
            })
        });
        (centres, image)
    }

    fn found(image: &GreyImage) -> super::super::disks::Detection {
        let class = RadiusRange {
            min: 16.0,
            max: 26.0,
        };
        detect(
            image,
            &[class],
            Region::Everything,
            Foreground::LocalMean,
            true,
        )
        .unwrap()
    }

    #[test]
    fn the_parallax_is_measured_and_the_disks_mid_planes_are_found() {
        // Offsets up to 9 px (the corners are 230 px from p₀): read without the parallax, the
        // disks' centres sit up to 4.6 px off and their radii 3.3 px large (measured).
        let (centres, image) = grid_in_parallax(0.04);
        let d = found(&image);
        let p = d.parallax.expect("a parallax");
        assert!((p.per_px - 0.04).abs() < 0.004, "{p:?}");
        assert!(
            (p.centre[0] - 180.0).hypot(p.centre[1] - 140.0) < 10.0,
            "{p:?}"
        );
        assert_eq!(d.disks.len(), centres.len());
        for c in &centres {
            let disk = d
                .disks
                .iter()
                .map(|k| k.circle)
                .min_by(|a, b| {
                    let da = (a.x - c[0]).hypot(a.y - c[1]);
                    da.total_cmp(&(b.x - c[0]).hypot(b.y - c[1]))
                })
                .unwrap();
            assert!(
                (disk.x - c[0]).hypot(disk.y - c[1]) < 0.3,
                "{c:?}: {disk:?}"
            );
            assert!((disk.r - 20.0).abs() < 0.5, "{c:?}: {disk:?}");
        }
    }

    #[test]
    fn a_telecentric_picture_has_no_parallax() {
        let (centres, image) = grid_in_parallax(0.0);
        let d = found(&image);
        assert_eq!(d.parallax, None);
        assert_eq!(d.disks.len(), centres.len());
    }
}
