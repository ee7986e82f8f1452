//! The contact graph of detected disks: geometry, optionally confirmed by the photoelastic
//! signal at the contact point; disks touching the container's sides.

use super::disks::{close_pairs, Disk};
use super::hough::Circle;
use crate::frame::{Domain, Wall};
use crate::stress::g2::GreyImage;

/// The default contact tolerance, pixels: on rendered packings at 20–60 px per diameter it
/// finds 95–100% of the true contacts with 95–97% precision (`photonet validate`). The radii
/// of touching disks come out slightly small (the narrow gaps beside a contact pull the rim
/// in, by ≈ 1.2 px² / r), which the tolerance absorbs.
pub const DEFAULT_TOL_PX: f64 = 0.6;

/// How contacts are decided.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ContactRule {
    /// Two disks touch when their centres are closer than r_i + r_j + this, pixels.
    pub tol_px: f64,
    /// When set, a geometric contact also needs at least this G² (full scale² per px²) within
    /// a fifth of the smaller radius of the contact point.
    pub g2_min: Option<f64>,
}

/// A contact between disks `i < j`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// First disk.
    pub i: usize,
    /// Second disk.
    pub j: usize,
    /// Contact point, pixels: on the centre line, halfway across the gap (or overlap).
    pub x: f64,
    /// Contact point, pixels.
    pub y: f64,
    /// G² of the stress image around the contact point.
    pub g2: f64,
}

/// The contacts of `disks` by `rule`, G² read from `stress`.
pub fn contacts(disks: &[Disk], stress: &GreyImage, rule: ContactRule) -> Vec<Contact> {
    let circles: Vec<Circle> = disks.iter().map(|d| d.circle).collect();
    let max_r = circles.iter().map(|c| c.r).fold(0.0, f64::max);
    close_pairs(&circles, 2.0 * max_r + rule.tol_px, |a, b| {
        circles[a].r + circles[b].r + rule.tol_px
    })
    .into_iter()
    .filter_map(|(i, j)| {
        let (a, b) = (circles[i], circles[j]);
        let d = (b.x - a.x).hypot(b.y - a.y);
        let along = a.r + 0.5 * (d - a.r - b.r);
        let (x, y) = (a.x + along * (b.x - a.x) / d, a.y + along * (b.y - a.y) / d);
        let g2 = stress
            .mean_g2_within(x, y, 0.2 * a.r.min(b.r))
            .unwrap_or(0.0);
        match rule.g2_min {
            Some(min) if g2 < min => None,
            _ => Some(Contact { i, j, x, y, g2 }),
        }
    })
    .collect()
}

/// Disks within `tol_px` of a side of `domain`, with the side (`bottom` is the y0 side).
pub fn wall_contacts(disks: &[Disk], domain: &Domain, tol_px: f64) -> Vec<(usize, Wall)> {
    let mut out = Vec::new();
    for (k, d) in disks.iter().enumerate() {
        let c = d.circle;
        let sides = [
            (c.x - c.r - domain.x0, Wall::Left),
            (domain.x1 - c.x - c.r, Wall::Right),
            (c.y - c.r - domain.y0, Wall::Bottom),
            (domain.y1 - c.y - c.r, Wall::Top),
        ];
        for (gap, wall) in sides {
            if gap <= tol_px {
                out.push((k, wall));
            }
        }
    }
    out
}
