//! The force measure of a disk against its known total force: the measure's exponents, where
//! the relation is linear, where it saturates.
//!
//! The measure is y = (r^β Σ_c S_c^α)^γ ([`measure`]), S_c the G² shares of the disk's contacts
//! ([`crate::stress::shares`]) and r its radius in pixels, against x = F, the disk's total force.
//! With α = γ = 1 and β = 0 it is the disk's G² sum, π r² times its mean G² (up to the margin).
//! Why F
//! and not F/r: near a contact of force f the fringe order falls as N ≈ ρ₁/ρ with the distance
//! ρ (ρ₁ ∝ f is where N = 1, in pixels), so |∇I|² ∝ ρ₁²/ρ⁴ and its sum over the disk is dominated
//! by the innermost fringes the camera resolves, ρ ≳ √(ρ₁ b) for a blur and pixel scale b:
//! Σ|∇I|² ∝ ρ₁/b ∝ f, whatever the disk's size. (Scaling with F/r would hold for a pattern
//! resolved everywhere, which point contacts never give; on rendered bidisperse packings at 40 px
//! per diameter it ranked the pooled disks at 0.90, against 0.98 with F.) α < 1 weighs a disk's
//! contacts more evenly: a share is a noisy measure of its own contact's force (its pixels also
//! see the fringes of the other contacts), and at a given G² sum a disk with more loaded
//! contacts carries more force. β absorbs what is left of the disk size's effect at coarse
//! resolution.
//!
//! α on [`ALPHAS`] and β on [`BETAS`] (β = 0 alone when every disk has nearly the same radius)
//! are the pair whose r^β Σ_c S_c^α ranks the samples' forces best (Spearman; the first on the
//! lists among equals). γ on [`GAMMAS`], which changes no rank, is the power that makes the
//! weaker half of the bin means most nearly a line (Pearson's r of bin-mean x and y): the
//! samples are sorted by x and cut into [`BINS`] bins of equal count. Starting from the three
//! weakest bins, the linear range then grows by one bin while that bin's mean y lies within
//! [`LINEAR_TOLERANCE`] (or [`SE_TOLERANCE`] standard errors of that mean, if larger: scatter
//! alone never ends the range) of the line fitted to the bin means before it; the lowest x of
//! the first bin left out is where G² saturates (more fringes than the pixels resolve, or the
//! intensity clipping). The line y = slope · x + intercept is fitted to the samples in the
//! linear range, and the Spearman rank correlation of x and y measured there.

use crate::analysis::fit::LinearFit;
use crate::picture::Channel;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Bins of equal count.
pub const BINS: usize = 10;
/// Largest relative deviation of a bin mean from the extrapolated line…
pub const LINEAR_TOLERANCE: f64 = 0.05;
/// … unless the bin mean's own standard error is larger: then this many standard errors.
pub const SE_TOLERANCE: f64 = 3.0;

/// The exponents α tried, from 1 (the disk's G² sum) down.
pub const ALPHAS: [f64; 13] = [
    1.0, 0.95, 0.9, 0.85, 0.8, 0.75, 0.7, 0.65, 0.6, 0.55, 0.5, 0.45, 0.4,
];
/// The exponents β tried, from 0 outwards.
pub const BETAS: [f64; 7] = [0.0, -0.25, 0.25, -0.5, 0.5, -0.75, -1.0];
/// The powers γ tried, from 1 up.
pub const GAMMAS: [f64; 11] = [1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7, 1.8, 1.9, 2.0];
/// β is fitted only when the largest radius exceeds the smallest by more than this factor.
pub const SIZES_DIFFER: f64 = 1.1;

/// A disk's force measure y = (r^β Σ_c S_c^α)^γ, in (full scale)^{2αγ} px^{βγ}: `shares` the G²
/// sums S_c of its contacts ((full scale)², [`crate::stress::shares`]), `radius_px` its radius r.
///
/// ```
/// # use photonet::stress::calibration::measure;
/// assert_eq!(measure(&[4.0, 9.0], 2.0, 0.5, 1.0, 2.0), 100.0);
/// ```
pub fn measure(shares: &[f64], radius_px: f64, alpha: f64, beta: f64, gamma: f64) -> f64 {
    let sum: f64 = shares.iter().map(|s| s.max(0.0).powf(alpha)).sum();
    (radius_px.powf(beta) * sum).powf(gamma)
}

/// One disk of a calibration set.
#[derive(Clone, Debug, PartialEq)]
pub struct DiskSample {
    /// True total force.
    pub force: f64,
    /// G² shares of its contacts, (full scale)².
    pub shares: Vec<f64>,
    /// Radius, pixels.
    pub radius_px: f64,
}

/// The gradient stencil of G² ([`crate::stress::g2`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Stencil {
    /// The mean of the squared differences along the two axes and the two diagonals.
    FourDirection,
}

/// How a disk's G² is shared among its contacts ([`crate::stress::shares`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SharesRule {
    /// Each pixel to the contact point nearest to it.
    NearestContact,
}

/// Everything the measure of a disk depends on besides its pixels: a calibration applies only
/// where these are the same.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeasureSettings {
    /// Pixels next to the rim left out of each disk's G².
    pub margin_px: f64,
    /// The channel of the stress picture.
    pub channel: Channel,
    /// The gradient stencil.
    pub stencil: Stencil,
    /// The rule that shares G² among the contacts.
    pub shares: SharesRule,
}

impl MeasureSettings {
    /// This version's stencil and shares rule with `margin_px` and `channel`.
    pub fn new(margin_px: f64, channel: Channel) -> MeasureSettings {
        MeasureSettings {
            margin_px,
            channel,
            stencil: Stencil::FourDirection,
            shares: SharesRule::NearestContact,
        }
    }
}

/// Why a calibration file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    /// The file cannot be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// Not a calibration, or one with bad values.
    #[error("{path}: not a calibration file: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// Written by another version: another model, or no record of its settings.
    #[error("{path}: a calibration of another version ({what}); run photonet calibrate again")]
    Outdated {
        /// The file.
        path: PathBuf,
        /// What differs.
        what: String,
    },
    /// Made with other settings than those it would be applied with.
    #[error(
        "{path} was made with {setting} = {made}, but this run uses {used}: use the same \
         setting or calibrate again"
    )]
    Mismatch {
        /// The file.
        path: PathBuf,
        /// The setting's name.
        setting: &'static str,
        /// Its value in the calibration.
        made: String,
        /// Its value in this run.
        used: String,
    },
}

/// The fitted calibration: (r^β Σ_c S_c^α)^γ = slope · F + intercept in its linear range.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Calibration {
    /// The relation, in words (must be [`MODEL`]).
    pub model: String,
    /// The settings the measure was computed with.
    pub settings: MeasureSettings,
    /// α, the exponent of each contact's share.
    pub alpha: f64,
    /// β, the exponent of the radius.
    pub beta: f64,
    /// γ, the power of the whole.
    pub gamma: f64,
    /// dy/dF in the linear range.
    pub slope: f64,
    /// y at zero force (background, noise).
    pub intercept: f64,
    /// Smallest and largest F of the linear range.
    pub linear_range: [f64; 2],
    /// F above which G² no longer grows linearly (`None`: linear throughout).
    pub saturation: Option<f64>,
    /// Spearman rank correlation of F and y in the linear range.
    pub spearman: f64,
    /// Disks used.
    pub disks: usize,
}

/// The model string of [`Calibration`].
pub const MODEL: &str = "(r^beta * sum over contacts c of S_c^alpha)^gamma = slope * F + \
intercept, S_c the G2 summed over the disk's pixels nearest contact c, r the radius in px";

impl Calibration {
    /// Reads a calibration file written by `photonet calibrate`, refusing one of another model
    /// or version, or with a slope that is not positive or values that are not finite.
    pub fn load(path: &Path) -> Result<Calibration, CalibrationError> {
        let text = std::fs::read_to_string(path).map_err(|source| CalibrationError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let invalid = |message: String| CalibrationError::Invalid {
            path: path.to_path_buf(),
            message,
        };
        let value: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| invalid(e.to_string()))?;
        let model = value.get("model").and_then(|m| m.as_str()).unwrap_or("");
        let outdated = |what: String| CalibrationError::Outdated {
            path: path.to_path_buf(),
            what,
        };
        if model != MODEL {
            return Err(outdated(format!("model \"{model}\"")));
        }
        if value.get("settings").is_none() {
            return Err(outdated("no record of its G² settings".to_string()));
        }
        let cal: Calibration = serde_json::from_value(value).map_err(|e| invalid(e.to_string()))?;
        let finite = [
            cal.alpha,
            cal.beta,
            cal.gamma,
            cal.intercept,
            cal.settings.margin_px,
        ]
        .iter()
        .all(|v| v.is_finite());
        if !(cal.slope > 0.0 && cal.slope.is_finite() && finite) {
            return Err(invalid(
                "the slope must be > 0 and every value finite".to_string(),
            ));
        }
        Ok(cal)
    }

    /// Refuses to apply this calibration (read from `path`) to a measure computed with `used`.
    pub fn check_applies(
        &self,
        path: &Path,
        used: &MeasureSettings,
    ) -> Result<(), CalibrationError> {
        let made = &self.settings;
        let mismatch = |setting, made: String, used: String| {
            Err(CalibrationError::Mismatch {
                path: path.to_path_buf(),
                setting,
                made,
                used,
            })
        };
        if (made.margin_px - used.margin_px).abs() > 1e-9 {
            return mismatch(
                "margin_px",
                made.margin_px.to_string(),
                used.margin_px.to_string(),
            );
        }
        if made.channel != used.channel {
            return mismatch(
                "channel",
                format!("{:?}", made.channel).to_lowercase(),
                format!("{:?}", used.channel).to_lowercase(),
            );
        }
        if made.stencil != used.stencil || made.shares != used.shares {
            return mismatch(
                "stencil and shares rule",
                format!("{:?}/{:?}", made.stencil, made.shares),
                format!("{:?}/{:?}", used.stencil, used.shares),
            );
        }
        Ok(())
    }

    /// The force of a disk of radius `radius_px` with these contact shares, extrapolated beyond
    /// the linear range, with whether it lies beyond saturation.
    pub fn force(&self, shares: &[f64], radius_px: f64) -> (f64, bool) {
        self.force_of(self.measure(shares, radius_px))
    }

    /// This calibration's [`measure`] of a disk.
    pub fn measure(&self, shares: &[f64], radius_px: f64) -> f64 {
        measure(shares, radius_px, self.alpha, self.beta, self.gamma)
    }

    /// The force of a disk with measure `y`, with whether it lies beyond saturation.
    pub fn force_of(&self, y: f64) -> (f64, bool) {
        let f = ((y - self.intercept) / self.slope).max(0.0);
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

/// Spearman's rank correlation: Pearson's correlation of the ranks. The ranks are written here
/// because statrs's (`OrderStatistics::ranks`) panics on a NaN, where these sort it last.
///
/// ```
/// # use photonet::stress::calibration::spearman;
/// assert!((spearman(&[1.0, 2.0, 3.0, 4.0], &[10.0, 20.0, 25.0, 100.0]) - 1.0).abs() < 1e-12);
/// assert!((spearman(&[1.0, 2.0, 3.0], &[3.0, 2.0, 1.0]) + 1.0).abs() < 1e-12);
/// ```
pub fn spearman(a: &[f64], b: &[f64]) -> f64 {
    pearson(&ranks(a), &ranks(b))
}

/// Pearson's correlation coefficient.
fn pearson(ra: &[f64], rb: &[f64]) -> f64 {
    let n = ra.len() as f64;
    let (ma, mb) = (ra.iter().sum::<f64>() / n, rb.iter().sum::<f64>() / n);
    let cov: f64 = ra.iter().zip(rb).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = ra.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = rb.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt()
}

/// Calibrates from disks of known force, measured with `settings`; `None` with fewer than 3
/// samples per bin.
pub fn calibrate(disks: &[DiskSample], settings: MeasureSettings) -> Option<Calibration> {
    if disks.len() < 3 * BINS {
        return None;
    }
    let (r_min, r_max) = disks.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), d| {
        (lo.min(d.radius_px), hi.max(d.radius_px))
    });
    let betas: &[f64] = if r_max > SIZES_DIFFER * r_min {
        &BETAS
    } else {
        &[0.0]
    };
    // The exponents that rank the forces best …
    let force: Vec<f64> = disks.iter().map(|d| d.force).collect();
    let mut best = (f64::NEG_INFINITY, 1.0, 0.0);
    for &alpha in &ALPHAS {
        for &beta in betas {
            let y: Vec<f64> = disks
                .iter()
                .map(|d| measure(&d.shares, d.radius_px, alpha, beta, 1.0))
                .collect();
            let rank = spearman(&force, &y);
            if rank > best.0 + 1e-12 {
                best = (rank, alpha, beta);
            }
        }
    }
    let (_, alpha, beta) = best;
    // … and the power that makes the weaker half of the bin means most nearly a line.
    let mut straightest = (f64::NEG_INFINITY, 1.0);
    for &gamma in &GAMMAS {
        let sorted = sorted_samples(disks, alpha, beta, gamma);
        let (bf, bg) = bin_means(&bins(&sorted)[..BINS / 2]);
        let r = pearson(&bf, &bg);
        if r > straightest.0 + 1e-12 {
            straightest = (r, gamma);
        }
    }
    let gamma = straightest.1;
    fit(
        &sorted_samples(disks, alpha, beta, gamma),
        alpha,
        beta,
        gamma,
        settings,
    )
}

/// (F, y) of every sample, sorted by F.
fn sorted_samples(disks: &[DiskSample], alpha: f64, beta: f64, gamma: f64) -> Vec<(f64, f64)> {
    let mut sorted: Vec<(f64, f64)> = disks
        .iter()
        .map(|d| (d.force, measure(&d.shares, d.radius_px, alpha, beta, gamma)))
        .collect();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    sorted
}

/// [`BINS`] bins of equal count (the last takes the remainder).
fn bins(sorted: &[(f64, f64)]) -> Vec<&[(f64, f64)]> {
    let per = sorted.len() / BINS;
    (0..BINS)
        .map(|b| {
            let end = if b + 1 == BINS {
                sorted.len()
            } else {
                (b + 1) * per
            };
            &sorted[b * per..end]
        })
        .collect()
}

/// The mean x and mean y of each bin.
fn bin_means(bins: &[&[(f64, f64)]]) -> (Vec<f64>, Vec<f64>) {
    bins.iter()
        .map(|b| {
            let n = b.len() as f64;
            (
                b.iter().map(|p| p.0).sum::<f64>() / n,
                b.iter().map(|p| p.1).sum::<f64>() / n,
            )
        })
        .unzip()
}

/// The calibration of the measure with exponents `alpha`, `beta` and `gamma` from its samples
/// sorted by F: its linear range and the line fitted there.
fn fit(
    sorted: &[(f64, f64)],
    alpha: f64,
    beta: f64,
    gamma: f64,
    settings: MeasureSettings,
) -> Option<Calibration> {
    let bins = bins(sorted);
    let (bf, bg) = bin_means(&bins);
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
    let (force, y): (Vec<f64>, Vec<f64>) = in_range.iter().copied().unzip();
    let fit = LinearFit::new(&force, &y)?;
    Some(Calibration {
        model: MODEL.to_string(),
        settings,
        alpha,
        beta,
        gamma,
        slope: fit.slope,
        intercept: fit.intercept,
        linear_range: [force[0], force[force.len() - 1]],
        saturation: (linear < BINS).then(|| bins[linear][0].0),
        spearman: spearman(&force, &y),
        disks: sorted.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> MeasureSettings {
        MeasureSettings::new(1.0, Channel::Gray)
    }

    #[test]
    fn a_calibration_is_refused_where_its_settings_differ_or_it_is_of_another_version() {
        let samples: Vec<DiskSample> = (1..=60)
            .map(|k| DiskSample {
                force: k as f64,
                shares: vec![2.0 * k as f64],
                radius_px: 10.0,
            })
            .collect();
        let cal = calibrate(&samples, settings()).unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("calibration.json");
        std::fs::write(&path, serde_json::to_string(&cal).unwrap()).unwrap();
        let read = Calibration::load(&path).unwrap();
        assert!(read.check_applies(&path, &settings()).is_ok());
        let err = read
            .check_applies(&path, &MeasureSettings::new(3.0, Channel::Gray))
            .unwrap_err()
            .to_string();
        assert!(err.contains("margin_px = 1, but this run uses 3"), "{err}");
        let err = read
            .check_applies(&path, &MeasureSettings::new(1.0, Channel::Green))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("channel = gray, but this run uses green"),
            "{err}"
        );
        // A file of the version before settings were recorded.
        let mut old = serde_json::to_value(&cal).unwrap();
        old.as_object_mut().unwrap().remove("settings");
        std::fs::write(&path, old.to_string()).unwrap();
        let err = Calibration::load(&path).unwrap_err().to_string();
        assert!(err.contains("no record of its G² settings"), "{err}");
    }

    /// A relation linear up to x = 6 and flat above is split there.
    #[test]
    fn finds_the_saturation_of_a_clipped_line() {
        let samples: Vec<DiskSample> = (0..200)
            .map(|k| {
                let x = k as f64 / 20.0;
                DiskSample {
                    force: x,
                    shares: vec![2.0 * x.min(6.0) + 0.1],
                    radius_px: 1.0,
                }
            })
            .collect();
        let c = calibrate(&samples, settings()).unwrap();
        assert_eq!((c.alpha, c.beta, c.gamma), (1.0, 0.0, 1.0));
        assert!((c.slope - 2.0).abs() < 1e-9 && (c.intercept - 0.1).abs() < 1e-9);
        let sat = c.saturation.unwrap();
        assert!((5.5..=7.0).contains(&sat), "saturation at {sat}");
        assert!((c.spearman - 1.0).abs() < 1e-12);
        assert_eq!(c.force(&[4.1], 1.0), (2.0, false));
        assert!(c.force(&[100.0], 1.0).1, "beyond saturation");
    }

    /// Disks with one to four contacts whose shares grow as the square of the contact force:
    /// α = ½ recovers the total force exactly, where the plain G² sum (α = 1) ranks it worse.
    #[test]
    fn alpha_undoes_shares_that_grow_as_the_squared_contact_force() {
        let samples: Vec<DiskSample> = (0..300u64)
            .map(|k| {
                let contacts = 1 + (k % 4) as usize;
                let f: Vec<f64> = (0..contacts)
                    .map(|c| 0.1 + ((k * 7919 + c as u64 * 104_729) % 1000) as f64 / 500.0)
                    .collect();
                DiskSample {
                    force: f.iter().sum(),
                    shares: f.iter().map(|f| 5.0 * f * f).collect(),
                    radius_px: 10.0,
                }
            })
            .collect();
        let c = calibrate(&samples, settings()).unwrap();
        assert_eq!((c.alpha, c.beta, c.gamma), (0.5, 0.0, 1.0));
        assert!((c.slope - 5f64.sqrt()).abs() < 1e-9 && c.intercept.abs() < 1e-9);
        let force: Vec<f64> = samples.iter().map(|d| d.force).collect();
        let plain: Vec<f64> = samples
            .iter()
            .map(|d| measure(&d.shares, d.radius_px, 1.0, 0.0, 1.0))
            .collect();
        assert!(spearman(&force, &plain) < 0.99);
    }

    /// A measure that grows as √F is squared (γ = 2) to a line over the whole range.
    #[test]
    fn gamma_straightens_a_concave_relation() {
        let samples: Vec<DiskSample> = (1..=200)
            .map(|k| DiskSample {
                force: k as f64,
                shares: vec![0.3 * (k as f64).sqrt()],
                radius_px: 10.0,
            })
            .collect();
        let c = calibrate(&samples, settings()).unwrap();
        assert_eq!((c.alpha, c.gamma), (1.0, 2.0));
        assert_eq!(c.saturation, None);
        assert!((c.slope - 0.09).abs() < 1e-9 && c.intercept.abs() < 1e-9);
        assert!((c.force(&[0.3 * 50f64.sqrt()], 10.0).0 - 50.0).abs() < 1e-9);
    }

    /// Disks of two sizes on one line need no radius factor; when the small disks' shares are
    /// inflated by (10 px / r)^½, β = ½ puts them back on the large disks' line.
    #[test]
    fn beta_puts_two_disk_sizes_on_one_line() {
        let sample = |k: usize, inflate: bool| {
            let (f, r): (f64, f64) = (0.1 + k as f64 / 40.0, if k % 2 == 0 { 10.0 } else { 14.0 });
            let s = if inflate { (10.0 / r).sqrt() } else { 1.0 };
            DiskSample {
                force: f,
                shares: vec![3.0 * f * s],
                radius_px: r,
            }
        };
        let plain: Vec<DiskSample> = (0..120).map(|k| sample(k, false)).collect();
        let c = calibrate(&plain, settings()).unwrap();
        assert_eq!((c.alpha, c.beta), (1.0, 0.0));
        assert!((c.slope - 3.0).abs() < 1e-9 && c.intercept.abs() < 1e-12);
        assert!((c.force(&[6.0], 14.0).0 - 2.0).abs() < 1e-9);
        let inflated: Vec<DiskSample> = (0..120).map(|k| sample(k, true)).collect();
        let c = calibrate(&inflated, settings()).unwrap();
        assert_eq!((c.alpha, c.beta), (1.0, 0.5));
        assert!((c.spearman - 1.0).abs() < 1e-12);
    }
}
