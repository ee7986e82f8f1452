//! A bootstrap interval for φ: the statistical uncertainty of S_max, which the regression's
//! Student-t interval cannot see with three or four sizes (it rests on the scatter of those few
//! points about the line, with t₀.₉₇₅ = 12.7 for three).
//!
//! Each replicate redraws every size's systems with replacement, recomputes S_max = max_k S(F̄_k)
//! from the redrawn systems' cluster sums (as [`super::ensemble::SizeCurves`] does) and refits
//! ln S_max against ln N; the interval is the 2.5% and 97.5% quantiles of the replicates' slopes.
//! Systems are treated as independent, which the parts of one cut domain are only approximately.

use super::fit::LinearFit;
use super::sweep::LevelStats;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Number of bootstrap replicates.
pub const REPLICATES: usize = 1000;

/// The 95% bootstrap interval of φ from every size's per-system sweeps and ln N per size;
/// `None` with fewer than two sizes, or when a size has one system only.
pub fn phi_ci95(sweeps: &[Vec<Vec<LevelStats>>], ln_n: &[f64]) -> Option<[f64; 2]> {
    if sweeps.len() < 2 || sweeps.iter().any(|s| s.len() < 2) {
        return None;
    }
    // A fixed seed: the same frames give the same interval.
    let mut rng = ChaCha8Rng::seed_from_u64(0x9e37_79b9);
    let mut slopes = Vec::with_capacity(REPLICATES);
    let mut ln_s = vec![0.0; sweeps.len()];
    for _ in 0..REPLICATES {
        for (size, systems) in sweeps.iter().enumerate() {
            let levels = systems[0].len();
            let (mut s1, mut s2) = (vec![0u64; levels], vec![0u64; levels]);
            for _ in 0..systems.len() {
                let pick = &systems[rng.gen_range(0..systems.len())];
                for (k, st) in pick.iter().enumerate() {
                    s1[k] += st.sum_s;
                    s2[k] += st.sum_s2;
                }
            }
            let s_max = s1
                .iter()
                .zip(&s2)
                .filter(|(a, _)| **a > 0)
                .map(|(a, b)| *b as f64 / *a as f64)
                .fold(0.0, f64::max);
            ln_s[size] = s_max.ln();
        }
        if let Some(fit) = LinearFit::new(ln_n, &ln_s) {
            slopes.push(fit.slope);
        }
    }
    if slopes.len() < REPLICATES / 2 {
        return None;
    }
    slopes.sort_by(f64::total_cmp);
    let at = |q: f64| slopes[((slopes.len() - 1) as f64 * q).round() as usize];
    Some([at(0.025), at(0.975)])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A system whose only non-percolating cluster has `s` particles, at every level.
    fn system(s: u64, levels: usize) -> Vec<LevelStats> {
        let st = LevelStats {
            sum_s: s,
            sum_s2: s * s,
            ..LevelStats::default()
        };
        vec![st; levels]
    }

    #[test]
    fn identical_systems_give_a_point_interval_on_the_true_slope() {
        // S_max = N^0.8 exactly at N = 100, 400, 1600.
        let ns = [100.0f64, 400.0, 1600.0];
        let sweeps: Vec<Vec<Vec<LevelStats>>> = ns
            .iter()
            .map(|n| vec![system(n.powf(0.8).round() as u64, 3); 5])
            .collect();
        let ln_n: Vec<f64> = ns.iter().map(|n| n.ln()).collect();
        let [lo, hi] = phi_ci95(&sweeps, &ln_n).unwrap();
        assert!(
            (lo - 0.8).abs() < 0.01 && (hi - lo).abs() < 1e-12,
            "{lo} {hi}"
        );
    }

    #[test]
    fn scatter_between_systems_widens_the_interval_and_covers_the_slope() {
        let ns = [100.0f64, 400.0, 1600.0];
        let sweeps: Vec<Vec<Vec<LevelStats>>> = ns
            .iter()
            .map(|n| {
                let s = n.powf(0.8);
                [0.5, 0.8, 1.0, 1.2, 1.5]
                    .iter()
                    .map(|m| system((s * m).round() as u64, 3))
                    .collect()
            })
            .collect();
        let ln_n: Vec<f64> = ns.iter().map(|n| n.ln()).collect();
        let [lo, hi] = phi_ci95(&sweeps, &ln_n).unwrap();
        assert!(lo < 0.8 && hi > 0.8 && hi - lo > 0.05, "{lo} {hi}");
        assert!(phi_ci95(&sweeps[..1], &ln_n[..1]).is_none());
    }
}
