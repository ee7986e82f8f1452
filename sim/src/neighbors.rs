//! Verlet list of candidate contacts, built with a cell grid, with each pair's tangential spring
//! kept beside it.
//!
//! A pair (i, j), i < j, is listed when its centres are closer than r_i + r_j + skin; the list
//! stays valid until some disk has moved by more than skin/2 since it was built, then it is
//! rebuilt. Pairs of two wall disks are never listed (walls do not interact). The list is sorted,
//! so a rebuild carries every surviving pair's spring over by a merge of the old and new lists.

use serde::{Deserialize, Serialize};

/// The pair list and the springs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VerletList {
    /// Candidate pairs (i, j), i < j, sorted.
    pub pairs: Vec<(u32, u32)>,
    /// Tangential spring ξ of each pair (zero while not in contact), d_ave.
    pub spring: Vec<[f64; 2]>,
    /// Reduced mass of each pair, m.
    pub reduced_mass: Vec<f64>,
    /// Positions at the last build.
    reference: Vec<[f64; 2]>,
    /// Skin, d_ave.
    skin: f64,
    /// Number of builds so far.
    pub builds: u64,
}

impl VerletList {
    /// An empty list with the given skin (built on first use).
    pub fn new(skin: f64) -> Self {
        VerletList {
            pairs: Vec::new(),
            spring: Vec::new(),
            reduced_mass: Vec::new(),
            reference: Vec::new(),
            skin,
            builds: 0,
        }
    }

    /// Whether some disk, at `positions` now, moved more than skin/2 since the last build (or
    /// there was none).
    #[inline]
    pub fn stale(&self, positions: impl ExactSizeIterator<Item = [f64; 2]>) -> bool {
        if self.reference.len() != positions.len() {
            return true;
        }
        let limit = 0.25 * self.skin * self.skin;
        self.reference
            .iter()
            .zip(positions)
            .any(|(r, p)| (p[0] - r[0]).powi(2) + (p[1] - r[1]).powi(2) > limit)
    }

    /// Rebuilds the list for disks at `x, y` with radii `radius` and masses `mass`; disks
    /// `first_wall..` are walls.
    pub fn rebuild(
        &mut self,
        x: &[f64],
        y: &[f64],
        radius: &[f64],
        mass: &[f64],
        first_wall: usize,
    ) {
        let n = x.len();
        let r_max = radius.iter().copied().fold(0.0, f64::max);
        let cell = 2.0 * r_max + self.skin;
        let (x_lo, y_lo) = (
            x.iter().copied().fold(f64::MAX, f64::min),
            y.iter().copied().fold(f64::MAX, f64::min),
        );
        let (x_hi, y_hi) = (
            x.iter().copied().fold(f64::MIN, f64::max),
            y.iter().copied().fold(f64::MIN, f64::max),
        );
        let nx = ((x_hi - x_lo) / cell) as usize + 1;
        let ny = ((y_hi - y_lo) / cell) as usize + 1;
        let cell_of = |k: usize| {
            let cx = (((x[k] - x_lo) / cell) as usize).min(nx - 1);
            let cy = (((y[k] - y_lo) / cell) as usize).min(ny - 1);
            (cx, cy)
        };
        // Counting sort of the disks into cells.
        let mut start = vec![0u32; nx * ny + 1];
        let cells: Vec<usize> = (0..n)
            .map(|k| {
                let (cx, cy) = cell_of(k);
                cy * nx + cx
            })
            .collect();
        for &c in &cells {
            start[c + 1] += 1;
        }
        for c in 0..nx * ny {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut members = vec![0u32; n];
        for (k, &c) in cells.iter().enumerate() {
            members[fill[c] as usize] = k as u32;
            fill[c] += 1;
        }
        let mut pairs = Vec::with_capacity(self.pairs.len().max(3 * n));
        for i in 0..n {
            let (cx, cy) = cell_of(i);
            let first = pairs.len();
            for oy in cy.saturating_sub(1)..=(cy + 1).min(ny - 1) {
                for ox in cx.saturating_sub(1)..=(cx + 1).min(nx - 1) {
                    let c = oy * nx + ox;
                    for &j in &members[start[c] as usize..start[c + 1] as usize] {
                        let j = j as usize;
                        if j <= i || (i >= first_wall && j >= first_wall) {
                            continue;
                        }
                        let reach = radius[i] + radius[j] + self.skin;
                        if (x[i] - x[j]).powi(2) + (y[i] - y[j]).powi(2) < reach * reach {
                            pairs.push((i as u32, j as u32));
                        }
                    }
                }
            }
            pairs[first..].sort_unstable();
        }
        // Carry the springs of pairs that stay listed.
        let mut spring = vec![[0.0; 2]; pairs.len()];
        let mut old = 0;
        for (k, p) in pairs.iter().enumerate() {
            while old < self.pairs.len() && self.pairs[old] < *p {
                old += 1;
            }
            if old < self.pairs.len() && self.pairs[old] == *p {
                spring[k] = self.spring[old];
            }
        }
        self.reduced_mass = pairs
            .iter()
            .map(|&(i, j)| {
                let (a, b) = (mass[i as usize], mass[j as usize]);
                a * b / (a + b)
            })
            .collect();
        self.pairs = pairs;
        self.spring = spring;
        self.reference = x.iter().zip(y).map(|(&a, &b)| [a, b]).collect();
        self.builds += 1;
    }
}
