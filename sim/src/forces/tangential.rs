//! The tangential (friction) contact force.

/// Cundall–Strack static friction (paper eqs. 2–3).
///
/// A spring **ξ** = ∫ **v**_t dt is created with the contact and grows with the tangential relative
/// velocity **v**_t (rotation included, d_ave/√(d_ave/g)); each step it is projected onto the
/// tangent plane, **ξ**′ = **ξ** − **n**(**n**·**ξ**), and gives the test force
///
/// **F**_t* = −k_t **ξ**′ − γ_t m̄ **v**_t,  γ_t = γ_n,
///
/// capped by Coulomb: **F**_t = min(μ|F_n|, |**F**_t*|) **F**_t*/|**F**_t*|. When the cap acts (the
/// contact slides) the spring is rewritten to match, **ξ** = −(**F**_t + γ_t m̄ **v**_t)/k_t, so
/// that it never stores more than the Coulomb limit. k_t in m g/d_ave, forces in m g.
///
/// In two dimensions the tangent plane is the line along **t** = (−n_y, n_x): **ξ**′ = ξ **t**
/// with ξ = **t**·**ξ**, **v**_t = v_t **t**, and the law is scalar, which is how it is computed:
/// F_t* = −k_t ξ − γ_t m̄ v_t, F_t = F_t* clamped to [−μ|F_n|, μ|F_n|], ξ = −(F_t + γ_t m̄ v_t)/k_t
/// when sliding.
///
/// `xi` is the projected spring ξ (d_ave), already advanced by v_t Δt when stepping; it is
/// overwritten when the contact slides. Returns F_t along **t** (on particle i) and whether it
/// slides.
///
/// ```
/// # use photonet_sim::forces::tangential::tangential_force;
/// // Spring 0.001 along t: F_t* = −3.2; μ|F_n| = 0.5 · 10 = 5 > 3.2.
/// let mut xi = 0.001;
/// let (f, sliding) = tangential_force(3200.0, 0.0, 0.5, 10.0, 0.0, 1.0, &mut xi);
/// assert!(!sliding && (f + 3.2).abs() < 1e-12);
/// // With F_n = 2 the cap is 1: the force sits on it and the spring shrinks to 1/3200.
/// let mut xi = 0.001;
/// let (f, sliding) = tangential_force(3200.0, 0.0, 0.5, 2.0, 0.0, 1.0, &mut xi);
/// assert!(sliding && (f + 1.0).abs() < 1e-12 && (xi - 1.0 / 3200.0).abs() < 1e-15);
/// ```
#[inline]
pub fn tangential_force(
    kt: f64,
    gamma_t: f64,
    mu: f64,
    fn_signed: f64,
    vt: f64,
    reduced_mass: f64,
    xi: &mut f64,
) -> (f64, bool) {
    let damping = gamma_t * reduced_mass;
    let test = -kt * *xi - damping * vt;
    let cap = mu * fn_signed.abs();
    if test.abs() <= cap {
        return (test, false);
    }
    let f = cap.copysign(test);
    if kt > 0.0 {
        *xi = -(f + damping * vt) / kt;
    }
    (f, true)
}
