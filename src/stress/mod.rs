//! The stress stage: a polarized picture plus the disks and contacts found on it
//! ([`ContactLayout`]) → forces ([`Forces`]). The [`g2`] gradient-squared of each disk, its
//! [`shares`] among the disk's contacts, the [`calibration`] of a force measure built from them
//! against known forces, and the [`inversion`] of each disk's fringe pattern into its contact
//! forces.

pub mod calibration;
pub mod g2;
pub mod inversion;
pub mod measured_optics;
pub mod shares;

use crate::layout::ContactLayout;
use crate::picture::GreyImage;
use calibration::Calibration;
use inversion::{DiskFit, Optics, RimPoints, FAMILY_UNKNOWNS};
use rayon::prelude::*;
use shares::Shares;

/// The default G² margin: 2.5% of the smallest disk diameter, at least 1 px.
pub fn default_margin_px(smallest_diameter_px: f64) -> f64 {
    (0.025 * smallest_diameter_px).max(1.0)
}

/// How forces are read off the polarized picture.
#[derive(Clone, Debug)]
pub struct StressSettings {
    /// Pixels next to the rim left out of each disk's G² and fit.
    pub margin_px: f64,
    /// Widen G²'s margin to the picture's rim band ([`g2::rim_band_px`]) where that is wider
    /// (the fits keep `margin_px`: they model the loads at the rim, where the fringes
    /// concentrate, and lose more with a wider margin than the band misleads them).
    pub widen_to_rim_band: bool,
    /// G² → force, when calibrated.
    pub calibration: Option<Calibration>,
    /// The optics, to fit each disk's contact forces to its fringe pattern (then the force).
    pub optics: Option<Optics>,
    /// Without `optics`: fit the forces with optics measured on the picture
    /// ([`measured_optics::from_picture`]) for this fringe value, f_σ per pixel.
    pub optics_from_picture: Option<f64>,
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
    /// The optics the forces were fitted with (given, or measured on the picture).
    pub optics: Option<Optics>,
    /// The margin G² applied, pixels.
    pub margin_px: f64,
    /// The picture's rim band, pixels, where it was measured.
    pub rim_band_px: Option<f64>,
}

/// Reads the forces of the disks and contacts of `layout` off `stress`; `edge[k]` says whether
/// disk k is cut by the picture's edge (it is not fitted); `rim_band_px` is the picture's rim
/// band ([`g2::rim_band_px`] of `stress` about the layout's disks).
pub fn measure(
    stress: &GreyImage,
    layout: &ContactLayout,
    edge: &[bool],
    rim_band_px: f64,
    settings: &StressSettings,
) -> Forces {
    let rim_band_px = settings.widen_to_rim_band.then_some(rim_band_px);
    let margin_px = settings.margin_px.max(rim_band_px.unwrap_or(0.0));
    let points = layout.points();
    let shares: Vec<Shares> = layout
        .disks
        .par_iter()
        .zip(&points)
        .map(|(&[x, y, r], points)| shares::shares(stress, x, y, r - margin_px, points))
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
    let optics = settings.optics.or_else(|| {
        settings
            .optics_from_picture
            .and_then(|f| measured_optics::from_picture(stress, &layout.disks, f))
    });
    let fits = optics.as_ref().map(|optics| {
        let margin_px = settings.margin_px;
        fit_all(stress, layout, &points, &shares, edge, margin_px, optics)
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
        optics,
        margin_px,
        rim_band_px,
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

/// Rounds of [`refit_from_neighbours`] at most: each lets good fits reach one disk further.
const NEIGHBOUR_PASSES: usize = 8;

/// Fits every disk's contact forces on `stress` (none for disks cut by the picture's edge),
/// starting from loads shaped like its G² `shares` and from uniform loads, then refits the
/// poorly fitted ones from their neighbours until no refit improves (at most
/// [`NEIGHBOUR_PASSES`] times), and among the loads that balance them, with their neighbours'
/// refits after each round ([`FAMILY_ROUNDS`] at most).
fn fit_all(
    stress: &GreyImage,
    layout: &ContactLayout,
    points: &[Vec<[f64; 2]>],
    shares: &[Shares],
    edge: &[bool],
    margin_px: f64,
    optics: &Optics,
) -> Vec<Option<DiskFit>> {
    let mut walls = vec![Vec::new(); layout.disks.len()];
    for (&(k, _), &slot) in layout.walls.iter().zip(&layout.slots().1) {
        walls[k].push(slot);
    }
    let fits: Vec<Option<DiskFit>> = layout
        .disks
        .par_iter()
        .zip(points)
        .zip(shares)
        .zip(edge)
        .zip(&walls)
        .map(|((((&[x, y, r], points), shares), &edge), walls)| {
            let disk = (x, y, r);
            let fit = (!edge)
                .then(|| inversion::fit_disk(stress, disk, margin_px, points, optics, &shares.sums))
                .flatten()?;
            Some(inversion::place_wall_contacts(
                stress, disk, margin_px, walls, optics, fit,
            ))
        })
        .collect();
    // A pass refits only the disks whose own fit or a neighbour's changed in the pass before
    // (at first, all): the others' starts are the same as then, and so would be their refits.
    let mut neighbours = vec![Vec::new(); layout.disks.len()];
    for &[i, j] in &layout.pairs {
        neighbours[i].push(j);
        neighbours[j].push(i);
    }
    let near = |changed: &[bool]| -> Vec<bool> {
        (0..changed.len())
            .map(|k| changed[k] || neighbours[k].iter().any(|&n| changed[n]))
            .collect()
    };
    let differ = |a: &[Option<DiskFit>], b: &[Option<DiskFit>]| -> Vec<bool> {
        a.iter().zip(b).map(|(x, y)| x != y).collect()
    };
    let neighbour_passes = |mut fits: Vec<Option<DiskFit>>, mut stale: Vec<bool>| {
        for _ in 0..NEIGHBOUR_PASSES {
            let refitted =
                refit_from_neighbours(stress, layout, points, margin_px, optics, &fits, &stale);
            let changed = differ(&refitted, &fits);
            if !changed.contains(&true) {
                break;
            }
            stale = near(&changed);
            fits = refitted;
        }
        fits
    };
    // Rounds of balanced families, each followed by neighbours' passes from what it changed: a
    // family fitted well gives its neighbours known loads, and so a family of their own.
    let mut fits = neighbour_passes(fits, vec![true; layout.disks.len()]);
    let mut stale = vec![true; layout.disks.len()];
    for _ in 0..FAMILY_ROUNDS {
        let balanced = fit_balanced_families(
            stress, layout, points, &walls, margin_px, optics, &fits, &stale,
        );
        let changed = differ(&balanced, &fits);
        if !changed.contains(&true) {
            break;
        }
        let refitted = neighbour_passes(balanced, near(&changed));
        stale = near(&differ(&refitted, &fits));
        fits = refitted;
    }
    fits
}

/// Rounds of [`fit_balanced_families`] at most.
const FAMILY_ROUNDS: usize = 3;

/// Refits every `stale` poorly fitted disk among the loads that balance it
/// ([`inversion::fit_balanced_family`]), its contacts' loads known where its neighbours give
/// them ([`known_loads`]), on each of its [`rim_variants`] until one fits well.
/// `walls[k]` lists disk k's wall contacts (their indices among its contact points).
#[allow(clippy::too_many_arguments)]
fn fit_balanced_families(
    stress: &GreyImage,
    layout: &ContactLayout,
    points: &[Vec<[f64; 2]>],
    walls: &[Vec<usize>],
    margin_px: f64,
    optics: &Optics,
    fits: &[Option<DiskFit>],
    stale: &[bool],
) -> Vec<Option<DiskFit>> {
    let given = NeighbourLoads::of(layout, fits);
    fits.par_iter()
        .zip(&layout.disks)
        .zip(points.par_iter().zip(stale))
        .zip(walls)
        .enumerate()
        .map(|(k, (((fit, &[x, y, r]), (points, &stale)), walls))| {
            let fit = fit.clone()?;
            if fits_well(&fit) || !stale {
                return Some(fit);
            }
            let fit = rim_variants(&given, k, points, walls)
                .iter()
                .fold(fit, |fit, rim| {
                    if fits_well(&fit) {
                        return fit;
                    }
                    inversion::fit_balanced_family(stress, (x, y, r), margin_px, optics, rim, fit)
                });
            Some(fit)
        })
        .collect()
}

/// Disk k's rim points for its balanced fits ([`known_loads`]): as found, with each wall
/// contact left out (known to carry nothing: a disk near the container's side is given a wall
/// contact it may not have), and with each wall contact touching at two points (a disk in the
/// dip between two wall disks) where it is the one unknown.
fn rim_variants(
    given: &NeighbourLoads,
    k: usize,
    points: &[[f64; 2]],
    walls: &[usize],
) -> Vec<RimPoints> {
    let rim = |known: Vec<Option<[f64; 2]>>| RimPoints {
        at: points.to_vec(),
        contact: (0..points.len()).collect(),
        known,
        turnable: (0..points.len()).map(|c| walls.contains(&c)).collect(),
    };
    let mut variants = vec![rim(known_loads(given, k, None, FAMILY_UNKNOWNS))];
    for &w in walls {
        variants.push(rim(known_loads(given, k, Some(w), FAMILY_UNKNOWNS)));
    }
    // A wall contact is always unknown: the lone unknown can only be the disk's one wall.
    if let [w] = walls {
        let one_unknown = known_loads(given, k, None, 1);
        if one_unknown.iter().filter(|v| v.is_none()).count() == 1 {
            let mut split = rim(one_unknown);
            split.at.push(points[*w]);
            split.contact.push(*w);
            split.known.push(None);
            split.turnable.push(true);
            variants.push(split);
        }
    }
    variants
}

/// Disk k's contact loads as its neighbours give them (Newton's third law): the wall contact
/// `left_out` at none, the well-fitted neighbours' values, and where more than `unknowns`
/// contacts stay unknown, the poorly fitted neighbours' too, the best fitted first, until that
/// many are left (its wall contacts are always unknown). A cluster of poorly fitted disks (a
/// row pressed into a corner) leaves each more unknowns than a balance solves; the best fitted
/// of them, often near its loads, fixes enough of them to start from.
fn known_loads(
    given: &NeighbourLoads,
    k: usize,
    left_out: Option<usize>,
    unknowns: usize,
) -> Vec<Option<[f64; 2]>> {
    let mut known = given.from_good[k].clone();
    if let Some(w) = left_out {
        known[w] = Some([0.0; 2]);
    }
    let mut poorly_given: Vec<usize> = (0..known.len())
        .filter(|&c| known[c].is_none() && given.from_fitted[k][c].is_some())
        .collect();
    poorly_given.sort_by(|&a, &b| given.giver_rms[k][a].total_cmp(&given.giver_rms[k][b]));
    let unknown = known.iter().filter(|v| v.is_none()).count();
    for &c in poorly_given.iter().take(unknown.saturating_sub(unknowns)) {
        known[c] = given.from_fitted[k][c];
    }
    known
}

/// Each disk's contact loads as its own fit and its neighbours' fits give them.
struct NeighbourLoads {
    /// Each disk's own (f_n, f_t) per contact (none where it was not fitted).
    own: Vec<Vec<[f64; 2]>>,
    /// The same with each contact shared with a fitted disk at that disk's values.
    shared: Vec<Vec<[f64; 2]>>,
    /// Per contact, the value a well-fitted neighbour gives it (Newton's third law).
    from_good: Vec<Vec<Option<[f64; 2]>>>,
    /// Per contact, the value any fitted neighbour gives it.
    from_fitted: Vec<Vec<Option<[f64; 2]>>>,
    /// Per contact, the residual of the fitted neighbour that gives it (∞ where none does).
    giver_rms: Vec<Vec<f64>>,
}

impl NeighbourLoads {
    fn of(layout: &ContactLayout, fits: &[Option<DiskFit>]) -> NeighbourLoads {
        // Each disk's own (f_n, f_t) per contact, and the same with its neighbours' values put in.
        let own: Vec<Vec<[f64; 2]>> = fits
            .iter()
            .map(|f| f.as_ref().map_or(Vec::new(), DiskFit::loads))
            .collect();
        let mut shared = own.clone();
        let unknown = || -> Vec<Vec<Option<[f64; 2]>>> {
            shared.iter().map(|s| vec![None; s.len()]).collect()
        };
        let (mut from_good, mut from_fitted) = (unknown(), unknown());
        let mut giver_rms: Vec<Vec<f64>> = shared
            .iter()
            .map(|s| vec![f64::INFINITY; s.len()])
            .collect();
        for (&[i, j], &[a, b]) in layout.pairs.iter().zip(&layout.slots().0) {
            if let (Some(fi), Some(fj)) = (&fits[i], &fits[j]) {
                let (of_j, of_i) = (own[j][b], own[i][a]);
                shared[i][a] = of_j;
                shared[j][b] = of_i;
                from_fitted[i][a] = Some(of_j);
                from_fitted[j][b] = Some(of_i);
                giver_rms[i][a] = fj.rms;
                giver_rms[j][b] = fi.rms;
                if fits_well(fj) {
                    from_good[i][a] = Some(of_j);
                }
                if fits_well(fi) {
                    from_good[j][b] = Some(of_i);
                }
            }
        }
        NeighbourLoads {
            own,
            shared,
            from_good,
            from_fitted,
            giver_rms,
        }
    }
}

/// Whether a fit reached the noise floor's neighbourhood ([`inversion::RETRY_RMS`]).
fn fits_well(fit: &DiskFit) -> bool {
    fit.rms <= inversion::RETRY_RMS
}

/// Refits every `stale` disk whose fit stayed poor from three starts its neighbours give: each contact
/// it shares with a fitted disk at that disk's (f_n, f_t) of it (Newton's third law), its wall
/// contacts at its own; the well-fitted neighbours' values with the rest [`balanced`]; and every
/// fitted neighbour's values with the rest (its wall contacts, where a poorly fitted neighbour
/// would leave more than two loads unknown) balanced.
fn refit_from_neighbours(
    stress: &GreyImage,
    layout: &ContactLayout,
    points: &[Vec<[f64; 2]>],
    margin_px: f64,
    optics: &Optics,
    fits: &[Option<DiskFit>],
    stale: &[bool],
) -> Vec<Option<DiskFit>> {
    let NeighbourLoads {
        own,
        shared,
        from_good,
        from_fitted,
        ..
    } = NeighbourLoads::of(layout, fits);
    fits.par_iter()
        .zip(&layout.disks)
        .zip(points)
        .zip(shared.into_par_iter().zip(&from_good).zip(&from_fitted))
        .zip(own.par_iter().zip(stale))
        .map(
            |((((fit, &[x, y, r]), points), ((shared, from_good), from_fitted)), (own, &stale))| {
                let fit = fit.clone()?;
                if fits_well(&fit) || !stale {
                    return Some(fit);
                }
                let starts = [
                    balanced([x, y], points, from_good, own),
                    balanced([x, y], points, from_fitted, own),
                    shared,
                ];
                Some(inversion::refit(
                    stress,
                    (x, y, r),
                    margin_px,
                    optics,
                    &starts,
                    fit,
                ))
            },
        )
        .collect()
}

/// The loads of a disk centred at `centre` with contact `points`: the `known` (f_n, f_t) where
/// given, and where one or two are not, those contacts' normal loads (f_t = 0) that balance the
/// known ones, Σ_c (−f_n,c n̂_c + f_t,c t̂_c) = 0 with n̂_c the outward normal at the contact and
/// t̂_c = (−n̂_y, n̂_x); `own` (the disk's own fit) for the contacts left (more than two unknown,
/// or a balance that needs a pulling contact).
fn balanced(
    centre: [f64; 2],
    points: &[[f64; 2]],
    known: &[Option<[f64; 2]>],
    own: &[[f64; 2]],
) -> Vec<[f64; 2]> {
    let normal: Vec<[f64; 2]> = points
        .iter()
        .map(|p| {
            let beta = (p[1] - centre[1]).atan2(p[0] - centre[0]);
            [beta.cos(), beta.sin()]
        })
        .collect();
    let mut loads: Vec<[f64; 2]> = known
        .iter()
        .zip(own)
        .map(|(k, o)| k.unwrap_or(*o))
        .collect();
    // The force the known contacts leave unbalanced, which the unknown ones' −f_n n̂ must cancel.
    let mut rest = [0.0; 2];
    for (k, n) in known.iter().zip(&normal) {
        if let Some([fn_, ft]) = k {
            rest[0] += fn_ * n[0] + ft * n[1];
            rest[1] += fn_ * n[1] - ft * n[0];
        }
    }
    let unknown: Vec<usize> = (0..known.len()).filter(|&c| known[c].is_none()).collect();
    match unknown[..] {
        [u] => {
            loads[u] = [
                (-(rest[0] * normal[u][0] + rest[1] * normal[u][1])).max(0.0),
                0.0,
            ]
        }
        [u, v] => {
            // −f_u n̂_u − f_v n̂_v = −rest, by Cramer's rule; contacts nearly in line are left.
            let (a, b) = (normal[u], normal[v]);
            let det = a[0] * b[1] - a[1] * b[0];
            if det.abs() > BALANCE_MIN_SINE {
                let f_u = -(rest[0] * b[1] - rest[1] * b[0]) / det;
                let f_v = -(a[0] * rest[1] - a[1] * rest[0]) / det;
                if f_u >= 0.0 && f_v >= 0.0 {
                    loads[u] = [f_u, 0.0];
                    loads[v] = [f_v, 0.0];
                }
            }
        }
        _ => {}
    }
    loads
}

/// The sine of the angle two unknown contacts' normals must make for [`balanced`] to solve them.
const BALANCE_MIN_SINE: f64 = 0.2;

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
            Some(f) => f.loads().into_iter().map(|[n, t]| [n, -t]).collect(),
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

#[cfg(test)]
mod tests {
    use super::{balanced, known_loads, NeighbourLoads};

    /// Points on the unit circle at these angles (degrees).
    fn rim(degrees: &[f64]) -> Vec<[f64; 2]> {
        degrees
            .iter()
            .map(|d| [d.to_radians().cos(), d.to_radians().sin()])
            .collect()
    }

    fn close(a: &[[f64; 2]], b: &[[f64; 2]]) -> bool {
        a.iter()
            .zip(b)
            .all(|(x, y)| (x[0] - y[0]).abs() < 1e-9 && (x[1] - y[1]).abs() < 1e-9)
    }

    #[test]
    fn a_disk_left_with_too_many_unknowns_takes_its_best_fitted_poor_neighbours_loads() {
        // Contact 0 from a well-fitted neighbour, 1 and 2 from poorly fitted ones (RMS 0.2 and
        // 0.06), 3 a wall: three unknowns, one too many; the better of the poor fits gives its.
        let (good, poor_1, poor_2) = ([1.0, 0.1], [2.0, 0.2], [3.0, 0.3]);
        let given = NeighbourLoads {
            own: vec![vec![[0.0; 2]; 4]],
            shared: vec![vec![[0.0; 2]; 4]],
            from_good: vec![vec![Some(good), None, None, None]],
            from_fitted: vec![vec![Some(good), Some(poor_1), Some(poor_2), None]],
            giver_rms: vec![vec![0.01, 0.2, 0.06, f64::INFINITY]],
        };
        assert_eq!(
            known_loads(&given, 0, None, 2),
            vec![Some(good), None, Some(poor_2), None]
        );
        // With the wall left out, two unknowns are left without the poor fits.
        assert_eq!(
            known_loads(&given, 0, Some(3), 2),
            vec![Some(good), None, None, Some([0.0; 2])]
        );
        // With two unknowns already, the poor fits are left out.
        let mut two = given;
        two.from_good[0][1] = Some(poor_1);
        assert_eq!(
            known_loads(&two, 0, None, 2),
            vec![Some(good), Some(poor_1), None, None]
        );
    }

    #[test]
    fn the_balance_gives_one_or_two_missing_loads() {
        let own = [[9.0, 9.0]; 4];
        // Three equal loads 120° apart: two give the third.
        let loads = balanced(
            [0.0; 2],
            &rim(&[0.0, 120.0, 240.0]),
            &[Some([1.0, 0.0]), Some([1.0, 0.0]), None],
            &own,
        );
        assert!(
            close(&loads, &[[1.0, 0.0], [1.0, 0.0], [1.0, 0.0]]),
            "{loads:?}"
        );
        // Two crossed diametral pairs: the known half gives the other half.
        let loads = balanced(
            [0.0; 2],
            &rim(&[0.0, 90.0, 180.0, 270.0]),
            &[Some([2.0, 0.0]), Some([1.0, 0.0]), None, None],
            &own,
        );
        assert!(close(&loads[2..], &[[2.0, 0.0], [1.0, 0.0]]), "{loads:?}");
        // A tangential load is balanced too: at 0° along +y, the contact at 90° must push
        // back down with f_n = 0.5 … and the one at 180° carry the normal load.
        let loads = balanced(
            [0.0; 2],
            &rim(&[0.0, 90.0, 180.0]),
            &[Some([1.0, 0.5]), None, None],
            &own,
        );
        assert!(close(&loads[1..], &[[0.5, 0.0], [1.0, 0.0]]), "{loads:?}");
    }

    #[test]
    fn a_balance_that_needs_a_pulling_contact_keeps_the_disks_own_loads() {
        let own = [[3.0, 0.1], [4.0, 0.2], [5.0, 0.3]];
        let loads = balanced(
            [0.0; 2],
            &rim(&[0.0, 45.0, 90.0]),
            &[Some([1.0, 0.0]), None, None],
            &own,
        );
        assert!(close(&loads, &[[1.0, 0.0], own[1], own[2]]), "{loads:?}");
    }
}
