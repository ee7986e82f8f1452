//! G² against known total force per disk: where the relation is linear, where it saturates.
//!
//! The variables are x = F (the disk's total force) and y = G² r² (r its radius in pixels; y/π
//! is G² summed over the disk's pixels), so that small and large disks of a bidisperse packing
//! share one line. Why F and not F/r: near a contact of force f the fringe order falls as
//! N ≈ ρ₁/ρ with the distance ρ (ρ₁ ∝ f is where N = 1, in pixels), so |∇I|² ∝ ρ₁²/ρ⁴ and its
//! sum over the disk is dominated by the innermost fringes the camera resolves, ρ ≳ √(ρ₁ b) for
//! a blur and pixel scale b: Σ|∇I|² ∝ ρ₁/b ∝ f, whatever the disk's size. (Scaling with F/r
//! would hold for a pattern resolved everywhere, which point contacts never give; on rendered
//! bidisperse packings at 40 px per diameter it ranked the pooled disks at 0.90, against 0.98
//! with F.) For one disk size this is a plain G²-against-F calibration.
//!
//! The samples are sorted by x and cut into [`BINS`] bins of equal count. Starting from the
//! three weakest bins, the linear range grows by one bin while that bin's mean y lies within
//! [`LINEAR_TOLERANCE`] (or [`SE_TOLERANCE`] standard errors of that mean, if larger: scatter
//! alone never ends the range) of the line fitted to the bin means before it; the lowest x of the
//! first bin left out is where G² saturates (more fringes than the pixels resolve, or the
//! intensity clipping). The line y = slope · x + intercept is then fitted to the samples in the
//! linear range, and the Spearman rank correlation of x and y measured there.

use crate::analysis::fit::LinearFit;

/// Bins of equal count.
pub const BINS: usize = 10;
/// Largest relative deviation of a bin mean from the extrapolated line…
pub const LINEAR_TOLERANCE: f64 = 0.05;
/// … unless the bin mean's own standard error is larger: then this many standard errors.
pub const SE_TOLERANCE: f64 = 3.0;

/// One disk of a calibration set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiskSample {
    /// True total force.
    pub force: f64,
    /// Measured G², (full scale)² per px².
    pub g2: f64,
    /// Radius, pixels.
    pub radius_px: f64,
}

impl DiskSample {
    /// x = F.
    pub fn x(&self) -> f64 {
        self.force
    }
    /// y = G² r².
    pub fn y(&self) -> f64 {
        self.g2 * self.radius_px * self.radius_px
    }
}

/// The fitted calibration: G² r² = slope · F + intercept in its linear range.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Calibration {
    /// The relation, in words.
    pub model: String,
    /// d(G² r²)/dF in the linear range.
    pub slope: f64,
    /// G² r² at zero force (background, noise).
    pub intercept: f64,
    /// Smallest and largest F of the linear range.
    pub linear_range: [f64; 2],
    /// F above which G² no longer grows linearly (`None`: linear throughout).
    pub saturation: Option<f64>,
    /// Spearman rank correlation of F and G² r² in the linear range.
    pub spearman: f64,
    /// Disks used.
    pub disks: usize,
}

/// The model string of [`Calibration`].
pub const MODEL: &str = "G2 r^2 = slope * F + intercept, r the radius in px";

impl Calibration {
    /// The force of a disk of radius `radius_px` with this G², extrapolated beyond the linear
    /// range, with whether it lies beyond saturation.
    pub fn force(&self, g2: f64, radius_px: f64) -> (f64, bool) {
        let f = ((g2 * radius_px * radius_px - self.intercept) / self.slope).max(0.0);
        let beyond = self.saturation.is_some_and(|limit| f > limit);
        (f, beyond)
    }
}

/// Ranks (1-based, ties averaged) of `values`.
fn ranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut rank = vec![0.0; values.len()];
    let mut k = 0;
    while k < order.len() {
        let mut end = k;
        while end + 1 < order.len() && values[order[end + 1]] == values[order[k]] {
            end += 1;
        }
        let average = (k + end) as f64 / 2.0 + 1.0;
        for &i in &order[k..=end] {
            rank[i] = average;
        }
        k = end + 1;
    }
    rank
}

/// Spearman's rank correlation: Pearson's correlation of the ranks. Written here because none of
/// the project's statistics crates offers it.
///
/// ```
/// # use photonet::stress::calibration::spearman;
/// assert!((spearman(&[1.0, 2.0, 3.0, 4.0], &[10.0, 20.0, 25.0, 100.0]) - 1.0).abs() < 1e-12);
/// assert!((spearman(&[1.0, 2.0, 3.0], &[3.0, 2.0, 1.0]) + 1.0).abs() < 1e-12);
/// ```
pub fn spearman(a: &[f64], b: &[f64]) -> f64 {
    let (ra, rb) = (ranks(a), ranks(b));
    let n = ra.len() as f64;
    let (ma, mb) = (ra.iter().sum::<f64>() / n, rb.iter().sum::<f64>() / n);
    let cov: f64 = ra.iter().zip(&rb).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = ra.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = rb.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt()
}

/// Calibrates from disks of known force; `None` with fewer than 3 samples per bin.
pub fn calibrate(disks: &[DiskSample]) -> Option<Calibration> {
    if disks.len() < 3 * BINS {
        return None;
    }
    let mut sorted: Vec<(f64, f64)> = disks.iter().map(|d| (d.x(), d.y())).collect();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    let per = sorted.len() / BINS;
    let bins: Vec<&[(f64, f64)]> = (0..BINS)
        .map(|b| {
            &sorted[b * per..if b + 1 == BINS {
                sorted.len()
            } else {
                (b + 1) * per
            }]
        })
        .collect();
    let mean = |s: &[(f64, f64)], k: usize| {
        s.iter()
            .map(|p| if k == 0 { p.0 } else { p.1 })
            .sum::<f64>()
            / s.len() as f64
    };
    let (bf, bg): (Vec<f64>, Vec<f64>) = bins.iter().map(|b| (mean(b, 0), mean(b, 1))).unzip();
    // Standard error of each bin's mean y.
    let se: Vec<f64> = bins
        .iter()
        .zip(&bg)
        .map(|(b, m)| {
            let var = b.iter().map(|p| (p.1 - m).powi(2)).sum::<f64>() / (b.len() - 1) as f64;
            (var / b.len() as f64).sqrt()
        })
        .collect();
    let mut linear = 3;
    while linear < BINS {
        let fit = LinearFit::new(&bf[..linear], &bg[..linear])?;
        let predicted = fit.intercept + fit.slope * bf[linear];
        let allowed = (LINEAR_TOLERANCE * predicted.abs()).max(SE_TOLERANCE * se[linear]);
        if fit.slope <= 0.0 || (bg[linear] - predicted).abs() > allowed {
            break;
        }
        linear += 1;
    }
    let in_range: Vec<(f64, f64)> = bins[..linear]
        .iter()
        .flat_map(|b| b.iter().copied())
        .collect();
    let (force, g2): (Vec<f64>, Vec<f64>) = in_range.iter().copied().unzip();
    let fit = LinearFit::new(&force, &g2)?;
    Some(Calibration {
        model: MODEL.to_string(),
        slope: fit.slope,
        intercept: fit.intercept,
        linear_range: [force[0], force[force.len() - 1]],
        saturation: (linear < BINS).then(|| bins[linear][0].0),
        spearman: spearman(&force, &g2),
        disks: disks.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A relation linear up to x = 6 and flat above is split there.
    #[test]
    fn finds_the_saturation_of_a_clipped_line() {
        let samples: Vec<DiskSample> = (0..200)
            .map(|k| {
                let x = k as f64 / 20.0;
                DiskSample {
                    force: x,
                    g2: 2.0 * x.min(6.0) + 0.1,
                    radius_px: 1.0,
                }
            })
            .collect();
        let c = calibrate(&samples).unwrap();
        assert!((c.slope - 2.0).abs() < 1e-9 && (c.intercept - 0.1).abs() < 1e-9);
        let sat = c.saturation.unwrap();
        assert!((5.5..=7.0).contains(&sat), "saturation at {sat}");
        assert!((c.spearman - 1.0).abs() < 1e-12);
        assert_eq!(c.force(4.1, 1.0), (2.0, false));
        assert!(c.force(100.0, 1.0).1, "beyond saturation");
    }

    /// Disks of two sizes whose G² follows the scaling G² r² = 3 F share one line.
    #[test]
    fn two_disk_sizes_share_the_scaled_line() {
        let samples: Vec<DiskSample> = (0..120)
            .map(|k| {
                let (f, r) = (0.1 + k as f64 / 40.0, if k % 2 == 0 { 10.0 } else { 14.0 });
                DiskSample {
                    force: f,
                    g2: 3.0 * f / (r * r),
                    radius_px: r,
                }
            })
            .collect();
        let c = calibrate(&samples).unwrap();
        assert!((c.slope - 3.0).abs() < 1e-9 && c.intercept.abs() < 1e-12);
        let (f, _) = c.force(3.0 * 2.0 / 196.0, 14.0);
        assert!((f - 2.0).abs() < 1e-9);
    }
}
