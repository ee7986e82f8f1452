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
}
