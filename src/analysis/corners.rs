//! The box's corners. In the paper's protocol the four walls are rows of disks that do not
//! interact with each other, so at each corner two rows pass through each other and pinch the
//! few disks caught between them. Those disks press on two perpendicular walls at once; this
//! module finds them, measures their share of the wall force, and removes them from a frame so
//! that their effect on the statistics can be measured (`analyze --drop-corners`).

use photonet_sim::frame::{Contacts, Frame, Particles, Wall, WallContacts};

/// The disks of `frame` in contact with a vertical (left or right) and a horizontal (bottom or
/// top) wall at once, ascending; empty without `walls.csv`.
pub fn corner_disks(frame: &Frame) -> Vec<usize> {
    let Some(w) = &frame.walls else {
        return Vec::new();
    };
    let mut flags = vec![(false, false); frame.particles.len()];
    for (&k, wall) in w.particle.iter().zip(&w.wall) {
        match wall {
            Wall::Left | Wall::Right => flags[k].0 = true,
            Wall::Bottom | Wall::Top => flags[k].1 = true,
        }
    }
    (0..flags.len())
        .filter(|&k| flags[k].0 && flags[k].1)
        .collect()
}

/// The fraction of the total wall normal force carried by the contacts of the corner disks
/// (`None` without wall force).
pub fn corner_share(frame: &Frame) -> Option<f64> {
    let w = frame.walls.as_ref()?;
    let total: f64 = w.normal.iter().sum();
    if total <= 0.0 {
        return None;
    }
    let corner = corner_disks(frame);
    let at_corners: f64 = w
        .particle
        .iter()
        .zip(&w.normal)
        .filter(|(k, _)| corner.binary_search(k).is_ok())
        .map(|(_, f)| f)
        .sum();
    Some(at_corners / total)
}

/// `frame` without the particles `drop` (ascending), their contacts and wall contacts; the
/// other particles keep their ids and order.
pub fn without(frame: &Frame, drop: &[usize]) -> Frame {
    let n = frame.particles.len();
    let mut new_index = vec![None; n];
    let mut particles = Particles::default();
    let p = &frame.particles;
    for k in (0..n).filter(|k| drop.binary_search(k).is_err()) {
        new_index[k] = Some(particles.len());
        particles.push(p.id[k], p.x[k], p.y[k], p.r[k], p.force[k]);
    }
    let mut contacts = Contacts::default();
    let c = &frame.contacts;
    for m in 0..c.len() {
        if let (Some(i), Some(j)) = (new_index[c.i[m]], new_index[c.j[m]]) {
            contacts.push(i, j, c.normal[m], c.tangential[m]);
        }
    }
    let walls = frame.walls.as_ref().map(|w| {
        let mut kept = WallContacts::default();
        for m in 0..w.particle.len() {
            if let Some(k) = new_index[w.particle[m]] {
                kept.particle.push(k);
                kept.wall.push(w.wall[m]);
                kept.normal.push(w.normal[m]);
                kept.tangential.push(w.tangential[m]);
            }
        }
        kept
    });
    Frame {
        meta: frame.meta.clone(),
        particles,
        contacts,
        walls,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic;

    #[test]
    fn a_disk_on_two_perpendicular_walls_is_a_corner_disk_and_can_be_removed() {
        // A 4 × 4 square crystal: disk 0 sits in the bottom-left corner, disk 1 beside it on
        // the bottom wall only.
        let mut frame = synthetic::square_crystal(4, 1.0);
        frame.walls = Some(WallContacts {
            particle: vec![0, 0, 1, 3],
            wall: vec![Wall::Left, Wall::Bottom, Wall::Bottom, Wall::Right],
            normal: vec![3.0, 3.0, 1.0, 1.0],
            tangential: vec![0.0; 4],
            extra: Vec::new(),
        });
        assert_eq!(corner_disks(&frame), vec![0]);
        assert_eq!(corner_share(&frame), Some(0.75));
        let cut = without(&frame, &[0]);
        assert_eq!(cut.particles.len(), 15);
        assert_eq!(cut.particles.id[0], frame.particles.id[1]);
        // Disk 0 had two contacts in the crystal (right and up): they go with it.
        assert_eq!(cut.contacts.len(), frame.contacts.len() - 2);
        let w = cut.walls.unwrap();
        assert_eq!(w.particle, vec![0, 2]);
        assert!(corner_disks(&without(&frame, &[0])).is_empty());
    }
}
