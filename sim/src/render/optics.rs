//! The photoelastic optics, each formula once: the renderer draws pictures with it and the
//! force inversion (`photonet::stress::inversion`) fits them with it.
//!
//! The fringe order is N = (σ₁ − σ₂)/f_σ with the material fringe value f_σ (stress difference
//! per fringe); a circular polariscope shows I = I_leak + I₀ φ(N) inside a disk, with
//! φ = sin²(π N) between crossed polarizers (dark field) and 1 − sin²(π N) = cos²(π N) between
//! parallel ones (bright field), and I_bg between disks. The camera's point-spread function is a
//! Gaussian ([`gaussian_weights`]) and each pixel averages supersample² sample points.

use crate::params::InvalidSetting;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// Which polariscope the photoelastic image shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Polariscope {
    /// Crossed circular polarizers: I = I₀ sin²(π N), unloaded disks dark.
    DarkField,
    /// Parallel circular polarizers: I = I₀ cos²(π N).
    BrightField,
}

/// The optics of a polariscope and camera, in one stress unit: the frame's (force per length)
/// for the renderer, force per pixel in `optics.json` and the inversion.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Optics {
    /// f_σ: principal stress difference per fringe (`fringe_value_px` in files of earlier
    /// versions, which held it per pixel as `optics.json` does).
    #[serde(alias = "fringe_value_px")]
    pub fringe_value: f64,
    /// Dark- or bright-field circular polariscope.
    pub polariscope: Polariscope,
    /// I₀, the polariscope's full intensity (fraction of full scale).
    pub intensity: f64,
    /// I_leak: light through the disks at zero stress.
    pub light_leak: f64,
    /// I_bg: the level between disks.
    pub background: f64,
    /// Standard deviation of the Gaussian point-spread function, pixels.
    pub blur_px: f64,
    /// Point loads are spread over this distance from their contact point, pixels.
    pub contact_blur_px: f64,
    /// Sample points per pixel side.
    pub supersample: usize,
}

/// An optics file that cannot be used.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct OpticsError {
    /// The file.
    pub path: PathBuf,
    /// What is wrong.
    pub message: String,
}

impl Optics {
    /// Reads an optics file (optics.json, as `photonet render` writes it) and checks it.
    pub fn load(path: &Path) -> Result<Optics, OpticsError> {
        let invalid = |message: String| OpticsError {
            path: path.to_path_buf(),
            message,
        };
        let text =
            std::fs::read_to_string(path).map_err(|e| invalid(format!("cannot read: {e}")))?;
        let optics: Optics =
            serde_json::from_str(&text).map_err(|e| invalid(format!("not an optics file: {e}")))?;
        optics.check().map_err(|e| invalid(e.0))?;
        Ok(optics)
    }

    /// The fringe order N = Δσ / f_σ of a principal stress difference Δσ.
    pub fn fringe_order(&self, difference: f64) -> f64 {
        difference / self.fringe_value
    }

    /// φ(N): sin²(π N) in a dark field, 1 − sin²(π N) in a bright field.
    pub fn phase(&self, order: f64) -> f64 {
        let dark = (PI * order).sin().powi(2);
        match self.polariscope {
            Polariscope::DarkField => dark,
            Polariscope::BrightField => 1.0 - dark,
        }
    }

    /// The intensity inside a disk at fringe order N, I_leak + I₀ φ(N), fraction of full scale.
    pub fn level(&self, order: f64) -> f64 {
        self.light_leak + self.intensity * self.phase(order)
    }

    /// The intensity averaged uniformly over the fringe orders N₁ … N₂ that one colour channel
    /// sees (N ∝ 1/λ, so uniformly over its band of wavenumbers): I_leak + I₀ ⟨φ⟩ with the
    /// dark field's ⟨sin²(π N)⟩ = ½ [1 − cos(π (N₁ + N₂)) sinc(π (N₂ − N₁))], sinc x = sin x / x,
    /// which is sin²(π N) for a narrow band and fades to ½ as the band spans a fringe.
    pub fn band_level(&self, [n1, n2]: [f64; 2]) -> f64 {
        let half_width = 0.5 * PI * (n2 - n1);
        let sinc = if half_width.abs() < 1e-8 {
            1.0
        } else {
            (2.0 * half_width).sin() / (2.0 * half_width)
        };
        let dark = 0.5 * (1.0 - (PI * (n1 + n2)).cos() * sinc);
        let phase = match self.polariscope {
            Polariscope::DarkField => dark,
            Polariscope::BrightField => 1.0 - dark,
        };
        self.light_leak + self.intensity * phase
    }

    /// The level I(N) and its slope dI/dN = ± I₀ π sin(2π N) (+ in a dark field, per fringe),
    /// from one sin_cos (the force fit's hot path).
    pub fn level_and_slope(&self, order: f64) -> (f64, f64) {
        let (s, c) = (PI * order).sin_cos();
        let (phase, sign) = match self.polariscope {
            Polariscope::DarkField => (s * s, 1.0),
            Polariscope::BrightField => (1.0 - s * s, -1.0),
        };
        (
            self.light_leak + self.intensity * phase,
            sign * self.intensity * PI * 2.0 * s * c,
        )
    }

    /// Checks every field; the message names it.
    pub fn check(&self) -> Result<(), InvalidSetting> {
        self.check_ranges().map_err(InvalidSetting)
    }

    fn check_ranges(&self) -> Result<(), String> {
        if !(self.fringe_value > 0.0 && self.fringe_value.is_finite()) {
            return Err(format!("fringe_value = {}: must be > 0", self.fringe_value));
        }
        for (name, v) in [
            ("intensity", self.intensity),
            ("light_leak", self.light_leak),
            ("background", self.background),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(format!("{name} = {v}: must lie in [0, 1]"));
            }
        }
        for (name, v) in [
            ("blur_px", self.blur_px),
            ("contact_blur_px", self.contact_blur_px),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(format!("{name} = {v}: must be ≥ 0"));
            }
        }
        if !(1..=8).contains(&self.supersample) {
            return Err(format!(
                "supersample = {}: must be 1 to 8",
                self.supersample
            ));
        }
        Ok(())
    }
}

/// The point-spread function's weights exp(−k²/2σ²) for k = −⌈3σ⌉ … ⌈3σ⌉ pixels, not yet
/// normalized (each user sums them in its own precision); `[1]` without blur.
pub fn gaussian_weights(sigma: f64) -> Vec<f64> {
    if sigma <= 0.0 {
        return vec![1.0];
    }
    let radius = (3.0 * sigma).ceil() as i64;
    (-radius..=radius)
        .map(|k| (-((k * k) as f64) / (2.0 * sigma * sigma)).exp())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn optics(polariscope: Polariscope) -> Optics {
        Optics {
            fringe_value: 2.0,
            polariscope,
            intensity: 0.8,
            light_leak: 0.05,
            background: 0.02,
            blur_px: 0.7,
            contact_blur_px: 1.0,
            supersample: 2,
        }
    }

    #[test]
    fn the_two_fields_are_complementary_and_the_slope_is_the_derivative() {
        let (dark, bright) = (
            optics(Polariscope::DarkField),
            optics(Polariscope::BrightField),
        );
        assert_eq!(dark.fringe_order(3.0), 1.5);
        for n in [0.0, 0.25, 0.5, 1.3] {
            let sum = dark.level(n) + bright.level(n);
            assert!((sum - (2.0 * 0.05 + 0.8)).abs() < 1e-12);
            for o in [dark, bright] {
                let h = 1e-6;
                let numeric = (o.level(n + h) - o.level(n - h)) / (2.0 * h);
                let (level, slope) = o.level_and_slope(n);
                assert!((level - o.level(n)).abs() < 1e-12, "{n}");
                assert!((numeric - slope).abs() < 1e-6, "{n}");
            }
        }
        assert_eq!(dark.level(0.0), 0.05, "unloaded disks leak only");
        assert_eq!(gaussian_weights(0.0), vec![1.0]);
        assert_eq!(gaussian_weights(0.7).len(), 2 * 3 + 1);
    }

    #[test]
    fn a_band_averages_the_fringes_it_spans() {
        for o in [
            optics(Polariscope::DarkField),
            optics(Polariscope::BrightField),
        ] {
            for n in [0.0, 0.3, 1.7] {
                // A narrow band sees one order.
                assert!((o.band_level([n, n]) - o.level(n)).abs() < 1e-12, "{n}");
                // The closed form is the mean over the band, here by the midpoint rule.
                let band = [n, n + 0.4];
                let steps = 20_000;
                let mean = (0..steps)
                    .map(|k| o.level(band[0] + (k as f64 + 0.5) / steps as f64 * 0.4))
                    .sum::<f64>()
                    / steps as f64;
                assert!((o.band_level(band) - mean).abs() < 1e-8, "{n}");
            }
            // A band one fringe wide shows the mean of φ, ½, wherever it lies.
            let grey = 0.05 + 0.8 * 0.5;
            for n in [0.0, 0.37, 4.2] {
                assert!((o.band_level([n, n + 1.0]) - grey).abs() < 1e-12, "{n}");
            }
        }
    }
}
