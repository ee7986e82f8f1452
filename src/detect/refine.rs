//! Sub-pixel refinement of a candidate circle: rim points located along rays, rays that face a
//! neighbour left out, then a robust circle fit.
//!
//! Along each ray from the candidate centre the intensity is sampled (bilinear, every ½ px)
//! across the expected rim; the rim is where it falls fastest outward (disks are brighter than
//! the gaps between them), located to a fraction of a pixel by a parabola through the three
//! steepest samples. Near a contact the gap closes and the rim vanishes, so rays within
//! α = √(2 px / r) (between 0.2 and 0.5 rad) of the direction of a touching neighbour are
//! dropped: there the gap between two disks is narrower than about 2 px. The points are fitted
//! by the algebraic (Kåsa) circle, then by geometric least squares with Tukey's biweight on the
//! distance residuals (scale 1.4826 × MAD), so a ray that caught a fringe or a neighbour's rim
//! carries no weight. Hand-written because no crate of ours does edge-point circle fitting; the
//! small solves use nalgebra.
//!
//! A lens that is not telecentric sees a disk of thickness t from height H obliquely: its near
//! and far faces appear as two circles offset by **u** = (t/H)(**c** − **p**₀) pixels, where **c**
//! is the disk's centre in the picture and **p**₀ the principal point (where the optical axis
//! meets it). Its outline is their convex hull, whose distance from the midpoint along the
//! direction **n** is r + |**u**·**n**|/2. With the picture's [`Parallax`] measured, each rim
//! point is moved in by |**u**·**n**|/2 before the fit, so the fitted circle is the disk's
//! mid-plane (where the stress is read) and a sharp rim keeps its sharp tolerance
//! ([`super::parallax`] measures it).

use super::hough::Circle;
use super::parallax::Parallax;
use crate::picture::GreyImage;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// A refined circle and how well the image supports it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Refined {
    /// The fitted circle.
    pub circle: Circle,
    /// Fraction of the rays not facing a neighbour (and inside the picture) that found a rim on
    /// the fitted circle.
    pub support: f64,
    /// Rays not facing a neighbour.
    pub free_rays: usize,
    /// Fraction of all the rays, free or not, that found a rim on the fitted circle: how much
    /// of the circumference shows its rim.
    pub coverage: f64,
    /// Robust spread of the rim points about the circle, pixels.
    pub residual_px: f64,
}

/// Tukey biweight tuning constant (95% efficiency for Gaussian residuals).
pub(super) const TUKEY_C: f64 = 4.685;
/// Rim points this far off the fitted circle (pixels) do not count as support …
const SUPPORT_TOLERANCE_PX: f64 = 1.0;
/// … or this fraction of the radius, when larger, …
const SUPPORT_TOLERANCE_FRACTION: f64 = 0.02;
/// … or this many times the picture's rim scatter ([`RimRule::scatter_px`]), …
const SUPPORT_SCATTER_FACTOR: f64 = 2.0;
/// … but never more than this fraction of the radius.
const SUPPORT_TOLERANCE_MAX_FRACTION: f64 = 0.06;

/// What a rim point must show to support a circle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RimRule {
    /// The steepness the fall across the rim must reach.
    pub min_fall: f64,
    /// The picture's typical scatter of rim points about their fitted circle, pixels (0 where
    /// not measured). A real disk's outline is not a perfect circle: a lens that is not
    /// telecentric shows its top and bottom faces a few pixels apart (a dark crescent on one
    /// side), and contacts flatten it; the scatter, measured on the picture's own disks, widens
    /// the tolerance for support where the camera makes it larger.
    pub scatter_px: f64,
    /// The picture's parallax between the disks' faces ([`Parallax::NONE`] where not measured).
    pub parallax: Parallax,
}

impl RimRule {
    /// How far off the fitted circle of radius `r` a rim point still supports it, pixels:
    /// max(1 px, 2% r, 2 × scatter), at most 6% r.
    fn tolerance_px(&self, r: f64) -> f64 {
        let widest = SUPPORT_TOLERANCE_MAX_FRACTION * r;
        SUPPORT_TOLERANCE_PX
            .max(SUPPORT_TOLERANCE_FRACTION * r)
            .max((SUPPORT_SCATTER_FACTOR * self.scatter_px).min(widest))
    }

    /// Whether the scatter widens the tolerance of a circle of radius `r`.
    pub fn widens(&self, r: f64) -> bool {
        self.tolerance_px(r)
            > RimRule {
                scatter_px: 0.0,
                ..*self
            }
            .tolerance_px(r)
    }
}

/// Bilinear intensity at (x, y) in pixel coordinates (pixel centres at half-integers), or
/// `None` outside the image.
pub(crate) fn sample(image: &GreyImage, x: f64, y: f64) -> Option<f64> {
    inside(image, x, y).then(|| {
        let (u, v) = (x - 0.5, y - 0.5);
        bilinear(image, u, v)
    })
}

/// Whether (x, y) has the four pixels [`sample`] reads.
fn inside(image: &GreyImage, x: f64, y: f64) -> bool {
    let (u, v) = (x - 0.5, y - 0.5);
    // u, v ≥ 0, so truncation is the floor (without a libm call on the hottest path).
    u >= 0.0 && v >= 0.0 && (u as usize) + 1 < image.width && (v as usize) + 1 < image.height
}

/// The bilinear intensity at (u, v) = (x − ½, y − ½), a point [`inside`] the picture. Pixel
/// indices are converted as `i32`, cheaper than `usize` (pictures are narrower than 2³¹ px).
#[inline(always)]
fn bilinear(image: &GreyImage, u: f64, v: f64) -> f64 {
    let (col, row) = (u as i32, v as i32);
    let (a, b) = (u - col as f64, v - row as f64);
    let w = image.width;
    let i = row as usize * w + col as usize;
    let (top, bottom) = (&image.data[i..i + 2], &image.data[i + w..i + w + 2]);
    (1.0 - a) * (1.0 - b) * top[0] as f64
        + a * (1.0 - b) * top[1] as f64
        + (1.0 - a) * b * bottom[0] as f64
        + a * b * bottom[1] as f64
}

/// Spacing of the samples along a ray, pixels.
const RAY_STEP_PX: f64 = 0.5;

/// Scratch space of [`rim_on_ray`]: the samples' coordinates and intensities.
#[derive(Default)]
struct RayScratch {
    u: Vec<f64>,
    v: Vec<f64>,
    values: Vec<f64>,
}

/// The rim along the ray in direction (cos θ, sin θ) = `dir` from `c`, searched within `half`
/// pixels of c.r: (distance from the centre, steepness of the fall in intensity per pixel), or
/// `None` off the image or without a fall.
///
/// The detection's hottest loop (`frame_100`, 2.8 Mpx, samples 8 × 10⁸ points with its sizes
/// estimated), so it is [`sample`] along the ray with the same arithmetic, arranged for speed:
/// each coordinate of the samples is monotone in their index (every operation rounds
/// monotonically), so the ray is inside the picture when its two ends are, and the coordinates
/// are computed in loops of their own, which the compiler vectorizes.
fn rim_on_ray(
    image: &GreyImage,
    c: Circle,
    dir: (f64, f64),
    half: f64,
    scratch: &mut RayScratch,
) -> Option<(f64, f64)> {
    let (dx, dy) = dir;
    let n = (2.0 * half / RAY_STEP_PX) as usize + 1;
    let start = (c.r - half).max(1.0);
    let end = start + (n - 1) as f64 * RAY_STEP_PX;
    if n < 5
        || !inside(image, c.x + start * dx, c.y + start * dy)
        || !inside(image, c.x + end * dx, c.y + end * dy)
    {
        return None;
    }
    let RayScratch { u, v, values } = scratch;
    for buffer in [&mut *u, &mut *v, &mut *values] {
        buffer.resize(n, 0.0);
    }
    for (k, (u, v)) in u.iter_mut().zip(v.iter_mut()).enumerate() {
        let s = start + k as f64 * RAY_STEP_PX;
        (*u, *v) = (c.x + s * dx - 0.5, c.y + s * dy - 0.5);
    }
    for ((value, &u), &v) in values.iter_mut().zip(u.iter()).zip(v.iter()) {
        *value = bilinear(image, u, v);
    }
    // Fall over ±1 px (two steps each side) at every sample; the steepest, the last of equals.
    let across = |window: &[f64]| (window[0] - window[4]) / (4.0 * RAY_STEP_PX);
    let fall = |k: usize| across(&values[k - 2..=k + 2]);
    let (mut best, mut peak) = (2, fall(2));
    for (k, window) in values.windows(5).enumerate().skip(1) {
        let f = across(window);
        if f.total_cmp(&peak).is_ge() {
            (best, peak) = (k + 2, f);
        }
    }
    rim_at(fall, best, peak, n, start)
}

/// The rim of a ray of `n` samples from `start` pixels, whose steepest fall `fall(best)` =
/// `peak`: (its distance from the centre, placed between samples by the parabola through the
/// falls about it, and `peak`), or `None` without a fall or at the window's edge.
fn rim_at(
    fall: impl Fn(usize) -> f64,
    best: usize,
    peak: f64,
    n: usize,
    start: f64,
) -> Option<(f64, f64)> {
    if peak <= 0.0 || best < 3 || best + 3 >= n {
        return None;
    }
    let (fm, fp) = (fall(best - 1), fall(best + 1));
    let curvature = fm - 2.0 * peak + fp;
    let offset = if curvature < 0.0 {
        (0.5 * (fm - fp) / curvature).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    Some((start + (best as f64 + offset) * RAY_STEP_PX, peak))
}

/// The algebraic circle through `points` (least squares of x² + y² + D x + E y + F = 0).
fn kasa_fit(points: &[(f64, f64)]) -> Option<Circle> {
    let mut a = Matrix3::<f64>::zeros();
    let mut b = Vector3::<f64>::zeros();
    for &(x, y) in points {
        let row = Vector3::new(x, y, 1.0);
        a += row * row.transpose();
        b -= row * (x * x + y * y);
    }
    let sol = a.lu().solve(&b)?;
    let (cx, cy) = (-sol[0] / 2.0, -sol[1] / 2.0);
    let r2 = cx * cx + cy * cy - sol[2];
    (r2 > 0.0).then(|| Circle {
        x: cx,
        y: cy,
        r: r2.sqrt(),
    })
}

/// The upper median of `values` (reordered; not empty).
fn median(values: &mut [f64]) -> f64 {
    let mid = values.len() / 2;
    *values.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// Geometric circle fit with Tukey-biweight weights, from `start`; also returns the robust
/// residual scale.
fn robust_fit(points: &[(f64, f64)], start: Circle) -> Option<(Circle, f64)> {
    let mut c = start;
    let mut scale = 0.0;
    let mut residuals = Vec::with_capacity(points.len());
    let mut abs = Vec::with_capacity(points.len());
    for _ in 0..15 {
        residuals.clear();
        residuals.extend(
            points
                .iter()
                .map(|&(x, y)| ((x - c.x).powi(2) + (y - c.y).powi(2)).sqrt() - c.r),
        );
        abs.clear();
        abs.extend(residuals.iter().map(|e| e.abs()));
        scale = (1.4826 * median(&mut abs)).max(0.05);
        let mut jtj = Matrix3::<f64>::zeros();
        let mut jte = Vector3::<f64>::zeros();
        for (&(x, y), &e) in points.iter().zip(&residuals) {
            let u = e / (TUKEY_C * scale);
            if u.abs() >= 1.0 {
                continue;
            }
            let w = (1.0 - u * u).powi(2);
            let d = (e + c.r).max(1e-9);
            let j = Vector3::new(-(x - c.x) / d, -(y - c.y) / d, -1.0);
            jtj += w * j * j.transpose();
            jte += w * j * e;
        }
        let delta = jtj.lu().solve(&(-jte))?;
        c = Circle {
            x: c.x + delta[0],
            y: c.y + delta[1],
            r: c.r + delta[2],
        };
        if delta.norm() < 1e-4 {
            break;
        }
    }
    (c.r > 0.0 && c.x.is_finite() && c.y.is_finite()).then_some((c, scale))
}

/// Rays are spaced about this many pixels apart along the rim …
const RAY_SPACING_PX: f64 = 1.5;
/// … between these many rays (small disks still get a robust fit; large ones no waste).
const RAYS: (usize, usize) = (24, 240);
/// Half-width of the rays masked around a neighbour's direction, radians: √(2/r), clamped to
/// this range (the arc a touching neighbour's rim crosses).
const MASK_HALF_ANGLE: (f64, f64) = (0.2, 0.5);
/// A neighbour faces the disk when its rim comes within this fraction of the smaller radius.
const FACING_FRACTION: f64 = 0.25;
/// Refinement passes: a wide search window first, then narrow ones around the fit.
const PASSES: usize = 3;
/// Half-width of the first pass's search window, fraction of r (a start a third of a radius
/// off) …
const FIRST_WINDOW: f64 = 0.35;
/// … and of the later passes' (the fit then knows the rim to a pixel or two), at least
/// [`MIN_WINDOW_PX`].
const LATER_WINDOW: f64 = 0.12;
/// Smallest half-width of the search window, pixels.
const MIN_WINDOW_PX: f64 = 3.0;
/// A fit that moves its centre or radius further than this fraction of the start's radius has
/// left the disk it started on.
const MAX_DRIFT_FRACTION: f64 = 0.35;

/// The rays cast around a circle: how many, and the directions (cos θ, sin θ) of those not
/// facing a neighbour (rays within `alpha` of a facing neighbour's direction are masked).
struct Rays {
    count: usize,
    unmasked: Vec<(f64, f64)>,
}

impl Rays {
    fn around(start: Circle, neighbours: &[Circle]) -> Rays {
        let alpha = (2.0 / start.r)
            .sqrt()
            .clamp(MASK_HALF_ANGLE.0, MASK_HALF_ANGLE.1);
        let facing: Vec<f64> = neighbours
            .iter()
            .filter(|n| {
                let d = ((n.x - start.x).powi(2) + (n.y - start.y).powi(2)).sqrt();
                d < start.r + n.r + FACING_FRACTION * start.r.min(n.r)
            })
            .map(|n| (n.y - start.y).atan2(n.x - start.x))
            .collect();
        let count = ((2.0 * std::f64::consts::PI * start.r / RAY_SPACING_PX).round() as usize)
            .clamp(RAYS.0, RAYS.1);
        let unmasked = (0..count)
            .map(|k| 2.0 * std::f64::consts::PI * k as f64 / count as f64)
            .filter(|&theta| {
                !facing.iter().any(|&phi| {
                    let d = (theta - phi).rem_euclid(2.0 * std::f64::consts::PI);
                    d.min(2.0 * std::f64::consts::PI - d) < alpha
                })
            })
            .map(|theta| (theta.cos(), theta.sin()))
            .collect();
        Rays { count, unmasked }
    }

    /// The rim points of the free rays from `c`, searched within `half` pixels of its outline
    /// (the circle bulged by the parallax): moved in by the bulge onto the mid-plane circle, as
    /// found on the outline, and the number of free rays (not facing a neighbour, inside the
    /// picture).
    fn rim_points(&self, image: &GreyImage, c: Circle, half: f64, rule: RimRule) -> RimPoints {
        let mut points = Vec::with_capacity(self.count);
        let mut outline_points = Vec::with_capacity(self.count);
        let mut free = 0;
        let mut scratch = RayScratch::default();
        for &(cos, sin) in &self.unmasked {
            let bulge = rule.parallax.bulge(c.x, c.y, (cos, sin));
            // A ray whose search window leaves the picture cannot see the rim (a disk cut by
            // the picture's edge).
            let reach = c.r + bulge + half + 2.0;
            let (ex, ey) = (c.x + reach * cos, c.y + reach * sin);
            let inside = ex >= 1.0
                && ey >= 1.0
                && ex <= image.width as f64 - 1.0
                && ey <= image.height as f64 - 1.0;
            if !inside {
                continue;
            }
            free += 1;
            let outline = Circle {
                r: c.r + bulge,
                ..c
            };
            if let Some((s, fall)) = rim_on_ray(image, outline, (cos, sin), half, &mut scratch) {
                if fall >= rule.min_fall {
                    outline_points.push((c.x + s * cos, c.y + s * sin));
                    let s = s - bulge;
                    points.push((c.x + s * cos, c.y + s * sin));
                }
            }
        }
        RimPoints {
            mid_plane: points,
            outline: outline_points,
            free,
        }
    }
}

/// The rim points along a circle's free rays.
struct RimPoints {
    /// Moved in by the parallax's bulge onto the mid-plane circle, pixels.
    mid_plane: Vec<(f64, f64)>,
    /// As found on the outline, pixels.
    outline: Vec<(f64, f64)>,
    /// Rays not facing a neighbour and inside the picture.
    free: usize,
}

/// A refinement before its support is counted. The fit depends on the rule's fall and parallax
/// only; the support also on its tolerance, so one fit serves reads that differ in the
/// tolerance alone.
#[derive(Clone, Debug)]
pub struct Fit {
    circle: Circle,
    residual_px: f64,
    free_rays: usize,
    rays: usize,
    /// Distance of each rim point of the last pass from the circle, pixels.
    misfits: Vec<f64>,
    /// The disk's own face offset fitted to its outline, where the picture has a parallax and
    /// that fit is plausible.
    own: Option<OwnFit>,
}

/// A disk's own face-offset fit ([`own_offset`]).
#[derive(Clone, Debug)]
struct OwnFit {
    circle: Circle,
    residual_px: f64,
    free_rays: usize,
    /// Distance of each outline point outside the hull, pixels.
    misfits: Vec<f64>,
}

impl Fit {
    /// The refined circle and its support under `rule`'s tolerance: the own face offset's fit
    /// where it is supported on more rays.
    pub fn refined(&self, rule: RimRule) -> Refined {
        let counted = |circle: Circle, residual_px, free: usize, misfits: &[f64]| {
            let tolerance = rule.tolerance_px(circle.r);
            let on_rim = misfits.iter().filter(|&&m| m.abs() <= tolerance).count();
            Refined {
                circle,
                support: on_rim as f64 / free.max(1) as f64,
                free_rays: free,
                coverage: on_rim as f64 / self.rays as f64,
                residual_px,
            }
        };
        let base = counted(self.circle, self.residual_px, self.free_rays, &self.misfits);
        match &self.own {
            Some(own) => {
                let hull = counted(own.circle, own.residual_px, own.free_rays, &own.misfits);
                if hull.support > base.support {
                    hull
                } else {
                    base
                }
            }
            None => base,
        }
    }
}

/// Refines `start` against `image`; `neighbours` are the nearby circles (the candidate itself
/// excluded) and `rule` what a rim point must show to count.
pub fn refine(
    image: &GreyImage,
    start: Circle,
    neighbours: &[Circle],
    rule: RimRule,
) -> Option<Refined> {
    fit(image, start, neighbours, rule).map(|f| f.refined(rule))
}

/// The fit of [`refine`], before its support is counted.
pub fn fit(image: &GreyImage, start: Circle, neighbours: &[Circle], rule: RimRule) -> Option<Fit> {
    let rays = Rays::around(start, neighbours);
    let mut c = start;
    let mut result = None;
    for pass in 0..PASSES {
        let window = if pass == 0 {
            FIRST_WINDOW
        } else {
            LATER_WINDOW
        };
        let half = (window * c.r).max(MIN_WINDOW_PX);
        let RimPoints {
            mid_plane: points,
            free,
            ..
        } = rays.rim_points(image, c, half, rule);
        if points.len() < 6 {
            return None;
        }
        let (fit, scale) = robust_fit(&points, kasa_fit(&points).unwrap_or(c))?;
        if (fit.r - start.r).abs() > MAX_DRIFT_FRACTION * start.r
            || (fit.x - start.x).hypot(fit.y - start.y) > MAX_DRIFT_FRACTION * start.r
        {
            return None;
        }
        let misfits = points
            .iter()
            .map(|&(x, y)| ((x - fit.x).powi(2) + (y - fit.y).powi(2)).sqrt() - fit.r)
            .collect();
        c = fit;
        result = Some(Fit {
            circle: fit,
            residual_px: scale,
            free_rays: free,
            rays: rays.count,
            misfits,
            own: None,
        });
    }
    if rule.parallax != Parallax::NONE {
        if let Some(fit) = result.as_mut() {
            fit.own = own_offset(image, &rays, fit.circle, rule);
        }
    }
    result
}

/// A disk's own face offset may be as large as this many times the picture's at its place, plus
/// [`OWN_OFFSET_SLACK_PX`] …
const OWN_OFFSET_FACTOR: f64 = 3.0;
/// … pixels.
const OWN_OFFSET_SLACK_PX: f64 = 2.0;

/// The disk refined to `c` with its own face offset fitted to its outline (the hull model, from
/// the picture's offset at its place), where that fit is plausible; [`Fit::refined`] keeps it
/// where it supports the disk on more rays. The picture's parallax is a model of the lens, and
/// a disk at a container's wall or leaning shows more.
fn own_offset(image: &GreyImage, rays: &Rays, c: Circle, rule: RimRule) -> Option<OwnFit> {
    let half = (LATER_WINDOW * c.r).max(MIN_WINDOW_PX);
    let RimPoints { outline, free, .. } = rays.rim_points(image, c, half, rule);
    let predicted = rule.parallax.offset(c.x, c.y);
    if outline.len() < OFFSET_MIN_POINTS {
        return None;
    }
    let (fit, u, scale) = hull_fit(&outline, c, predicted)?;
    let plausible = u[0].hypot(u[1])
        <= OWN_OFFSET_FACTOR * predicted[0].hypot(predicted[1]) + OWN_OFFSET_SLACK_PX
        && (fit.r - c.r).abs() < 0.35 * c.r
        && (fit.x - c.x).hypot(fit.y - c.y) < 0.35 * c.r;
    plausible.then(|| OwnFit {
        circle: fit,
        residual_px: scale,
        free_rays: free,
        misfits: outline
            .iter()
            .map(|&(x, y)| hull_misfit(fit, u, x, y))
            .collect(),
    })
}

/// The distance of (x, y) outside the hull of two circles `c` offset by ±`u`/2: its distance
/// from c's centre less r + |**u**·**n**|/2, pixels.
fn hull_misfit(c: Circle, u: [f64; 2], x: f64, y: f64) -> f64 {
    let (dx, dy) = (x - c.x, y - c.y);
    let d = dx.hypot(dy).max(1e-9);
    d - c.r - 0.5 * (u[0] * dx / d + u[1] * dy / d).abs()
}

/// Half-width of the search window about a refined circle for its faces' offset, fraction of r
/// (the outline lies up to |**u**|/2 outside it).
const OFFSET_WINDOW: f64 = 0.2;
/// Fewest rim points for a face offset: five parameters, robustly.
const OFFSET_MIN_POINTS: usize = 24;

/// The offset **u** between the faces of the refined disk `c` that best explains its outline:
/// the convex hull of two circles offset by ±**u**/2, r + |**u**·**n**|/2 from the midpoint,
/// fitted to its rim points (rays facing `neighbours` left out) by Gauss–Newton with Tukey's
/// biweight; `None` where too few rays find the rim. **u** and −**u** give the same outline.
pub fn face_offset(
    image: &GreyImage,
    c: Circle,
    neighbours: &[Circle],
    min_fall: f64,
) -> Option<[f64; 2]> {
    let rule = RimRule {
        min_fall,
        scatter_px: 0.0,
        parallax: Parallax::NONE,
    };
    let half = (OFFSET_WINDOW * c.r).max(MIN_WINDOW_PX);
    let points = Rays::around(c, neighbours)
        .rim_points(image, c, half, rule)
        .outline;
    if points.len() < OFFSET_MIN_POINTS {
        return None;
    }
    // The bulge |u·n| has no slope at u = 0: the fit starts 2 px off in four directions.
    let s = std::f64::consts::FRAC_1_SQRT_2 * 2.0;
    [[2.0, 0.0], [0.0, 2.0], [s, s], [s, -s]]
        .into_iter()
        .filter_map(|u| hull_fit(&points, c, u))
        .min_by(|a, b| a.2.total_cmp(&b.2))
        .map(|fit| fit.1)
}

/// The hull model's fit from (`start`, `u`): the mid-plane circle, the offset and the robust
/// residual scale.
fn hull_fit(points: &[(f64, f64)], start: Circle, u: [f64; 2]) -> Option<(Circle, [f64; 2], f64)> {
    // Parameters: centre x, y, radius, offset ux, uy.
    let mut p = SVector::<f64, 5>::new(start.x, start.y, start.r, u[0], u[1]);
    let mut scale = 0.0;
    for _ in 0..20 {
        let terms: Vec<(f64, [f64; 2], f64)> = points
            .iter()
            .map(|&(x, y)| {
                let (dx, dy) = (x - p[0], y - p[1]);
                let d = dx.hypot(dy).max(1e-9);
                let n = [dx / d, dy / d];
                let along = p[3] * n[0] + p[4] * n[1];
                (d - p[2] - 0.5 * along.abs(), n, along.signum())
            })
            .collect();
        let mut abs: Vec<f64> = terms.iter().map(|t| t.0.abs()).collect();
        scale = (1.4826 * median(&mut abs)).max(0.05);
        let mut jtj = SMatrix::<f64, 5, 5>::zeros();
        let mut jte = SVector::<f64, 5>::zeros();
        for &(e, n, sign) in &terms {
            let w = e / (TUKEY_C * scale);
            if w.abs() >= 1.0 {
                continue;
            }
            let w = (1.0 - w * w).powi(2);
            let j =
                SVector::<f64, 5>::new(-n[0], -n[1], -1.0, -0.5 * sign * n[0], -0.5 * sign * n[1]);
            jtj += w * j * j.transpose();
            jte += w * j * e;
        }
        let delta = jtj.lu().solve(&(-jte))?;
        p += delta;
        if delta.norm() < 1e-4 {
            break;
        }
    }
    let circle = Circle {
        x: p[0],
        y: p[1],
        r: p[2],
    };
    (p.iter().all(|v| v.is_finite()) && p[2] > 0.0).then_some((circle, [p[3], p[4]], scale))
}

/// The steepest fall found on each of `rays` rays of `c` (for the image's rim contrast).
pub fn rim_falls(image: &GreyImage, c: Circle, rays: usize) -> Vec<f64> {
    let mut scratch = RayScratch::default();
    (0..rays)
        .filter_map(|k| {
            let theta = 2.0 * std::f64::consts::PI * k as f64 / rays as f64;
            let dir = (theta.cos(), theta.sin());
            rim_on_ray(image, c, dir, (0.35 * c.r).max(3.0), &mut scratch).map(|(_, fall)| fall)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::disks::{rim_shown, MIN_SUPPORT};
    use super::super::test_pictures::covered;
    use super::*;

    /// The rule of a picture whose rim scatter is not measured.
    fn rule(min_fall: f64) -> RimRule {
        RimRule {
            min_fall,
            scatter_px: 0.0,
            parallax: Parallax::NONE,
        }
    }

    /// A bright disk of radius `r` at (x, y) on a dark background, each pixel the covered
    /// fraction measured on a 16 × 16 sub-grid.
    fn disk_image(w: usize, h: usize, x: f64, y: f64, r: f64) -> GreyImage {
        covered(w, h, 16, |px, py| {
            (px - x).powi(2) + (py - y).powi(2) <= r * r
        })
    }

    #[test]
    fn a_sharp_disk_is_located_to_a_few_hundredths_of_a_pixel() {
        let truth = Circle {
            x: 31.37,
            y: 28.81,
            r: 12.23,
        };
        let image = disk_image(64, 60, truth.x, truth.y, truth.r);
        let start = Circle {
            x: 32.0,
            y: 28.0,
            r: 13.0,
        };
        let fit = refine(&image, start, &[], rule(0.05)).expect("refines");
        assert!((fit.circle.x - truth.x).abs() < 0.03, "{fit:?}");
        assert!((fit.circle.y - truth.y).abs() < 0.03, "{fit:?}");
        assert!((fit.circle.r - truth.r).abs() < 0.05, "{fit:?}");
        assert!(fit.support > 0.95);
    }

    #[test]
    fn a_large_disk_with_an_uneven_rim_is_supported_along_all_of_it() {
        // A disk of radius 64 whose rim wanders ±1.1 px about the circle (a cut edge, a worn
        // disk): within 2% of the radius more than 90% of the rays find it on the circle; a
        // fixed 1 px tolerance gives 0.80 (measured).
        let (w, h, x0, y0, r0) = (160, 160, 80.0, 80.0, 64.0);
        let image = covered(w, h, 1, |px, py| {
            let (dx, dy) = (px - x0, py - y0);
            dx.hypot(dy) <= r0 + 1.1 * (7.0 * dy.atan2(dx)).sin()
        });
        let fit = refine(
            &image,
            Circle {
                x: x0,
                y: y0,
                r: r0,
            },
            &[],
            rule(0.05),
        )
        .expect("refines");
        assert!((fit.circle.r - r0).abs() < 0.5, "{fit:?}");
        assert!(fit.support > 0.9, "{fit:?}");
    }

    #[test]
    fn a_circle_between_neighbours_and_the_pictures_edge_needs_its_rim_on_a_fifth_of_it() {
        // A circle centred 2 px from the right edge, faced by three touching neighbours on its
        // left: only the rays straight up and down are free. Rim fragments there (other disks'
        // edges, noise in a margin) support it on two thirds of them, but they cover a seventh
        // of the circle.
        let (w, h, x0, y0, r0) = (80, 100, 78.0, 50.0, 20.0);
        let image = covered(w, h, 1, |px, py| {
            let (dx, dy) = (px - x0, py - y0);
            dx.abs() < 0.45 * dy.abs() && dx.hypot(dy) <= r0
        });
        let c = Circle {
            x: x0,
            y: y0,
            r: r0,
        };
        let neighbours: Vec<Circle> = [130.0f64, 180.0, 230.0]
            .iter()
            .map(|deg| Circle {
                x: x0 + 2.0 * r0 * deg.to_radians().cos(),
                y: y0 + 2.0 * r0 * deg.to_radians().sin(),
                r: r0,
            })
            .collect();
        let fragment = refine(&image, c, &neighbours, rule(0.05)).expect("refines");
        assert!(fragment.support >= MIN_SUPPORT, "{fragment:?}");
        assert!(fragment.coverage < 0.2, "{fragment:?}");
        assert!(!rim_shown(&fragment));
        // A whole disk cut in half by the same edge shows its rim on the visible half.
        let cut = refine(&disk_image(w, h, x0, y0, r0), c, &[], rule(0.05)).expect("refines");
        assert!(cut.coverage > 0.4, "{cut:?}");
        assert!(rim_shown(&cut));
    }

    /// [`rim_on_ray`] as its doc states it, sample by sample: `None` where any sample is off
    /// the picture, else the parabola's peak about the steepest fall (the last of equals).
    fn rim_on_ray_by_definition(
        image: &GreyImage,
        c: Circle,
        (dx, dy): (f64, f64),
        half: f64,
    ) -> Option<(f64, f64)> {
        let n = (2.0 * half / RAY_STEP_PX) as usize + 1;
        let start = (c.r - half).max(1.0);
        let values = (0..n)
            .map(|k| {
                let s = start + k as f64 * RAY_STEP_PX;
                sample(image, c.x + s * dx, c.y + s * dy)
            })
            .collect::<Option<Vec<f64>>>()?;
        let fall = |k: usize| (values[k - 2] - values[k + 2]) / (4.0 * RAY_STEP_PX);
        let (best, peak) = (2..n.saturating_sub(2))
            .map(|k| (k, fall(k)))
            .max_by(|a, b| a.1.total_cmp(&b.1))?;
        rim_at(fall, best, peak, n, start)
    }

    /// The fast ray search gives the definition's result to the bit, on rays inside the
    /// picture, across its edges and off it, on a noisy disk with plateaus of equal falls.
    #[test]
    fn the_rim_on_a_ray_is_its_definition_to_the_bit() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut image = disk_image(90, 70, 41.3, 33.8, 21.6);
        for (k, v) in image.data.iter_mut().enumerate() {
            // Quantized noise, so that equal falls occur; a flat band at the right.
            *v = if k % 90 > 80 {
                0.25
            } else {
                ((*v + 0.1 * rng.gen::<f32>()) * 16.0).round() / 16.0
            };
        }
        let (mut found, mut off, mut cut) = (0, 0, 0);
        let mut scratch = RayScratch::default();
        for _ in 0..20_000 {
            let c = Circle {
                x: rng.gen_range(-10.0..100.0),
                y: rng.gen_range(-10.0..80.0),
                r: rng.gen_range(2.0..40.0),
            };
            let theta: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
            let dir = (theta.cos(), theta.sin());
            let half = rng.gen_range(0.5..15.0);
            let fast = rim_on_ray(&image, c, dir, half, &mut scratch);
            let defined = rim_on_ray_by_definition(&image, c, dir, half);
            assert_eq!(
                fast.map(|(s, f)| (s.to_bits(), f.to_bits())),
                defined.map(|(s, f)| (s.to_bits(), f.to_bits())),
                "{c:?} {dir:?} {half}"
            );
            let start = (c.r - half).max(1.0);
            let ends_inside = [
                start,
                start + ((2.0 * half / RAY_STEP_PX) as usize) as f64 * RAY_STEP_PX,
            ]
            .map(|s| sample(&image, c.x + s * dir.0, c.y + s * dir.1).is_some());
            match (fast.is_some(), ends_inside) {
                (true, _) => found += 1,
                (false, [false, false]) => off += 1,
                (false, [a, b]) if a != b => cut += 1,
                _ => {}
            }
        }
        // The draws cover every case: rims found, rays off the picture and rays across its edge.
        assert!(
            found > 1_000 && off > 1_000 && cut > 1_000,
            "{found} {off} {cut}"
        );
    }

    #[test]
    fn a_flat_image_has_no_rim() {
        let image = GreyImage {
            width: 40,
            height: 40,
            data: vec![0.5; 1600],
        };
        let start = Circle {
            x: 20.0,
            y: 20.0,
            r: 8.0,
        };
        assert!(refine(&image, start, &[], rule(0.01)).is_none());
    }

    /// A thick disk seen through a lens that is not telecentric: its top and bottom faces 8 px
    /// apart, so its outline is two circles' union. Its rim points scatter about one circle by
    /// more than a sharp rim's tolerance; with the scatter measured, they support it.
    #[test]
    fn a_disk_seen_in_parallax_is_supported_once_the_rim_scatter_is_measured() {
        let (w, h, r) = (160, 160, 50.0);
        let (top, bottom) = (
            disk_image(w, h, 76.0, 80.0, r),
            disk_image(w, h, 84.0, 80.0, r),
        );
        let image = GreyImage {
            data: top
                .data
                .iter()
                .zip(&bottom.data)
                .map(|(a, b)| a.max(*b))
                .collect(),
            ..top
        };
        let start = Circle {
            x: 80.0,
            y: 80.0,
            r,
        };
        let sharp = refine(&image, start, &[], rule(0.05)).expect("refines");
        let measured = RimRule {
            scatter_px: sharp.residual_px,
            ..rule(0.05)
        };
        assert!(measured.widens(r), "{sharp:?}");
        let wide = refine(&image, start, &[], measured).expect("refines");
        assert!(sharp.support < 0.7, "{sharp:?}");
        assert!(wide.support > 0.9, "{wide:?}");
        assert!(
            (wide.circle.x - 80.0).abs() < 0.5 && (wide.circle.r - 51.0).abs() < 1.5,
            "{wide:?}"
        );
    }
}
