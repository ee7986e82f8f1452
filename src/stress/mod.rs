//! The stress stage: a polarized picture plus the disks and contacts found on it
//! ([`ContactLayout`]) → forces ([`Forces`]). The [`g2`] gradient-squared of each disk, its
//! [`shares`] among the disk's contacts, the [`calibration`] of a force measure built from them
//! against known forces, and the [`inversion`] of each disk's fringe pattern into its contact
//! forces.

pub mod calibration;
pub mod g2;
pub mod inversion;
pub mod shares;

use crate::layout::ContactLayout;
use crate::picture::GreyImage;
use calibration::Calibration;
use inversion::{DiskFit, Optics};
use rayon::prelude::*;
use shares::Shares;

/// The default G² margin: 2.5% of the smallest disk diameter, at least 1 px.
pub fn default_margin_px(smallest_diameter_px: f64) -> f64 {
    (0.025 * smallest_diameter_px).max(1.0)
}

/// How forces are read off the polarized picture.
#[derive(Clone, Debug)]
pub struct StressSettings {
    /// Pixels next to the rim left out of each disk's G².
    pub margin_px: f64,
    /// G² → force, when calibrated.
    pub calibration: Option<Calibration>,
    /// The optics, to fit each disk's contact forces to its fringe pattern (then the force).
    pub optics: Option<Optics>,
}

/// A disk's calibrated force measure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Calibrated {
    /// The measure (r^β Σ_c S_c^α)^γ.
    pub measure: f64,
    /// The force it gives.
    pub force: f64,
    /// Whether that force lies beyond the calibration's saturation.
    pub saturated: bool,
}

/// The forces of one picture, per disk, per contact and per wall contact, in the order of the
/// layout.
#[derive(Clone, Debug)]
pub struct Forces {
    /// Each disk's G² shared among its contact points ([`ContactLayout::points`]).
    pub shares: Vec<Shares>,
    /// Each disk's mean G², (full scale)² per px².
    pub g2: Vec<f64>,
    /// Each disk's calibrated measure, with a calibration.
    pub calibrated: Option<Vec<Calibrated>>,
    /// Each disk's fitted loads, with optics (`None` for a disk cut by the picture's edge or
    /// that could not be fitted).
    pub fits: Option<Vec<Option<DiskFit>>>,
    /// Each pair's G² shares (i's, j's).
    pub pair_shares: Vec<[f64; 2]>,
    /// Each pair's (fn, ft): the means of its two disks' fits (the one fit where only one disk
    /// was fitted, 0 where none), in the frame's convention of the tangent; 0 without optics.
    pub pair_loads: Vec<[f64; 2]>,
    /// Each pair's fn as fitted on each of its two disks (i's, j's; 0 where that disk was not
    /// fitted): Newton's third law makes them equal, so they measure the fit's consistency.
    pub pair_sides: Vec<[f64; 2]>,
    /// Each wall contact's (fn, ft) from its disk's fit; 0 without.
    pub wall_loads: Vec<[f64; 2]>,
    /// Each disk's force: the fitted total normal force with optics (0 where no fit), else the
    /// calibrated force, else G².
    pub force: Vec<f64>,
}

/// Reads the forces of the disks and contacts of `layout` off `stress`; `edge[k]` says whether
/// disk k is cut by the picture's edge (it is not fitted).
pub fn measure(
    stress: &GreyImage,
    layout: &ContactLayout,
    edge: &[bool],
    settings: &StressSettings,
) -> Forces {
    let points = layout.points();
    let shares: Vec<Shares> = layout
        .disks
        .par_iter()
        .zip(&points)
        .map(|(&[x, y, r], points)| shares::shares(stress, x, y, r - settings.margin_px, points))
        .collect();
    let g2: Vec<f64> = shares.iter().map(Shares::mean).collect();
    let calibrated = settings.calibration.as_ref().map(|cal| {
        shares
            .iter()
            .zip(&layout.disks)
            .map(|(s, d)| {
                let measure = cal.measure(&s.sums, d[2]);
                let (force, saturated) = cal.force_of(measure);
                Calibrated {
                    measure,
                    force,
                    saturated,
                }
            })
            .collect::<Vec<_>>()
    });
    let fits = settings.optics.as_ref().map(|optics| {
        fit_all(
            stress,
            layout,
            &points,
            &shares,
            edge,
            settings.margin_px,
            optics,
        )
    });
    let lists: Vec<&[f64]> = shares.iter().map(|s| s.sums.as_slice()).collect();
    let pair_shares = layout
        .by_contact(&lists)
        .0
        .iter()
        .map(|s| [s[0].unwrap_or(0.0), s[1].unwrap_or(0.0)])
        .collect();
    let (pair_loads, pair_sides, wall_loads) = match &fits {
        Some(fits) => contact_loads(layout, fits),
        None => (
            vec![[0.0; 2]; layout.pairs.len()],
            vec![[0.0; 2]; layout.pairs.len()],
            vec![[0.0; 2]; layout.walls.len()],
        ),
    };
    let force = match (&fits, &calibrated) {
        (Some(fits), _) => fits
            .iter()
            .map(|f| f.as_ref().map_or(0.0, DiskFit::total))
            .collect(),
        (None, Some(cal)) => cal.iter().map(|c| c.force).collect(),
        (None, None) => g2.clone(),
    };
    Forces {
        shares,
        g2,
        calibrated,
        fits,
        pair_shares,
        pair_loads,
        pair_sides,
        wall_loads,
        force,
    }
}

/// Rounds of [`refit_from_neighbours`].
const NEIGHBOUR_PASSES: usize = 3;

/// Fits every disk's contact forces on `stress` (none for disks cut by the picture's edge),
/// starting from loads shaped like its G² `shares` and from uniform loads, then refits the
/// poorly fitted ones from their neighbours, [`NEIGHBOUR_PASSES`] times.
fn fit_all(
    stress: &GreyImage,
    layout: &ContactLayout,
    points: &[Vec<[f64; 2]>],
    shares: &[Shares],
    edge: &[bool],
    margin_px: f64,
    optics: &Optics,
) -> Vec<Option<DiskFit>> {
    let mut fits: Vec<Option<DiskFit>> = layout
        .disks
        .par_iter()
        .zip(points)
        .zip(shares)
        .zip(edge)
        .map(|(((&[x, y, r], points), shares), &edge)| {
            (!edge)
                .then(|| {
                    inversion::fit_disk(stress, (x, y, r), margin_px, points, optics, &shares.sums)
                })
                .flatten()
        })
        .collect();
    for _ in 0..NEIGHBOUR_PASSES {
        fits = refit_from_neighbours(stress, layout, points, margin_px, optics, fits);
    }
    fits
}

/// Refits every disk whose fit stayed poor (RMS residual above [`inversion::RETRY_RMS`]) from
/// its neighbours' fitted loads on the contacts they share (its own for its wall contacts).
fn refit_from_neighbours(
    stress: &GreyImage,
    layout: &ContactLayout,
    points: &[Vec<[f64; 2]>],
    margin_px: f64,
    optics: &Optics,
    fits: Vec<Option<DiskFit>>,
) -> Vec<Option<DiskFit>> {
    let mut starts: Vec<Vec<f64>> = fits
        .iter()
        .map(|f| f.as_ref().map_or(Vec::new(), |f| f.normal.clone()))
        .collect();
    for (&[i, j], &[a, b]) in layout.pairs.iter().zip(&layout.slots().0) {
        if let (Some(fi), Some(fj)) = (&fits[i], &fits[j]) {
            starts[i][a] = fj.normal[b];
            starts[j][b] = fi.normal[a];
        }
    }
    fits.into_par_iter()
        .zip(&layout.disks)
        .zip(points)
        .zip(&starts)
        .map(|(((fit, &[x, y, r]), points), start)| {
            let fit = fit?;
            if fit.rms <= inversion::RETRY_RMS {
                return Some(fit);
            }
            Some(inversion::refit(
                stress,
                (x, y, r),
                margin_px,
                points,
                optics,
                start,
                fit,
            ))
        })
        .collect()
}

/// Pairs' (fn, ft), pairs' fn on either side, wall contacts' (fn, ft).
type ContactLoads = (Vec<[f64; 2]>, Vec<[f64; 2]>, Vec<[f64; 2]>);

/// Each pair's and wall contact's (fn, ft) from the disks' fits: a pair's are the means of its
/// two disks' fits (the one fit where only one was fitted, 0 where none), a wall contact's its
/// disk's; and each pair's fn on either side. The frame's tangent of a contact is minus the
/// fit's t̂ (see [`inversion`]).
fn contact_loads(layout: &ContactLayout, fits: &[Option<DiskFit>]) -> ContactLoads {
    let loads: Vec<Vec<[f64; 2]>> = fits
        .iter()
        .map(|f| match f {
            Some(f) => f
                .normal
                .iter()
                .zip(&f.tangential)
                .map(|(&n, &t)| [n, -t])
                .collect(),
            None => Vec::new(),
        })
        .collect();
    let lists: Vec<&[[f64; 2]]> = loads.iter().map(Vec::as_slice).collect();
    let (pairs, walls) = layout.by_contact(&lists);
    let sides = pairs
        .iter()
        .map(|s| s.map(|side| side.map_or(0.0, |v| v[0])))
        .collect();
    let pairs = pairs
        .iter()
        .map(|sides| {
            let known: Vec<[f64; 2]> = sides.iter().flatten().copied().collect();
            if known.is_empty() {
                return [0.0; 2];
            }
            let n = known.len() as f64;
            [
                known.iter().map(|v| v[0]).sum::<f64>() / n,
                known.iter().map(|v| v[1]).sum::<f64>() / n,
            ]
        })
        .collect();
    let walls = walls.iter().map(|w| w.unwrap_or([0.0; 2])).collect();
    (pairs, sides, walls)
}
