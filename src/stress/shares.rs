//! A disk's G² shared out among its contacts.
//!
//! Each pixel of the disk (within its radius minus the margin) goes to the contact point nearest
//! to it, and the share S_c of contact c is the sum of the four-direction stencil G² over its
//! pixels, in (full scale)². One number per disk (its mean G²) cannot tell one strong contact
//! from several moderate ones, and where the camera does not resolve the fringes near a contact
//! (20 px per diameter and below) the share grows faster than the contact force (S_c ∝ f_c^{1/α}
//! with 1/α between 1, fringes resolved, and 2, none resolved): summing S_c^α over the contacts
//! then follows the total force, where the disk's mean G² follows Σ f_c^{1/α}
//! ([`crate::stress::calibration`] fits α).

use super::g2::GreyImage;
use crate::frame::{Frame, Wall};

/// The contact points of every particle of a frame in pixel units (y down, the `bottom` wall on
/// the y0 side, as `photonet detect` and the renderer write them): for a contact (i, j) the
/// point on the centre line halfway across the gap (or overlap), for a wall contact the rim
/// point facing the wall. Each particle lists its contacts in the order of `contacts.csv`, then
/// its wall contacts in the order of `walls.csv`.
pub fn contact_points(frame: &Frame) -> Vec<Vec<[f64; 2]>> {
    let p = &frame.particles;
    let mut points = vec![Vec::new(); p.len()];
    let c = &frame.contacts;
    for (&i, &j) in c.i.iter().zip(&c.j) {
        let (dx, dy) = (p.x[j] - p.x[i], p.y[j] - p.y[i]);
        let d = dx.hypot(dy);
        let along = if d > 0.0 {
            (p.r[i] + 0.5 * (d - p.r[i] - p.r[j])) / d
        } else {
            0.0
        };
        let point = [p.x[i] + along * dx, p.y[i] + along * dy];
        points[i].push(point);
        points[j].push(point);
    }
    if let Some(w) = &frame.walls {
        for (&k, &wall) in w.particle.iter().zip(&w.wall) {
            let (x, y, r) = (p.x[k], p.y[k], p.r[k]);
            points[k].push(match wall {
                Wall::Left => [x - r, y],
                Wall::Right => [x + r, y],
                Wall::Bottom => [x, y - r],
                Wall::Top => [x, y + r],
            });
        }
    }
    points
}

/// Where each contact of `frame` sits in its particles' lists of [`contact_points`]: for each
/// contact (i, j) the pair (its index in i's list, its index in j's list), and for each wall
/// contact its index in its particle's list.
pub fn slots(frame: &Frame) -> (Vec<[usize; 2]>, Vec<usize>) {
    let mut next = vec![0usize; frame.particles.len()];
    let mut take = |k: usize| {
        next[k] += 1;
        next[k] - 1
    };
    let c = &frame.contacts;
    let pairs =
        c.i.iter()
            .zip(&c.j)
            .map(|(&i, &j)| [take(i), take(j)])
            .collect();
    let walls = frame
        .walls
        .iter()
        .flat_map(|w| w.particle.iter())
        .map(|&k| take(k))
        .collect();
    (pairs, walls)
}

/// Values listed per particle in the order of [`contact_points`] (`per_particle[k][c]` for its
/// c-th contact point), regrouped per contact: for each contact (i, j) of `frame` the pair
/// (i's value, j's value), and for each wall contact its particle's value (`None` where a
/// particle's list is short).
pub fn by_contact<T: Copy>(
    frame: &Frame,
    per_particle: &[&[T]],
) -> (Vec<[Option<T>; 2]>, Vec<Option<T>>) {
    let (pair_slots, wall_slots) = slots(frame);
    let c = &frame.contacts;
    let get = |k: usize, slot: usize| per_particle[k].get(slot).copied();
    let pairs =
        c.i.iter()
            .zip(&c.j)
            .zip(&pair_slots)
            .map(|((&i, &j), &[a, b])| [get(i, a), get(j, b)])
            .collect();
    let walls = frame
        .walls
        .iter()
        .flat_map(|w| w.particle.iter())
        .zip(&wall_slots)
        .map(|(&k, &slot)| get(k, slot))
        .collect();
    (pairs, walls)
}

/// A disk's G² shared among its contacts.
#[derive(Clone, Debug, PartialEq)]
pub struct Shares {
    /// S_c of each contact point, (full scale)²; one sum, the whole disk's, without contacts.
    pub sums: Vec<f64>,
    /// Pixels summed.
    pub pixels: usize,
}

impl Shares {
    /// The disk's mean G², (full scale)² per px² (0 without pixels).
    pub fn mean(&self) -> f64 {
        if self.pixels == 0 {
            0.0
        } else {
            self.sums.iter().sum::<f64>() / self.pixels as f64
        }
    }
}

/// The shares of the disk at (x, y) among `points`, over the pixels within `reach` of its centre
/// (the disk's radius minus the margin).
pub fn shares(image: &GreyImage, x: f64, y: f64, reach: f64, points: &[[f64; 2]]) -> Shares {
    let mut sums = vec![0.0; points.len().max(1)];
    let mut pixels = 0;
    for (col, row) in image.pixels_within(x, y, reach) {
        pixels += 1;
        let (px, py) = (col as f64 + 0.5, row as f64 + 0.5);
        let nearest = points
            .iter()
            .map(|q| (q[0] - px).powi(2) + (q[1] - py).powi(2))
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map_or(0, |(k, _)| k);
        sums[nearest] += image.gradient_squared(col, row);
    }
    Shares { sums, pixels }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::{Domain, FrameMeta, Source, Units, WallContacts};

    /// Two disks in contact, the left one also against the left wall.
    fn pair() -> Frame {
        let mut f = Frame {
            meta: FrameMeta::new(
                Source::Image,
                Units::Pixels,
                Domain {
                    x0: 0.0,
                    y0: 0.0,
                    x1: 40.0,
                    y1: 20.0,
                },
            ),
            particles: Default::default(),
            contacts: Default::default(),
            walls: Some(WallContacts::default()),
        };
        f.particles.push(0, 10.0, 10.0, 10.0, 0.0);
        f.particles.push(1, 30.0, 10.0, 9.0, 0.0);
        f.contacts.push(0, 1, 0.0, 0.0);
        let w = f.walls.as_mut().unwrap();
        w.particle.push(0);
        w.wall.push(Wall::Left);
        w.normal.push(0.0);
        w.tangential.push(0.0);
        f
    }

    #[test]
    fn contact_points_lie_halfway_across_the_gap_and_on_the_rim_facing_a_wall() {
        let points = contact_points(&pair());
        // Gap 1 px between the rims at x = 20 and x = 21: the point is at 20.5.
        assert_eq!(points[0], vec![[20.5, 10.0], [0.0, 10.0]]);
        assert_eq!(points[1], vec![[20.5, 10.0]]);
        let shares = [
            Shares {
                sums: vec![1.0, 2.0],
                pixels: 9,
            },
            Shares {
                sums: vec![3.0],
                pixels: 7,
            },
        ];
        let lists: Vec<&[f64]> = shares.iter().map(|s| s.sums.as_slice()).collect();
        let (pairs, walls) = by_contact(&pair(), &lists);
        assert_eq!(pairs, vec![[Some(1.0), Some(3.0)]]);
        assert_eq!(walls, vec![Some(2.0)]);
    }

    /// A gradient confined to the right half of a disk goes to the contact on the right; the
    /// shares add up to the disk's G² sum.
    #[test]
    fn each_pixel_goes_to_its_nearest_contact() {
        let (w, h) = (41, 41);
        let data = (0..w * h)
            .map(|k| {
                let col = k % w;
                if col > 25 {
                    0.02 * ((col * 7 + k / w * 3) % 5) as f32
                } else {
                    0.5
                }
            })
            .collect();
        let image = GreyImage {
            width: w,
            height: h,
            data,
        };
        let s = shares(&image, 20.5, 20.5, 15.0, &[[5.5, 20.5], [35.5, 20.5]]).sums;
        assert_eq!(s[0], 0.0);
        assert!(s[1] > 0.0);
        let whole = shares(&image, 20.5, 20.5, 15.0, &[]);
        assert!((whole.sums[0] - s[1]).abs() < 1e-12);
        let mean = image.mean_g2_within(20.5, 20.5, 15.0).unwrap();
        assert!((whole.mean() - mean).abs() < 1e-12);
    }
}
