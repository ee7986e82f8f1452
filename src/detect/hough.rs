//! Candidate disks from OpenCV's Hough circle transform — the only module that touches OpenCV;
//! it takes a [`GreyImage`] and gives back photonet [`Circle`]s.
//!
//! Touching disks are the normal case in a packing, and OpenCV's defaults (Canny edges of the
//! raw picture, an accumulator threshold of 100, one accumulator cell per pixel, no radius
//! range) find few of them: between touching disks the rim shows only as a thin dark wedge,
//! pixel noise inside bright disks makes Canny edges of its own, and the votes of a rim that is
//! cut by contacts scatter over several cells. What works on packings (tried on rendered
//! packings at 20 to 63 px per diameter, see `photonet validate`):
//!
//! * **Binarize against the local mean** ([`Foreground::LocalMean`], bright-field pictures). A pixel is foreground when it is brighter than the
//!   box-filtered mean over a window of two largest diameters. In a packing that mean lies
//!   between the disk and gap levels and follows uneven lighting, and a thin gap, darker than
//!   its surroundings, stays background. Noise inside a disk never crosses the threshold, so
//!   Canny sees only the disks' outlines.
//! * **Smooth the mask** with a Gaussian of σ = 1 px, so Canny's Sobel gradients point along
//!   the radius (a raw binary step gives quantized directions and scattered votes).
//! * **`HOUGH_GRADIENT` with dp = 2.** Each edge pixel votes along its gradient only inside
//!   [r_min, r_max]; a rim cut by contacts still concentrates its votes when the accumulator has
//!   half the image's resolution. (`HOUGH_GRADIENT_ALT` needs whole contours and found no disk
//!   in a packing.) The centre is then refined to sub-pixel accuracy by [`super::refine`], so
//!   the coarse accumulator costs nothing in accuracy.
//! * **Low thresholds.** Canny's high threshold is 100 on the smoothed 0/255 mask (every
//!   outline passes); the accumulator threshold is 0.15 × 2π r_min; the minimum centre
//!   distance is r_min/2. Every disk must become a candidate. The extra candidates (circles in
//!   the gaps, a disk found twice) are rejected by the rim check of the refinement and by the
//!   duplicate rule in [`super::disks`].
//! * **Flat regions flagged.** Where the picture is flat (a dark margin outside the container,
//!   a blank background), the local mean follows the pixel noise and the mask is speckle, in
//!   which the transform finds circles by the thousand. A candidate whose centre's window
//!   spreads less than [`FLAT_NOISE_SIGMAS`] times the pixel noise is flagged
//!   ([`Candidate::flat`]) and not refined: its whole circle lies in noise. A disk's window
//!   always holds its rim, so no disk that stands out of the noise is flagged.
//!
//! A light field's picture, inverted, has its gaps darkest, but an unloaded disk there can sit
//! below the local mean of fringed neighbours (their dark fringes are bright once inverted) and
//! vanish from that mask; [`Foreground::AboveLocalBackground`] takes instead everything brighter
//! than midway between the local background (the darkest level around) and the local mean.
//!
//! On a polarized picture alone ([`Foreground::AboveBackground`]) the mask is instead
//! everything brighter than the dark background: the disks must glow (light leaking through
//! the polarizers, or fringes); disks that show nothing cannot be found.

use crate::picture::GreyImage;
use opencv::core::{self, Mat, Vector};
use opencv::imgproc;
use opencv::prelude::*;

/// A circle in pixel coordinates (pixel (c, r) has its centre at (c + ½, r + ½)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circle {
    /// Centre, pixels.
    pub x: f64,
    /// Centre, pixels (down).
    pub y: f64,
    /// Radius, pixels.
    pub r: f64,
}

/// Canny high threshold on the smoothed 0/255 mask.
const CANNY_HIGH: f64 = 100.0;
/// Accumulator threshold as a fraction of the rim length 2π r_min.
const VOTE_FRACTION: f64 = 0.15;
/// Inverse accumulator resolution.
const DP: f64 = 2.0;
/// Minimum centre distance, in r_min.
const MIN_DISTANCE: f64 = 0.5;
/// Window of the local mean, in largest diameters.
const MEAN_WINDOW_DIAMETERS: f64 = 2.0;
/// Radius the picture is shrunk to for the transform when disks are larger, pixels.
const COARSE_RADIUS_PX: f64 = 12.0;
/// Smoothing of the mask, pixels.
const MASK_SIGMA_PX: f64 = 1.0;
/// A polarized picture's background is this percentile (the darkest gaps) …
const BACKGROUND_PERCENTILE: f64 = 0.02;
/// … and its noise is measured on the pixels below this percentile (gaps only, no disk).
const NOISE_PERCENTILE: f64 = 0.1;
/// The median absolute deviation times this is the standard deviation of Gaussian noise.
const MAD_TO_SIGMA: f64 = 1.4826;
/// Foreground lies this many standard deviations of the smoothed noise above the background …
const NOISE_SIGMAS: f64 = 6.0;
/// … and at least one 8-bit grey level above it.
const MIN_STEP: f64 = 1.0 / 255.0;
/// Distance-map peaks count from this fraction of r_min deep (a disk's centre, not a neck) …
const PEAK_DEPTH_FRACTION: f64 = 0.7;
/// … up to this fraction of r_max (deeper is a merged blob, not one disk).
const PEAK_MAX_FRACTION: f64 = 1.15;
/// A distance-map peak within this fraction of r_min of a transform candidate adds nothing …
const PEAK_NEAR_CANDIDATE: f64 = 0.2;
/// … nor one within this fraction of r_min of a deeper peak (one plateau).
const PEAK_NEAR_PEAK: f64 = 0.5;
/// The accumulator threshold never falls below this many votes (tiny radii).
const MIN_VOTES: f64 = 4.0;
/// A candidate is centred where the picture is flat when the grey levels' standard deviation
/// over the local mean's window there is under this many times the pixel noise.
const FLAT_NOISE_SIGMAS: f64 = 2.0;
/// White noise of σ less its Gaussian smoothing of s = 1 px has a standard deviation of this
/// times σ: √(1 − 2 w₀ + 1/(4π s²)), w₀ = 1/(2π s²) the kernel's centre weight.
const NOISE_RESIDUAL_RATIO: f64 = 0.87;

/// How the disks stand out of the picture the candidates are searched on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Foreground {
    /// A bright-field picture: disks bright, gaps dark; foreground is brighter than the local
    /// mean.
    LocalMean,
    /// A light field's picture, inverted: gaps dark, every disk brighter than them but its
    /// inside on either side of the local mean where it shows fringes; foreground is brighter
    /// than midway between the local background (the minimum over the local mean's window,
    /// then averaged over it) and the local mean.
    AboveLocalBackground,
    /// A polarized (dark-field) picture: disks glow faintly (light leaking through the
    /// polarizers) or show fringes on a dark background; foreground is, after a 1 px
    /// Gaussian, brighter than the background (the 2nd percentile) by 6 standard deviations
    /// of the smoothed noise, measured on the darkest tenth of the picture. Unloaded disks
    /// that do not glow cannot be found this way: take a bright-field picture.
    AboveBackground,
}

/// `image` averaged over a `window` × `window` box.
fn box_mean(image: &Mat, window: i32) -> opencv::Result<Mat> {
    let mut mean = Mat::default();
    imgproc::box_filter(
        image,
        &mut mean,
        core::CV_32F,
        core::Size::new(window, window),
        core::Point::new(-1, -1),
        true,
        core::BORDER_REFLECT,
    )?;
    Ok(mean)
}

/// The side of the local mean's window for disks up to `r_max`, pixels (odd).
fn mean_window(r_max: f64) -> i32 {
    ((MEAN_WINDOW_DIAMETERS * 2.0 * r_max) as i32).max(3) | 1
}

/// The picture the candidates are searched on, with what the mask and the flatness test both
/// read of it, computed once.
struct Raw<'a> {
    levels: &'a Mat,
    /// The local mean over the window of [`mean_window`].
    mean: Mat,
    window: i32,
    /// The levels smoothed by [`gaussian`].
    smooth: Mat,
}

impl<'a> Raw<'a> {
    /// `levels` for disks up to `r_max` pixels.
    fn new(levels: &'a Mat, r_max: f64) -> opencv::Result<Raw<'a>> {
        let window = mean_window(r_max);
        Ok(Raw {
            levels,
            mean: box_mean(levels, window)?,
            window,
            smooth: gaussian(levels)?,
        })
    }
}

/// The foreground mask (0 or 255) and its smoothed version, which the transform sees.
fn prepare(picture: &Raw, foreground: Foreground) -> opencv::Result<(Mat, Mat)> {
    let mut mask = Mat::default();
    let (raw, window) = (picture.levels, picture.window);
    match foreground {
        Foreground::LocalMean => {
            core::compare(raw, &picture.mean, &mut mask, core::CMP_GT)?;
        }
        Foreground::AboveLocalBackground => {
            let kernel = imgproc::get_structuring_element(
                imgproc::MORPH_RECT,
                core::Size::new(window, window),
                core::Point::new(-1, -1),
            )?;
            let mut minimum = Mat::default();
            imgproc::erode(
                raw,
                &mut minimum,
                &kernel,
                core::Point::new(-1, -1),
                1,
                core::BORDER_REFLECT,
                imgproc::morphology_default_border_value()?,
            )?;
            let mut level = Mat::default();
            let background = box_mean(&minimum, window)?;
            core::add_weighted(&background, 0.5, &picture.mean, 0.5, 0.0, &mut level, -1)?;
            core::compare(raw, &level, &mut mask, core::CMP_GT)?;
        }
        Foreground::AboveBackground => {
            let smooth = &picture.smooth;
            let (s, r) = (smooth.data_typed::<f32>()?, raw.data_typed::<f32>()?);
            let [background, dark] =
                super::percentiles(s, [BACKGROUND_PERCENTILE, NOISE_PERCENTILE]);
            let noise = residual_spread(s, r, |v| v <= dark);
            // A Gaussian of σ px averages over about 4π σ² pixels.
            let smoothed_noise = noise / (4.0 * std::f64::consts::PI).sqrt() / MASK_SIGMA_PX;
            let level = background as f64 + (NOISE_SIGMAS * smoothed_noise).max(MIN_STEP);
            core::compare(smooth, &core::Scalar::all(level), &mut mask, core::CMP_GT)?;
        }
    }
    let smooth = gaussian(&mask)?;
    Ok((mask, smooth))
}

/// The standard deviation of the picture's pixel noise: the robust spread of each pixel's
/// difference from its Gaussian smoothing ([`MASK_SIGMA_PX`]) over [`NOISE_RESIDUAL_RATIO`]
/// (edges and texture are a minority of the pixels and do not move the median).
fn pixel_noise(picture: &Raw) -> opencv::Result<f64> {
    let (s, r) = (
        picture.smooth.data_typed::<f32>()?,
        picture.levels.data_typed::<f32>()?,
    );
    Ok(residual_spread(s, r, |_| true) / NOISE_RESIDUAL_RATIO)
}

/// The robust spread (MAD × [`MAD_TO_SIGMA`]) of `raw − smooth` over the pixels whose smoothed
/// level `keep` holds.
fn residual_spread(smooth: &[f32], raw: &[f32], keep: impl Fn(f32) -> bool) -> f64 {
    let residual: Vec<f32> = smooth
        .iter()
        .zip(raw)
        .filter(|(a, _)| keep(**a))
        .map(|(a, b)| (b - a).abs())
        .collect();
    let [median] = super::percentiles(&residual, [0.5]);
    MAD_TO_SIGMA * median as f64
}

/// Whether the picture is flat at each of `circles`' centres: the variance of its levels over
/// the local mean's window there, E[v²] − E[v]², under ([`FLAT_NOISE_SIGMAS`] × the pixel
/// noise)².
fn flat_at(picture: &Raw, circles: &[Circle]) -> opencv::Result<Vec<bool>> {
    let (raw, mean) = (picture.levels, &picture.mean);
    let noise = pixel_noise(picture)?;
    let mut square = Mat::default();
    core::multiply(raw, raw, &mut square, 1.0, -1)?;
    let mean_square = box_mean(&square, picture.window)?;
    let (cols, rows) = (raw.cols(), raw.rows());
    circles
        .iter()
        .map(|c| {
            let (x, y) = (
                (c.x as i32).clamp(0, cols - 1),
                (c.y as i32).clamp(0, rows - 1),
            );
            let m = *mean.at_2d::<f32>(y, x)? as f64;
            let variance = *mean_square.at_2d::<f32>(y, x)? as f64 - m * m;
            Ok(variance < (FLAT_NOISE_SIGMAS * noise).powi(2))
        })
        .collect()
}

/// `image` smoothed by a Gaussian of σ = [`MASK_SIGMA_PX`].
fn gaussian(image: &Mat) -> opencv::Result<Mat> {
    let mut smooth = Mat::default();
    imgproc::gaussian_blur(
        image,
        &mut smooth,
        core::Size::new(0, 0),
        MASK_SIGMA_PX,
        MASK_SIGMA_PX,
        core::BORDER_REFLECT,
    )?;
    Ok(smooth)
}

/// Centres where the mask's distance to the background peaks within
/// [[`PEAK_DEPTH_FRACTION`] r_min, [`PEAK_MAX_FRACTION`] r_max]:
/// a second source of candidates for small disks, whose accumulator peaks can sit a quarter
/// radius off. A disk's distance map peaks at its centre even where it touches neighbours
/// (the neck at a contact is narrow).
fn distance_peaks(mask: &Mat, r_min: f64, r_max: f64) -> opencv::Result<Vec<Circle>> {
    let mut distance = Mat::default();
    imgproc::distance_transform(
        mask,
        &mut distance,
        imgproc::DIST_L2,
        imgproc::DIST_MASK_PRECISE,
        core::CV_32F,
    )?;
    let side = (2.0 * (0.5 * r_min).round() + 1.0) as i32;
    let kernel = imgproc::get_structuring_element(
        imgproc::MORPH_ELLIPSE,
        core::Size::new(side, side),
        core::Point::new(-1, -1),
    )?;
    let mut dilated = Mat::default();
    imgproc::dilate(
        &distance,
        &mut dilated,
        &kernel,
        core::Point::new(-1, -1),
        1,
        core::BORDER_CONSTANT,
        imgproc::morphology_default_border_value()?,
    )?;
    let mut peaks = Mat::default();
    core::compare(&distance, &dilated, &mut peaks, core::CMP_GE)?;
    let mut deep = Mat::default();
    core::compare(
        &distance,
        &core::Scalar::all(PEAK_DEPTH_FRACTION * r_min),
        &mut deep,
        core::CMP_GE,
    )?;
    let mut both = Mat::default();
    core::bitwise_and_def(&peaks, &deep, &mut both)?;
    let mut points = Vector::<core::Point>::new();
    core::find_non_zero(&both, &mut points)?;
    let mut out = Vec::new();
    for p in points.iter() {
        let d = *distance.at_2d::<f32>(p.y, p.x)? as f64;
        if d <= PEAK_MAX_FRACTION * r_max {
            out.push(Circle {
                x: p.x as f64 + 0.5,
                y: p.y as f64 + 0.5,
                r: d.clamp(r_min, r_max),
            });
        }
    }
    Ok(out)
}

/// A candidate disk.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    /// Its circle.
    pub circle: Circle,
    /// Whether the picture is flat about its centre (the grey levels' spread over the local
    /// mean's window, two diameters a side, is under [`FLAT_NOISE_SIGMAS`] times the pixel
    /// noise): the whole circle lies in pixel noise and has no rim. On a flat background the
    /// local mean follows the noise and the mask is speckle, which the transform reads as
    /// circles by the thousand.
    pub flat: bool,
}

/// Candidate circles with radii in [r_min, r_max] pixels: the transform's, then the peaks of
/// the mask's distance map.
///
/// Large disks are searched for on a picture shrunk by an integer factor (pixel averaging) that
/// brings r_min down to about [`COARSE_RADIUS_PX`]: the transform's cost grows with the radius,
/// and the refinement works on the full picture anyway.
pub fn find_circles(
    image: &GreyImage,
    r_min: f64,
    r_max: f64,
    foreground: Foreground,
) -> Result<Vec<Candidate>, super::DetectError> {
    let scale = (r_min / COARSE_RADIUS_PX).floor().max(1.0);
    let run = || -> opencv::Result<Vec<Candidate>> {
        let full =
            Mat::new_rows_cols_with_data(image.height as i32, image.width as i32, &image.data)?;
        let raw = if scale > 1.0 {
            let mut small = Mat::default();
            imgproc::resize(
                &full,
                &mut small,
                core::Size::new(0, 0),
                1.0 / scale,
                1.0 / scale,
                imgproc::INTER_AREA,
            )?;
            small
        } else {
            full.try_clone()?
        };
        let (r_min, r_max) = (r_min / scale, r_max / scale);
        let picture = Raw::new(&raw, r_max)?;
        let (mask, seen) = prepare(&picture, foreground)?;
        let mut found = Vector::<core::Vec3f>::new();
        imgproc::hough_circles(
            &seen,
            &mut found,
            imgproc::HOUGH_GRADIENT,
            DP,
            MIN_DISTANCE * r_min,
            CANNY_HIGH,
            (VOTE_FRACTION * 2.0 * std::f64::consts::PI * r_min).max(MIN_VOTES),
            r_min.floor() as i32,
            r_max.ceil() as i32,
        )?;
        let mut circles: Vec<Circle> = found
            .iter()
            .map(|c| Circle {
                x: c[0] as f64 + 0.5,
                y: c[1] as f64 + 0.5,
                r: c[2] as f64,
            })
            .collect();
        // A peak on a transform candidate's centre, or near a deeper peak (one plateau), adds
        // nothing.
        let mut peaks = distance_peaks(&mask, r_min, r_max)?;
        peaks.sort_by(|a, b| b.r.total_cmp(&a.r));
        let hough_count = circles.len();
        for p in peaks {
            let distance = |c: &Circle| (c.x - p.x).hypot(c.y - p.y);
            if !circles[..hough_count]
                .iter()
                .any(|c| distance(c) < PEAK_NEAR_CANDIDATE * r_min)
                && !circles[hough_count..]
                    .iter()
                    .any(|c| distance(c) < PEAK_NEAR_PEAK * r_min)
            {
                circles.push(p);
            }
        }
        let flat = flat_at(&picture, &circles)?;
        Ok(circles
            .into_iter()
            .zip(flat)
            .map(|(c, flat)| Candidate {
                circle: Circle {
                    x: c.x * scale,
                    y: c.y * scale,
                    r: c.r * scale,
                },
                flat,
            })
            .collect())
    };
    Ok(run()?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    /// A `side` × `side` picture of grey levels `level(x, y)` plus Gaussian noise of `sigma`.
    fn noisy(side: usize, sigma: f64, level: impl Fn(f64, f64) -> f64) -> GreyImage {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let noise = Normal::new(0.0, sigma).unwrap();
        let data = (0..side * side)
            .map(|i| {
                let (x, y) = ((i % side) as f64 + 0.5, (i / side) as f64 + 0.5);
                (level(x, y) + noise.sample(&mut rng)) as f32
            })
            .collect();
        GreyImage {
            width: side,
            height: side,
            data,
        }
    }

    /// The circles the transform reads in the speckle of a flat, noisy region are flagged
    /// flat, and every disk of a noisy packing is a candidate that is not.
    #[test]
    fn circles_in_flat_noise_are_flagged_and_disks_are_not() {
        let sigma = 0.02;
        let flat = noisy(300, sigma, |_, _| 0.3);
        let mat = Mat::new_rows_cols_with_data(300, 300, &flat.data)
            .and_then(|m| m.try_clone())
            .unwrap();
        let measured = pixel_noise(&Raw::new(&mat, 13.0).unwrap()).unwrap();
        assert!((measured / sigma - 1.0).abs() < 0.1, "noise {measured}");
        let found = find_circles(&flat, 10.0, 13.0, Foreground::LocalMean).unwrap();
        let kept = found.iter().filter(|c| !c.flat).count();
        assert!(found.len() > 100, "{} circles in noise", found.len());
        assert!(
            kept <= 2,
            "{kept} of {} circles in noise not flat",
            found.len()
        );

        let centres: Vec<(f64, f64)> = (0..9)
            .map(|k| (60.0 + 90.0 * (k % 3) as f64, 60.0 + 90.0 * (k / 3) as f64))
            .collect();
        let packing = noisy(300, sigma, |x, y| {
            let inside = centres
                .iter()
                .any(|&(cx, cy)| (x - cx).hypot(y - cy) < 12.0);
            if inside {
                0.7
            } else {
                0.3
            }
        });
        let found = find_circles(&packing, 10.0, 13.0, Foreground::LocalMean).unwrap();
        for &(cx, cy) in &centres {
            assert!(
                found
                    .iter()
                    .any(|c| !c.flat && (c.circle.x - cx).hypot(c.circle.y - cy) < 2.0),
                "no candidate at ({cx}, {cy}) among {found:?}"
            );
        }
    }
}
