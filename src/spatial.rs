//! Pairs of points closer than a distance, through a cell list: the one pair search of the
//! image and analysis sides (detection's touching circles, the structure's g(r)). The
//! simulator's Verlet list (`photonet_sim::neighbors`) is its own: it keeps the contact springs
//! beside the pairs and is rebuilt only when a disk has moved half the skin.

/// Most cells a side: bounds the grid's memory whatever the points' extent.
const MAX_CELLS_PER_SIDE: f64 = 1024.0;

/// Calls `visit(i, j, r_ij)` for every pair i < j of the points (`x[k]`, `y[k]`) closer than
/// `r_max`. The cells are squares of side at least `r_max` (larger when the points spread over
/// more than [`MAX_CELLS_PER_SIDE`] of them), so each pair lies in one cell or two neighbours.
pub fn pairs_within(x: &[f64], y: &[f64], r_max: f64, mut visit: impl FnMut(usize, usize, f64)) {
    let n = x.len().min(y.len());
    if n < 2 || r_max.is_nan() || r_max <= 0.0 {
        return;
    }
    let lo = |v: &[f64]| v[..n].iter().copied().fold(f64::INFINITY, f64::min);
    let hi = |v: &[f64]| v[..n].iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (x0, y0) = (lo(x), lo(y));
    let extent = (hi(x) - x0).max(hi(y) - y0);
    let side = r_max.max(extent / MAX_CELLS_PER_SIDE);
    let nx = ((hi(x) - x0) / side).floor() as usize + 1;
    let ny = ((hi(y) - y0) / side).floor() as usize + 1;
    let cell_of = |k: usize| {
        let cx = (((x[k] - x0) / side) as usize).min(nx - 1);
        let cy = (((y[k] - y0) / side) as usize).min(ny - 1);
        (cx, cy)
    };
    // Compressed cell list: the points of cell c are members[start[c]..start[c + 1]].
    let mut start = vec![0usize; nx * ny + 1];
    for k in 0..n {
        let (cx, cy) = cell_of(k);
        start[cy * nx + cx + 1] += 1;
    }
    for c in 0..nx * ny {
        start[c + 1] += start[c];
    }
    let mut fill = start.clone();
    let mut members = vec![0usize; n];
    for k in 0..n {
        let (cx, cy) = cell_of(k);
        let c = cy * nx + cx;
        members[fill[c]] = k;
        fill[c] += 1;
    }
    let r2 = r_max * r_max;
    for i in 0..n {
        let (cx, cy) = cell_of(i);
        for oy in cy.saturating_sub(1)..=(cy + 1).min(ny - 1) {
            for ox in cx.saturating_sub(1)..=(cx + 1).min(nx - 1) {
                let c = oy * nx + ox;
                for &j in &members[start[c]..start[c + 1]] {
                    if j <= i {
                        continue;
                    }
                    let (dx, dy) = (x[j] - x[i], y[j] - y[i]);
                    let d2 = dx * dx + dy * dy;
                    if d2 < r2 {
                        visit(i, j, d2.sqrt());
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn every_close_pair_is_found_once_as_by_brute_force() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        // Clustered points and one far away: the grid is capped, the pairs still all found.
        let mut x: Vec<f64> = (0..400).map(|_| rng.gen_range(0.0..20.0)).collect();
        let mut y: Vec<f64> = (0..400).map(|_| rng.gen_range(0.0..20.0)).collect();
        x.push(1e7);
        y.push(-3e6);
        let mut found = Vec::new();
        pairs_within(&x, &y, 1.3, |i, j, r| found.push((i, j, r)));
        found.sort_by_key(|p| (p.0, p.1));
        let mut brute = Vec::new();
        for i in 0..x.len() {
            for j in i + 1..x.len() {
                let r = (x[j] - x[i]).hypot(y[j] - y[i]);
                if r < 1.3 {
                    brute.push((i, j));
                }
            }
        }
        assert!(!brute.is_empty());
        let pairs: Vec<(usize, usize)> = found.iter().map(|p| (p.0, p.1)).collect();
        assert_eq!(pairs, brute);
        assert!(found
            .iter()
            .all(|p| (p.2 - (x[p.1] - x[p.0]).hypot(y[p.1] - y[p.0])).abs() < 1e-12));
    }
}
