//! Fourth-order Gear predictor–corrector for second-order equations of motion (paper §II).
//!
//! Each coordinate q carries four scaled derivatives r₀ = q, r₁ = Δt q̇, r₂ = Δt² q̈/2,
//! r₃ = Δt³ q⃛/6. The predictor is the Taylor step (a Pascal-triangle update); with the
//! acceleration a evaluated at the predicted state, Δ = Δt² a/2 − r₂ corrects every value,
//! r_k += c_k Δ, with Gear's coefficients for the four-value second-order method,
//! c = (1/6, 5/6, 1, 1/3) (C. W. Gear, *Numerical initial value problems in ordinary differential
//! equations*, 1971; M. P. Allen & D. J. Tildesley, *Computer Simulation of Liquids*, app. E).
//!
//! Why four values and not five: the five-value scheme amplifies fast oscillations (an undamped
//! oscillator grows ×2.3 over 2·10⁴ steps at ω Δt = 0.3, and ×80 at 0.4), and the stiffest modes
//! of a frictional packing — tangential springs coupled through rotation — reach ω Δt ≈ 0.2–0.45
//! at Δt = 0.02 τ_c: a relaxed frictional packing then never came to rest (7% unbalanced force
//! per disk). The four-value scheme damps those modes slightly instead (×0.55 at ω Δt = 0.3)
//! and keeps slow motion intact (×0.9996 at ω Δt = 0.1).

use serde::{Deserialize, Serialize};

/// Gear's corrector coefficients c₀ … c₃.
pub const CORRECTOR: [f64; 4] = [1.0 / 6.0, 5.0 / 6.0, 1.0, 1.0 / 3.0];

/// The four scaled derivatives of many coordinates, one `Vec` per order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gear {
    /// r₀ … r₃, each indexed by coordinate.
    pub r: [Vec<f64>; 4],
}

impl Gear {
    /// Coordinates at `q` moving at `v`, higher derivatives zero, for time step `dt`.
    pub fn new(q: Vec<f64>, v: &[f64], dt: f64) -> Gear {
        let n = q.len();
        Gear {
            r: [
                q,
                v.iter().map(|v| v * dt).collect(),
                vec![0.0; n],
                vec![0.0; n],
            ],
        }
    }

    /// Number of coordinates.
    pub fn len(&self) -> usize {
        self.r[0].len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.r[0].is_empty()
    }

    /// The Taylor predictor, advancing every coordinate by one step.
    #[inline]
    pub fn predict(&mut self) {
        let [r0, r1, r2, r3] = &mut self.r;
        // Zipped iterators: no bounds checks, so the loop vectorizes.
        for (((q0, q1), q2), &q3) in r0
            .iter_mut()
            .zip(r1.iter_mut())
            .zip(r2.iter_mut())
            .zip(&*r3)
        {
            *q0 += *q1 + *q2 + q3;
            *q1 += 2.0 * *q2 + 3.0 * q3;
            *q2 += 3.0 * q3;
        }
    }

    /// The corrector, given the acceleration `accel(k)` of coordinate k at the predicted state.
    #[inline]
    pub fn correct(&mut self, accel: impl Fn(usize) -> f64, dt: f64) {
        let half_dt2 = 0.5 * dt * dt;
        let [r0, r1, r2, r3] = &mut self.r;
        let coordinates = r0
            .iter_mut()
            .zip(r1.iter_mut())
            .zip(r2.iter_mut())
            .zip(r3.iter_mut());
        for (k, (((q0, q1), q2), q3)) in coordinates.enumerate() {
            let delta = half_dt2 * accel(k) - *q2;
            *q0 += CORRECTOR[0] * delta;
            *q1 += CORRECTOR[1] * delta;
            *q2 += delta;
            *q3 += CORRECTOR[3] * delta;
        }
    }

    /// Velocity of coordinate k, r₁/Δt.
    pub fn velocity(&self, k: usize, dt: f64) -> f64 {
        self.r[1][k] / dt
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit harmonic oscillator started on q = cos t, integrated for `steps` of `dt`;
    /// returns (|q − cos t|, amplitude √(q² + q̇²)) at the end.
    fn oscillator(dt: f64, steps: usize) -> (f64, f64) {
        let mut g = Gear::new(vec![1.0], &[0.0], dt);
        g.r[2][0] = -dt * dt / 2.0;
        for _ in 0..steps {
            g.predict();
            let q = g.r[0][0];
            g.correct(|_| -q, dt);
        }
        let t = dt * steps as f64;
        let (q, v) = (g.r[0][0], g.velocity(0, dt));
        ((q - t.cos()).abs(), q.hypot(v))
    }

    /// Halving Δt shrinks the error of one period by the method's order: at least 2³ here.
    #[test]
    fn error_shrinks_with_the_order_of_the_method() {
        let period = 2.0 * std::f64::consts::PI;
        let errors: Vec<f64> = [50, 100, 200, 400]
            .iter()
            .map(|&s| oscillator(period / s as f64, s).0)
            .collect();
        for w in errors.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!(order > 2.9, "errors {errors:?}: observed order {order}");
        }
        assert!(errors[3] < 1e-5, "errors {errors:?}");
    }

    /// Fast modes never grow: the amplitude after 2·10⁴ steps is at most the initial one.
    #[test]
    fn fast_oscillations_do_not_grow() {
        for w_dt in [0.1, 0.2, 0.3, 0.4, 0.5] {
            let (_, amplitude) = oscillator(w_dt, 20_000);
            assert!(
                amplitude <= 1.0 + 1e-9,
                "ω Δt = {w_dt}: amplitude {amplitude}"
            );
        }
        assert!(oscillator(0.1, 20_000).1 > 0.999, "slow motion is kept");
    }
}
