//! The G² (gradient-squared) measure of a disk's photoelastic stress (Howell, Behringer &
//! Veje, PRL 82, 5241 (1999)): the fringe density grows with the load, and so does the mean
//! squared intensity gradient over the disk.

use crate::picture::GreyImage;

impl GreyImage {
    fn at(&self, col: usize, row: usize) -> f64 {
        self.data[row * self.width + col] as f64
    }

    /// |∇I|² at an interior pixel by the four-direction stencil
    ///
    /// G²_ij = ¼ [((I_{i−1,j} − I_{i+1,j})/2)² + ((I_{i,j−1} − I_{i,j+1})/2)²
    ///          + ((I_{i−1,j−1} − I_{i+1,j+1})/(2√2))² + ((I_{i+1,j−1} − I_{i−1,j+1})/(2√2))²],
    ///
    /// the mean of the squared derivatives along the two axes and the two diagonals, in
    /// (full scale)² per pixel²; for a smooth field it is ½|∇I|².
    ///
    /// ```
    /// # use photonet::picture::GreyImage;
    /// // A ramp of slope a = 0.01 per pixel along x: G² = a²/2.
    /// let (w, h) = (5, 5);
    /// let data = (0..w * h).map(|k| 0.01 * (k % w) as f32).collect();
    /// let image = GreyImage { width: w, height: h, data };
    /// assert!((image.gradient_squared(2, 2) - 0.5e-4).abs() < 1e-9);
    /// ```
    pub fn gradient_squared(&self, col: usize, row: usize) -> f64 {
        let (i, j) = (col, row);
        let half = |a: f64, b: f64| ((a - b) / 2.0).powi(2);
        let diag = |a: f64, b: f64| ((a - b) / (2.0 * std::f64::consts::SQRT_2)).powi(2);
        0.25 * (half(self.at(i - 1, j), self.at(i + 1, j))
            + half(self.at(i, j - 1), self.at(i, j + 1))
            + diag(self.at(i - 1, j - 1), self.at(i + 1, j + 1))
            + diag(self.at(i + 1, j - 1), self.at(i - 1, j + 1)))
    }

    /// The mean of the stencil over the pixels whose centres lie within `reach` of (x, y) and
    /// inside the image (the part of a disk cut by the image edge that shows); `None` without
    /// such a pixel.
    pub fn mean_g2_within(&self, x: f64, y: f64, reach: f64) -> Option<f64> {
        let (mut sum, mut count) = (0.0, 0usize);
        for (col, row) in self.pixels_within(x, y, reach) {
            sum += self.gradient_squared(col, row);
            count += 1;
        }
        (count > 0).then(|| sum / count as f64)
    }
}

/// Width of the rings of [`rim_band_px`], pixels.
const RING_PX: f64 = 0.5;
/// The rim band reaches at most this fraction of the smallest radius deep.
const RIM_BAND_MAX_DEPTH: f64 = 0.3;
/// A ring lies in the rim band while its G² exceeds the interior's this many times.
const RIM_BAND_RATIO: f64 = 2.0;

/// The width of the band inside the disks' rims whose G² the rim makes rather than the
/// stress: the blurred edge, an outline where the disk's side refracts light away, a chamfer;
/// pixels, 0 without one. The depth below the rim is cut into rings [`RING_PX`] wide; each ring
/// gets the median over the disks of each one's median G² in it, as does the interior (0.3 to
/// 0.6 r deep). The band ends below the deepest ring, at most [`RIM_BAND_MAX_DEPTH`] of the
/// smallest radius deep, whose G² exceeds [`RIM_BAND_RATIO`] times the interior's. Medians
/// over a ring keep out the contacts' fringes, which cover a few of its pixels. Only disks
/// whole in the picture count.
pub fn rim_band_px(stress: &GreyImage, disks: &[[f64; 3]]) -> f64 {
    let whole: Vec<[f64; 3]> = disks
        .iter()
        .copied()
        .filter(|&[x, y, r]| stress.holds_disk(x, y, r))
        .collect();
    let Some(r_min) = whole.iter().map(|d| d[2]).min_by(f64::total_cmp) else {
        return 0.0;
    };
    let rings = (RIM_BAND_MAX_DEPTH * r_min / RING_PX).floor() as usize;
    if rings == 0 {
        return 0.0;
    }
    let median = |values: &mut Vec<f64>| -> Option<f64> {
        (!values.is_empty()).then(|| {
            values.sort_unstable_by(f64::total_cmp);
            crate::detect::median(values)
        })
    };
    // Per ring (and the interior last), each disk's median G² there.
    let mut per_ring: Vec<Vec<f64>> = vec![Vec::new(); rings + 1];
    for &[x, y, r] in &whole {
        let mut values: Vec<Vec<f64>> = vec![Vec::new(); rings + 1];
        for (col, row) in stress.pixels_within(x, y, r) {
            let depth = r - (col as f64 + 0.5 - x).hypot(row as f64 + 0.5 - y);
            let ring = (depth / RING_PX) as usize;
            let slot = if ring < rings {
                ring
            } else if (0.3 * r..0.6 * r).contains(&depth) {
                rings
            } else {
                continue;
            };
            values[slot].push(stress.gradient_squared(col, row));
        }
        for (slot, mut v) in values.into_iter().enumerate() {
            if let Some(m) = median(&mut v) {
                per_ring[slot].push(m);
            }
        }
    }
    let Some(interior) = median(&mut per_ring[rings]) else {
        return 0.0;
    };
    (0..rings)
        .rev()
        .find(|&k| median(&mut per_ring[k]).is_some_and(|g| g > RIM_BAND_RATIO * interior))
        .map_or(0.0, |k| (k + 1) as f64 * RING_PX)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_image_has_no_gradient_and_g2_is_never_negative() {
        let image = GreyImage {
            width: 40,
            height: 40,
            data: vec![0.3; 1600],
        };
        assert_eq!(image.mean_g2_within(20.0, 20.0, 8.0), Some(0.0));
        let noisy = GreyImage {
            width: 40,
            height: 40,
            data: (0..1600)
                .map(|k| ((k * 7919) % 101) as f32 / 100.0)
                .collect(),
        };
        let g = noisy.mean_g2_within(20.0, 20.0, 8.0).unwrap();
        assert!(g > 0.0);
        assert!(noisy.holds_disk(20.0, 20.0, 10.0));
        assert!(!noisy.holds_disk(5.0, 20.0, 10.0), "cut by the edge");
        assert_eq!(noisy.mean_g2_within(20.0, 20.0, 0.0), None);
    }

    /// A disk of radius 20 px with a dark outline 3 px wide over its rim, on a picture with
    /// faint fringes inside: the band reaches the outline's inner edge (3 px and the ring
    /// past its blurred step); without the outline there is none.
    #[test]
    fn the_rim_band_spans_an_outline_and_only_an_outline() {
        let picture = |outline: f64| {
            let (w, h) = (60, 60);
            let data = (0..w * h)
                .map(|k| {
                    let (x, y) = ((k % w) as f64 + 0.5, (k / w) as f64 + 0.5);
                    let d = (x - 30.0).hypot(y - 30.0);
                    let inside = 0.5 + 0.05 * (x / 3.0).sin();
                    let level = if d > 20.0 {
                        0.9
                    } else if d > 20.0 - outline {
                        0.8 * inside
                    } else {
                        inside
                    };
                    level as f32
                })
                .collect();
            GreyImage {
                width: w,
                height: h,
                data,
            }
        };
        let disk = [[30.0, 30.0, 20.0]];
        let band = rim_band_px(&picture(3.0), &disk);
        assert!((3.0..=4.0).contains(&band), "{band}");
        assert!(rim_band_px(&picture(0.0), &disk) <= 1.0);
        assert_eq!(rim_band_px(&picture(3.0), &[]), 0.0);
    }
}
