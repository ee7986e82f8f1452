//! The fractal dimension D_f of a cluster by box counting (Minkowski–Bouligand), paper §III.B.
//!
//! The area the cluster's disks cover is rasterised on a fine pixel grid (`px_per_diameter`
//! pixels per mean diameter d̄). For each box side ε, from one mean diameter to the domain's longer
//! side in `sizes` logarithmic steps, the domain is tiled by ε × ε boxes from its lower-left corner
//! and N(ε) counts the boxes that hold covered area. A box cut by the domain's edge counts by the
//! fraction of its area inside the domain, so a side that does not divide the domain does not
//! inflate N(ε): a space-filling cluster gives N(ε) = A/ε² exactly, D_f = 2. Then
//! N(ε) ∝ ε^{−D_f}, and D_f is minus the least-squares slope of ln N against ln ε
//! (the paper writes the same law as N(r) ∼ r^{D_f} with r the inverse box size).

use super::fit::LinearFit;
use super::network::Network;

/// Resolution and number of box sizes.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct BoxCountParams {
    /// Raster resolution, pixels per mean particle diameter.
    pub px_per_diameter: f64,
    /// Number of box sides between one mean diameter and the domain side.
    pub sizes: usize,
}

impl Default for BoxCountParams {
    fn default() -> Self {
        BoxCountParams {
            px_per_diameter: 8.0,
            sizes: 500,
        }
    }
}

/// N(ε) and the slope fit.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BoxCount {
    /// Box sides ε, in the frame's length unit.
    pub eps: Vec<f64>,
    /// N(ε), edge boxes weighted by their area inside the domain.
    pub count: Vec<f64>,
    /// Fit of ln N against ln ε.
    pub fit: LinearFit,
    /// D_f = −slope.
    pub dimension: f64,
}

/// Bytes of the coverage raster of `net` ([`box_count`]): a flag and a 4-byte running sum per
/// pixel, at `px_per_diameter` pixels per mean diameter over the whole domain.
pub fn raster_bytes(net: &Network, params: &BoxCountParams) -> f64 {
    let h = net.mean_diameter() / params.px_per_diameter;
    let d = net.domain;
    5.0 * (d.width() / h + 1.0) * (d.height() / h + 1.0)
}

/// Box-counts the area covered by the disks of particles `members` of `net`.
pub fn box_count(net: &Network, members: &[usize], params: &BoxCountParams) -> Option<BoxCount> {
    if members.is_empty() {
        return None;
    }
    let d = net.domain;
    let mean_d = net.mean_diameter();
    let h = mean_d / params.px_per_diameter;
    let nx = (d.width() / h).ceil() as usize;
    let ny = (d.height() / h).ceil() as usize;
    // Integral image of coverage: sum[(i, j)] = covered pixels with column < i and row < j.
    let stride = nx + 1;
    let mut covered = vec![false; nx * ny];
    for &k in members {
        let (cx, cy, r) = (net.x[k] - d.x0, net.y[k] - d.y0, net.r[k]);
        let i0 = ((cx - r) / h).floor().max(0.0) as usize;
        let i1 = (((cx + r) / h).ceil().max(0.0) as usize).min(nx);
        let j0 = ((cy - r) / h).floor().max(0.0) as usize;
        let j1 = (((cy + r) / h).ceil().max(0.0) as usize).min(ny);
        for j in j0..j1 {
            let py = (j as f64 + 0.5) * h - cy;
            for i in i0..i1 {
                let px = (i as f64 + 0.5) * h - cx;
                if px * px + py * py <= r * r {
                    covered[j * nx + i] = true;
                }
            }
        }
    }
    let mut sum = vec![0u32; stride * (ny + 1)];
    for j in 0..ny {
        let mut row = 0u32;
        for i in 0..nx {
            row += u32::from(covered[j * nx + i]);
            sum[(j + 1) * stride + i + 1] = sum[j * stride + i + 1] + row;
        }
    }
    let rect = |i0: usize, i1: usize, j0: usize, j1: usize| {
        sum[j1 * stride + i1] + sum[j0 * stride + i0]
            - sum[j0 * stride + i1]
            - sum[j1 * stride + i0]
    };
    let side = d.width().max(d.height());
    let ratio = side / mean_d;
    let n = params.sizes.max(2);
    let eps: Vec<f64> = (0..n)
        .map(|k| mean_d * ratio.powf(k as f64 / (n - 1) as f64))
        .collect();
    let count: Vec<f64> = eps
        .iter()
        .map(|&e| {
            let bx = (d.width() / e).ceil() as usize;
            let by = (d.height() / e).ceil() as usize;
            let edge = |b: usize, len: f64, pixels: usize| {
                let lo = b as f64 * e;
                let hi = ((b + 1) as f64 * e).min(len);
                let p0 = ((lo / h).round() as usize).min(pixels);
                let p1 = ((hi / h).round() as usize).min(pixels);
                (p0, p1, (hi - lo) / e)
            };
            let mut total = 0.0;
            for b in 0..by {
                let (j0, j1, wy) = edge(b, d.height(), ny);
                for a in 0..bx {
                    let (i0, i1, wx) = edge(a, d.width(), nx);
                    if rect(i0, i1, j0, j1) > 0 {
                        total += wx * wy;
                    }
                }
            }
            total
        })
        .collect();
    let ln_e: Vec<f64> = eps.iter().map(|e| e.ln()).collect();
    let ln_n: Vec<f64> = count.iter().map(|c| c.ln()).collect();
    let fit = LinearFit::new(&ln_e, &ln_n)?;
    Some(BoxCount {
        dimension: -fit.slope,
        eps,
        count,
        fit,
    })
}
