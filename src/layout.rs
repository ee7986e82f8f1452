//! The geometry the stress stage works on: the disks, their contacts and wall contacts, and the
//! point where each contact touches each disk, in pixel units (y down, the `bottom` wall on the
//! y0 side, as `photonet detect` and the renderer write them). Detection builds it from what it
//! found; a frame (a rendered packing's truth) gives it too.

use crate::frame::{Frame, Wall};

/// The point on the centre line of disks `a` and `b`, each (x, y, r), halfway across their gap
/// (or overlap): at distance r_a + (d − r_a − r_b)/2 from a's centre, d the distance between
/// the centres (a's centre when they coincide).
pub fn halfway(a: [f64; 3], b: [f64; 3]) -> [f64; 2] {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let d = dx.hypot(dy);
    let along = if d > 0.0 {
        (a[2] + 0.5 * (d - a[2] - b[2])) / d
    } else {
        0.0
    };
    [a[0] + along * dx, a[1] + along * dy]
}

/// Disks with their contacts and wall contacts.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ContactLayout {
    /// Each disk's (x, y, r), pixels.
    pub disks: Vec<[f64; 3]>,
    /// Disk–disk contacts (i, j), i < j.
    pub pairs: Vec<[usize; 2]>,
    /// Disk–wall contacts (disk, wall).
    pub walls: Vec<(usize, Wall)>,
}

impl ContactLayout {
    /// The layout of a frame's particles, contacts and wall contacts.
    pub fn of_frame(frame: &Frame) -> ContactLayout {
        let p = &frame.particles;
        let c = &frame.contacts;
        ContactLayout {
            disks: (0..p.len()).map(|k| [p.x[k], p.y[k], p.r[k]]).collect(),
            pairs: c.i.iter().zip(&c.j).map(|(&i, &j)| [i, j]).collect(),
            walls: frame
                .walls
                .iter()
                .flat_map(|w| w.particle.iter().copied().zip(w.wall.iter().copied()))
                .collect(),
        }
    }

    /// The contact points of every disk: for a contact the [`halfway`] point, for a wall
    /// contact the rim point facing the wall. Each disk lists its contacts in the order of
    /// `pairs`, then its wall contacts in the order of `walls`.
    pub fn points(&self) -> Vec<Vec<[f64; 2]>> {
        let mut points = vec![Vec::new(); self.disks.len()];
        for &[i, j] in &self.pairs {
            let point = halfway(self.disks[i], self.disks[j]);
            points[i].push(point);
            points[j].push(point);
        }
        for &(k, wall) in &self.walls {
            let [x, y, r] = self.disks[k];
            points[k].push(match wall {
                Wall::Left => [x - r, y],
                Wall::Right => [x + r, y],
                Wall::Bottom => [x, y - r],
                Wall::Top => [x, y + r],
            });
        }
        points
    }

    /// Where each contact sits in its disks' lists of [`ContactLayout::points`]: for each pair
    /// (its index in i's list, its index in j's list), and for each wall contact its index in
    /// its disk's list.
    pub fn slots(&self) -> (Vec<[usize; 2]>, Vec<usize>) {
        let mut next = vec![0usize; self.disks.len()];
        let mut take = |k: usize| {
            next[k] += 1;
            next[k] - 1
        };
        let pairs = self
            .pairs
            .iter()
            .map(|&[i, j]| [take(i), take(j)])
            .collect();
        let walls = self.walls.iter().map(|&(k, _)| take(k)).collect();
        (pairs, walls)
    }

    /// Values listed per disk in the order of [`ContactLayout::points`] (`per_disk[k][c]` for
    /// its c-th contact point), regrouped per contact: for each pair (i's value, j's value), and
    /// for each wall contact its disk's value (`None` where a disk's list is short).
    pub fn by_contact<T: Copy>(&self, per_disk: &[&[T]]) -> (Vec<[Option<T>; 2]>, Vec<Option<T>>) {
        let (pair_slots, wall_slots) = self.slots();
        let get = |k: usize, slot: usize| per_disk[k].get(slot).copied();
        let pairs = self
            .pairs
            .iter()
            .zip(&pair_slots)
            .map(|(&[i, j], &[a, b])| [get(i, a), get(j, b)])
            .collect();
        let walls = self
            .walls
            .iter()
            .zip(&wall_slots)
            .map(|(&(k, _), &slot)| get(k, slot))
            .collect();
        (pairs, walls)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two disks in contact, the left one also against the left wall.
    fn pair() -> ContactLayout {
        ContactLayout {
            disks: vec![[10.0, 10.0, 10.0], [30.0, 10.0, 9.0]],
            pairs: vec![[0, 1]],
            walls: vec![(0, Wall::Left)],
        }
    }

    #[test]
    fn contact_points_lie_halfway_across_the_gap_and_on_the_rim_facing_a_wall() {
        let points = pair().points();
        // Gap 1 px between the rims at x = 20 and x = 21: the point is at 20.5.
        assert_eq!(points[0], vec![[20.5, 10.0], [0.0, 10.0]]);
        assert_eq!(points[1], vec![[20.5, 10.0]]);
        let lists: [&[f64]; 2] = [&[1.0, 2.0], &[3.0]];
        let (pairs, walls) = pair().by_contact(&lists);
        assert_eq!(pairs, vec![[Some(1.0), Some(3.0)]]);
        assert_eq!(walls, vec![Some(2.0)]);
    }
}
