//! The simulated box: mobile disks integrated with the Gear scheme, four walls of disks moving
//! inward, the Verlet list with the contact springs, and measurements of the current state.
//!
//! Geometry: the box's inner faces are x = s, x = L − s, y = s, y = L − s for wall displacement
//! s; each wall is a row of L disks of diameter 1 centred half a diameter outside its face at
//! along-wall positions k + ½ (k = 0 … L − 1), moving inward at the wall speed. Wall disks do not
//! interact with each other; with mobile disks they interact by the same law as mobile pairs,
//! with mass 1 in the reduced mass (they move as prescribed, whatever the force). The packing
//! fraction is ρ = Σ π r_i² / (L − 2s)².

use crate::forces::{Contact, ContactLaw, Geometry, Pair};
use crate::frame::{self, Contacts, Domain, Frame, FrameMeta, Particles, Wall, WallContacts};
use crate::integrate::Gear;
use crate::neighbors::VerletList;
use crate::params::Params;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Mass given to wall disks in the reduced mass.
pub const WALL_MASS: f64 = 1.0;

/// The whole state of a run: enough to continue it bit for bit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct System {
    /// Parameters.
    pub params: Params,
    /// Radii of the mobile disks.
    pub radius: Vec<f64>,
    /// x of the mobile disks.
    pub x: Gear,
    /// y of the mobile disks.
    pub y: Gear,
    /// Rotation angle of the mobile disks.
    pub angle: Gear,
    /// Whether the box has walls (a free system has none).
    pub walls: bool,
    /// Wall displacement s from the initial box (d_ave).
    pub wall_shift: f64,
    /// Initial box: inner faces at `wall_origin` and `L − wall_origin` before any motion.
    pub wall_origin: f64,
    /// Current wall speed (internal units, inward positive).
    pub wall_speed: f64,
    /// Candidate contacts and springs.
    pub list: VerletList,
    /// Time since the start, √(d_ave/g).
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
}

/// What the force loop reads of one disk, packed so that a pair touches two cache lines.
#[derive(Clone, Copy, Debug, Default)]
struct Disk {
    p: [f64; 2],
    v: [f64; 2],
    omega: f64,
    radius: f64,
}

/// A listed pair that touches in this step.
#[derive(Clone, Copy, Debug)]
struct Touching {
    /// Index in the Verlet list (of its spring).
    pair: u32,
    /// The two disks, as listed.
    i: u32,
    j: u32,
    /// Their reduced mass.
    reduced_mass: f64,
    /// Where they meet.
    geometry: Geometry,
}

/// Per-step work arrays, rebuilt from the state; never saved.
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    disks: Vec<Disk>,
    radius: Vec<f64>,
    mass: Vec<f64>,
    force: Vec<[f64; 3]>,
    touching: Vec<Touching>,
    inverse_mass: Vec<f64>,
    inverse_inertia: Vec<f64>,
    /// Largest overlap seen in the last step, d_ave.
    pub max_overlap: f64,
}

/// One contact of a measured state.
#[derive(Clone, Copy, Debug)]
pub struct MeasuredContact {
    /// Mobile disk.
    pub i: usize,
    /// Other disk: mobile index, or `n + k` for wall disk k.
    pub j: usize,
    /// The force.
    pub contact: Contact,
}

/// The contacts and forces of the current (corrected) state.
#[derive(Clone, Debug)]
pub struct Measurement {
    /// Every contact.
    pub contacts: Vec<MeasuredContact>,
    /// Net force on each mobile disk.
    pub net_force: Vec<[f64; 2]>,
    /// Σ |F_n| over each mobile disk's contacts, walls included.
    pub total_normal: Vec<f64>,
    /// Net torque on each mobile disk.
    pub net_torque: Vec<f64>,
    /// Σ |F_n| over wall contacts / the inner perimeter 4(L − 2s): force per length, m g/d_ave.
    pub pressure: f64,
    /// Force of each wall on the disks: left, right, bottom, top.
    pub wall_force: [[f64; 2]; 4],
}

impl System {
    /// The paper's start: N_p disks with flat random diameters (or the bidisperse mixture) on a
    /// square lattice at ρ_start, Gaussian random velocities (σ = `v_init` per component, total
    /// momentum removed), no spin. With the mixture at q = 1.4 the spacing is below d_l, so
    /// neighbouring large disks start overlapping by up to ≈ 0.03 d_ave and push apart at once.
    ///
    /// The lattice has n = ⌈√N_p⌉ sites a side in a box of side s₀ = √(Σ π r²/ρ_start), so ρ is
    /// exactly ρ_start and the walls start at (L − s₀)/2; the disks take a random subset of the
    /// sites. Its spacing s₀/n is at least the largest diameter 1 + r_p/2 for L ≥ 50 at
    /// ρ_start = 0.63, so no disks overlap; at L = 25 (N_p = 500 → 23² sites, spacing ≈ 1.087
    /// < 1.1) neighbours that are both large overlap by at most 1 + r_p/2 − s₀/n ≈ 0.013 d_ave,
    /// and these few overlaps relax in the first collision times. This keeps the paper's N_p.
    pub fn new(params: Params, seed: u64) -> System {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n = params.particle_count();
        let mut radius: Vec<f64> = (0..n)
            .map(|k| 0.5 * params.diameter(k, n, rng.gen::<f64>()))
            .collect();
        if params.size_ratio > 1.0 {
            // The mixture comes sorted by size; the lattice sites are taken in order.
            radius.shuffle(&mut rng);
        }
        let area: f64 = radius.iter().map(|r| PI * r * r).sum();
        let side = (area / params.rho_start).sqrt();
        let origin = 0.5 * (params.l as f64 - side);
        let per_row = (n as f64).sqrt().ceil() as usize;
        let spacing = side / per_row as f64;
        let mut sites: Vec<usize> = (0..per_row * per_row).collect();
        for k in 0..n {
            let pick = rng.gen_range(k..sites.len());
            sites.swap(k, pick);
        }
        let mut chosen = sites[..n].to_vec();
        chosen.sort_unstable();
        let px: Vec<f64> = chosen
            .iter()
            .map(|s| origin + (s % per_row) as f64 * spacing + 0.5 * spacing)
            .collect();
        let py: Vec<f64> = chosen
            .iter()
            .map(|s| origin + (s / per_row) as f64 * spacing + 0.5 * spacing)
            .collect();
        let tau = params.tau_c();
        let normal = Normal::new(0.0, params.v_init / tau).expect("v_init is finite");
        let mut vx: Vec<f64> = (0..n).map(|_| normal.sample(&mut rng)).collect();
        let mut vy: Vec<f64> = (0..n).map(|_| normal.sample(&mut rng)).collect();
        let mass: Vec<f64> = radius.iter().map(|r| 4.0 * r * r).collect();
        let total: f64 = mass.iter().sum();
        let (mx, my) = (0..n).fold((0.0, 0.0), |(a, b), k| {
            (a + mass[k] * vx[k], b + mass[k] * vy[k])
        });
        for k in 0..n {
            vx[k] -= mx / total;
            vy[k] -= my / total;
        }
        let dt = params.dt_internal();
        System {
            params,
            radius,
            x: Gear::new(px, &vx, dt),
            y: Gear::new(py, &vy, dt),
            angle: Gear::new(vec![0.0; n], &vec![0.0; n], dt),
            walls: true,
            wall_shift: 0.0,
            wall_origin: origin,
            wall_speed: params.vc / tau,
            list: VerletList::new(params.skin),
            time: 0.0,
            steps: 0,
        }
    }

    /// Mobile disks from explicit positions, velocities and spins, without walls (for tests and
    /// experiments with few bodies).
    pub fn free(
        params: Params,
        radius: Vec<f64>,
        pos: Vec<[f64; 2]>,
        vel: Vec<[f64; 2]>,
        spin: Vec<f64>,
    ) -> System {
        let dt = params.dt_internal();
        let x = Gear::new(
            pos.iter().map(|p| p[0]).collect(),
            &vel.iter().map(|v| v[0]).collect::<Vec<_>>(),
            dt,
        );
        let y = Gear::new(
            pos.iter().map(|p| p[1]).collect(),
            &vel.iter().map(|v| v[1]).collect::<Vec<_>>(),
            dt,
        );
        let angle = Gear::new(vec![0.0; radius.len()], &spin, dt);
        System {
            params: Params { l: 4, ..params },
            radius,
            x,
            y,
            angle,
            walls: false,
            wall_shift: 0.0,
            wall_origin: 0.0,
            wall_speed: 0.0,
            list: VerletList::new(params.skin),
            time: 0.0,
            steps: 0,
        }
    }

    /// Number of mobile disks.
    pub fn len(&self) -> usize {
        self.radius.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.radius.is_empty()
    }

    /// Mass of mobile disk k, m_k = d_k² (m).
    pub fn mass(&self, k: usize) -> f64 {
        4.0 * self.radius[k] * self.radius[k]
    }

    /// The inner faces: (low, high), equal for x and y.
    pub fn faces(&self) -> (f64, f64) {
        let s = self.wall_origin + self.wall_shift;
        (s, self.params.l as f64 - s)
    }

    /// The box inside the walls' inner faces.
    pub fn domain(&self) -> Domain {
        let (lo, hi) = self.faces();
        Domain {
            x0: lo,
            y0: lo,
            x1: hi,
            y1: hi,
        }
    }

    /// Packing fraction Σ π r² / (area inside the inner faces).
    pub fn rho(&self) -> f64 {
        let (lo, hi) = self.faces();
        self.radius.iter().map(|r| PI * r * r).sum::<f64>() / ((hi - lo) * (hi - lo))
    }

    /// Wall displacement at which ρ reaches `rho`.
    pub fn shift_for_rho(&self, rho: f64) -> f64 {
        let area: f64 = self.radius.iter().map(|r| PI * r * r).sum();
        0.5 * (self.params.l as f64 - (area / rho).sqrt()) - self.wall_origin
    }

    /// Kinetic energy (translation and rotation) per mobile disk, m d_ave²/τ_c².
    pub fn kinetic_energy_per_disk(&self) -> f64 {
        let dt = self.params.dt_internal();
        let tau = self.params.tau_c();
        let e: f64 = (0..self.len())
            .map(|k| {
                let m = self.mass(k);
                let (vx, vy, w) = (
                    self.x.velocity(k, dt),
                    self.y.velocity(k, dt),
                    self.angle.velocity(k, dt),
                );
                0.5 * m * (vx * vx + vy * vy)
                    + 0.5 * (m * 4.0 * self.radius[k] * self.radius[k] / 8.0) * w * w
            })
            .sum();
        e / self.len() as f64 * tau * tau
    }

    /// Number of wall disks (4 L, or 0 for a free system).
    fn wall_disks(&self) -> usize {
        if self.walls {
            4 * self.params.l
        } else {
            0
        }
    }

    /// Which wall disk k belongs to, and its position and velocity.
    fn wall_disk(&self, k: usize) -> (Wall, [f64; 2], [f64; 2]) {
        let l = self.params.l;
        let along = (k % l) as f64 + 0.5;
        let (lo, hi) = self.faces();
        let v = self.wall_speed;
        match k / l {
            0 => (Wall::Left, [lo - 0.5, along], [v, 0.0]),
            1 => (Wall::Right, [hi + 0.5, along], [-v, 0.0]),
            2 => (Wall::Bottom, [along, lo - 0.5], [0.0, v]),
            _ => (Wall::Top, [along, hi + 0.5], [0.0, -v]),
        }
    }

    /// Fills the scratch arrays with the current Gear values (positions, velocities) of every disk.
    #[inline(always)]
    fn load(&self, s: &mut Scratch) {
        let n = self.len();
        let total = n + self.wall_disks();
        let inverse_dt = 1.0 / self.params.dt_internal();
        if s.radius.len() != total {
            s.radius = self.radius.clone();
            s.radius.resize(total, 0.5);
            s.mass = (0..n).map(|k| self.mass(k)).collect();
            s.mass.resize(total, WALL_MASS);
            s.inverse_mass = (0..n).map(|k| 1.0 / self.mass(k)).collect();
            s.inverse_inertia = (0..n)
                .map(|k| 8.0 / (self.mass(k) * 4.0 * self.radius[k] * self.radius[k]))
                .collect();
            s.disks = vec![Disk::default(); total];
        }
        let (x, y) = (&self.x.r, &self.y.r);
        let mobile = s.disks[..n]
            .iter_mut()
            .zip(x[0].iter().zip(&y[0]))
            .zip(x[1].iter().zip(&y[1]))
            .zip(self.angle.r[1].iter().zip(&self.radius));
        for (((d, (&x, &y)), (&vx, &vy)), (&spin, &radius)) in mobile {
            *d = Disk {
                p: [x, y],
                v: [vx * inverse_dt, vy * inverse_dt],
                omega: spin * inverse_dt,
                radius,
            };
        }
        for k in 0..self.wall_disks() {
            let (_, p, v) = self.wall_disk(k);
            s.disks[n + k] = Disk {
                p,
                v,
                omega: 0.0,
                radius: 0.5,
            };
        }
    }

    /// Rebuilds `list` for the disks of `s` (walls from `first_wall` on) when it is stale.
    #[inline(always)]
    fn refresh(list: &mut VerletList, s: &Scratch, first_wall: usize) {
        if list.stale(s.disks.iter().map(|d| d.p)) {
            let (x, y): (Vec<f64>, Vec<f64>) = s.disks.iter().map(|d| (d.p[0], d.p[1])).unzip();
            list.rebuild(&x, &y, &s.radius, &s.mass, first_wall);
        }
    }

    /// The pair of disks a, b (reduced mass m̄) as the contact law sees it.
    #[inline]
    fn pair(a: &Disk, b: &Disk, reduced_mass: f64) -> Pair {
        Pair {
            d: [a.p[0] - b.p[0], a.p[1] - b.p[1]],
            radius: [a.radius, b.radius],
            v: [a.v[0] - b.v[0], a.v[1] - b.v[1]],
            omega: [a.omega, b.omega],
            reduced_mass,
        }
    }

    /// One time step: predict, move the walls, evaluate the contact forces at the predicted state
    /// (advancing the springs), correct.
    ///
    /// On x86-64 processors with AVX2 the step runs as code compiled for them: the same
    /// arithmetic in the same order (no fused multiply–add), so the same bits, in about a quarter
    /// fewer instructions (three-operand forms, four-wide predictor and corrector).
    pub fn step(&mut self, s: &mut Scratch) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor supports AVX2, checked just above.
            unsafe { self.step_avx2(s) };
            return;
        }
        self.step_portable(s);
    }

    /// [`System::step`] compiled for AVX2.
    ///
    /// # Safety
    /// The processor must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn step_avx2(&mut self, s: &mut Scratch) {
        self.step_portable(s);
    }

    /// [`System::step`] for any processor; inlined into each compiled variant.
    #[inline(always)]
    fn step_portable(&mut self, s: &mut Scratch) {
        let n = self.len();
        let dt = self.params.dt_internal();
        let law = ContactLaw::new(&self.params);
        self.x.predict();
        self.y.predict();
        self.angle.predict();
        self.wall_shift += self.wall_speed * dt;
        self.time += dt;
        self.load(s);
        Self::refresh(&mut self.list, s, n);
        s.force.clear();
        s.force.resize(n, [0.0; 3]);
        // Two passes: the first finds the touching pairs and their geometry (short independent
        // chains through the square root and the division), the second their forces.
        let list = &mut self.list;
        let disks = &s.disks[..];
        s.touching.clear();
        for (k, ((p, spring), &reduced_mass)) in list
            .pairs
            .iter()
            .zip(list.spring.iter_mut())
            .zip(&list.reduced_mass)
            .enumerate()
        {
            let (a, b) = (&disks[p.0 as usize], &disks[p.1 as usize]);
            match Geometry::of([a.p[0] - b.p[0], a.p[1] - b.p[1]], a.radius + b.radius) {
                None => *spring = [0.0, 0.0],
                Some(geometry) => s.touching.push(Touching {
                    pair: k as u32,
                    i: p.0,
                    j: p.1,
                    reduced_mass,
                    geometry,
                }),
            }
        }
        let mut max_overlap: f64 = 0.0;
        let force = &mut s.force[..];
        for t in &s.touching {
            let (i, j) = (t.i as usize, t.j as usize);
            let pair = Self::pair(&disks[i], &disks[j], t.reduced_mass);
            let c = law.force(&pair, &t.geometry, &mut list.spring[t.pair as usize], true);
            if c.overlap > max_overlap {
                max_overlap = c.overlap;
            }
            let fi = &mut force[i];
            fi[0] += c.force[0];
            fi[1] += c.force[1];
            fi[2] += c.torque[0];
            if j < n {
                let fj = &mut force[j];
                fj[0] -= c.force[0];
                fj[1] -= c.force[1];
                fj[2] += c.torque[1];
            }
        }
        s.max_overlap = max_overlap;
        let (force, inv_m, inv_i) = (&s.force, &s.inverse_mass, &s.inverse_inertia);
        self.x.correct(|k| force[k][0] * inv_m[k], dt);
        self.y.correct(|k| force[k][1] * inv_m[k], dt);
        self.angle.correct(|k| force[k][2] * inv_i[k], dt);
        self.steps += 1;
    }

    /// Contacts and forces of the current corrected state (springs read, not advanced).
    pub fn measure(&self) -> Measurement {
        let mut s = Scratch::default();
        self.load(&mut s);
        let n = self.len();
        let law = ContactLaw::new(&self.params);
        let mut list = self.list.clone();
        Self::refresh(&mut list, &s, n);
        let mut m = Measurement {
            contacts: Vec::new(),
            net_force: vec![[0.0; 2]; n],
            total_normal: vec![0.0; n],
            net_torque: vec![0.0; n],
            pressure: 0.0,
            wall_force: [[0.0; 2]; 4],
        };
        let mut wall_normal = 0.0;
        for ((p, spring), &mass) in list.pairs.iter().zip(&list.spring).zip(&list.reduced_mass) {
            let (i, j) = (p.0 as usize, p.1 as usize);
            let mut xi = *spring;
            let Some(c) = law.evaluate(&Self::pair(&s.disks[i], &s.disks[j], mass), &mut xi, false)
            else {
                continue;
            };
            m.net_force[i][0] += c.force[0];
            m.net_force[i][1] += c.force[1];
            m.net_torque[i] += c.torque[0];
            m.total_normal[i] += c.normal.abs();
            if j < n {
                m.net_force[j][0] -= c.force[0];
                m.net_force[j][1] -= c.force[1];
                m.net_torque[j] += c.torque[1];
                m.total_normal[j] += c.normal.abs();
            } else {
                wall_normal += c.normal.abs();
                let w = (j - n) / self.params.l;
                m.wall_force[w][0] += c.force[0];
                m.wall_force[w][1] += c.force[1];
            }
            m.contacts.push(MeasuredContact { i, j, contact: c });
        }
        let (lo, hi) = self.faces();
        m.pressure = wall_normal / (4.0 * (hi - lo));
        m
    }

    /// The current state as a frame (units d_ave; `force` the total normal force Σ|F_n|).
    pub fn to_frame(&self, seed: u64, realization: u64) -> Frame {
        let m = self.measure();
        let n = self.len();
        let mut particles = Particles::default();
        for k in 0..n {
            particles.push(
                k as u64,
                self.x.r[0][k],
                self.y.r[0][k],
                self.radius[k],
                m.total_normal[k],
            );
        }
        particles.extra = vec![
            frame::Column {
                name: "fx".into(),
                values: m.net_force.iter().map(|f| f[0]).collect(),
            },
            frame::Column {
                name: "fy".into(),
                values: m.net_force.iter().map(|f| f[1]).collect(),
            },
            frame::Column {
                name: "torque".into(),
                values: m.net_torque.clone(),
            },
        ];
        let mut contacts = Contacts::default();
        let (mut cx, mut cy) = (Vec::new(), Vec::new());
        let mut walls = WallContacts::default();
        let (mut wx, mut wy) = (Vec::new(), Vec::new());
        for c in &m.contacts {
            if c.j < n {
                contacts.push(c.i, c.j, c.contact.normal.abs(), c.contact.tangential);
                cx.push(self.x.r[0][c.i] + c.contact.arm_i[0]);
                cy.push(self.y.r[0][c.i] + c.contact.arm_i[1]);
            } else {
                walls.particle.push(c.i);
                walls.wall.push(self.wall_disk(c.j - n).0);
                walls.normal.push(c.contact.normal.abs());
                walls.tangential.push(c.contact.tangential);
                wx.push(self.x.r[0][c.i] + c.contact.arm_i[0]);
                wy.push(self.y.r[0][c.i] + c.contact.arm_i[1]);
            }
        }
        walls.extra = vec![
            frame::Column {
                name: "cx".into(),
                values: wx,
            },
            frame::Column {
                name: "cy".into(),
                values: wy,
            },
        ];
        contacts.extra = vec![
            frame::Column {
                name: "cx".into(),
                values: cx,
            },
            frame::Column {
                name: "cy".into(),
                values: cy,
            },
        ];
        let mut meta = FrameMeta::new(frame::Source::Sim, frame::Units::Diameters, self.domain());
        meta.rho = Some(self.rho());
        if let serde_json::Value::Object(map) =
            serde_json::to_value(self.params).expect("params serialise")
        {
            meta.system = map;
        }
        meta.system.insert("N_p".into(), (n as u64).into());
        meta.seed = Some(seed);
        meta.realization = Some(realization);
        let tau = self.params.tau_c();
        meta.extra.insert("time".into(), (self.time / tau).into());
        meta.extra.insert("steps".into(), self.steps.into());
        meta.extra.insert("pressure".into(), m.pressure.into());
        Frame {
            meta,
            particles,
            contacts,
            walls: Some(walls),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::NamedSystem;

    /// The step compiled for AVX2 (taken on processors that have it) and the portable one give
    /// the same state to the last bit: no fused or reordered arithmetic. On a processor without
    /// AVX2 both calls run the portable step.
    #[test]
    fn the_avx2_step_gives_the_same_bits_as_the_portable_one() {
        let params = Params {
            vc: 0.02,
            ..Params::named(NamedSystem::Reference, 10)
        };
        let mut a = System::new(params, 7);
        let mut b = a.clone();
        let (mut sa, mut sb) = (Scratch::default(), Scratch::default());
        let mut touched = false;
        for _ in 0..3000 {
            a.step(&mut sa);
            b.step_portable(&mut sb);
            touched |= sa.max_overlap > 0.0;
        }
        assert!(touched, "the disks never touched");
        assert!(a == b, "the two steps part");
    }
}
