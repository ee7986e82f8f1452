//! The simulated system's parameters, in the paper's units, and the quantities derived from them.
//!
//! Units (paper §II): length d_ave (the mean diameter), mass m (the mass of a disk of diameter
//! d_ave; disk masses scale as d², so the mean mass is m(1 + r_p²/12)), force m g, so k_n is in
//! m g / d_ave. Internally time is in √(d_ave/g); the paper's time unit is the binary collision
//! time τ_c = 2π √(d_ave / (2 g k_n)), and every time or speed a user gives is in τ_c.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A setting out of its range; the message names the setting and the range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct InvalidSetting(pub String);

/// One of the paper's four systems, or custom parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NamedSystem {
    /// r_p = 0.2, μ = 0.5 (ρ_J = 0.789).
    Reference,
    /// r_p = 0, μ = 0.5 (ρ_J = 0.804).
    MonoFrictional,
    /// r_p = 0.2, μ = 0 (ρ_J = 0.827).
    PolyFrictionless,
    /// r_p = 0, μ = 0 (ρ_J = 0.861).
    MonoFrictionless,
}

impl NamedSystem {
    /// (r_p, μ) of the system.
    pub fn rp_mu(self) -> (f64, f64) {
        match self {
            NamedSystem::Reference => (0.2, 0.5),
            NamedSystem::MonoFrictional => (0.0, 0.5),
            NamedSystem::PolyFrictionless => (0.2, 0.0),
            NamedSystem::MonoFrictionless => (0.0, 0.0),
        }
    }
}

/// Every parameter of a compression run (paper §II); see [`Params::check`] for the allowed ranges.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Params {
    /// Wall length L in d_ave: each wall is a row of L disks of diameter d_ave.
    #[serde(rename = "L")]
    pub l: usize,
    /// Width r_p of the flat diameter distribution, diameters in [1 − r_p/2, 1 + r_p/2] d_ave.
    pub rp: f64,
    /// Bidisperse mixture instead of the flat distribution when > 1: half the disks small and half
    /// large, diameters d_s = 2/(1 + q) and q d_s (mean d_ave = 1), q this ratio; 1 = not
    /// bidisperse (r_p applies). Photoelastic experiments commonly use q ≈ 1.4 against
    /// crystallisation.
    #[serde(default = "monodisperse_ratio")]
    pub size_ratio: f64,
    /// Friction coefficient μ.
    pub mu: f64,
    /// Normal spring constant k_n, in m g / d_ave.
    pub kn: f64,
    /// Normal restitution coefficient e_n of a pair of average disks, in (0, 1].
    pub en: f64,
    /// k_t / k_n.
    pub kt_ratio: f64,
    /// Wall speed v_c, in d_ave / τ_c.
    pub vc: f64,
    /// Time step in units of τ_c.
    pub dt: f64,
    /// Packing fraction at the start (square lattice).
    pub rho_start: f64,
    /// Packing fraction at which the compression ends.
    pub rho_end: f64,
    /// Standard deviation of each initial velocity component, in d_ave / τ_c.
    pub v_init: f64,
    /// Relaxation stops every `relax_every` in ρ (0 = none).
    pub relax_every: f64,
    /// A relaxation ends when the kinetic energy per disk falls below this, in m d_ave² / τ_c².
    pub relax_ke: f64,
    /// A relaxation also ends after this many τ_c.
    pub relax_max_time: f64,
    /// Verlet-list skin, in d_ave.
    pub skin: f64,
}

/// The longest compression accepted, in time steps: 6·10⁴ times the paper's protocol at L = 100
/// (1.6·10⁷ steps), days of computing at any size.
const MAX_STEPS: f64 = 1e12;

fn monodisperse_ratio() -> f64 {
    1.0
}

impl Params {
    /// The paper's reference values (k_n = 4000, e_n = 0.5, k_t = 0.8 k_n, Δt = 0.02 τ_c,
    /// v_c = 2.5·10⁻⁵ d_ave/τ_c, ρ from 0.63 to 0.90) for a named system and wall length.
    pub fn named(system: NamedSystem, l: usize) -> Params {
        let (rp, mu) = system.rp_mu();
        Params {
            l,
            rp,
            size_ratio: 1.0,
            mu,
            kn: 4000.0,
            en: 0.5,
            kt_ratio: 0.8,
            vc: 2.5e-5,
            dt: 0.02,
            rho_start: 0.63,
            rho_end: 0.90,
            v_init: 0.01,
            relax_every: 0.0,
            relax_ke: 1e-8,
            relax_max_time: 2000.0,
            skin: 0.2,
        }
    }

    /// Checks every range; the message names the parameter.
    pub fn check(&self) -> Result<(), InvalidSetting> {
        self.check_ranges().map_err(InvalidSetting)
    }

    fn check_ranges(&self) -> Result<(), String> {
        let bad = |name: &str, v: f64, want: &str| Err(format!("{name} = {v}: must be {want}"));
        if self.l < 4 {
            return Err(format!("L = {}: must be at least 4", self.l));
        }
        let finite = [
            self.rp,
            self.size_ratio,
            self.mu,
            self.kn,
            self.en,
            self.kt_ratio,
            self.vc,
            self.dt,
            self.rho_start,
            self.rho_end,
            self.v_init,
            self.relax_every,
            self.relax_ke,
            self.relax_max_time,
            self.skin,
        ];
        if finite.iter().any(|v| !v.is_finite()) {
            return Err(format!("parameters must be finite: {self:?}"));
        }
        if !(0.0..1.0).contains(&self.rp) {
            return bad("rp", self.rp, "in [0, 1)");
        }
        if !(1.0..=3.0).contains(&self.size_ratio) {
            return bad("size-ratio", self.size_ratio, "in [1, 3]");
        }
        if self.size_ratio > 1.0 && self.rp > 0.0 {
            return Err(format!(
                "rp = {} and size-ratio = {}: choose a flat distribution or a bidisperse mixture",
                self.rp, self.size_ratio
            ));
        }
        if self.mu < 0.0 {
            return bad("mu", self.mu, "≥ 0");
        }
        if self.kn <= 0.0 {
            return bad("kn", self.kn, "> 0");
        }
        if !(self.en > 0.0 && self.en <= 1.0) {
            return bad("en", self.en, "in (0, 1]");
        }
        if self.kt_ratio < 0.0 {
            return bad("kt-ratio", self.kt_ratio, "≥ 0");
        }
        if self.vc < 0.0 {
            return bad("vc", self.vc, "≥ 0");
        }
        if !(self.dt > 0.0 && self.dt <= 0.1) {
            return bad("dt", self.dt, "in (0, 0.1] τ_c");
        }
        if !(self.rho_start > 0.1 && self.rho_start < self.rho_end && self.rho_end < 0.95) {
            return Err(format!(
                "rho from {} to {}: need 0.1 < start < end < 0.95",
                self.rho_start, self.rho_end
            ));
        }
        if self.skin <= 0.0 {
            return bad("skin", self.skin, "> 0");
        }
        if self.v_init < 0.0 {
            return bad("v_init", self.v_init, "≥ 0");
        }
        if self.vc > 0.0 {
            let steps = self.compression_steps();
            if steps > MAX_STEPS {
                return Err(format!(
                    "vc = {:e}: the compression would take {steps:.1e} steps of dt, more than {MAX_STEPS:.0e}",
                    self.vc
                ));
            }
        }
        Ok(())
    }

    /// τ_c = 2π √(d_ave / (2 g k_n)), in √(d_ave/g).
    pub fn tau_c(&self) -> f64 {
        2.0 * PI * (1.0 / (2.0 * self.kn)).sqrt()
    }

    /// The time step, in √(d_ave/g).
    pub fn dt_internal(&self) -> f64 {
        self.dt * self.tau_c()
    }

    /// γ_n = −2 ω₀ ln e_n / √(π² + ln² e_n), ω₀² = k_n / m̄ for two average disks (m̄ = m/2), in
    /// 1/√(d_ave/g): the damping that makes such a pair rebound with e_n.
    ///
    /// ```
    /// # use photonet_sim::params::{NamedSystem, Params};
    /// let p = Params::named(NamedSystem::Reference, 50);
    /// // 2 ln 2 √8000 / √(π² + ln² 2) = 38.5415 (the LAMMPS peer's value).
    /// assert!((p.gamma_n() - 38.5415).abs() < 1e-4);
    /// ```
    pub fn gamma_n(&self) -> f64 {
        let omega0 = (2.0 * self.kn).sqrt();
        let ln_e = self.en.ln();
        -2.0 * omega0 * ln_e / (PI * PI + ln_e * ln_e).sqrt()
    }

    /// k_t = kt_ratio · k_n.
    pub fn kt(&self) -> f64 {
        self.kt_ratio * self.kn
    }

    /// The two diameters of the bidisperse mixture, (d_s, d_l) = (2/(1 + q), 2q/(1 + q)).
    pub fn bidisperse_diameters(&self) -> (f64, f64) {
        let q = self.size_ratio;
        (2.0 / (1.0 + q), 2.0 * q / (1.0 + q))
    }

    /// Mean of d²: 1 + r_p²/12 for the flat distribution, (d_s² + d_l²)/2 for the mixture.
    pub fn mean_d2(&self) -> f64 {
        if self.size_ratio > 1.0 {
            let (ds, dl) = self.bidisperse_diameters();
            0.5 * (ds * ds + dl * dl)
        } else {
            1.0 + self.rp * self.rp / 12.0
        }
    }

    /// Diameter of disk `k` of `n` drawn from `uniform` ∈ [0, 1): the flat distribution, or the
    /// mixture's small size for the first ⌊n/2⌋ disks and its large size for the rest.
    pub fn diameter(&self, k: usize, n: usize, uniform: f64) -> f64 {
        if self.size_ratio > 1.0 {
            let (ds, dl) = self.bidisperse_diameters();
            if k < n / 2 {
                ds
            } else {
                dl
            }
        } else {
            1.0 + self.rp * (uniform - 0.5)
        }
    }

    /// Bytes a run of these parameters allocates: about 1 KiB per disk (its Gear state, forces,
    /// Verlet pairs with their springs, and the frame written from it; 0.5 KiB measured at
    /// L = 300).
    pub fn memory_bytes(&self) -> f64 {
        let l = self.l as f64;
        1024.0 * (self.rho_start * l * l / (PI / 4.0 * self.mean_d2()) + 4.0 * l)
    }

    /// Time steps of the compression from ρ_start to ρ_end, relaxation stops excluded: each wall
    /// travels (L − L √(ρ_start/ρ_end))/2 (in d_ave) at v_c (d_ave/τ_c), in steps of dt (τ_c).
    pub fn compression_steps(&self) -> f64 {
        let travel = 0.5 * self.l as f64 * (1.0 - (self.rho_start / self.rho_end).sqrt());
        travel / self.vc / self.dt
    }

    /// Number of mobile disks, N_p = round(ρ_start L² / (π ⟨d²⟩ / 4)) (the paper's N_p ≈ 2000 at L = 50).
    pub fn particle_count(&self) -> usize {
        let l = self.l as f64;
        (self.rho_start * l * l / (PI / 4.0 * self.mean_d2())).round() as usize
    }
}
