//! The contact graph of detected disks: geometry, optionally confirmed by the photoelastic
//! signal at the contact point; disks touching the container's sides.

use super::disks::{close_pairs, Disk, RadiusRange};
use super::hough::Circle;
use super::parallax::Parallax;
use crate::frame::{Domain, Wall};
use crate::picture::GreyImage;

/// The default contact tolerance, pixels: 2% of the smallest class's diameter, at least
/// 1.5 px. Geometry alone cannot tell a contact from a gap narrower than the measurement error
/// (the radii of touching disks also come out slightly small: the narrow gaps beside a contact
/// pull the rim in, by ≈ 1.2 px² / r), so the tolerance is generous and the gap test of the
/// detection image ([`DEFAULT_DARKNESS_MAX`]) removes the near misses.
pub fn default_tol_px(classes: &[RadiusRange]) -> f64 {
    (0.02 * super::disks::smallest_diameter(classes)).max(1.5)
}

/// The default largest [`gap_darkness`] of a contact, when the disks are found on a
/// bright-field picture: on rendered packings at 20–60 px per diameter, geometry within
/// [`default_tol_px`] and this gap test find 99.9–100% of the true contacts with 97–99%
/// precision (`photonet validate`).
pub const DEFAULT_DARKNESS_MAX: f64 = 0.1;

/// Fewest disks whose nearest gaps can set an [`apparent_gap_px`].
const MIN_GAP_DISKS: usize = 8;

/// Largest [`apparent_gap_px`], in radii of the smallest class (`min` of its range): disks
/// standing further apart than this do not touch, whatever their faces look like.
const MAX_GAP_RADII: f64 = 0.15;

/// The apparent gap between touching disks' outlines, pixels. In a bright-field picture the
/// faces of real disks often show inset from their edges (light meeting a disk's side near its
/// rim, a chamfer or a rough cut, is refracted away: a dark band a pixel or two wide), so that
/// touching disks stand a few pixels apart, and so do the circles fitted to their faces. Each
/// disk's nearest gap d − r_i − r_j then peaks there, as it peaks at 0 where the outlines meet.
/// The apparent gap is the median of the disks' nearest gaps where that median is positive and
/// within [`MAX_GAP_RADII`] of the smallest radius and their robust spread is within
/// `tol_px` (a peak, not the spread of a loose packing); 0 otherwise.
pub fn apparent_gap_px(circles: &[Circle], classes: &[RadiusRange], tol_px: f64) -> f64 {
    let r_min = classes.iter().map(|c| c.min).fold(f64::INFINITY, f64::min);
    let max_gap = MAX_GAP_RADII * r_min;
    if circles.len() < MIN_GAP_DISKS || !max_gap.is_finite() {
        return 0.0;
    }
    // A disk with no neighbour within reach counts as an infinite gap.
    let mut nearest: Vec<f64> = nearest_neighbours(circles, max_gap + tol_px)
        .iter()
        .map(|n| n.map_or(f64::INFINITY, |(gap, _)| gap))
        .collect();
    nearest.sort_unstable_by(f64::total_cmp);
    let m = super::median(&nearest);
    let peaked = m > 0.0 && m <= max_gap && super::robust_spread(&nearest) <= tol_px;
    if peaked {
        m
    } else {
        0.0
    }
}

/// Each circle's nearest neighbour among those within `reach` of touching it, with their gap
/// d − r_i − r_j, pixels.
fn nearest_neighbours(circles: &[Circle], reach: f64) -> Vec<Option<(f64, usize)>> {
    let max_r = circles.iter().map(|c| c.r).fold(0.0, f64::max);
    let mut nearest: Vec<Option<(f64, usize)>> = vec![None; circles.len()];
    for (i, j) in close_pairs(circles, 2.0 * max_r + reach, |i, j| {
        circles[i].r + circles[j].r + reach
    }) {
        let (a, b) = (circles[i], circles[j]);
        let gap = (b.x - a.x).hypot(b.y - a.y) - a.r - b.r;
        for (k, other) in [(i, j), (j, i)] {
            if nearest[k].map_or(true, |(best, _)| gap < best) {
                nearest[k] = Some((gap, other));
            }
        }
    }
    nearest
}

/// Whether touching disks merge in the detection image, so that [`gap_darkness`] can tell a
/// contact from a near miss: the median darkness of each disk's nearest pair, among the pairs
/// within `gap_px` + `tol_px` of touching, is at most [`DEFAULT_DARKNESS_MAX`]. Where the faces
/// show inset from their edges (see [`apparent_gap_px`]) a dark line divides touching disks
/// too; in an overlapping packing of soft disks whose overlaps are about twice the inset, some
/// of the pairs merge and some do not, and the gap test would keep only the first.
pub fn faces_merge(image: &GreyImage, disks: &[Disk], gap_px: f64, tol_px: f64) -> bool {
    let levels = PictureLevels::measure(image, disks);
    let circles: Vec<Circle> = disks.iter().map(|d| d.circle).collect();
    let nearest = nearest_neighbours(&circles, gap_px + tol_px);
    let mut darkness: Vec<f64> = nearest
        .iter()
        .enumerate()
        .filter_map(|(k, n)| n.map(|(_, other)| (k, other)))
        .filter(|(k, other)| k < other || nearest[*other].map_or(true, |(_, o)| o != *k))
        .map(|(k, other)| {
            let (a, b) = (circles[k], circles[other]);
            let [x, y] = crate::layout::halfway([a.x, a.y, a.r], [b.x, b.y, b.r]);
            gap_darkness(image, a, b, x, y, levels)
        })
        .collect();
    if darkness.is_empty() {
        return true;
    }
    darkness.sort_unstable_by(f64::total_cmp);
    super::median(&darkness) <= DEFAULT_DARKNESS_MAX
}

/// How contacts are decided.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ContactRule {
    /// Two disks touch when their centres are closer than r_i + r_j + `gap_px` + this, pixels.
    pub tol_px: f64,
    /// A disk touches a side of the container when its rim is closer than `gap_px`/2 + this,
    /// pixels.
    pub wall_tol_px: f64,
    /// The apparent gap between touching disks' outlines, pixels (see [`apparent_gap_px`]);
    /// `None` in the settings: measured on the disks found.
    pub gap_px: Option<f64>,
    /// When set, a geometric contact also needs at least this [`face_g2`] (full scale² per
    /// px²) on both disks, as PeGS asks of both sides.
    pub g2_min: Option<f64>,
    /// When set, a geometric contact must show no gap darker than this in the detection image
    /// (see [`gap_darkness`]).
    pub darkness_max: Option<f64>,
}

impl ContactRule {
    /// The default rule for disks of `classes`: [`default_tol_px`], [`default_wall_tol_px`], the
    /// gap measured on the disks, no G² or gap test of its own.
    pub fn defaults(classes: &[RadiusRange]) -> ContactRule {
        ContactRule {
            tol_px: default_tol_px(classes),
            wall_tol_px: default_wall_tol_px(classes),
            gap_px: None,
            g2_min: None,
            darkness_max: None,
        }
    }
}

/// Intensity levels of the detection image: inside disks and in the gaps between them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PictureLevels {
    /// Typical intensity inside a disk.
    pub disk: f64,
    /// Typical intensity of a wide gap.
    pub gap: f64,
}

impl PictureLevels {
    /// The median intensity at the disks' centres and the 2nd percentile of the picture.
    pub fn measure(image: &GreyImage, disks: &[Disk]) -> PictureLevels {
        let mut centres: Vec<f64> = disks
            .iter()
            .filter_map(|d| super::refine::sample(image, d.circle.x, d.circle.y))
            .collect();
        centres.sort_unstable_by(f64::total_cmp);
        let [gap] = super::percentiles(&image.data, [0.02]);
        PictureLevels {
            disk: centres.get(centres.len() / 2).copied().unwrap_or(1.0),
            gap: gap as f64,
        }
    }
}

/// How dark the detection image gets between disks `a` and `b` around their contact point
/// (x, y): with I_d the mean intensity just inside the two rims and I_min the lowest intensity
/// on the centre line within a pixel of the gap, darkness = (I_d − I_min) / (I_d (1 − g/d)),
/// g/d the picture's gap-to-disk level ratio (so uneven lighting cancels): 0 where the disks
/// merge, 1 for a gap as dark as a wide one. Touching disks show only the blur of the thin
/// wedge beside the contact; a gap of a few tenths of a pixel already shows.
pub fn gap_darkness(
    image: &GreyImage,
    a: Circle,
    b: Circle,
    x: f64,
    y: f64,
    levels: PictureLevels,
) -> f64 {
    let d = (b.x - a.x).hypot(b.y - a.y);
    let (ux, uy) = ((b.x - a.x) / d, (b.y - a.y) / d);
    let gap = (d - a.r - b.r).max(0.0);
    let inside = 0.5 * gap + (0.25 * a.r.min(b.r)).max(2.0);
    let at = |s: f64| super::refine::sample(image, x + s * ux, y + s * uy);
    let (Some(ia), Some(ib)) = (at(-inside), at(inside)) else {
        return 0.0;
    };
    let reach = 0.5 * gap + 1.0;
    let steps = (2.0 * reach / 0.25).ceil() as usize;
    let lowest = (0..=steps)
        .filter_map(|k| at(-reach + k as f64 * 0.25))
        .fold(f64::INFINITY, f64::min);
    let disk = 0.5 * (ia + ib);
    let contrast = disk * (1.0 - levels.gap / levels.disk);
    if contrast <= 0.0 || !lowest.is_finite() {
        return 0.0;
    }
    ((disk - lowest) / contrast).max(0.0)
}

/// A contact between disks `i < j`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// First disk.
    pub i: usize,
    /// Second disk.
    pub j: usize,
    /// Contact point, pixels ([`crate::layout::halfway`]).
    pub x: f64,
    /// Contact point, pixels.
    pub y: f64,
    /// [`face_g2`] of the stress image on disk `i` and on disk `j`.
    pub g2: [f64; 2],
    /// [`gap_darkness`] of the detection image at the contact.
    pub darkness: f64,
}

/// Radius of the patch of [`face_g2`], in radii of its disk.
const FACE_PATCH_RADII: f64 = 0.25;

/// The photoelastic evidence of a contact on one of its disks, (full scale)² per px²: the
/// mean G² of the stress image over a patch of radius ρ = [`FACE_PATCH_RADII`] r inside the
/// disk's face, centred on the line of centres at r − `rim_band_px` − ρ − 1 from its centre (the
/// patch and the stencil's pixel of reach stop at the rim band, whose G² the rim makes rather
/// than the stress). The fringes a load concentrates at the contact fill the patch; an unloaded
/// contact leaves it as quiet as the rest of the face. `toward` is the unit vector to the other disk.
pub fn face_g2(stress: &GreyImage, disk: Circle, toward: (f64, f64), rim_band_px: f64) -> f64 {
    let rho = FACE_PATCH_RADII * disk.r;
    let s = (disk.r - rim_band_px - rho - 1.0).max(0.0);
    stress
        .mean_g2_within(disk.x + s * toward.0, disk.y + s * toward.1, rho)
        .unwrap_or(0.0)
}

/// The [`face_g2`] of `stress` on both disks of a contact between `a` and `b`, each patch on the
/// line of centres toward the other disk and clear of the rim band `rim_band_px`.
pub fn face_evidence(stress: &GreyImage, a: Circle, b: Circle, rim_band_px: f64) -> [f64; 2] {
    let d = (b.x - a.x).hypot(b.y - a.y).max(f64::MIN_POSITIVE);
    let u = ((b.x - a.x) / d, (b.y - a.y) / d);
    [
        face_g2(stress, a, u, rim_band_px),
        face_g2(stress, b, (-u.0, -u.1), rim_band_px),
    ]
}

/// The contacts of `disks` by `rule`, the gaps read from `detect_on` and the [`face_g2`] of
/// both disks from `stress` (clear of its rim band, `rim_band_px`). In a
/// picture with `parallax` each pair's tolerance grows by both outlines' bulges along the line
/// of centres (|**u**·**n**|/2 each): a mid-plane radius is known only to within which face's rim
/// its rays caught.
pub fn contacts(
    disks: &[Disk],
    parallax: Option<Parallax>,
    detect_on: &GreyImage,
    stress: &GreyImage,
    rim_band_px: f64,
    rule: ContactRule,
) -> Vec<Contact> {
    let levels = PictureLevels::measure(detect_on, disks);
    let circles: Vec<Circle> = disks.iter().map(|d| d.circle).collect();
    let max_r = circles.iter().map(|c| c.r).fold(0.0, f64::max);
    let parallax = parallax.unwrap_or(Parallax::NONE);
    let gap = rule.gap_px.unwrap_or(0.0);
    let max_bulge = circles
        .iter()
        .map(|c| parallax.largest_bulge(c.x, c.y))
        .fold(0.0, f64::max);
    close_pairs(
        &circles,
        2.0 * (max_r + max_bulge) + gap + rule.tol_px,
        |i, j| {
            let (a, b) = (circles[i], circles[j]);
            let theta = (b.y - a.y).atan2(b.x - a.x);
            let n = (theta.cos(), theta.sin());
            let slack = parallax.bulge(a.x, a.y, n) + parallax.bulge(b.x, b.y, n);
            a.r + b.r + gap + rule.tol_px + slack
        },
    )
    .into_iter()
    .filter_map(|(i, j)| {
        let (a, b) = (circles[i], circles[j]);
        let [x, y] = crate::layout::halfway([a.x, a.y, a.r], [b.x, b.y, b.r]);
        let g2 = face_evidence(stress, a, b, rim_band_px);
        let darkness = gap_darkness(detect_on, a, b, x, y, levels);
        let dark = rule.darkness_max.is_some_and(|max| darkness > max);
        let faint = rule.g2_min.is_some_and(|min| g2[0].min(g2[1]) < min);
        (!dark && !faint).then_some(Contact {
            i,
            j,
            x,
            y,
            g2,
            darkness,
        })
    })
    .collect()
}

/// The default largest gap between a disk's rim and a side of the container for a wall contact,
/// pixels: the contact tolerance plus a quarter of the smallest class's diameter. A wall of
/// disks (the simulator's, after the paper) lets a disk sit in the dip between two wall disks,
/// up to ≈ 0.13 diameters past the inner face (and further in a squeezed corner), while the
/// domain's side lies along the median rim of the outer layer; the second row of disks lies
/// ≳ 0.8 diameters further in.
pub fn default_wall_tol_px(classes: &[RadiusRange]) -> f64 {
    default_tol_px(classes) + 0.25 * super::disks::smallest_diameter(classes)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A triangular lattice of disks of radius `r` whose outlines stand `gap` px apart, each
    /// centre moved by `jitter` px (a fixed pseudo-random pattern).
    fn lattice(r: f64, gap: f64, jitter: f64) -> Vec<Circle> {
        let pitch = 2.0 * r + gap;
        (0..36)
            .map(|k| {
                let (row, col) = ((k / 6) as f64, (k % 6) as f64);
                let wobble = |s: f64| jitter * (s * 12.9898 + k as f64 * 78.233).sin();
                Circle {
                    x: pitch * (col + 0.5 * (row % 2.0)) + wobble(1.0),
                    y: pitch * row * 0.75_f64.sqrt() + wobble(2.0),
                    r,
                }
            })
            .collect()
    }

    #[test]
    fn the_gap_between_touching_faces_is_read_off_a_packing_and_only_off_a_packing() {
        let classes = [RadiusRange {
            min: 45.0,
            max: 56.0,
        }];
        let gap = |circles: &[Circle]| apparent_gap_px(circles, &classes, 2.0);
        // Faces inset by 2 px: touching disks stand 4 px apart.
        assert!((gap(&lattice(50.0, 4.0, 0.3)) - 4.0).abs() < 0.5);
        // Outlines that meet or overlap: no gap.
        assert_eq!(gap(&lattice(50.0, -1.0, 0.3)), 0.0);
        // A loose packing (nearest gaps spread over ±3 px about 5 px) and a dilute one (20 px
        // apart, beyond 0.15 r) are not packings of inset faces.
        assert_eq!(gap(&lattice(50.0, 5.0, 3.0)), 0.0);
        assert_eq!(gap(&lattice(50.0, 20.0, 0.3)), 0.0);
        // Too few disks to tell.
        assert_eq!(gap(&lattice(50.0, 4.0, 0.3)[..6]), 0.0);
    }

    #[test]
    fn face_evidence_sees_the_fringes_of_a_loaded_contact_and_not_the_rim() {
        // A disk of radius 40 at (60, 60): a dark rim band 4 px wide (a steep edge all round)
        // and, within 15 px of its right-hand contact point (100, 60), fringes of period 6 px.
        let (w, h) = (120, 120);
        let data = (0..w * h)
            .map(|k| {
                let (x, y) = ((k % w) as f64 + 0.5, (k / w) as f64 + 0.5);
                let depth = 40.0 - (x - 60.0).hypot(y - 60.0);
                let from_contact = (x - 100.0).hypot(y - 60.0);
                let level = if depth < 0.0 {
                    1.0
                } else if depth < 4.0 {
                    0.1
                } else if from_contact < 15.0 {
                    0.5 + 0.4 * (std::f64::consts::TAU * from_contact / 6.0).cos()
                } else {
                    0.5
                };
                level as f32
            })
            .collect();
        let stress = GreyImage {
            width: w,
            height: h,
            data,
        };
        let disk = Circle {
            x: 60.0,
            y: 60.0,
            r: 40.0,
        };
        let loaded = face_g2(&stress, disk, (1.0, 0.0), 4.0);
        let unloaded = face_g2(&stress, disk, (0.0, 1.0), 4.0);
        assert!(loaded > 1e-3, "{loaded}");
        assert!(unloaded < 1e-6, "{unloaded}");
        // Without keeping clear of the rim band the quiet side picks up the rim's edge.
        assert!(face_g2(&stress, disk, (0.0, 1.0), 0.0) > 1e-4);
    }

    #[test]
    fn a_picture_in_parallax_widens_each_pairs_tolerance_by_both_bulges() {
        // Two disks of radius 40, 5 px apart along x, 300 and 380 px right of the principal
        // point: with k = 0.02 their faces are offset by 6 and 7.6 px along the line of centres,
        // bulges of 3 and 3.8 px, so the gap lies within 2 px + 6.8 px; a third disk 5 px below
        // the first, across the offsets, stays out.
        let disk = |x: f64, y: f64| Disk {
            circle: Circle { x, y, r: 40.0 },
            class: 0,
            edge: false,
            support: 1.0,
        };
        let disks = [disk(400.0, 100.0), disk(485.0, 100.0), disk(400.0, 185.0)];
        let flat = GreyImage {
            width: 600,
            height: 300,
            data: vec![0.5; 600 * 300],
        };
        let rule = ContactRule {
            tol_px: 2.0,
            wall_tol_px: 2.0,
            gap_px: None,
            g2_min: None,
            darkness_max: None,
        };
        let parallax = Parallax {
            per_px: 0.02,
            centre: [100.0, 100.0],
        };
        let pairs = |p: Option<Parallax>| -> Vec<(usize, usize)> {
            contacts(&disks, p, &flat, &flat, 0.0, rule)
                .iter()
                .map(|c| (c.i, c.j))
                .collect()
        };
        assert_eq!(pairs(None), vec![]);
        assert_eq!(pairs(Some(parallax)), vec![(0, 1)]);
    }
}
