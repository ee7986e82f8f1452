//! Particle–particle and particle–wall contact forces (paper §II): the [`normal`] spring–dashpot
//! and the [`tangential`] Cundall–Strack spring with the Coulomb cap, combined by [`ContactLaw`].

pub mod normal;
pub mod tangential;

use crate::params::Params;

/// The contact law's constants, in the internal units (m, d_ave, √(d_ave/g)).
#[derive(Clone, Copy, Debug)]
pub struct ContactLaw {
    /// k_n, m g/d_ave.
    pub kn: f64,
    /// k_t, m g/d_ave.
    pub kt: f64,
    /// γ_n = γ_t, 1/√(d_ave/g).
    pub gamma: f64,
    /// μ.
    pub mu: f64,
    /// Δt, √(d_ave/g).
    pub dt: f64,
}

/// Two disks as the force sees them: centres, radii, velocities, spins and masses.
#[derive(Clone, Copy, Debug)]
pub struct Pair {
    /// **r**_i − **r**_j.
    pub d: [f64; 2],
    /// Radii r_i, r_j.
    pub radius: [f64; 2],
    /// **v**_i − **v**_j.
    pub v: [f64; 2],
    /// Angular velocities ω_i, ω_j (counter-clockwise positive).
    pub omega: [f64; 2],
    /// Reduced mass m̄ = m_i m_j/(m_i + m_j).
    pub reduced_mass: f64,
}

/// Where two touching disks meet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geometry {
    /// Unit normal **n** = (**r**_i − **r**_j)/r_ij.
    pub n: [f64; 2],
    /// Overlap x = r_i + r_j − r_ij, d_ave.
    pub overlap: f64,
}

impl Geometry {
    /// The contact of disks whose centres are `d` = **r**_i − **r**_j apart and whose radii add
    /// up to `reach`, or `None` when they do not touch.
    #[inline]
    pub fn of(d: [f64; 2], reach: f64) -> Option<Geometry> {
        let r2 = d[0] * d[0] + d[1] * d[1];
        if r2 >= reach * reach {
            return None;
        }
        let r = r2.sqrt();
        Some(Geometry {
            n: [d[0] / r, d[1] / r],
            overlap: reach - r,
        })
    }
}

/// The result for a pair in contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Total force on i (on j it is the opposite), m g.
    pub force: [f64; 2],
    /// Torques on i and j, m g d_ave.
    pub torque: [f64; 2],
    /// Signed normal force F_n along **n** (positive repulsive).
    pub normal: f64,
    /// Tangential force on i along **t** = (−n_y, n_x).
    pub tangential: f64,
    /// Whether the Coulomb cap acts.
    pub sliding: bool,
    /// Overlap x, d_ave.
    pub overlap: f64,
    /// Contact point, relative to i's centre.
    pub arm_i: [f64; 2],
}

impl ContactLaw {
    /// The law of `params`.
    pub fn new(params: &Params) -> Self {
        ContactLaw {
            kn: params.kn,
            kt: params.kt(),
            gamma: params.gamma_n(),
            mu: params.mu,
            dt: params.dt_internal(),
        }
    }

    /// The force between the disks of `pair`, or `None` when they do not touch (then the spring
    /// `xi` must be reset by the caller): [`Geometry::of`] then [`ContactLaw::force`].
    #[inline]
    pub fn evaluate(&self, pair: &Pair, xi: &mut [f64; 2], advance: bool) -> Option<Contact> {
        let geometry = Geometry::of(pair.d, pair.radius[0] + pair.radius[1])?;
        Some(self.force(pair, &geometry, xi, advance))
    }

    /// The force between the touching disks of `pair` with contact `geometry`. With `advance`,
    /// the spring `xi` first grows by **v**_t Δt (a time step, with the velocity of the predicted
    /// state); without, it is only read (a measurement of the current state).
    ///
    /// The contact point lies in the middle of the overlap, at distance a_i = r_i − x/2 from i's
    /// centre, so the relative velocity there is **v**_i − **v**_j − (a_i ω_i + a_j ω_j) **t** and
    /// the torques are τ_i = −a_i (**n** × **F**_t), τ_j = −a_j (**n** × **F**_t): both
    /// disks apply the same force at the same point, so angular momentum is conserved.
    #[inline]
    pub fn force(
        &self,
        pair: &Pair,
        geometry: &Geometry,
        xi: &mut [f64; 2],
        advance: bool,
    ) -> Contact {
        let Geometry { n, overlap } = *geometry;
        let t = [-n[1], n[0]];
        let arm = [
            pair.radius[0] - 0.5 * overlap,
            pair.radius[1] - 0.5 * overlap,
        ];
        let spin = arm[0] * pair.omega[0] + arm[1] * pair.omega[1];
        let v = [pair.v[0] - spin * t[0], pair.v[1] - spin * t[1]];
        let vn = v[0] * n[0] + v[1] * n[1];
        let vt = v[0] * t[0] + v[1] * t[1];
        let reduced = pair.reduced_mass;
        let f_n = normal::normal_force(self.kn, self.gamma, overlap, vn, reduced);
        let (f_t, sliding) = if self.mu > 0.0 {
            // The stored spring is a vector: its projection on the current tangent.
            let mut spring = xi[0] * t[0] + xi[1] * t[1];
            if advance {
                spring += vt * self.dt;
            }
            let out = tangential::tangential_force(
                self.kt,
                self.gamma,
                self.mu,
                f_n,
                vt,
                reduced,
                &mut spring,
            );
            if advance {
                *xi = [spring * t[0], spring * t[1]];
            }
            out
        } else {
            (0.0, false)
        };
        // n × (F_t t) = F_t, since n × t = 1.
        Contact {
            force: [f_n * n[0] + f_t * t[0], f_n * n[1] + f_t * t[1]],
            torque: [-arm[0] * f_t, -arm[1] * f_t],
            normal: f_n,
            tangential: f_t,
            sliding,
            overlap,
            arm_i: [-arm[0] * n[0], -arm[0] * n[1]],
        }
    }
}
