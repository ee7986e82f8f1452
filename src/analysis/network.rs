//! The force network of one system: normalised forces on the contact graph, and which particles
//! touch which side of the domain.

use super::AnalysisError;
use photonet_sim::frame::{Domain, Frame, Wall};
use serde::Serialize;

/// Bit flags for the four sides of the domain a particle touches.
pub mod side {
    /// x = x0.
    pub const LEFT: u8 = 1;
    /// x = x1.
    pub const RIGHT: u8 = 2;
    /// y = y0.
    pub const BOTTOM: u8 = 4;
    /// y = y1.
    pub const TOP: u8 = 8;
}

/// Which opposite sides a cluster must connect to count as percolating.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SpanRule {
    /// Left to right or bottom to top.
    Any,
    /// Left to right.
    X,
    /// Bottom to top.
    Y,
    /// Left to right and bottom to top.
    Both,
}

impl SpanRule {
    /// Whether a cluster touching the sides in `flags` percolates under this rule.
    pub fn spans(self, flags: u8) -> bool {
        let x = flags & (side::LEFT | side::RIGHT) == side::LEFT | side::RIGHT;
        let y = flags & (side::BOTTOM | side::TOP) == side::BOTTOM | side::TOP;
        match self {
            SpanRule::Any => x || y,
            SpanRule::X => x,
            SpanRule::Y => y,
            SpanRule::Both => x && y,
        }
    }
}

/// The default side tolerance δ/r̄ (the rule of the Python peer in `shared/bench/python_ref`).
pub const DEFAULT_SIDE_TOL: f64 = 1.5;

/// How a particle is found to touch a side of the domain.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SideRule {
    /// Where the frame has wall contacts (`walls.csv`), a particle touches a wall's side exactly
    /// when it presses on that wall: the physical rule of a simulated box.
    pub walls: bool,
    /// Otherwise (a frame without wall contacts, the inner cuts of a subdomain, or `walls` off)
    /// a disk touches a side when its edge comes within this many mean radii of it.
    pub tol: f64,
}

impl SideRule {
    /// Wall contacts where they exist, the default tolerance elsewhere.
    pub const DEFAULT: SideRule = SideRule {
        walls: true,
        tol: DEFAULT_SIDE_TOL,
    };

    /// The geometric rule alone, with tolerance `tol` mean radii.
    pub fn tolerance(tol: f64) -> SideRule {
        SideRule { walls: false, tol }
    }

    /// The [`side`] flags of the walls each particle of `frame` presses on, when this rule takes
    /// them from the frame (`None`: the frame has no wall contacts, or the rule ignores them).
    pub fn wall_flags(&self, frame: &Frame) -> Option<Vec<u8>> {
        let walls = frame
            .walls
            .as_ref()
            .filter(|w| self.walls && !w.particle.is_empty())?;
        let mut flags = vec![0u8; frame.particles.len()];
        for (&k, wall) in walls.particle.iter().zip(&walls.wall) {
            flags[k] |= match wall {
                Wall::Left => side::LEFT,
                Wall::Right => side::RIGHT,
                Wall::Bottom => side::BOTTOM,
                Wall::Top => side::TOP,
            };
        }
        Some(flags)
    }
}

/// A system ready for the threshold sweep.
///
/// * `force[k] / ⟨force⟩` is the normalised force `f_k` that is compared with the threshold F̄
///   (the mean is over this system's particles);
/// * the contact graph is kept in compressed-row form (`offsets`, `neighbours`);
/// * particle `k` touches a side when its disk comes within δ of it, for example the left side
///   when `x_k − r_k ≤ x0 + δ`, with δ = `side_tol` × the mean radius. A disk cut by the side
///   (as at a wall it presses on, or at a subdomain cut) touches it whatever δ.
#[derive(Clone, Debug)]
pub struct Network {
    /// Centre x, in the frame's length unit.
    pub x: Vec<f64>,
    /// Centre y.
    pub y: Vec<f64>,
    /// Radius.
    pub r: Vec<f64>,
    /// Normalised force `force / ⟨force⟩` (dimensionless).
    pub f: Vec<f64>,
    /// Sides each particle touches ([`side`] flags).
    pub sides: Vec<u8>,
    /// The box whose opposite sides a percolating cluster connects.
    pub domain: Domain,
    /// Row offsets of the adjacency: neighbours of `k` are `neighbours[offsets[k]..offsets[k+1]]`.
    pub offsets: Vec<u32>,
    /// Concatenated neighbour lists.
    pub neighbours: Vec<u32>,
    /// Wall pressure: total normal wall force over the domain's perimeter (force per length),
    /// when the frame has `walls.csv`.
    pub wall_pressure: Option<f64>,
    /// Whether some of `sides` came from wall contacts rather than the tolerance.
    pub sides_from_walls: bool,
    /// The share of the wall force carried by disks pressed into a corner
    /// ([`super::corners::corner_share`]), when the frame has `walls.csv`.
    pub corner_share: Option<f64>,
}

impl Network {
    /// Builds the network of particles `x, y, r, force` joined by `edges` (index pairs) in `domain`.
    pub fn new(
        x: Vec<f64>,
        y: Vec<f64>,
        r: Vec<f64>,
        force: &[f64],
        edges: &[(usize, usize)],
        domain: Domain,
        side_tol: f64,
    ) -> Result<Network, AnalysisError> {
        let n = x.len();
        if n == 0 {
            return Err(AnalysisError::Empty("no particles".into()));
        }
        let mean_force = force.iter().sum::<f64>() / n as f64;
        if mean_force <= 0.0 || !mean_force.is_finite() {
            return Err(AnalysisError::Empty(format!(
                "the mean force is {mean_force}: no particle carries force"
            )));
        }
        let f = force.iter().map(|v| v / mean_force).collect();
        let delta = side_tol * r.iter().sum::<f64>() / n as f64;
        let sides = (0..n)
            .map(|k| {
                let mut s = 0;
                if x[k] - r[k] <= domain.x0 + delta {
                    s |= side::LEFT;
                }
                if x[k] + r[k] >= domain.x1 - delta {
                    s |= side::RIGHT;
                }
                if y[k] - r[k] <= domain.y0 + delta {
                    s |= side::BOTTOM;
                }
                if y[k] + r[k] >= domain.y1 - delta {
                    s |= side::TOP;
                }
                s
            })
            .collect();
        let mut degree = vec![0u32; n + 1];
        for &(i, j) in edges {
            degree[i + 1] += 1;
            degree[j + 1] += 1;
        }
        for k in 0..n {
            degree[k + 1] += degree[k];
        }
        let offsets = degree;
        let mut fill = offsets.clone();
        let mut neighbours = vec![0u32; 2 * edges.len()];
        for &(i, j) in edges {
            neighbours[fill[i] as usize] = j as u32;
            fill[i] += 1;
            neighbours[fill[j] as usize] = i as u32;
            fill[j] += 1;
        }
        Ok(Network {
            x,
            y,
            r,
            f,
            sides,
            domain,
            offsets,
            neighbours,
            wall_pressure: None,
            sides_from_walls: false,
            corner_share: None,
        })
    }

    /// Replaces the flags of the sides in `mask` by `walls` (flags per particle), keeping the
    /// geometric flags of the other sides.
    pub fn take_wall_sides(&mut self, walls: &[u8], mask: u8) {
        for (s, &w) in self.sides.iter_mut().zip(walls) {
            *s = (*s & !mask) | (w & mask);
        }
        self.sides_from_walls = mask != 0;
    }

    /// The network of a whole frame, its domain the frame's, its sides found by `rule`.
    pub fn from_frame(frame: &Frame, rule: SideRule) -> Result<Network, AnalysisError> {
        let p = &frame.particles;
        let edges: Vec<(usize, usize)> = frame
            .contacts
            .i
            .iter()
            .zip(&frame.contacts.j)
            .map(|(&i, &j)| (i, j))
            .collect();
        let mut net = Network::new(
            p.x.clone(),
            p.y.clone(),
            p.r.clone(),
            &p.force,
            &edges,
            frame.meta.domain,
            rule.tol,
        )?;
        if let Some(flags) = rule.wall_flags(frame) {
            net.take_wall_sides(&flags, side::LEFT | side::RIGHT | side::BOTTOM | side::TOP);
        }
        net.corner_share = super::corners::corner_share(frame);
        net.wall_pressure = frame.walls.as_ref().map(|w| {
            let d = frame.meta.domain;
            w.normal.iter().sum::<f64>() / (2.0 * (d.width() + d.height()))
        });
        Ok(net)
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether there are no particles (never true for a built network).
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Number of particle–particle contacts, the paper's N.
    pub fn contacts(&self) -> usize {
        self.neighbours.len() / 2
    }

    /// Neighbours of particle `k`.
    pub fn neighbours_of(&self, k: usize) -> &[u32] {
        &self.neighbours[self.offsets[k] as usize..self.offsets[k + 1] as usize]
    }

    /// Mean particle diameter.
    pub fn mean_diameter(&self) -> f64 {
        2.0 * self.r.iter().sum::<f64>() / self.len() as f64
    }
}
