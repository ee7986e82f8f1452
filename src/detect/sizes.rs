//! The disks' sizes read off the picture when none are given (hand-tuned Hough radii are the
//! first thing a new user of a photoelastic toolkit trips over).
//!
//! 1. **A scan of radius bins** r_k = [`SCAN_FIRST_PX`] · q^k, q = [`SCAN_STEP`], up to a
//!    quarter of the picture's shorter side. Each bin, as the class [r_k / q, r_k q], is
//!    detected by every picture model asked for, on the picture shrunk (block means) until
//!    r_k is about [`SCAN_RADIUS_PX`], bins under [`SCAN_ENLARGED_RADIUS_PX`] enlarged to it
//!    (bicubic), and without the retries of a failed candidate from other starts: the scan
//!    costs about as much as one detection of the smallest bin. A bin's score is the area of
//!    the packing's disks (the largest cluster of touching disks) found in it: circles in the
//!    gaps or in a disk's fringes fail the rim check or stay lone, and disks of the wrong size
//!    are not found at all. Circles much larger than the disks, drawn around groups of them,
//!    can cover as much, so the bin taken is the smallest covering [`GOOD_COVER`] of the most,
//!    or the local maximum above it; the most is taken among the bins that found
//!    [`MIN_PACKING_DISKS`], where there are such (the circles around groups are few).
//! 2. **One detection** with each model covering [`CONTENDER_COVER`] of what the bin's best
//!    covers, the one whose disks cover the most kept, over [r / [`SPAN`], r · SPAN] (as
//!    [`WIDE_CLASSES`] classes of equal ratio) gives the radii of the disks, in the picture's
//!    centred window of [`WIDE_WINDOW_DIAMETERS`] (the whole picture where that holds fewer
//!    than [`MIN_WIDE_DISKS`]), resized until r is about
//!    [`WIDE_RADIUS_PX`] (shrunk by block means, or enlarged bicubically where the disks are
//!    smaller): a rim fit there is good to a few hundredths of the radius, well inside the
//!    classes' slack, at a fraction of the cost of the full picture.
//! 3. **The classes**: the log-radii are split in two where the within-group variance is least
//!    (Otsu's rule); two classes are kept when both hold [`MIN_CLASS_SHARE`] of the disks and
//!    their medians lie [`MIN_SEPARATION`] pooled robust standard deviations apart, otherwise
//!    one; medians and spreads weigh each circle by its area (a small circle on a rim or in a
//!    fringe counts for little). A group holding less than [`MIN_CLASS_AREA_SHARE`] of the
//!    disks' area is set aside (small circles found on marks or fringes) and the rest split
//!    again. Each class spans its median log-radius ± [`RANGE_SIGMAS`] robust standard
//!    deviations, at least ± [`MIN_RANGE_HALF`].

use super::disks::{self, RadiusRange, Region};
use super::{DetectError, PictureKind};
use crate::picture::GreyImage;
use rayon::prelude::*;

/// The smallest radius scanned, pixels (smaller disks cannot be refined).
pub const SCAN_FIRST_PX: f64 = 4.0;
/// Ratio of consecutive radius bins.
const SCAN_STEP: f64 = 1.25;
/// Each bin is searched on a picture shrunk until its radius is about this, pixels (at 6 px
/// the bins of a dark-field photo shrunk twofold, disks of 10–16 px, covered a fifth of what
/// they cover at 8).
const SCAN_RADIUS_PX: f64 = 8.0;
/// Each bin is searched in the picture's centred window of this many of its diameters a side
/// (the whole picture for large disks): several hundred disks, at a cost that does not grow
/// with the picture.
const WINDOW_DIAMETERS: f64 = 24.0;
/// A bin whose radius is under this, pixels, is searched on its window enlarged (bicubic) to
/// it. Shrunk by block means, a picture's rims stay sharp down to [`SCAN_RADIUS_PX`]; at its own
/// scale a small disk's rim is blurred over a pixel or two, which the rim search's pixel scales
/// do not resolve: on a rendered dark-field picture of disks of 7.5 and 10.5 px the bin of
/// 9.8 px covered 0.29 of its window, and the scan took a bin of circles drawn around groups
/// of disks. Enlarged to 12 px the scan finds both sizes, and detection with the sizes
/// estimated takes about 5% more on a 2.8 Mpx photo (median of three runs); to 16 px, 27–41%
/// more (single runs).
const SCAN_ENLARGED_RADIUS_PX: f64 = 12.0;
/// The final detection spans the best bin's radius divided and multiplied by this: a
/// bidisperse packing of size ratio up to about 1.7 is found whichever of its sizes won.
const SPAN: f64 = 1.8;
/// The detection that gives the radii runs on the picture resized until the best bin's radius
/// is about this, pixels (well above [`SPAN`] × [`SCAN_FIRST_PX`], so the smaller disks of a
/// bidisperse packing are still refined sharply: at 12 px the PeGS2 photos' radii scattered
/// enough to merge their two sizes).
const WIDE_RADIUS_PX: f64 = 20.0;
/// That detection runs in the picture's centred window of this many best-bin diameters a side
/// (about a hundred disks of a dense packing, which set two classes' medians and spreads well) …
const WIDE_WINDOW_DIAMETERS: f64 = 12.0;
/// … and on the whole picture where the window holds fewer disks than this.
const MIN_WIDE_DISKS: usize = 60;
/// That detection's span is searched as this many classes of equal ratio: the transform finds
/// small disks poorly over a range three times wide (on rendered dark-field pictures of disks
/// of 9–13 px it found 19 of 200).
const WIDE_CLASSES: usize = 3;
/// The chosen bin is the first that covers this fraction of the most any bin covers (then up
/// to its local maximum).
const GOOD_COVER: f64 = 0.5;
/// A bin that found at least this many disks found a packing's worth; the most any bin covers
/// is taken among those where there are such (on `test2` vignetted, five circles of 142 px drawn
/// around groups of its 21 disks covered 45% of the picture, its disks' bin 20%).
const MIN_PACKING_DISKS: usize = 10;
/// Fewest disks a bin and the classes are estimated from.
const MIN_DISKS: usize = 5;
/// The picture models whose disks cover at least this fraction of what the best one's cover
/// in the chosen bin each give their radii, and the one whose disks cover the most is kept: two
/// models can read a bin almost alike (0.194 and 0.183 of `test2` vignetted) and the wide read
/// of one of them still find few disks (5 of its 21).
const CONTENDER_COVER: f64 = 0.8;
/// Each of two classes holds at least this fraction of the disks …
const MIN_CLASS_SHARE: f64 = 0.1;
/// … and this fraction of their area, …
const MIN_CLASS_AREA_SHARE: f64 = 0.15;
/// … and their median log-radii lie this many pooled robust standard deviations apart (a
/// single Gaussian size distribution split in two gives about 2.3) …
const MIN_SEPARATION: f64 = 5.0;
/// … a spread taken as at least this (log-radius: rim fits are good to about a percent of the
/// radius, so a group of a few nearly equal radii does not look infinitely narrow).
const MIN_SPREAD: f64 = 0.01;
/// A class spans its median log-radius ± this many robust standard deviations (all of a
/// uniform spread of sizes, 4σ of a Gaussian one; a tail of circles found in gaps or on marks
/// does not widen it) …
const RANGE_SIGMAS: f64 = 4.0;
/// … and at least ± this (ln 1.12: the Hough transform needs slack about the radii of equal
/// disks, as a user giving sizes by hand allows).
const MIN_RANGE_HALF: f64 = 0.113;

/// What the size estimate found.
#[derive(Clone, Debug, PartialEq)]
pub struct SizeEstimate {
    /// The size classes, smallest first.
    pub classes: Vec<RadiusRange>,
    /// The model of the picture whose disks of step 2 cover the most area.
    pub picture: PictureKind,
    /// The radius of the bin that found the most disk area, pixels.
    pub best_radius: f64,
    /// The radii of the disks of step 2's detection, those the edge cuts left out, pixels,
    /// ascending.
    pub radii: Vec<f64>,
}

/// One radius bin of the scan: for the model that covered most, the area fraction of the
/// window its packing's disks cover and how many disks it found.
struct Bin {
    radius: f64,
    covered: f64,
    disks: usize,
    /// The area each model's disks cover, as a fraction of the window (models that found
    /// fewer than [`MIN_DISKS`] left out).
    covers: Vec<(PictureKind, f64)>,
}

/// Estimates the size classes of the disks on `image` with each of `models` (each on its
/// [`PictureKind::view`], as in [`super::find`]).
pub fn estimate(image: &GreyImage, models: &[PictureKind]) -> Result<SizeEstimate, DetectError> {
    let side = image.width.min(image.height) as f64;
    let last = side / 4.0;
    let mut radii = vec![SCAN_FIRST_PX];
    while radii[radii.len() - 1] * SCAN_STEP <= last {
        radii.push(radii[radii.len() - 1] * SCAN_STEP);
    }
    let scan: Vec<Bin> = radii
        .par_iter()
        .map(|&radius| {
            let side = (WINDOW_DIAMETERS * 2.0 * radius).ceil() as usize;
            let window = image.centre_crop(side, side);
            let window_area = (window.width * window.height) as f64;
            let factor = resize_factor(radius, SCAN_ENLARGED_RADIUS_PX, SCAN_RADIUS_PX, &window);
            let mut bin = Bin {
                radius,
                covered: 0.0,
                disks: 0,
                covers: Vec::new(),
            };
            let Ok(resized) = super::resized(&window, factor) else {
                return bin;
            };
            for &kind in models {
                let class = RadiusRange {
                    min: radius / SCAN_STEP / factor,
                    max: radius * SCAN_STEP / factor,
                };
                // Without retries: a bin is scored by the area its packing covers, which the
                // disks found at once give (with step 2's contenders, the same estimates on
                // the development set's photos and variants but one, which took its original's;
                // Bellybutton's detection 10.4 / 9.4 → 8.1 / 9.1 s, alternating runs).
                let Ok(mut found) = disks::detect(
                    &kind.view(&resized),
                    &[class],
                    Region::LargestCluster,
                    kind.foreground(),
                    false,
                ) else {
                    continue;
                };
                disks::keep_region(&mut found, Region::LargestCluster);
                let covered = cover(found.disks.iter().map(|d| d.circle.r * factor), window_area);
                if found.disks.len() < MIN_DISKS {
                    continue;
                }
                bin.covers.push((kind, covered));
                if covered > bin.covered {
                    (bin.covered, bin.disks) = (covered, found.disks.len());
                }
            }
            bin
        })
        .collect();
    let no_sizes = |found: usize| DetectError::NoSizes {
        scanned: format!("{SCAN_FIRST_PX:.0}–{last:.0}"),
        found,
    };
    // The smallest bin that covers a good part of the most any bin covers, then up to its
    // local maximum: a few large circles drawn around groups of disks can cover as much as the
    // disks themselves, small circles in fringes never do. The most is taken over the bins
    // that found a packing's worth of disks, where there are such: those circles are few.
    let packing = scan.iter().any(|b| b.disks >= MIN_PACKING_DISKS);
    let most = scan
        .iter()
        .filter(|b| !packing || b.disks >= MIN_PACKING_DISKS)
        .map(|b| b.covered)
        .fold(0.0, f64::max);
    if most <= 0.0 {
        return Err(no_sizes(0));
    }
    let Some(mut k) = scan.iter().position(|b| b.covered >= GOOD_COVER * most) else {
        return Err(no_sizes(0));
    };
    while k + 1 < scan.len() && scan[k + 1].covered > scan[k].covered {
        k += 1;
    }
    let best = &scan[k];
    let best_radius = best.radius;

    // The radii, from the centred window first and from the whole picture where the window
    // holds too few disks (a packing off the picture's centre), of each contending model.
    let side_px = (WIDE_WINDOW_DIAMETERS * 2.0 * best_radius).ceil() as usize;
    let window = image.centre_crop(side_px, side_px);
    let mut chosen: Option<(PictureKind, Vec<f64>)> = None;
    let mut most_covered = 0.0;
    for &(kind, covered) in &best.covers {
        if covered < CONTENDER_COVER * best.covered {
            continue;
        }
        let (mut radii, mut read_on) = (wide_radii(&window, kind, best_radius)?, &window);
        if radii.len() < MIN_WIDE_DISKS && side_px < image.width.max(image.height) {
            (radii, read_on) = (wide_radii(image, kind, best_radius)?, image);
        }
        let read_cover = cover(
            radii.iter().copied(),
            (read_on.width * read_on.height) as f64,
        );
        if chosen.is_none() || read_cover > most_covered {
            (chosen, most_covered) = (Some((kind, radii)), read_cover);
        }
    }
    let Some((picture, mut radii)) = chosen else {
        return Err(no_sizes(0));
    };
    if radii.len() < MIN_DISKS {
        return Err(no_sizes(radii.len()));
    }
    radii.sort_by(f64::total_cmp);
    Ok(SizeEstimate {
        classes: classes(&radii),
        picture,
        best_radius,
        radii,
    })
}

/// The fraction of an area of `area_px` pixels that disks of radii `radii` (pixels) cover.
fn cover(radii: impl Iterator<Item = f64>, area_px: f64) -> f64 {
    radii.map(|r| std::f64::consts::PI * (r * r)).sum::<f64>() / area_px
}

/// The factor by which `image` is resized (÷, [`super::resized`]) to read disks of radius `r`:
/// below 1, bringing r up to `enlarge_below` where it is smaller ([`super::enlargement`]);
/// otherwise the integer that brings r down to about `shrink_to` (at least 1).
fn resize_factor(r: f64, enlarge_below: f64, shrink_to: f64, image: &GreyImage) -> f64 {
    if r < enlarge_below {
        super::enlargement(r, enlarge_below, image.width, image.height)
    } else {
        (r / shrink_to).floor().max(1.0)
    }
}

/// The radii, pixels, of the disks of the packing on `image` (those the picture's edge cuts left
/// out: a fit to part of a rim is a poor radius) found by one detection with the model
/// `picture` over [r / [`SPAN`], r · SPAN] about the bin radius `best_radius`.
fn wide_radii(
    image: &GreyImage,
    picture: PictureKind,
    best_radius: f64,
) -> Result<Vec<f64>, DetectError> {
    let factor = resize_factor(best_radius, WIDE_RADIUS_PX, WIDE_RADIUS_PX, image);
    let side = image.width.min(image.height) as f64;
    let (min, max) = (
        (best_radius / SPAN / factor).max(SCAN_FIRST_PX),
        (best_radius * SPAN).min(side / 2.0) / factor,
    );
    let step = (max / min).powf(1.0 / WIDE_CLASSES as f64);
    let classes: Vec<RadiusRange> = (0..WIDE_CLASSES)
        .map(|k| RadiusRange {
            min: min * step.powi(k as i32),
            max: min * step.powi(k as i32 + 1),
        })
        .collect();
    let mut found = disks::detect(
        &picture.view(&super::resized(image, factor)?),
        &classes,
        Region::LargestCluster,
        picture.foreground(),
        true,
    )?;
    disks::keep_region(&mut found, Region::LargestCluster);
    Ok(found
        .disks
        .iter()
        .filter(|d| !d.edge)
        .map(|d| d.circle.r * factor)
        .collect())
}

/// The size classes of the ascending `radii`: one, or two split by Otsu's rule on the
/// log-radii when they are well apart; none without radii.
pub fn classes(radii: &[f64]) -> Vec<RadiusRange> {
    if radii.is_empty() {
        return Vec::new();
    }
    // A group covering little of the packing's area is not a size class (circles found on
    // marks, fringes or gaps): it is set aside and the rest split again, so that such circles
    // do not hide two sizes behind them.
    let area = |g: &[f64]| g.iter().map(|r| r * r).sum::<f64>();
    let total = area(radii);
    let mut rest = radii;
    let groups: Vec<&[f64]> = loop {
        match otsu_split(rest) {
            Some(k) => {
                let (a, b) = rest.split_at(k);
                match (
                    area(a) >= MIN_CLASS_AREA_SHARE * total,
                    area(b) >= MIN_CLASS_AREA_SHARE * total,
                ) {
                    (true, true) => break vec![a, b],
                    (false, true) => rest = b,
                    (true, false) => rest = a,
                    (false, false) => break Vec::new(),
                }
            }
            None => break vec![rest],
        }
    };
    let mut out: Vec<RadiusRange> = groups
        .iter()
        .map(|g| {
            let (centre, half) = (
                area_median(g),
                (RANGE_SIGMAS * area_spread(g)).max(MIN_RANGE_HALF),
            );
            RadiusRange {
                min: (centre - half).exp(),
                max: (centre + half).exp(),
            }
        })
        .collect();
    if out.len() == 2 && out[0].max >= out[1].min {
        // Widened ranges that meet are cut at the middle of the gap between the groups.
        let middle = (groups[0][groups[0].len() - 1] * groups[1][0]).sqrt();
        out[0].max = middle;
        out[1].min = middle * (1.0 + 1e-6);
    }
    out
}

/// Where Otsu's rule splits the ascending `radii` in two (least within-group variance of the
/// log-radii, each group holding [`MIN_CLASS_SHARE`] of them), when the groups' medians lie
/// [`MIN_SEPARATION`] pooled robust standard deviations apart; `None` for one size.
fn otsu_split(radii: &[f64]) -> Option<usize> {
    let logs: Vec<f64> = radii.iter().map(|r| r.ln()).collect();
    let n = logs.len();
    let within = |xs: &[f64]| {
        let m = xs.iter().sum::<f64>() / xs.len() as f64;
        xs.iter().map(|x| (x - m).powi(2)).sum::<f64>()
    };
    let smallest = ((MIN_CLASS_SHARE * n as f64).ceil() as usize).max(1);
    (smallest..=n.saturating_sub(smallest))
        .filter(|&k| k > 0 && k < n)
        .map(|k| (k, within(&logs[..k]) + within(&logs[k..])))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(k, _)| k)
        .filter(|&k| separation(&radii[..k], &radii[k..]) >= MIN_SEPARATION)
}

/// How far apart the groups of ascending radii `a` and `b` lie: the gap between their
/// log-radii's area medians in pooled area spreads (so that a stray circle found on a mark does
/// not merge two sizes).
fn separation(a: &[f64], b: &[f64]) -> f64 {
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let pooled = ((na * area_spread(a).powi(2) + nb * area_spread(b).powi(2)) / (na + nb)).sqrt();
    (area_median(b) - area_median(a)) / pooled.max(MIN_SPREAD)
}

/// The median of the (value, weight) `pairs`: the least value with half the weight at or
/// below it.
fn weighted_median(mut pairs: Vec<(f64, f64)>) -> f64 {
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let half = 0.5 * pairs.iter().map(|p| p.1).sum::<f64>();
    let mut sum = 0.0;
    for (value, weight) in &pairs {
        sum += weight;
        if sum >= half {
            return *value;
        }
    }
    pairs.last().map_or(0.0, |p| p.0)
}

/// The median of the log-radii of `radii` weighted by each disk's area r²: the sizes by the
/// packing they cover, in which small circles found on rims and in fringes count for little (on
/// Bellybutton's dark-field photo halved, 26 of the 50 circles of the smaller size were such).
fn area_median(radii: &[f64]) -> f64 {
    weighted_median(radii.iter().map(|r| (r.ln(), r * r)).collect())
}

/// The robust standard deviation of the log-radii of `radii` about [`area_median`]: 1.4826 ×
/// their area-weighted median absolute deviation.
fn area_spread(radii: &[f64]) -> f64 {
    let centre = area_median(radii);
    1.4826
        * weighted_median(
            radii
                .iter()
                .map(|r| ((r.ln() - centre).abs(), r * r))
                .collect(),
        )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_narrow_size_is_one_class_and_two_sizes_are_two() {
        let mono: Vec<f64> = (0..200)
            .map(|k| 20.0 + 0.4 * ((k % 9) as f64 - 4.0) / 4.0)
            .collect();
        let mut sorted = mono.clone();
        sorted.sort_by(f64::total_cmp);
        let one = classes(&sorted);
        assert_eq!(one.len(), 1, "{one:?}");
        assert!(
            one[0].min < 19.6 && one[0].max > 20.4 && one[0].max < 22.5,
            "{one:?}"
        );
        let mut bi: Vec<f64> = mono
            .iter()
            .enumerate()
            .map(|(k, r)| if k % 3 == 0 { r * 1.4 } else { *r })
            .collect();
        bi.sort_by(f64::total_cmp);
        let two = classes(&bi);
        assert_eq!(two.len(), 2, "{two:?}");
        assert!(two[0].max < two[1].min, "{two:?}");
        assert!(two[0].min < 19.6 && two[0].max > 20.4, "{two:?}");
        assert!(two[1].min < 27.5 && two[1].max > 28.5, "{two:?}");
    }

    #[test]
    fn a_stray_circle_does_not_merge_two_sizes() {
        // The radii found on a PeGS2 photo shrunk fourfold: 15 small disks, 14 large ones and a
        // circle on a mark. Its log-radius alone gives the small group a standard deviation
        // that would put the two sizes only four apart.
        let radii = [
            32.3, 50.4, 50.9, 51.0, 51.0, 51.0, 51.1, 51.2, 51.5, 51.6, 51.6, 51.8, 51.8, 51.9,
            52.1, 52.7, 72.4, 73.0, 73.3, 73.5, 73.5, 73.7, 73.7, 73.8, 73.8, 73.8, 73.9, 74.0,
            74.1, 74.4,
        ];
        let two = classes(&radii);
        assert_eq!(two.len(), 2, "{two:?}");
        assert!(two[0].max < 60.0 && two[1].min > 60.0, "{two:?}");
    }

    #[test]
    fn circles_found_in_gaps_do_not_widen_a_class() {
        // 200 disks of radius 39–41 px and 15 circles of 31–37 px found in the gaps: 5% of
        // the area, enough to pull a 5th percentile down to them.
        let mut radii: Vec<f64> = (0..200).map(|k| 39.0 + 2.0 * (k as f64) / 199.0).collect();
        radii.extend((0..15).map(|k| 31.0 + 6.0 * (k as f64) / 14.0));
        radii.sort_by(f64::total_cmp);
        let one = classes(&radii);
        assert_eq!(one.len(), 1, "{one:?}");
        assert!(one[0].min > 35.0 && one[0].min < 39.0, "{one:?}");
        assert!(one[0].max > 41.0 && one[0].max < 46.0, "{one:?}");
    }

    #[test]
    fn circles_in_fringes_do_not_hide_two_sizes() {
        // The radii found on a PeGS2 photo: eleven circles in fringes and gaps (22–44 px), then
        // 15 small disks and 11 large ones. Split once, the circles go one way and both sizes
        // the other, as one class about the small disks' radius.
        let radii = [
            22.8, 25.4, 26.4, 28.7, 29.2, 29.4, 30.2, 34.6, 35.6, 38.7, 44.0, 50.4, 51.0, 51.3,
            51.5, 51.7, 51.8, 51.8, 51.8, 51.8, 51.9, 51.9, 52.0, 52.1, 52.2, 52.3, 72.8, 72.9,
            73.2, 73.5, 73.5, 73.5, 73.7, 73.7, 73.8, 73.8, 74.0,
        ];
        let two = classes(&radii);
        assert_eq!(two.len(), 2, "{two:?}");
        assert!(two[0].min > 44.0 && two[0].max > 52.3, "{two:?}");
        assert!(two[1].min < 72.8 && two[1].max > 74.0, "{two:?}");
    }

    #[test]
    fn circles_on_glowing_rims_weigh_little_and_do_not_merge_two_sizes() {
        // The radii found on Bellybutton's dark-field photo halved (`bench variants`): 26
        // small circles on glowing rims (6.5–10.5 px) below 24 disks of about 11 px, then 38
        // of about 15.5 px. By count the tail widens the smaller group until the two sizes are
        // not apart (one class of 1.7–72 px); by area they are.
        let radii = [
            6.52, 6.55, 6.71, 7.01, 7.21, 7.24, 7.29, 7.44, 7.52, 7.65, 7.7, 7.81, 7.84, 7.96,
            7.98, 8.28, 8.3, 8.65, 8.79, 8.97, 9.02, 9.33, 9.38, 9.44, 9.75, 10.07, 10.58, 10.89,
            10.9, 10.91, 10.93, 10.96, 10.98, 10.99, 11.0, 11.04, 11.06, 11.08, 11.08, 11.09, 11.1,
            11.15, 11.16, 11.16, 11.16, 11.18, 11.18, 11.2, 12.74, 13.17, 15.06, 15.12, 15.12,
            15.14, 15.21, 15.26, 15.27, 15.28, 15.28, 15.28, 15.29, 15.29, 15.31, 15.32, 15.33,
            15.33, 15.37, 15.4, 15.41, 15.42, 15.43, 15.45, 15.46, 15.47, 15.48, 15.48, 15.48,
            15.5, 15.5, 15.5, 15.51, 15.53, 15.58, 15.61, 15.62, 15.63, 15.65, 15.66,
        ];
        let two = classes(&radii);
        assert_eq!(two.len(), 2, "{two:?}");
        assert!(two[0].min <= 11.0 && 11.0 <= two[0].max, "{two:?}");
        assert!(two[1].min <= 15.5 && 15.5 <= two[1].max, "{two:?}");
    }

    #[test]
    fn a_shrunk_picture_averages_its_blocks() {
        let image = GreyImage {
            width: 5,
            height: 4,
            data: (0..20).map(|v| v as f32).collect(),
        };
        let small = image.shrunk(2);
        assert_eq!((small.width, small.height), (2, 2));
        assert_eq!(small.data, vec![3.0, 5.0, 13.0, 15.0]);
    }
}
