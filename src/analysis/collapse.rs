//! f_c and ν from the finite-size collapse of the S(F̄) curves (the paper's §III.A, after Ostojic
//! et al., Nature 439, 828 (2006)).
//!
//! With the scaling form S(F̄) = A N^φ M₂(B (F̄ − f_c) N^{1/(2ν)}), the rescaled curves
//! Ŝ_L = S_L N_L^{−φ} plotted against x = (F̄ − f_c) N_L^{1/(2ν)} coincide for the right f_c and ν.
//! For each size L take the window [a_L, b_L] around the peak where S ≥ S_max / 8, rescale its ends
//! to a′_L = (a_L − f_c) N_L^{1/(2ν)}, b′_L = (b_L − f_c) N_L^{1/(2ν)} (the paper prints a_L in
//! both), intersect them into [a′, b′] = ∩ [a′_L, b′_L], sample x_i = a′ + i (b′ − a′)/(M − 1),
//! i = 0 … M − 1, and measure
//!
//! err(f_c, ν) = (1/M) Σ_{m<n} Σ_i |Ŝ_{L_m}(x_i) − Ŝ_{L_n}(x_i)|,
//!
//! where Ŝ_L(x) = N_L^{−φ} S_L(f_c + x N_L^{−1/(2ν)}) (the paper prints the inverse map) and S_L
//! is interpolated linearly between levels. err is dimensionless when S is in particles and N in
//! contacts, as here. Where the windows do not overlap, err is undefined (NaN).

use super::sweep::Levels;
use ndarray::Array2;
use rayon::prelude::*;

/// The search grid and the collapse's own settings.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct CollapseParams {
    /// Smallest and largest f_c searched (units of the mean force).
    pub f_c_range: (f64, f64),
    /// Smallest and largest ν searched.
    pub nu_range: (f64, f64),
    /// Grid step for both.
    pub step: f64,
    /// Number of sample points M.
    pub points: usize,
    /// The window is where S ≥ S_max × this fraction.
    pub window_fraction: f64,
}

impl Default for CollapseParams {
    fn default() -> Self {
        CollapseParams {
            f_c_range: (0.5, 2.5),
            nu_range: (0.5, 14.0),
            step: 0.01,
            points: 100,
            window_fraction: 1.0 / 8.0,
        }
    }
}

/// One size's input to the collapse.
#[derive(Clone, Debug)]
pub struct CollapseCurve<'a> {
    /// S at every level.
    pub s: &'a [f64],
    /// Mean contact number N.
    pub contacts: f64,
}

/// The err landscape and its minimum.
#[derive(Clone, Debug)]
pub struct Collapse {
    /// The f_c grid.
    pub f_c_grid: Vec<f64>,
    /// The ν grid.
    pub nu_grid: Vec<f64>,
    /// err at (f_c index, ν index); NaN where the windows do not overlap.
    pub err: Array2<f64>,
    /// f_c at the minimum.
    pub f_c: f64,
    /// ν at the minimum.
    pub nu: f64,
    /// The minimum of err.
    pub err_min: f64,
    /// For each f_c of the grid: (min over ν of err, the ν that attains it); NaN where undefined.
    pub profile: Vec<(f64, f64)>,
}

/// The window [a, b] (threshold values) around the peak of `s` where `s ≥ fraction · max s`.
pub fn window(s: &[f64], levels: &Levels, fraction: f64) -> (f64, f64) {
    let (k_max, s_max) =
        s.iter().copied().enumerate().fold(
            (0, f64::MIN),
            |best, (k, v)| if v > best.1 { (k, v) } else { best },
        );
    let cut = fraction * s_max;
    let mut lo = k_max;
    while lo > 0 && s[lo - 1] >= cut {
        lo -= 1;
    }
    let mut hi = k_max;
    while hi + 1 < s.len() && s[hi + 1] >= cut {
        hi += 1;
    }
    (levels.value(lo), levels.value(hi))
}

/// `s` at threshold `f`, interpolated linearly between levels (clamped to the grid).
fn interpolate(s: &[f64], levels: &Levels, f: f64) -> f64 {
    let t = (f / levels.step()).clamp(0.0, (s.len() - 1) as f64);
    let k = (t.floor() as usize).min(s.len() - 2);
    let w = t - k as f64;
    s[k] * (1.0 - w) + s[k + 1] * w
}

/// The grid `lo, lo + step, …, hi`, each value computed from its index.
pub fn grid(range: (f64, f64), step: f64) -> Vec<f64> {
    let n = ((range.1 - range.0) / step + 1e-9).floor() as usize + 1;
    (0..n).map(|k| range.0 + k as f64 * step).collect()
}

/// err(f_c, ν) for the given curves and φ.
pub fn err_at(
    curves: &[CollapseCurve],
    windows: &[(f64, f64)],
    levels: &Levels,
    phi: f64,
    points: usize,
    f_c: f64,
    nu: f64,
) -> f64 {
    let stretch: Vec<f64> = curves
        .iter()
        .map(|c| c.contacts.powf(1.0 / (2.0 * nu)))
        .collect();
    let (mut a, mut b) = (f64::MIN, f64::MAX);
    for (w, e) in windows.iter().zip(&stretch) {
        a = a.max((w.0 - f_c) * e);
        b = b.min((w.1 - f_c) * e);
    }
    if b <= a {
        return f64::NAN;
    }
    let scale: Vec<f64> = curves.iter().map(|c| c.contacts.powf(-phi)).collect();
    let mut hat = vec![0.0; curves.len()];
    let mut sum = 0.0;
    for i in 0..points {
        let x = a + i as f64 * (b - a) / (points - 1) as f64;
        for (m, c) in curves.iter().enumerate() {
            hat[m] = scale[m] * interpolate(c.s, levels, f_c + x / stretch[m]);
        }
        for m in 0..hat.len() {
            for n in m + 1..hat.len() {
                sum += (hat[m] - hat[n]).abs();
            }
        }
    }
    sum / points as f64
}

/// Searches the whole grid; `None` with fewer than two sizes or when no grid point is defined.
pub fn collapse(
    curves: &[CollapseCurve],
    levels: &Levels,
    phi: f64,
    params: &CollapseParams,
) -> Option<Collapse> {
    if curves.len() < 2 || !phi.is_finite() {
        return None;
    }
    let windows: Vec<(f64, f64)> = curves
        .iter()
        .map(|c| window(c.s, levels, params.window_fraction))
        .collect();
    let f_c_grid = grid(params.f_c_range, params.step);
    let nu_grid = grid(params.nu_range, params.step);
    let rows: Vec<Vec<f64>> = f_c_grid
        .par_iter()
        .map(|&f_c| {
            nu_grid
                .iter()
                .map(|&nu| err_at(curves, &windows, levels, phi, params.points, f_c, nu))
                .collect()
        })
        .collect();
    let err = Array2::from_shape_fn((f_c_grid.len(), nu_grid.len()), |(i, j)| rows[i][j]);
    let profile: Vec<(f64, f64)> = rows
        .iter()
        .map(|row| {
            row.iter().enumerate().filter(|(_, e)| e.is_finite()).fold(
                (f64::NAN, f64::NAN),
                |best, (j, &e)| {
                    if best.0.is_nan() || e < best.0 {
                        (e, nu_grid[j])
                    } else {
                        best
                    }
                },
            )
        })
        .collect();
    let (best_row, &(err_min, nu)) = profile
        .iter()
        .enumerate()
        .filter(|(_, p)| p.0.is_finite())
        .min_by(|a, b| a.1 .0.total_cmp(&b.1 .0))?;
    Some(Collapse {
        f_c: f_c_grid[best_row],
        nu,
        err_min,
        f_c_grid,
        nu_grid,
        err,
        profile,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Curves made from an exact scaling form collapse at the f_c and ν they were made with.
    #[test]
    fn exact_scaling_form_is_recovered() {
        let levels = Levels::default();
        let (f_c, nu, phi) = (1.2, 1.5, 0.8);
        let sizes = [500.0, 2000.0, 8000.0, 32000.0];
        let curves: Vec<Vec<f64>> = sizes
            .iter()
            .map(|&n: &f64| {
                (0..levels.count)
                    .map(|k| {
                        let x = (levels.value(k) - f_c) * n.powf(1.0 / (2.0 * nu));
                        n.powf(phi) * (-x * x / 2.0).exp()
                    })
                    .collect()
            })
            .collect();
        let input: Vec<CollapseCurve> = curves
            .iter()
            .zip(sizes)
            .map(|(s, n)| CollapseCurve { s, contacts: n })
            .collect();
        let c = collapse(&input, &levels, phi, &CollapseParams::default()).unwrap();
        assert!((c.f_c - f_c).abs() < 0.015, "f_c = {}", c.f_c);
        assert!((c.nu - nu).abs() < 0.1, "nu = {}", c.nu);
        assert!(c.err_min < 0.05 * (sizes.len() * (sizes.len() - 1) / 2) as f64);
        assert_eq!(c.err.dim(), (201, 1351));
    }

    #[test]
    fn window_is_the_run_around_the_peak() {
        let levels = Levels { max: 6.0, count: 7 };
        let s = [8.0, 0.5, 2.0, 16.0, 4.0, 1.0, 0.0];
        assert_eq!(window(&s, &levels, 1.0 / 8.0), (2.0, 4.0));
    }
}
