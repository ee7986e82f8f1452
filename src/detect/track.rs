//! Disk ids kept across the frames of one experiment: each frame's disks are linked to the
//! disks of the frames before it, so that a disk keeps its track id while the packing is
//! compressed or sheared.
//!
//! A disk and a track (a disk's last known place and radius) are linked when each is the
//! other's nearest within the gate, a step of at most [`TrackSettings::max_step`] radii with
//! radii within [`TrackSettings::radius_tolerance`] (the gate grows with the frames a track
//! has missed); a track not seen for more than [`TrackSettings::memory`] frames is closed, so
//! that a disk missed in one frame gets its id back in the next. Mutual nearest neighbours
//! are the standard linking of dense granular packings, where a disk moves a small fraction
//! of its radius between frames while its neighbours stay a diameter away; a global
//! assignment would only matter for steps of the order of the spacing.

use crate::spatial::pairs_within;

/// How disks are linked from frame to frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackSettings {
    /// Largest step from one frame to the next, in radii of the disk.
    pub max_step: f64,
    /// Largest relative difference of the radii of a disk and its track.
    pub radius_tolerance: f64,
    /// Frames a track stays open without its disk.
    pub memory: usize,
}

impl Default for TrackSettings {
    fn default() -> Self {
        TrackSettings {
            max_step: 0.5,
            radius_tolerance: 0.2,
            memory: 2,
        }
    }
}

/// A disk's last known place.
struct Track {
    x: f64,
    y: f64,
    r: f64,
    last_seen: usize,
}

/// The track id of every disk (x, y, r) of every frame, frames in the order of the series: ids
/// count from 0 in the order tracks open.
pub fn link(frames: &[Vec<[f64; 3]>], settings: &TrackSettings) -> Vec<Vec<u64>> {
    let mut tracks: Vec<Track> = Vec::new();
    let mut ids = Vec::with_capacity(frames.len());
    for (t, disks) in frames.iter().enumerate() {
        let open: Vec<usize> = (0..tracks.len())
            .filter(|&k| t - tracks[k].last_seen <= settings.memory)
            .collect();
        // Points: the open tracks, then the frame's disks.
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for &k in &open {
            x.push(tracks[k].x);
            y.push(tracks[k].y);
        }
        for d in disks {
            x.push(d[0]);
            y.push(d[1]);
        }
        let largest = disks
            .iter()
            .map(|d| d[2])
            .chain(open.iter().map(|&k| tracks[k].r))
            .fold(0.0, f64::max);
        let n = open.len();
        let mut nearest_disk = vec![(f64::INFINITY, usize::MAX); n];
        let mut nearest_track = vec![(f64::INFINITY, usize::MAX); disks.len()];
        let reach = settings.max_step * largest * (settings.memory + 1) as f64;
        pairs_within(&x, &y, reach, |a, b, distance| {
            if a >= n || b < n {
                return;
            }
            let (track, disk) = (&tracks[open[a]], &disks[b - n]);
            let frames = (t - track.last_seen) as f64;
            let gate = settings.max_step * track.r.max(disk[2]) * frames;
            let radii = (track.r - disk[2]).abs() <= settings.radius_tolerance * track.r;
            if distance > gate || !radii {
                return;
            }
            if distance < nearest_disk[a].0 {
                nearest_disk[a] = (distance, b - n);
            }
            if distance < nearest_track[b - n].0 {
                nearest_track[b - n] = (distance, a);
            }
        });
        let mut frame_ids = Vec::with_capacity(disks.len());
        for (d, disk) in disks.iter().enumerate() {
            let (_, a) = nearest_track[d];
            let here = Track {
                x: disk[0],
                y: disk[1],
                r: disk[2],
                last_seen: t,
            };
            let k = if a != usize::MAX && nearest_disk[a].1 == d {
                tracks[open[a]] = here;
                open[a]
            } else {
                tracks.push(here);
                tracks.len() - 1
            };
            frame_ids.push(k as u64);
        }
        ids.push(frame_ids);
    }
    ids
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square lattice of disks that drifts by a third of a radius per frame, loses one disk in
    /// the second frame and gains a new one in the third: every disk keeps its id, the missed
    /// one gets its own back, the newcomer a new one.
    #[test]
    fn disks_keep_their_ids_through_drift_and_a_missed_frame() {
        let r = 10.0;
        let lattice = |shift: f64| -> Vec<[f64; 3]> {
            (0..25)
                .map(|k| [20.0 * (k % 5) as f64 + shift, 20.0 * (k / 5) as f64, r])
                .collect()
        };
        let first = lattice(0.0);
        let mut second = lattice(3.3);
        second.remove(12);
        let mut third = lattice(6.6);
        third.push([200.0, 200.0, r]);
        // The third frame listed in another order.
        third.reverse();
        let ids = link(&[first, second, third], &TrackSettings::default());
        let expected: Vec<u64> = (0..25).collect();
        assert_eq!(ids[0], expected);
        let mut without = expected.clone();
        without.remove(12);
        assert_eq!(ids[1], without);
        let mut with_new: Vec<u64> = expected.iter().rev().copied().collect();
        with_new.insert(0, 25);
        assert_eq!(ids[2], with_new);
    }

    /// A step longer than the gate, or a radius of another class, opens a new track.
    #[test]
    fn a_long_step_or_another_size_is_another_disk() {
        let settings = TrackSettings::default();
        let ids = link(
            &[
                vec![[0.0, 0.0, 10.0], [100.0, 0.0, 10.0]],
                vec![[6.0, 0.0, 10.0], [100.0, 0.0, 14.0]],
            ],
            &settings,
        );
        assert_eq!(ids, vec![vec![0, 1], vec![2, 3]]);
    }
}
