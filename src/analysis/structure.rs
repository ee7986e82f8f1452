//! Structure of the packing and of its forces: g(r), g_f(r) and the bond-angle order Q₆ (paper §III.C).
//!
//! * g(r) = ⟨n_c(r)⟩ / (ρ_n 2π r Δr): n_c(r) counts the particles at distance [r, r + Δr) from a
//!   central particle, ρ_n = N_p / A is the number density; only particles at least r_max from
//!   every side of the domain are centres, so no edge correction is needed.
//! * g_f(r) = Σ_{i<j} δ(r_ij − r) (f_i − 1)(f_j − 1) / Σ_{i<j} δ(r_ij − r), with f = F/⟨F⟩ the
//!   normalised total normal force (the paper's F − ⟨F⟩, divided by ⟨F⟩ so that systems compare).
//! * Q₆ = (1/N_p) Σ_i (1/(C_i − 1)) Σ_{k=1}^{C_i−1} cos 6θ_k, θ_k the angle between consecutive
//!   contacts of particle i going round it (contact directions from centre to centre); the sum is
//!   over particles with C_i ≥ 2 and N_p counts them. Q₆ = 1 for a hexagonal crystal.
//!
//! Distances r are in mean diameters d̄ of each frame, so frames of different units average.

use super::network::Network;
use std::f64::consts::PI;

/// Range and resolution of g(r) and g_f(r).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct StructureParams {
    /// Largest distance, in mean diameters.
    pub r_max: f64,
    /// Number of distance bins.
    pub bins: usize,
}

impl Default for StructureParams {
    fn default() -> Self {
        StructureParams {
            r_max: 5.0,
            bins: 250,
        }
    }
}

/// Sums over systems, turned into [`Structure`] at the end.
#[derive(Clone, Debug)]
pub struct StructureSums {
    params: StructureParams,
    pairs_central: Vec<f64>,
    centre_density: f64,
    gf_num: Vec<f64>,
    gf_den: Vec<f64>,
    q6_sum: f64,
    q6_count: usize,
}

/// g(r), g_f(r) and Q₆ averaged over systems.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Structure {
    /// Bin centres, in mean diameters.
    pub r: Vec<f64>,
    /// g(r); NaN when no particle was far enough from the sides to be a centre.
    pub g: Vec<f64>,
    /// g_f(r); NaN in bins with fewer than a thousandth of the fullest bin's pairs.
    pub g_f: Vec<f64>,
    /// Q₆ (NaN when no particle has two contacts).
    pub q6: f64,
    /// Particles that entered Q₆.
    pub q6_particles: usize,
}

impl StructureSums {
    /// Empty sums.
    pub fn new(params: StructureParams) -> Self {
        StructureSums {
            params,
            pairs_central: vec![0.0; params.bins],
            centre_density: 0.0,
            gf_num: vec![0.0; params.bins],
            gf_den: vec![0.0; params.bins],
            q6_sum: 0.0,
            q6_count: 0,
        }
    }

    /// Adds one system.
    pub fn add(&mut self, net: &Network) {
        let d_mean = net.mean_diameter();
        let r_max = self.params.r_max * d_mean;
        let dr = self.params.r_max / self.params.bins as f64;
        let dom = net.domain;
        let central: Vec<bool> = (0..net.len())
            .map(|k| {
                net.x[k] - dom.x0 >= r_max
                    && dom.x1 - net.x[k] >= r_max
                    && net.y[k] - dom.y0 >= r_max
                    && dom.y1 - net.y[k] >= r_max
            })
            .collect();
        // Number density in particles per d̄².
        let density = net.len() as f64 * d_mean * d_mean / dom.area();
        self.centre_density += central.iter().filter(|&&c| c).count() as f64 * density;
        crate::spatial::pairs_within(&net.x, &net.y, r_max, |i, j, r| {
            let bin = ((r / d_mean / dr) as usize).min(self.params.bins - 1);
            self.pairs_central[bin] +=
                f64::from(u8::from(central[i])) + f64::from(u8::from(central[j]));
            self.gf_num[bin] += (net.f[i] - 1.0) * (net.f[j] - 1.0);
            self.gf_den[bin] += 1.0;
        });
        for k in 0..net.len() {
            let mut angles: Vec<f64> = net
                .neighbours_of(k)
                .iter()
                .map(|&j| (net.y[j as usize] - net.y[k]).atan2(net.x[j as usize] - net.x[k]))
                .collect();
            if angles.len() < 2 {
                continue;
            }
            angles.sort_by(f64::total_cmp);
            let mean_cos = angles
                .windows(2)
                .map(|w| (6.0 * (w[1] - w[0])).cos())
                .sum::<f64>()
                / (angles.len() - 1) as f64;
            self.q6_sum += mean_cos;
            self.q6_count += 1;
        }
    }

    /// The averages over every system added.
    pub fn finish(&self) -> Structure {
        let bins = self.params.bins;
        let dr = self.params.r_max / bins as f64;
        let r: Vec<f64> = (0..bins).map(|b| (b as f64 + 0.5) * dr).collect();
        let g = r
            .iter()
            .zip(&self.pairs_central)
            .map(|(&rc, &count)| {
                let shell = 2.0 * PI * rc * dr;
                count / (self.centre_density * shell)
            })
            .collect();
        // Bins with a thousandth of the fullest bin's pairs (the edges of the first peak) are noise.
        let enough = 1e-3 * self.gf_den.iter().copied().fold(0.0, f64::max);
        let g_f = self
            .gf_num
            .iter()
            .zip(&self.gf_den)
            .map(|(&n, &d)| {
                if d > 0.0 && d >= enough {
                    n / d
                } else {
                    f64::NAN
                }
            })
            .collect();
        Structure {
            r,
            g,
            g_f,
            q6: self.q6_sum / self.q6_count as f64,
            q6_particles: self.q6_count,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::network::SideRule;
    use crate::frame::Domain;
    use crate::synthetic::{square_crystal, triangular, ForceModel, Triangular};
    use rand::{Rng, SeedableRng};

    fn structure_of(nets: &[Network]) -> Structure {
        let mut sums = StructureSums::new(StructureParams::default());
        for n in nets {
            sums.add(n);
        }
        sums.finish()
    }

    #[test]
    fn q6_is_one_on_a_triangular_lattice_and_negative_on_a_square_one() {
        let mut t = Triangular::square(20, ForceModel::Contact, 1);
        t.jitter = 0.0;
        let tri = Network::from_frame(&triangular(&t), SideRule::DEFAULT).unwrap();
        assert!((structure_of(&[tri]).q6 - 1.0).abs() < 1e-9);
        // Square lattice: consecutive contacts 90° apart give cos 540° = −1, except where a missing
        // neighbour leaves a 180° gap inside the sorted angles (cos 1080° = +1): the 18 top-edge
        // particles (gap across +90°) and 18 right-edge ones (across 0°) average to 0. So
        // Q6 = −(400 − 36)/400 = −0.91 on a 20 × 20 crystal.
        let sq = Network::from_frame(&square_crystal(20, 1.0), SideRule::DEFAULT).unwrap();
        let q6 = structure_of(&[sq]).q6;
        assert!((q6 + 0.91).abs() < 1e-9, "square Q6 = {q6}");
    }

    /// Uniform random points (an ideal gas) have g(r) = 1 at every r.
    #[test]
    fn ideal_gas_has_flat_pair_correlation() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let side = 60.0;
        let nets: Vec<Network> = (0..8)
            .map(|_| {
                let n = 3000;
                let x: Vec<f64> = (0..n).map(|_| rng.gen_range(0.0..side)).collect();
                let y: Vec<f64> = (0..n).map(|_| rng.gen_range(0.0..side)).collect();
                let domain = Domain {
                    x0: 0.0,
                    y0: 0.0,
                    x1: side,
                    y1: side,
                };
                Network::new(
                    x,
                    y,
                    vec![0.5; n],
                    &vec![1.0; n],
                    &[],
                    domain,
                    SideRule::DEFAULT.tol,
                )
                .unwrap()
            })
            .collect();
        let st = structure_of(&nets);
        let (sum, count) =
            st.r.iter()
                .zip(&st.g)
                .filter(|(r, _)| **r > 1.0)
                .fold((0.0, 0), |(s, c), (_, g)| (s + g, c + 1));
        let mean = sum / count as f64;
        assert!((mean - 1.0).abs() < 0.02, "mean g = {mean}");
    }

    /// Forces summed from shared contact forces correlate between neighbours; independent ones do
    /// not. With six Exp(1) contact forces per particle, f = F/6 and neighbours share one contact,
    /// so g_f(1) = cov(f_i, f_j) = 1/36 (edge particles, with fewer contacts, add a little).
    #[test]
    fn force_correlation_sees_shared_contacts() {
        let first_shell = |forces| {
            let nets: Vec<Network> = (0..4)
                .map(|s| {
                    Network::from_frame(
                        &triangular(&Triangular::square(60, forces, s)),
                        SideRule::DEFAULT,
                    )
                    .unwrap()
                })
                .collect();
            let st = structure_of(&nets);
            let near: Vec<f64> =
                st.r.iter()
                    .zip(&st.g_f)
                    .filter(|(r, g)| (**r - 1.0).abs() < 0.1 && g.is_finite())
                    .map(|(_, g)| *g)
                    .collect();
            near.iter().sum::<f64>() / near.len() as f64
        };
        let correlated = first_shell(ForceModel::Contact);
        let independent = first_shell(ForceModel::Site);
        assert!(
            (correlated - 1.0 / 36.0).abs() < 0.006,
            "contact model g_f(1) = {correlated}"
        );
        assert!(
            independent.abs() < 0.006,
            "site model g_f(1) = {independent}"
        );
    }
}
