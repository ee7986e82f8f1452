//! Generated packings with known answers: the built-in default of `photonet demo`, test fixtures and
//! benchmark inputs.
//!
//! * [`triangular`]: a jittered triangular lattice of unit-spaced disks with its six-neighbour
//!   bonds (the same construction as `shared/bench/python_ref/gen_synthetic.py`). With
//!   [`ForceModel::Site`] every particle force is an independent Exp(1) number, so the network at
//!   threshold F̄ is random site percolation with occupation p = e^{−F̄}: on the triangular
//!   lattice p_c = ½, hence f_c = ln 2, ν = 4/3, D_f = 91/48, τ = 187/91 as the size grows.
//! * [`square_crystal`]: touching equal disks on a square lattice, all forces equal — the paper's
//!   thought experiment, one cluster filling the domain for F̄ ≤ 1 and nothing above.

use crate::frame::{Contacts, Domain, Frame, FrameMeta, Particles, Source, Units};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Exp1, StandardNormal};

/// How particle forces are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ForceModel {
    /// Independent Exp(1) per particle: random site percolation (contact forces are left 0).
    Site,
    /// Independent Exp(1) per contact, each particle's force the sum over its contacts
    /// (spatially correlated, as in a packing).
    Contact,
}

/// Settings of a [`triangular`] packing.
#[derive(Clone, Copy, Debug)]
pub struct Triangular {
    /// Sites per row.
    pub nx: usize,
    /// Rows.
    pub ny: usize,
    /// Standard deviation of the Gaussian jitter of each site, in lattice spacings.
    pub jitter: f64,
    /// Relative spread of the radii around ½ (clipped to [0.4, 0.6]).
    pub radius_spread: f64,
    /// Force model.
    pub forces: ForceModel,
    /// Seed of the generator.
    pub seed: u64,
}

impl Triangular {
    /// An `n × n` lattice with the Python reference's defaults (jitter 0.05, radius spread 0.04).
    pub fn square(n: usize, forces: ForceModel, seed: u64) -> Self {
        Triangular {
            nx: n,
            ny: n,
            jitter: 0.05,
            radius_spread: 0.04,
            forces,
            seed,
        }
    }
}

/// The triangular-lattice packing; its domain is the disks' bounding box and `system.L` is `nx`.
pub fn triangular(t: &Triangular) -> Frame {
    let mut rng = ChaCha8Rng::seed_from_u64(t.seed);
    let n = t.nx * t.ny;
    let mut particles = Particles::default();
    for k in 0..n {
        let (row, col) = (k / t.nx, k % t.nx);
        let gx: f64 = StandardNormal.sample(&mut rng);
        let gy: f64 = StandardNormal.sample(&mut rng);
        let gr: f64 = StandardNormal.sample(&mut rng);
        let x = col as f64 + 0.5 * (row % 2) as f64 + t.jitter * gx;
        let y = row as f64 * 3f64.sqrt() / 2.0 + t.jitter * gy;
        let r = (0.5 * (1.0 + t.radius_spread * gr)).clamp(0.4, 0.6);
        particles.push(k as u64, x, y, r, 0.0);
    }
    let mut contacts = Contacts::default();
    let site = |row: usize, col: usize| row * t.nx + col;
    for row in 0..t.ny {
        for col in 0..t.nx {
            let i = site(row, col);
            if col + 1 < t.nx {
                contacts.push(i, site(row, col + 1), 0.0, 0.0);
            }
            if row + 1 < t.ny {
                contacts.push(i, site(row + 1, col), 0.0, 0.0);
                if row % 2 == 0 && col >= 1 {
                    contacts.push(i, site(row + 1, col - 1), 0.0, 0.0);
                } else if row % 2 == 1 && col + 1 < t.nx {
                    contacts.push(i, site(row + 1, col + 1), 0.0, 0.0);
                }
            }
        }
    }
    match t.forces {
        ForceModel::Site => {
            for f in particles.force.iter_mut() {
                *f = Exp1.sample(&mut rng);
            }
        }
        ForceModel::Contact => {
            for c in 0..contacts.len() {
                let f: f64 = Exp1.sample(&mut rng);
                contacts.normal[c] = f;
                particles.force[contacts.i[c]] += f;
                particles.force[contacts.j[c]] += f;
            }
        }
    }
    let domain = particles.bounding_box();
    let mut meta = FrameMeta::new(Source::Sim, Units::Diameters, domain);
    meta.system.insert("L".into(), (t.nx as u64).into());
    meta.system
        .insert("model".into(), "triangular-lattice".into());
    meta.system.insert(
        "forces".into(),
        match t.forces {
            ForceModel::Site => "site-exp1",
            ForceModel::Contact => "contact-exp1",
        }
        .into(),
    );
    meta.seed = Some(t.seed);
    Frame {
        meta,
        particles,
        contacts,
        walls: None,
    }
}

/// `n × n` touching unit disks on a square lattice, every force `force`, domain `[0, n]²`.
pub fn square_crystal(n: usize, force: f64) -> Frame {
    let mut particles = Particles::default();
    let mut contacts = Contacts::default();
    for row in 0..n {
        for col in 0..n {
            let k = row * n + col;
            particles.push(k as u64, col as f64 + 0.5, row as f64 + 0.5, 0.5, force);
            if col + 1 < n {
                contacts.push(k, k + 1, force / 2.0, 0.0);
            }
            if row + 1 < n {
                contacts.push(k, k + n, force / 2.0, 0.0);
            }
        }
    }
    let domain = Domain {
        x0: 0.0,
        y0: 0.0,
        x1: n as f64,
        y1: n as f64,
    };
    let mut meta = FrameMeta::new(Source::Sim, Units::Diameters, domain);
    meta.system.insert("L".into(), (n as u64).into());
    meta.system.insert("model".into(), "square-crystal".into());
    meta.rho = Some(std::f64::consts::PI / 4.0);
    Frame {
        meta,
        particles,
        contacts,
        walls: None,
    }
}
