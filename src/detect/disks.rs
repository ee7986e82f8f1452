//! From an image to the disks of the packing: Hough candidates per size class, refinement,
//! duplicates and overlaps resolved, the packing's region, disks cut by the image edge.

use super::hough::{self, Circle, Foreground};
use super::parallax::{self, Parallax};
use super::refine::{self, Refined, RimRule};
use crate::frame::Domain;
use crate::picture::GreyImage;
use rayon::prelude::*;
use serde::Serialize;

/// A size class: radii in [min, max] pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RadiusRange {
    /// Smallest radius, pixels.
    pub min: f64,
    /// Largest radius, pixels.
    pub max: f64,
}

/// The middle diameter of the smallest size class, pixels (∞ without classes).
pub fn smallest_diameter(classes: &[RadiusRange]) -> f64 {
    classes
        .iter()
        .map(|c| c.min + c.max)
        .fold(f64::INFINITY, f64::min)
}

/// Where the packing is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Region {
    /// Every disk found.
    Everything,
    /// Disks whose centre lies in this rectangle, pixels (y down: y0 is the top).
    Roi(Domain),
    /// The largest cluster of touching disks (the packing inside its container): lone disks
    /// and circles found on the container or outside it are left out.
    LargestCluster,
}

/// A disk of the packing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disk {
    /// The refined circle, pixels.
    pub circle: Circle,
    /// Index of its size class.
    pub class: usize,
    /// Cut by the image edge (its G² covers the visible part only).
    pub edge: bool,
    /// Fraction of free rays that found the rim on the circle.
    pub support: f64,
}

/// Why a circle was not kept.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Rejection {
    /// Its rim was not found on enough rays or on enough of its circumference, or the fit left
    /// the size class.
    WeakRim,
    /// The same disk as a better supported one.
    Duplicate,
    /// Overlaps a better supported disk by more than soft disks do.
    Overlap,
    /// Outside the region of interest or the packing.
    Outside,
    /// As dark as the light-field picture's opaque parts and far darker than every disk: a
    /// wall's scallop or a hole, not a disk, which transmits light ([`drop_opaque`]).
    Opaque,
}

/// A circle that was found but not kept.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rejected {
    /// The circle (refined where refinement succeeded).
    pub circle: Circle,
    /// Why.
    pub reason: Rejection,
}

/// The disks of one image.
#[derive(Clone, Debug, Default)]
pub struct Detection {
    /// Disks kept, in reading order (top to bottom, then left to right).
    pub disks: Vec<Disk>,
    /// Circles left out, with the reason.
    pub rejected: Vec<Rejected>,
    /// The parallax between the disks' faces, where the picture shows one.
    pub parallax: Option<Parallax>,
    /// What the rims of its disks showed (`None` where no candidate had a rim).
    pub rule: Option<RimRule>,
}

impl Detection {
    /// The detection made on a picture resized by 1/`factor` (shrunk where `factor` > 1,
    /// enlarged where it is below 1), in the pixels of the full picture, `width` × `height`:
    /// circles, parallax and rim rule scaled, and the edge flags read again (a shrunk picture
    /// leaves out the partial blocks at its right and bottom edges).
    pub fn in_full_pixels(mut self, factor: f64, width: usize, height: usize) -> Detection {
        let scale = |c: Circle| Circle {
            x: c.x * factor,
            y: c.y * factor,
            r: c.r * factor,
        };
        for d in &mut self.disks {
            d.circle = scale(d.circle);
            d.edge = cut_by_edge(d.circle, width, height);
        }
        for r in &mut self.rejected {
            r.circle = scale(r.circle);
        }
        let enlarge = |p: Parallax| Parallax {
            centre: p.centre.map(|v| v * factor),
            ..p
        };
        self.parallax = self.parallax.map(enlarge);
        self.rule = self.rule.map(|rule| RimRule {
            min_fall: rule.min_fall / factor,
            scatter_px: rule.scatter_px * factor,
            parallax: enlarge(rule.parallax),
        });
        self
    }
}

/// Whether the picture's edge (`width` × `height` pixels) cuts circle `c`.
fn cut_by_edge(c: Circle, width: usize, height: usize) -> bool {
    let (width, height) = (width as f64, height as f64);
    c.x - c.r < 0.5 || c.y - c.r < 0.5 || c.x + c.r > width - 0.5 || c.y + c.r > height - 0.5
}

/// Smallest support (fraction of free rays on the rim) of a kept disk.
pub const MIN_SUPPORT: f64 = 0.5;
/// Smallest coverage (fraction of the whole circumference whose rim was found) of a kept disk.
/// Support counts only the free rays: where neighbours face a circle from one side and the
/// picture's edge cuts the other, a handful of rays is left, and noise in a dark margin can
/// support half of them.
pub const MIN_COVERAGE: f64 = 0.2;
/// Smallest support of a candidate in the first pass, where contacts and close neighbours
/// still hide part of the rim.
const MIN_FIRST_SUPPORT: f64 = 0.3;
/// A rim must fall at least this fraction of the image's typical rim steepness.
const MIN_FALL_FRACTION: f64 = 0.25;
/// The steepest rim of a picture with disks falls at least this much per pixel (fraction of
/// full scale; a 16-bit level is 1.5e-5): a flat picture has none, nor one enlarged from a flat
/// picture, whose interpolation leaves ripples of about 1e-8.
const MIN_RIM_FALL: f64 = 1e-6;
/// Two circles closer than this fraction of the smaller radius are one disk.
const DUPLICATE_FRACTION: f64 = 0.5;
/// Two disks may overlap by at most this fraction of the smaller radius.
const MAX_OVERLAP_FRACTION: f64 = 0.3;
/// A first-pass circle may end this far outside its class's radius range (fraction of the
/// range's ends): the final pass checks the range itself.
const FIRST_PASS_RADIUS_SLACK: f64 = 0.1;
/// A failed candidate is retried from the class's middle radius at its centre and this
/// fraction of that radius to each side (the accumulator's offset for small disks).
const RETRY_SHIFT_FRACTION: f64 = 0.25;
/// Circles within half the smallest radius of touching are each other's neighbours in the
/// refinement (their rims are masked from each other's rays).
const NEIGHBOUR_SLACK_FRACTION: f64 = 0.5;
/// A picture's parallax is used where the rim scatter about the disks it finds is below this
/// fraction of the scatter without it.
const PARALLAX_SCATTER_GAIN: f64 = 0.75;
/// Disks closer than r_i + r_j + this fraction of the smaller radius are one cluster for
/// [`Region::LargestCluster`].
const CLUSTER_GAP_FRACTION: f64 = 0.3;

/// Pairs (i, j), i < j, of circles whose centres are closer than `reach(i, j)`, sorted;
/// `reach` never exceeds `max_reach`.
pub fn close_pairs(
    circles: &[Circle],
    max_reach: f64,
    reach: impl Fn(usize, usize) -> f64,
) -> Vec<(usize, usize)> {
    let x: Vec<f64> = circles.iter().map(|c| c.x).collect();
    let y: Vec<f64> = circles.iter().map(|c| c.y).collect();
    let mut pairs = Vec::new();
    crate::spatial::pairs_within(&x, &y, max_reach, |a, b, _| {
        let d = (circles[a].x - circles[b].x).hypot(circles[a].y - circles[b].y);
        if d < reach(a, b) {
            pairs.push((a, b));
        }
    });
    pairs.sort_unstable();
    pairs
}

/// Whether a refined circle's rim shows well enough for a disk: on [`MIN_SUPPORT`] of its free
/// rays and [`MIN_COVERAGE`] of its circumference.
pub fn rim_shown(r: &Refined) -> bool {
    r.support >= MIN_SUPPORT && r.coverage >= MIN_COVERAGE
}

/// For each circle, the others within `reach` of touching it.
fn neighbour_lists(circles: &[Circle], slack: f64) -> Vec<Vec<Circle>> {
    let max_r = circles.iter().map(|c| c.r).fold(0.0, f64::max);
    let mut lists = vec![Vec::new(); circles.len()];
    for (a, b) in close_pairs(circles, 2.0 * max_r + slack, |a, b| {
        circles[a].r + circles[b].r + slack
    }) {
        lists[a].push(circles[b]);
        lists[b].push(circles[a]);
    }
    lists
}

/// The typical steepness of a rim and the steepest: the median and the largest fall over the
/// rays of up to 200 candidates (0 without falls).
fn rim_contrast(image: &GreyImage, candidates: &[Circle]) -> (f64, f64) {
    let step = (candidates.len() / 200).max(1);
    let mut falls: Vec<f64> = candidates
        .iter()
        .step_by(step)
        .flat_map(|&c| refine::rim_falls(image, c, 32))
        .collect();
    if falls.is_empty() {
        return (0.0, 0.0);
    }
    falls.sort_unstable_by(f64::total_cmp);
    (falls[falls.len() / 2], falls[falls.len() - 1])
}

/// How near touching two circles are each other's neighbours in a refinement, pixels.
fn smallest_slack(circles: &[Circle]) -> f64 {
    let smallest = circles.iter().map(|c| c.r).fold(f64::INFINITY, f64::min);
    (NEIGHBOUR_SLACK_FRACTION * smallest).max(1.0)
}

/// The median robust spread of the rim points about `circles` refined under `rule`, over those
/// whose rim shows, pixels.
fn rim_scatter(image: &GreyImage, circles: &[Circle], rule: RimRule) -> Option<f64> {
    let mut spread: Vec<f64> = refine_all(image, circles, rule)
        .into_iter()
        .flatten()
        .filter(rim_shown)
        .map(|r| r.residual_px)
        .collect();
    spread.sort_unstable_by(f64::total_cmp);
    spread.get(spread.len() / 2).copied()
}

/// Refines every circle with the others as neighbours.
fn refine_all(image: &GreyImage, circles: &[Circle], rule: RimRule) -> Vec<Option<Refined>> {
    let neighbours = neighbour_lists(circles, smallest_slack(circles));
    circles
        .par_iter()
        .zip(neighbours.par_iter())
        .map(|(&c, n)| refine::refine(image, c, n, rule))
        .collect()
}

/// The first refinement of a Hough candidate, on its own (candidates include duplicates and
/// circles in the gaps, useless as neighbours; the robust fit discounts the rim points near
/// contacts). The accumulator can place the centre of a small disk a quarter radius off, where
/// the rays' search window misses part of the rim, so a candidate that fails is tried again
/// from the class's middle radius at its centre and a quarter radius to each side.
/// The retries are tried only with `retry`. `tried` holds the fits of the starts tried so far
/// by a read with the same fall and parallax (only the tolerance may differ), and gains those
/// this read tries beyond them: a wider tolerance accepts the same start or an earlier one, so
/// a read again costs no new fits.
fn first_pass(
    image: &GreyImage,
    c: Circle,
    range: RadiusRange,
    rule: RimRule,
    tried: &mut Vec<Option<refine::Fit>>,
    retry: bool,
) -> Result<Refined, Option<Refined>> {
    let accept = |r: &Refined| {
        r.support >= MIN_FIRST_SUPPORT
            && r.circle.r >= (1.0 - FIRST_PASS_RADIUS_SLACK) * range.min
            && r.circle.r <= (1.0 + FIRST_PASS_RADIUS_SLACK) * range.max
    };
    let middle = 0.5 * (range.min + range.max);
    let shift = RETRY_SHIFT_FRACTION * middle;
    let starts = [
        c,
        Circle { r: middle, ..c },
        Circle {
            x: c.x + shift,
            r: middle,
            ..c
        },
        Circle {
            x: c.x - shift,
            r: middle,
            ..c
        },
        Circle {
            y: c.y + shift,
            r: middle,
            ..c
        },
        Circle {
            y: c.y - shift,
            r: middle,
            ..c
        },
    ];
    let mut first = None;
    let tries = if retry { starts.len() } else { 1 };
    for (k, start) in starts.into_iter().enumerate().take(tries) {
        if tried.len() == k {
            tried.push(refine::fit(image, start, &[], rule));
        }
        let refined = tried[k].as_ref().map(|f| f.refined(rule));
        match refined {
            Some(r) if accept(&r) => return Ok(r),
            _ => first = first.or(refined),
        }
    }
    Err(first)
}

/// Whether each candidate lies inside a circle that another candidate's first start found with
/// a strong rim ([`MIN_SUPPORT`]). Its retries start within a quarter of its class's middle
/// radius and a fit moves a little over a third of it, so a circle they found would overlap
/// the strong one by a sixth of its radius or more: no disk beside a real one.
fn inside_strong(
    candidates: &[(Circle, usize)],
    first: &[Result<Refined, Option<Refined>>],
) -> Vec<bool> {
    let strong: Vec<Circle> = first
        .iter()
        .filter_map(|r| r.as_ref().ok())
        .filter(|r| r.support >= MIN_SUPPORT)
        .map(|r| r.circle)
        .collect();
    let mut x: Vec<f64> = strong.iter().map(|c| c.x).collect();
    let mut y: Vec<f64> = strong.iter().map(|c| c.y).collect();
    x.extend(candidates.iter().map(|c| c.0.x));
    y.extend(candidates.iter().map(|c| c.0.y));
    let max_r = strong.iter().map(|c| c.r).fold(0.0, f64::max);
    let mut inside = vec![false; candidates.len()];
    crate::spatial::pairs_within(&x, &y, max_r, |a, b, d| {
        let (s, k) = match (a < strong.len(), b < strong.len()) {
            (true, false) => (a, b - strong.len()),
            (false, true) => (b, a - strong.len()),
            _ => return,
        };
        if d < strong[s].r {
            inside[k] = true;
        }
    });
    inside
}

/// Finds the disks of `image` in the size `classes` wherever they are ([`keep_region`] keeps
/// those in `region`, on which the picture's parallax is measured); `foreground` says how they
/// stand out. With `retry`, a candidate whose own circle fails is tried again from other
/// starts ([`first_pass`]).
pub fn detect(
    image: &GreyImage,
    classes: &[RadiusRange],
    region: Region,
    foreground: Foreground,
    retry: bool,
) -> Result<Detection, super::DetectError> {
    let mut all_candidates: Vec<(hough::Candidate, usize)> = Vec::new();
    for (k, class) in classes.iter().enumerate() {
        all_candidates.extend(
            hough::find_circles(image, class.min, class.max, foreground)?
                .into_iter()
                .map(|c| (c, k)),
        );
    }
    let circles: Vec<Circle> = all_candidates.iter().map(|c| c.0.circle).collect();
    // Falls are positive, so the median is too wherever the steepest passes. Every candidate
    // counts in the typical fall, as MIN_FALL_FRACTION was set with; those centred where the
    // picture is flat are not fitted (on `frame_100`, 1,350 of 3,700 in its dark margins).
    let (contrast, steepest) = rim_contrast(image, &circles);
    if steepest < MIN_RIM_FALL {
        return Ok(Detection::default());
    }
    let candidates: Vec<(Circle, usize)> = all_candidates
        .iter()
        .filter(|(c, _)| !c.flat)
        .map(|&(c, k)| (c.circle, k))
        .collect();
    let min_fall = MIN_FALL_FRACTION * contrast;
    // A pass at the tolerance of a sharp rim finds the disks on which the picture's parallax
    // is measured; where there is one, the picture is read again with it. That pass measures
    // the picture's rim scatter on the disks it keeps; where that widens the tolerance of the
    // typical disk, the picture is read once more with it.
    let sharp = RimRule {
        min_fall,
        scatter_px: 0.0,
        parallax: Parallax::NONE,
    };
    let mut fits = vec![Vec::new(); candidates.len()];
    let (mut found, mut scatter_px) =
        find_disks(image, &candidates, classes, sharp, &mut fits, retry);
    let circles: Vec<Circle> = disks_in(&found, region).iter().map(|d| d.circle).collect();
    let neighbours = neighbour_lists(&circles, smallest_slack(&circles));
    let mut seen = parallax::measure(image, &circles, &neighbours, min_fall);
    // Tried first on the disks found: a picture is read again only where the parallax narrows
    // their rims' scatter.
    let narrows = |rule: RimRule| {
        let all: Vec<Circle> = found.disks.iter().map(|d| d.circle).collect();
        rim_scatter(image, &all, rule)
            .zip(rim_scatter(image, &all, sharp))
            .is_some_and(|(a, b)| a < PARALLAX_SCATTER_GAIN * b)
    };
    if let Some(parallax) = seen.filter(|&parallax| narrows(RimRule { parallax, ..sharp })) {
        let rule = RimRule { parallax, ..sharp };
        let mut with_parallax = vec![Vec::new(); candidates.len()];
        let (again, scatter) =
            find_disks(image, &candidates, classes, rule, &mut with_parallax, retry);
        // Kept where it explains the outlines better: their scatter about the disks shrinks.
        if scatter
            .zip(scatter_px)
            .is_some_and(|(a, b)| a < PARALLAX_SCATTER_GAIN * b)
        {
            (found, scatter_px) = (again, scatter);
            fits = with_parallax;
        } else {
            seen = None;
        }
    } else {
        seen = None;
    }
    let sharp = RimRule {
        parallax: seen.unwrap_or(Parallax::NONE),
        ..sharp
    };
    let mut radii: Vec<f64> = found.disks.iter().map(|d| d.circle.r).collect();
    radii.sort_unstable_by(f64::total_cmp);
    let measured = RimRule {
        scatter_px: scatter_px.unwrap_or(0.0),
        ..sharp
    };
    // A disk the sharper read found stays found where the wider tolerance saw another circle.
    let mut found = if radii
        .get(radii.len() / 2)
        .is_some_and(|&r| measured.widens(r))
    {
        let mut wider = find_disks(image, &candidates, classes, measured, &mut fits, retry).0;
        add_unclashed(&mut wider, &found, |_, d| Some(*d));
        wider
    } else {
        found
    };
    found.parallax = seen;
    found.rule = Some(measured);
    Ok(found)
}

/// The disks among `candidates` (circles and their classes) under `rule`, and the picture's rim
/// scatter: the median robust spread of the rim points about the kept disks' circles, pixels.
/// `fits` holds each candidate's first-pass fits ([`first_pass`]); `retry` as in [`detect`].
fn find_disks(
    image: &GreyImage,
    candidates: &[(Circle, usize)],
    classes: &[RadiusRange],
    rule: RimRule,
    fits: &mut [Vec<Option<refine::Fit>>],
    retry: bool,
) -> (Detection, Option<f64>) {
    let mut out = Detection::default();
    // Each candidate's own circle first; the retries only for those that failed outside every
    // disk a candidate found there (most candidates are circles inside disks, from the fringes
    // or from the other size class).
    let mut first: Vec<Result<Refined, Option<Refined>>> = candidates
        .par_iter()
        .zip(fits.par_iter_mut())
        .map(|(&(c, class), tried)| first_pass(image, c, classes[class], rule, tried, false))
        .collect();
    if retry {
        let settled = inside_strong(candidates, &first);
        first
            .par_iter_mut()
            .zip(candidates.par_iter().zip(fits.par_iter_mut()))
            .zip(settled.par_iter())
            .filter(|((result, _), &settled)| result.is_err() && !settled)
            .for_each(|((result, (&(c, class), tried)), _)| {
                *result = first_pass(image, c, classes[class], rule, tried, true);
            });
    }
    let mut kept: Vec<(Refined, usize)> = Vec::new();
    for ((c, class), refined) in candidates.iter().zip(first) {
        match refined {
            Ok(r) => kept.push((r, *class)),
            Err(failed) => out.rejected.push(Rejected {
                circle: failed.map_or(*c, |r| r.circle),
                reason: Rejection::WeakRim,
            }),
        }
    }
    // Duplicates and impossible overlaps: the better supported circle wins. Circles whose rim
    // showed on fewer than MIN_SUPPORT of the rays (a disk caged by close neighbours, or a
    // circle in a gap) come last and are provisional: they must reach MIN_SUPPORT in the
    // second pass, once their neighbours are known.
    kept.sort_by(|a, b| {
        let strong = |r: &Refined| r.support >= MIN_SUPPORT;
        strong(&b.0)
            .cmp(&strong(&a.0))
            .then(b.0.support.total_cmp(&a.0.support))
    });
    // Each circle is checked against the earlier ones it reaches (a clash needs d < r_a + r_c),
    // found on a grid rather than among all of them: the size scan makes thousands.
    let circles: Vec<Circle> = kept.iter().map(|k| k.0.circle).collect();
    let max_r = circles.iter().map(|c| c.r).fold(0.0, f64::max);
    let mut earlier: Vec<Vec<usize>> = vec![Vec::new(); circles.len()];
    for (a, b) in close_pairs(&circles, 2.0 * max_r, |a, b| circles[a].r + circles[b].r) {
        earlier[b].push(a);
    }
    let mut taken = vec![false; circles.len()];
    let mut accepted: Vec<(Refined, usize)> = Vec::new();
    let mut clashed: Vec<(Refined, usize, Rejection)> = Vec::new();
    for (k, (r, class)) in kept.into_iter().enumerate() {
        let c = r.circle;
        let clashing = earlier[k]
            .iter()
            .filter(|&&j| taken[j])
            .find_map(|&j| clash(circles[j], c));
        match clashing {
            Some(reason) => clashed.push((r, class, reason)),
            None => {
                taken[k] = true;
                accepted.push((r, class));
            }
        }
    }
    // Second pass: refine again against the clean set of neighbours.
    let clean: Vec<Circle> = accepted.iter().map(|a| a.0.circle).collect();
    let mut disks: Vec<Disk> = Vec::new();
    let cut_by_edge = |c: Circle| cut_by_edge(c, image.width, image.height);
    // A circle whose rim the second pass does not confirm keeps its first fit when that one
    // was strong (a disk caged by neighbours that hide most of its rim) — unless the picture's
    // edge cuts it: there the first pass saw a container's frame as readily as a disk.
    let mut spread: Vec<f64> = Vec::new();
    for ((first, class), again) in accepted.iter().zip(refine_all(image, &clean, rule)) {
        let provisional = !rim_shown(first);
        match again.filter(rim_shown) {
            Some(r) => {
                spread.push(r.residual_px);
                disks.push(Disk {
                    circle: r.circle,
                    class: *class,
                    edge: cut_by_edge(r.circle),
                    support: r.support,
                })
            }
            None if !provisional && !cut_by_edge(first.circle) => disks.push(Disk {
                circle: first.circle,
                class: *class,
                edge: false,
                support: first.support,
            }),
            None => out.rejected.push(Rejected {
                circle: first.circle,
                reason: Rejection::WeakRim,
            }),
        }
    }
    // A circle that clashed only with circles the second pass dropped (a circle in a gap
    // supported better than the disk beside it in the first pass) is tried again, and kept where
    // its rim shows and it stands out as the kept disks commonly do (a circle in an empty
    // corner, ringed by the rims of its neighbours, does not).
    let free = unclashed(&disks, &clashed);
    let common = common_contrast(image, &disks);
    for ((first, class, reason), free) in clashed.into_iter().zip(free) {
        let c = first.circle;
        let again = free
            .then(|| refine::refine(image, c, &neighbours_among(c, &disks), rule))
            .flatten()
            .filter(|r| {
                rim_shown(r)
                    && common.map_or(true, |t| stands_out(image, r.circle, t))
                    && disks.iter().all(|d| clash(d.circle, r.circle).is_none())
            });
        match again {
            Some(r) => {
                spread.push(r.residual_px);
                disks.push(Disk {
                    circle: r.circle,
                    class,
                    edge: cut_by_edge(r.circle),
                    support: r.support,
                });
            }
            None => out.rejected.push(Rejected { circle: c, reason }),
        }
    }
    out.disks = disks;
    sort_reading_order(&mut out.disks);
    spread.sort_unstable_by(f64::total_cmp);
    let scatter = spread.get(spread.len() / 2).copied();
    (out, scatter)
}

/// For each of the `clashed` circles, whether it clashes with none of `disks`.
fn unclashed(disks: &[Disk], clashed: &[(Refined, usize, Rejection)]) -> Vec<bool> {
    let circles: Vec<Circle> = disks
        .iter()
        .map(|d| d.circle)
        .chain(clashed.iter().map(|c| c.0.circle))
        .collect();
    let max_r = circles.iter().map(|c| c.r).fold(0.0, f64::max);
    let mut free = vec![true; clashed.len()];
    for (a, b) in close_pairs(&circles, 2.0 * max_r, |a, b| circles[a].r + circles[b].r) {
        if a < disks.len() && b >= disks.len() && clash(circles[a], circles[b]).is_some() {
            free[b - disks.len()] = false;
        }
    }
    free
}

/// Sorts disks top to bottom (by rounded y), then left to right.
fn sort_reading_order(disks: &mut [Disk]) {
    disks.sort_by(|a, b| {
        a.circle
            .y
            .round()
            .total_cmp(&b.circle.y.round())
            .then(a.circle.x.total_cmp(&b.circle.x))
    });
}

/// Whether two circles are one disk or overlap more than soft disks do, and which.
fn clash(a: Circle, c: Circle) -> Option<Rejection> {
    let d = (a.x - c.x).hypot(a.y - c.y);
    let small = a.r.min(c.r);
    if d < DUPLICATE_FRACTION * small {
        Some(Rejection::Duplicate)
    } else if d < a.r + c.r - MAX_OVERLAP_FRACTION * small {
        Some(Rejection::Overlap)
    } else {
        None
    }
}

/// Adds to `found` the disks of `other` (the same picture read under another model) that clash
/// with none of its own, as `adopt` takes them (`None` leaves one out), and drops its
/// rejections of them.
pub fn add_unclashed(
    found: &mut Detection,
    other: &Detection,
    adopt: impl Fn(&Detection, &Disk) -> Option<Disk>,
) {
    for disk in &other.disks {
        let unclashed = |d: &Disk| {
            found
                .disks
                .iter()
                .all(|f| clash(f.circle, d.circle).is_none())
        };
        let Some(added) = unclashed(disk).then(|| adopt(found, disk)).flatten() else {
            continue;
        };
        if unclashed(&added) {
            found
                .rejected
                .retain(|r| clash(added.circle, r.circle) != Some(Rejection::Duplicate));
            found.disks.push(added);
        }
    }
    sort_reading_order(&mut found.disks);
}

/// `disk` read again in `image` as `found`'s disks were, among them: refined under their rule,
/// where its rim shows.
pub fn reread(image: &GreyImage, found: &Detection, disk: &Disk) -> Option<Disk> {
    let c = disk.circle;
    let r = refine::refine(image, c, &neighbours_among(c, &found.disks), found.rule?)
        .filter(rim_shown)?;
    Some(Disk {
        circle: r.circle,
        support: r.support,
        ..*disk
    })
}

/// The circles of `disks` within the refinement's slack of touching `c`.
fn neighbours_among(c: Circle, disks: &[Disk]) -> Vec<Circle> {
    disks
        .iter()
        .map(|d| d.circle)
        .filter(|d| (d.x - c.x).hypot(d.y - c.y) < d.r + c.r + smallest_slack(&[*d, c]))
        .collect()
}

/// The inside of a disk where its contrast is measured, fraction of its radius …
const CONTRAST_INSIDE: f64 = 0.7;
/// … and the ring around it (inner and outer radius), fraction of its radius.
const CONTRAST_RING: (f64, f64) = (1.1, 1.5);

/// How much circle `c` stands out of its surroundings in `image`: the mean grey level inside
/// [`CONTRAST_INSIDE`] r less the mean over the ring [`CONTRAST_RING`] (grey levels, sampled on
/// 64 directions every 0.1 r); `None` when either lies outside the picture.
pub fn contrast(image: &GreyImage, c: Circle) -> Option<f64> {
    const DIRECTIONS: usize = 64;
    const STEP: f64 = 0.1;
    let mean = |from: f64, to: f64| {
        let (mut sum, mut n) = (0.0, 0usize);
        for k in 0..DIRECTIONS {
            let theta = 2.0 * std::f64::consts::PI * k as f64 / DIRECTIONS as f64;
            let mut f = from;
            while f <= to + 1e-9 {
                let (x, y) = (c.x + f * c.r * theta.cos(), c.y + f * c.r * theta.sin());
                if let Some(v) = refine::sample(image, x, y) {
                    sum += v;
                    n += 1;
                }
                f += STEP;
            }
        }
        (n > 0).then(|| sum / n as f64)
    };
    Some(mean(0.0, CONTRAST_INSIDE)? - mean(CONTRAST_RING.0, CONTRAST_RING.1)?)
}

/// How much most of `disks` stand out in `image`: the 10th percentile of their [`contrast`],
/// where it is positive (`None` without disks, or where they do not stand out by their
/// insides, as in a dark-field picture whose disks glow at their rims).
pub fn common_contrast(image: &GreyImage, disks: &[Disk]) -> Option<f64> {
    let mut values: Vec<f64> = disks
        .iter()
        .filter_map(|d| contrast(image, d.circle))
        .collect();
    values.sort_unstable_by(f64::total_cmp);
    values.get(values.len() / 10).copied().filter(|&t| t > 0.0)
}

/// Whether circle `c` stands out in `image` at least as much as `common` ([`common_contrast`]).
pub fn stands_out(image: &GreyImage, c: Circle, common: f64) -> bool {
    contrast(image, c).is_some_and(|k| k >= common)
}

/// Moves the disks of `found` outside `region` to its rejections.
pub fn keep_region(found: &mut Detection, region: Region) {
    let inside = region_mask(&found.disks, region);
    let disks = std::mem::take(&mut found.disks);
    for (disk, keep) in disks.into_iter().zip(inside) {
        if keep {
            found.disks.push(disk);
        } else {
            found.rejected.push(Rejected {
                circle: disk.circle,
                reason: Rejection::Outside,
            });
        }
    }
}

/// A circle's face is opaque when its level lies this many robust spreads below the disks'
/// median face level …
const OPAQUE_SPREADS: f64 = 5.0;
/// … and within this fraction of the way from the picture's darkest level (its 1st
/// percentile) up to that median.
const OPAQUE_FRACTION: f64 = 0.25;
/// Fewest disks whose faces can set the disks' typical level.
const OPAQUE_MIN_DISKS: usize = 8;

/// Leaves out the circles of a light-field `photo` (bright background, tinted disks) whose
/// faces are opaque: a disk between a polariscope's filters passes light, dimmed by its tint and
/// striped by dark fringes that cover part of it, while the dark scallops of a container's wall
/// or a hole in it read as round and stay as dark as the picture's darkest parts. A face's
/// level is its median within 0.8 r; it is opaque when it lies [`OPAQUE_SPREADS`] robust
/// spreads below the disks' median level and within [`OPAQUE_FRACTION`] of the way from the
/// picture's 1st percentile up to it.
pub fn drop_opaque(found: &mut Detection, photo: &GreyImage) {
    if found.disks.len() < OPAQUE_MIN_DISKS {
        return;
    }
    let face = |c: Circle| {
        let mut levels: Vec<f64> = photo
            .pixels_within(c.x, c.y, 0.8 * c.r)
            .map(|(col, row)| f64::from(photo.data[row * photo.width + col]))
            .collect();
        levels.sort_unstable_by(f64::total_cmp);
        (!levels.is_empty()).then(|| super::median(&levels))
    };
    let faces: Vec<Option<f64>> = found.disks.iter().map(|d| face(d.circle)).collect();
    let mut sorted: Vec<f64> = faces.iter().flatten().copied().collect();
    sorted.sort_unstable_by(f64::total_cmp);
    if sorted.len() < OPAQUE_MIN_DISKS {
        return;
    }
    let typical = super::median(&sorted);
    let spread = super::robust_spread(&sorted);
    let [darkest] = super::percentiles(&photo.data, [0.01]);
    let darkest = f64::from(darkest);
    let opaque = |level: f64| {
        level < typical - OPAQUE_SPREADS * spread
            && level < darkest + OPAQUE_FRACTION * (typical - darkest)
    };
    let disks = std::mem::take(&mut found.disks);
    for (disk, level) in disks.into_iter().zip(faces) {
        if level.is_some_and(opaque) {
            found.rejected.push(Rejected {
                circle: disk.circle,
                reason: Rejection::Opaque,
            });
        } else {
            found.disks.push(disk);
        }
    }
}

/// The disks of `found` in `region`.
pub fn disks_in(found: &Detection, region: Region) -> Vec<Disk> {
    let inside = region_mask(&found.disks, region);
    found
        .disks
        .iter()
        .zip(inside)
        .filter_map(|(d, keep)| keep.then_some(*d))
        .collect()
}

/// Which disks lie in `region`.
fn region_mask(disks: &[Disk], region: Region) -> Vec<bool> {
    match region {
        Region::Everything => vec![true; disks.len()],
        Region::Roi(roi) => disks
            .iter()
            .map(|d| {
                let c = d.circle;
                roi.contains(c.x, c.y)
            })
            .collect(),
        Region::LargestCluster => {
            let circles: Vec<Circle> = disks.iter().map(|d| d.circle).collect();
            let max_r = circles.iter().map(|c| c.r).fold(0.0, f64::max);
            let mut root: Vec<usize> = (0..circles.len()).collect();
            fn find(root: &mut [usize], mut a: usize) -> usize {
                while root[a] != a {
                    root[a] = root[root[a]];
                    a = root[a];
                }
                a
            }
            let reach = |a: usize, b: usize| {
                circles[a].r + circles[b].r + CLUSTER_GAP_FRACTION * circles[a].r.min(circles[b].r)
            };
            for (a, b) in close_pairs(&circles, (2.0 + CLUSTER_GAP_FRACTION) * max_r, reach) {
                let (ra, rb) = (find(&mut root, a), find(&mut root, b));
                root[ra] = rb;
            }
            let mut size = vec![0usize; circles.len()];
            for k in 0..circles.len() {
                let r = find(&mut root, k);
                size[r] += 1;
            }
            let Some(biggest) = (0..circles.len()).max_by_key(|&k| size[k]) else {
                return Vec::new();
            };
            (0..circles.len())
                .map(|k| find(&mut root, k) == biggest)
                .collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_pictures::covered;
    use super::*;

    /// Bright disks (x, y, r) on a dark picture, each pixel the covered fraction on an 8 × 8
    /// sub-grid.
    fn picture(width: usize, height: usize, disks: &[[f64; 3]]) -> GreyImage {
        covered(width, height, 8, |px, py| {
            disks
                .iter()
                .any(|d| (px - d[0]).powi(2) + (py - d[1]).powi(2) <= d[2] * d[2])
        })
    }

    #[test]
    fn another_models_disk_joins_only_where_it_stands_out_and_clashes_with_none() {
        // Bright disks at x = 40 and 100 on a dark picture; the other model reads both again
        // (one 3 px off), a third at x = 160 where the picture is blank, and one overlapping.
        let image = picture(200, 80, &[[40.0, 40.0, 20.0], [100.0, 40.0, 20.0]]);
        let disk = |x: f64, r: f64| Disk {
            circle: Circle { x, y: 40.0, r },
            class: 0,
            edge: false,
            support: 0.9,
        };
        let mut found = Detection {
            disks: vec![disk(40.0, 20.0)],
            rejected: vec![Rejected {
                circle: Circle {
                    x: 101.0,
                    y: 41.0,
                    r: 19.0,
                },
                reason: Rejection::WeakRim,
            }],
            ..Detection::default()
        };
        let other = Detection {
            disks: vec![
                disk(43.0, 20.0),
                disk(100.0, 20.0),
                disk(160.0, 20.0),
                disk(70.0, 20.0),
            ],
            ..Detection::default()
        };
        let typical = common_contrast(&image, &found.disks).unwrap();
        assert!(
            typical > 0.5,
            "a bright disk on black stands out: {typical}"
        );
        assert!(
            contrast(
                &image,
                Circle {
                    x: 160.0,
                    y: 40.0,
                    r: 20.0
                }
            )
            .unwrap()
                < 0.1
        );
        add_unclashed(&mut found, &other, |_, d| {
            contrast(&image, d.circle)
                .is_some_and(|k| k >= typical)
                .then_some(*d)
        });
        let xs: Vec<f64> = found.disks.iter().map(|d| d.circle.x).collect();
        assert_eq!(xs, [40.0, 100.0]);
        assert!(found.rejected.is_empty(), "{:?}", found.rejected);
    }

    #[test]
    fn opaque_circles_of_a_light_field_are_left_out_and_fringed_disks_kept() {
        // A light field (background 0.9) whose top 20 rows are an opaque wall (0.02), twelve
        // disks of radius 15 with faces 0.45–0.56, three of them with a dark fringe (0.1) across
        // a quarter of their face, and two round holes in the wall's level.
        let disk = |x: f64, y: f64| Disk {
            circle: Circle { x, y, r: 15.0 },
            class: 0,
            edge: false,
            support: 1.0,
        };
        let mut disks: Vec<Disk> = (0..12)
            .map(|k| disk(20.0 + 32.0 * (k % 6) as f64, 60.0 + 40.0 * (k / 6) as f64))
            .collect();
        let holes = [disk(250.0, 60.0), disk(290.0, 100.0)];
        disks.extend(holes);
        let image = covered(320, 140, 1, |_, _| false);
        let data = (0..320 * 140)
            .map(|k| {
                let (x, y) = ((k % 320) as f64 + 0.5, (k / 320) as f64 + 0.5);
                if y < 20.0 {
                    return 0.02;
                }
                match disks
                    .iter()
                    .position(|d| (x - d.circle.x).hypot(y - d.circle.y) <= 15.0)
                {
                    Some(n) if n >= 12 => 0.03,
                    Some(n) if n % 4 == 1 && x < disks[n].circle.x - 7.0 => 0.1,
                    Some(n) => 0.45 + 0.01 * n as f32,
                    None => 0.9,
                }
            })
            .collect();
        let image = GreyImage { data, ..image };
        let mut found = Detection {
            disks: disks.clone(),
            rejected: Vec::new(),
            parallax: None,
            rule: None,
        };
        drop_opaque(&mut found, &image);
        assert_eq!(found.disks, disks[..12]);
        let left_out: Vec<Circle> = found.rejected.iter().map(|r| r.circle).collect();
        assert_eq!(left_out, holes.map(|d| d.circle));
        assert!(found.rejected.iter().all(|r| r.reason == Rejection::Opaque));
        // Too few disks to know their faces: nothing is left out.
        let mut few = Detection {
            disks: disks[8..].to_vec(),
            ..found.clone()
        };
        drop_opaque(&mut few, &image);
        assert_eq!(few.disks.len(), 6);
    }

    #[test]
    fn disks_cut_by_the_pictures_edge_are_kept_and_flagged_even_centred_off_it() {
        // Three whole disks; one cut by the bottom edge with its centre inside; one whose
        // centre lies 6 px below the picture (two fifths of its rim inside).
        let disks = [
            [40.0, 40.0, 20.0],
            [90.0, 40.0, 20.0],
            [140.0, 40.0, 20.0],
            [40.0, 100.0, 20.0],
            [100.0, 126.0, 20.0],
        ];
        let image = picture(180, 120, &disks);
        let range = RadiusRange {
            min: 16.0,
            max: 24.0,
        };
        let found = detect(
            &image,
            &[range],
            Region::Everything,
            Foreground::LocalMean,
            true,
        )
        .unwrap();
        let near = |c: &Circle, x: f64, y: f64| (c.x - x).hypot(c.y - y) < 2.0;
        let kept: Vec<(f64, f64, bool)> = found
            .disks
            .iter()
            .map(|d| (d.circle.x, d.circle.y, d.edge))
            .collect();
        assert_eq!(found.disks.len(), 5, "{kept:?}");
        for [x, y, _] in &disks {
            let disk = found.disks.iter().find(|d| near(&d.circle, *x, *y));
            let disk = disk.unwrap_or_else(|| panic!("({x}, {y}) found: {kept:?}"));
            assert_eq!(disk.edge, *y > 60.0, "{kept:?}");
        }
    }
}
