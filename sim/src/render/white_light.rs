//! A colour camera's photograph of the polariscope in white light: the look of a light-field
//! colour polariscope (a bright background, tinted disks with dark outlines, coloured fringes).
//!
//! The fringe order at wavelength λ is N(λ) = N λ₀/λ, N the order at the reference wavelength
//! λ₀ where the material's fringe value holds (the stress-optic coefficient's dispersion is
//! neglected). Channel c of the sensor passes the band [λ_c,lo, λ_c,hi] and sees the orders
//! N λ₀/λ_c,hi … N λ₀/λ_c,lo, averaged ([`Optics::band_level`]): red fringes lie farther apart
//! than blue ones, and the colours fade past a few orders as each band spans whole fringes.
//! Inside a disk channel c shows I_c = S_c T_c ⟨I_leak + I₀ φ⟩_c (S the illuminant, T the
//! material's transmission), darkened within its outline's width w of the rim (light meeting
//! the disk's side near the rim is refracted away) by the factor O + (1 − O) s(δ/w), δ the
//! depth below the rim and s(t) = 3t² − 2t³ the smoothstep: O at the rim, rising softly to 1 at
//! w, as the rim bands of real photographs do over several pixels; between disks, S_c I_bg.

use super::optics::Optics;
use serde::{Deserialize, Serialize};

/// λ₀, the wavelength at which the fringe value holds, nm.
pub const REFERENCE_NM: f64 = 540.0;

/// The sensor's passbands (red, green, blue), nm: a Bayer filter's, roughly at half maximum.
pub const BANDS_NM: [[f64; 2]; 3] = [[575.0, 660.0], [500.0, 575.0], [430.0, 500.0]];

/// The colours of a white-light photograph.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WhiteLight {
    /// S: the light source's level per channel (red, green, blue), fraction of full scale.
    pub illuminant: [f64; 3],
    /// T: the disk material's transmission per channel.
    pub tint: [f64; 3],
    /// Width of each disk's outline inside its rim, pixels.
    pub outline_px: f64,
    /// O: the fraction of the disk's light its outline passes.
    pub outline_level: f64,
}

impl WhiteLight {
    /// A near-white lamp and the teal-green urethane of the PeGS colour photographs (unloaded
    /// disks at about a third to a half of the background), with a 2 px outline from 80%.
    pub const DEFAULT: WhiteLight = WhiteLight {
        illuminant: [1.0, 0.98, 0.94],
        tint: [0.32, 0.5, 0.47],
        outline_px: 2.0,
        outline_level: 0.8,
    };

    /// The outline's factor `depth` pixels below the rim (see the module's formula).
    pub fn outline_factor(&self, depth: f64) -> f64 {
        if depth >= self.outline_px {
            return 1.0;
        }
        let t = (depth / self.outline_px).max(0.0);
        self.outline_level + (1.0 - self.outline_level) * t * t * (3.0 - 2.0 * t)
    }

    /// I_c inside a disk at fringe order `order` (at λ₀), `depth` pixels below its rim.
    pub fn disk(&self, optics: &Optics, order: f64, depth: f64) -> [f64; 3] {
        let outline = self.outline_factor(depth);
        std::array::from_fn(|c| {
            let [lo, hi] = BANDS_NM[c];
            let orders = [order * REFERENCE_NM / hi, order * REFERENCE_NM / lo];
            self.illuminant[c] * self.tint[c] * outline * optics.band_level(orders)
        })
    }

    /// I_c between disks.
    pub fn background(&self, optics: &Optics) -> [f64; 3] {
        self.illuminant.map(|s| s * optics.background)
    }

    /// Checks every field; the message names it.
    pub fn check(&self) -> Result<(), String> {
        for (name, values) in [("illuminant", self.illuminant), ("tint", self.tint)] {
            if values.iter().any(|v| !(0.0..=1.0).contains(v)) {
                return Err(format!("{name} = {values:?}: each must lie in [0, 1]"));
            }
        }
        if !(0.0..=1.0).contains(&self.outline_level) {
            return Err(format!(
                "outline-level = {}: must lie in [0, 1]",
                self.outline_level
            ));
        }
        if !(self.outline_px >= 0.0 && self.outline_px.is_finite()) {
            return Err(format!("outline-px = {}: must be ≥ 0", self.outline_px));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::optics::Polariscope;

    fn light_field() -> Optics {
        Optics {
            polariscope: Polariscope::BrightField,
            background: 0.95,
            ..crate::render::camera::Camera::DEFAULT.optics
        }
    }

    #[test]
    fn each_channel_fringes_at_its_own_wavelengths_and_the_colours_fade_at_high_orders() {
        let (o, w) = (light_field(), WhiteLight::DEFAULT);
        let unloaded = w.disk(&o, 0.0, f64::INFINITY);
        let full = o.light_leak + o.intensity;
        for (c, level) in unloaded.iter().enumerate() {
            let expected = w.illuminant[c] * w.tint[c] * full;
            assert!((level - expected).abs() < 1e-12, "channel {c}");
        }
        // Half a fringe at 540 nm: green, nearest λ₀, is the darkest (relative to its tint).
        let half = w.disk(&o, 0.5, f64::INFINITY);
        let relative: Vec<f64> = (0..3).map(|c| half[c] / unloaded[c]).collect();
        assert!(
            relative[1] < relative[0] && relative[1] < relative[2],
            "{relative:?}"
        );
        assert!(relative[1] < 0.2, "{relative:?}");
        // The channels' first dark fringes fall in the order of their wavelengths.
        let first_dark = |c: usize| {
            (1..2000)
                .map(|k| k as f64 * 1e-3)
                .min_by(|a, b| {
                    w.disk(&o, *a, f64::INFINITY)[c].total_cmp(&w.disk(&o, *b, f64::INFINITY)[c])
                })
                .unwrap()
        };
        let (r, g, b) = (first_dark(0), first_dark(1), first_dark(2));
        assert!(r > g && g > b, "red {r}, green {g}, blue {b}");
        // Twenty fringes in: each band spans more than two, and every channel is near grey.
        let high = w.disk(&o, 20.0, f64::INFINITY);
        for (c, level) in high.iter().enumerate() {
            let grey = w.illuminant[c] * w.tint[c] * (o.light_leak + 0.5 * o.intensity);
            assert!((level - grey).abs() < 0.1 * unloaded[c], "channel {c}");
        }
        // The outline darkens, the background is the lamp's through the polarizers.
        let outline = w.disk(&o, 0.0, 0.0);
        assert!((outline[1] - 0.8 * unloaded[1]).abs() < 1e-12);
        // The outline fades in softly: halfway across it the factor is halfway, and it rises
        // without a step to 1 at its width.
        assert!((w.outline_factor(0.5 * w.outline_px) - 0.9).abs() < 1e-12);
        let steps: Vec<f64> = (0..=20)
            .map(|k| w.outline_factor(k as f64 * 0.1 * w.outline_px))
            .collect();
        assert!(steps
            .windows(2)
            .all(|p| p[1] >= p[0] && p[1] - p[0] <= 0.031));
        assert_eq!(w.outline_factor(w.outline_px), 1.0);
        assert_eq!(w.background(&o)[0], 0.95);
        assert!(WhiteLight {
            tint: [1.2, 0.5, 0.5],
            ..w
        }
        .check()
        .is_err());
    }
}
