//! A disk's G² shared out among its contacts.
//!
//! Each pixel of the disk (within its radius minus the margin) goes to the contact point nearest
//! to it, and the share S_c of contact c is the sum of the four-direction stencil G² over its
//! pixels, in (full scale)². One number per disk (its mean G²) cannot tell one strong contact
//! from several moderate ones, and where the camera does not resolve the fringes near a contact
//! (20 px per diameter and below) the share grows faster than the contact force (S_c ∝ f_c^{1/α}
//! with 1/α between 1, fringes resolved, and 2, none resolved): summing S_c^α over the contacts
//! then follows the total force, where the disk's mean G² follows Σ f_c^{1/α}
//! ([`crate::stress::calibration`] fits α).

use crate::picture::GreyImage;

/// A disk's G² shared among its contacts.
#[derive(Clone, Debug, PartialEq)]
pub struct Shares {
    /// S_c of each contact point, (full scale)²; one sum, the whole disk's, without contacts.
    pub sums: Vec<f64>,
    /// Pixels summed.
    pub pixels: usize,
}

impl Shares {
    /// The disk's mean G², (full scale)² per px² (0 without pixels).
    pub fn mean(&self) -> f64 {
        if self.pixels == 0 {
            0.0
        } else {
            self.sums.iter().sum::<f64>() / self.pixels as f64
        }
    }
}

/// The shares of the disk at (x, y) among `points`, over the pixels within `reach` of its centre
/// (the disk's radius minus the margin).
pub fn shares(image: &GreyImage, x: f64, y: f64, reach: f64, points: &[[f64; 2]]) -> Shares {
    let mut sums = vec![0.0; points.len().max(1)];
    let mut pixels = 0;
    for (col, row) in image.pixels_within(x, y, reach) {
        pixels += 1;
        let (px, py) = (col as f64 + 0.5, row as f64 + 0.5);
        let nearest = points
            .iter()
            .map(|q| (q[0] - px).powi(2) + (q[1] - py).powi(2))
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map_or(0, |(k, _)| k);
        sums[nearest] += image.gradient_squared(col, row);
    }
    Shares { sums, pixels }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A gradient confined to the right half of a disk goes to the contact on the right; the
    /// shares add up to the disk's G² sum.
    #[test]
    fn each_pixel_goes_to_its_nearest_contact() {
        let (w, h) = (41, 41);
        let data = (0..w * h)
            .map(|k| {
                let col = k % w;
                if col > 25 {
                    0.02 * ((col * 7 + k / w * 3) % 5) as f32
                } else {
                    0.5
                }
            })
            .collect();
        let image = GreyImage {
            width: w,
            height: h,
            data,
        };
        let s = shares(&image, 20.5, 20.5, 15.0, &[[5.5, 20.5], [35.5, 20.5]]).sums;
        assert_eq!(s[0], 0.0);
        assert!(s[1] > 0.0);
        let whole = shares(&image, 20.5, 20.5, 15.0, &[]);
        assert!((whole.sums[0] - s[1]).abs() < 1e-12);
        let mean = image.mean_g2_within(20.5, 20.5, 15.0).unwrap();
        assert!((whole.mean() - mean).abs() < 1e-12);
    }
}
