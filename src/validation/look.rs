//! A real photograph beside the renderer's picture of what the pipeline read on it
//! (`photonet look`): the disks found, their fitted contact forces and the optics measured on
//! the photo, drawn by the renderer onto the photo's own pixels. Where the two differ, the
//! renderer lacks something real (or the pipeline read the photo wrong), so both pictures get
//! the same figures: the levels, the texture of the quietest disks, the rim band and each
//! disk's G².

use crate::detect::parallax::Parallax;
use crate::frame::{Domain, Frame};
use crate::picture::{self, Channel, GreyImage};
use crate::stress::calibration::spearman;
use crate::stress::g2::rim_band_px;
use crate::stress::inversion::Optics;
use photonet_sim::render::camera::{self, Camera};
use photonet_sim::render::optics::Polariscope;
use photonet_sim::render::white_light::WhiteLight;
use serde::Serialize;

/// The share of the disks, those with the smallest fitted forces, whose texture is measured.
const QUIET_SHARE: f64 = 0.25;

/// The rim profile's rings, 1 px each, from this many pixels outside the rim …
const PROFILE_OUTSIDE_PX: usize = 6;
/// … to this many inside (at most 0.3 of the smallest radius).
const PROFILE_INSIDE_PX: usize = 16;

/// The outline's fit leaves out the rings this many pixels below the rim.
const PROFILE_BLURRED_PX: usize = 2;

/// A rim whose level differs from the interior's by less than this (fraction of full scale)
/// shows no outline.
const OUTLINE_MIN_STEP: f64 = 0.01;

/// Why a look cannot be drawn.
#[derive(Debug, thiserror::Error)]
pub enum LookError {
    /// The frame's pixels do not fit the photo.
    #[error("the frame's disks do not lie on the photo of {width} × {height} pixels")]
    Mismatch {
        /// The photo's width.
        width: u32,
        /// The photo's height.
        height: u32,
    },
    /// No disk lies whole in the photo, so nothing can be compared.
    #[error("no disk lies whole inside the photo")]
    NoDisk,
    /// The renderer refused the camera built from the frame.
    #[error("the camera built from the frame is invalid: {0}")]
    Camera(String),
}

/// The figures of one picture, measured alike on the photo and on the rendering.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Figures {
    /// Median level between the disks (more than 1.15 r from every centre).
    pub background: f64,
    /// Median level inside the quietest disks (within 0.8 r).
    pub quiet_level: f64,
    /// Median over the quietest disks of their mean G² within r − margin, (full scale)² per
    /// pixel²: the texture a photo adds to a disk that carries little.
    pub quiet_g2: f64,
    /// The band inside the rims whose G² the rim makes ([`rim_band_px`]), pixels.
    pub rim_band_px: f64,
    /// The quietest disks' level by distance to the rim: ring k covers depths
    /// [k − [`PROFILE_OUTSIDE_PX`], k + 1 − [`PROFILE_OUTSIDE_PX`]) px below it (negative:
    /// outside), each the median over the disks of each one's median level there.
    pub rim_profile: Vec<f64>,
    /// The disks' G² by depth in the same rings, over every disk whole in the picture with
    /// the rings outside it (the contacts' fringes cover few of a ring's pixels): where the
    /// rim band of G² comes from.
    pub g2_profile: Vec<f64>,
    /// The outline the profile shows, the renderer's fitted to it ([`outline`]): O, the
    /// fraction of the quiet level left at the rim (< 1 a dark outline, > 1 a bright rim) …
    pub outline_level: f64,
    /// … and its width w, pixels.
    pub outline_px: f64,
}

/// The photo and its rendering compared.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    /// Disks whole in the photo.
    pub disks: usize,
    /// Of those, the quietest ones measured for texture.
    pub quiet_disks: usize,
    /// The photo's figures.
    pub photo: Figures,
    /// The rendering's figures.
    pub rendering: Figures,
    /// Spearman rank correlation of the disks' mean G² within r − margin, photo against
    /// rendering.
    pub g2_spearman: f64,
    /// Root-mean-square difference of the levels within r − margin of the centres.
    pub rms_inside: f64,
    /// a of [`Camera::texture`] that gives the rendering the photo's G² in the quietest disks.
    pub texture: f64,
    /// Its correlation length ℓ ([`correlation_length`]; the renderer's 2 px where the photo
    /// shows no excess to measure it on), pixels.
    pub texture_px: f64,
    /// The figures of the rendering with that texture.
    pub textured: Figures,
    /// Spearman rank correlation of the disks' G², the textured rendering against the plain
    /// one: what the texture alone leaves of a G² ranking of the same forces.
    pub textured_g2_spearman: f64,
}

/// A rendering of a photo's frame on the photo's pixels.
pub struct Look {
    /// The rendering as a camera delivers it (8 bits; RGB for a colour photo read as its
    /// luminance, otherwise grey).
    pub picture: image::DynamicImage,
    /// The rendering with the photo's texture ([`Comparison::texture`]).
    pub textured: image::DynamicImage,
    /// The camera it was drawn with (without the texture).
    pub camera: Camera,
    /// The figures of both.
    pub comparison: Comparison,
}

/// Draws `frame` (pixel units, y down, as `photonet detect` writes it; its contact forces
/// fitted with `optics`, forces in f_σ × px) onto the pixels of `photo`, whose stress picture
/// is `stress_channel`, whose G² was read within r − `margin_px` and whose disks showed
/// `parallax` (if any), and compares the two.
///
/// The camera is the renderer's with the measured optics and parallax, one pixel per length
/// unit, no lighting gradient and its default noise. A colour photo read as its luminance is drawn in
/// white light ([`photonet_sim::render::white_light`]) with S_c, the lamp's level in channel c,
/// the photo's median between the disks over I_bg, and T_c, the disks' tint, the quietest
/// disks' median over S_c times the unloaded level (I_leak + I₀ in a light field, I_leak in a
/// dark one); any other photo is compared in its stress channel alone.
pub fn look(
    photo: &image::DynamicImage,
    frame: &Frame,
    stress_channel: Channel,
    optics: Optics,
    margin_px: f64,
    parallax: Option<Parallax>,
) -> Result<Look, LookError> {
    let (width, height) = (photo.width(), photo.height());
    let p = &frame.particles;
    let disks: Vec<[f64; 3]> = (0..p.len()).map(|k| [p.x[k], p.y[k], p.r[k]]).collect();
    let inside = |&[x, y, _]: &[f64; 3]| {
        (0.0..width as f64).contains(&x) && (0.0..height as f64).contains(&y)
    };
    if !disks.iter().all(inside) {
        return Err(LookError::Mismatch { width, height });
    }
    let photo_stress = picture::channel(photo, stress_channel);
    let whole: Vec<usize> = (0..disks.len())
        .filter(|&k| {
            let [x, y, r] = disks[k];
            photo_stress.holds_disk(x, y, r)
        })
        .collect();
    if whole.is_empty() {
        return Err(LookError::NoDisk);
    }
    let mut by_force = whole.clone();
    by_force.sort_by(|&a, &b| p.force[a].total_cmp(&p.force[b]));
    let quiet = &by_force[..((QUIET_SHARE * whole.len() as f64).ceil() as usize).max(1)];

    let photo_figures = figures(&photo_stress, &disks, quiet, margin_px);
    let white_light =
        (stress_channel == Channel::Gray && picture::has_colour(photo)).then(|| WhiteLight {
            outline_level: photo_figures.outline_level.clamp(0.0, 1.0),
            outline_px: photo_figures.outline_px,
            ..white_light_of(photo, &disks, quiet, &optics)
        });
    let camera = Camera {
        px_per_d: 1.0,
        optics: Optics {
            supersample: 2,
            ..optics
        },
        lighting_gradient: 0.0,
        margin: 0.0,
        white_light,
        parallax: parallax.map_or(0.0, |p| p.per_px),
        parallax_centre_px: parallax.map(|p| p.centre),
        ..Camera::DEFAULT
    };
    camera.check().map_err(|e| LookError::Camera(e.0))?;
    let mut drawn = frame.clone();
    drawn.meta.domain = Domain {
        x0: 0.0,
        y0: 0.0,
        x1: width as f64,
        y1: height as f64,
    };
    // The renderer's frames have y up: flipped about the photo's height, the disks land on
    // their own pixels.
    let drawn = camera::in_pixels(&drawn, 0.0, height as f64, 1.0);
    let draw = |camera: &Camera| {
        let rendered = camera::render(&drawn, camera, 1);
        let picture = match &rendered.white {
            Some([red, green, blue]) => super::colour_photograph(
                [red, green, blue],
                (rendered.width, rendered.height),
                None,
            ),
            None => image::DynamicImage::ImageLuma8(
                super::quantize(rendered.polar, rendered.width, rendered.height, 8).to_luma8(),
            ),
        };
        let stress = picture::channel(&picture, stress_channel);
        (picture, stress)
    };
    let (picture, rendered_stress) = draw(&camera);
    let rendering = figures(&rendered_stress, &disks, quiet, margin_px);
    // The texture that gives the rendering the photo's G² in its quietest disks: its
    // correlation length from how the photo's excess over the rendering falls between
    // differences over 1 and 2 px, a first guess of its amplitude from the field's G² per a² I²,
    // then one correction for the blur and the quantization.
    let target = photo_figures.quiet_g2 - rendering.quiet_g2;
    let mut textured_camera = camera;
    let excess = |h: usize| {
        step_g2(&photo_stress, &disks, quiet, margin_px, h)
            - step_g2(&rendered_stress, &disks, quiet, margin_px, h)
    };
    if let Some(length) = correlation_length(excess(1), excess(2)) {
        textured_camera.texture_px = length;
    }
    if target > 0.0 {
        let per_amplitude =
            texture_g2(textured_camera.texture_px) * photo_figures.quiet_level.powi(2);
        textured_camera.texture = (target / per_amplitude.max(1e-12)).sqrt();
        let (_, trial) = draw(&textured_camera);
        let reached = quiet_g2(&trial, &disks, quiet, margin_px) - rendering.quiet_g2;
        if reached > 0.0 {
            textured_camera.texture *= (target / reached).sqrt();
        }
    }
    let (textured, textured_stress) = draw(&textured_camera);
    let comparison = Comparison {
        disks: whole.len(),
        quiet_disks: quiet.len(),
        photo: photo_figures,
        g2_spearman: g2_rank(&photo_stress, &rendered_stress, &disks, &whole, margin_px),
        rms_inside: rms_inside(&photo_stress, &rendered_stress, &disks, &whole, margin_px),
        rendering,
        texture: textured_camera.texture,
        texture_px: textured_camera.texture_px,
        textured: figures(&textured_stress, &disks, quiet, margin_px),
        textured_g2_spearman: g2_rank(
            &textured_stress,
            &rendered_stress,
            &disks,
            &whole,
            margin_px,
        ),
    };
    Ok(Look {
        picture,
        textured,
        camera,
        comparison,
    })
}

/// The median over the disks `quiet` of their mean squared central difference over `h` pixels,
/// ½ [((I(x + h) − I(x − h))/2h)² + ((I(y + h) − I(y − h))/2h)²], within r − `margin_px` − h.
fn step_g2(
    image: &GreyImage,
    disks: &[[f64; 3]],
    quiet: &[usize],
    margin_px: f64,
    h: usize,
) -> f64 {
    let at = |col: usize, row: usize| f64::from(image.data[row * image.width + col]);
    median(
        quiet
            .iter()
            .map(|&k| {
                let [x, y, r] = disks[k];
                let (mut sum, mut count) = (0.0, 0usize);
                for (col, row) in image.pixels_within(x, y, r - margin_px - h as f64) {
                    if col < h || row < h || col + h >= image.width || row + h >= image.height {
                        continue;
                    }
                    let dx = (at(col + h, row) - at(col - h, row)) / (2 * h) as f64;
                    let dy = (at(col, row + h) - at(col, row - h)) / (2 * h) as f64;
                    sum += 0.5 * (dx * dx + dy * dy);
                    count += 1;
                }
                sum / count.max(1) as f64
            })
            .collect(),
    )
}

/// The correlation length ℓ of a texture whose mean squared central differences over 1 and
/// 2 px are `d1` and `d2`: with ⟨ξ(x) ξ(x + r)⟩ = exp(−r²/(4ℓ²)) the difference over h averages
/// (1 − e^(−h²/ℓ²))/(2h²), so d2/d1 = (1 − e^(−4/ℓ²))/(4 (1 − e^(−1/ℓ²))), which rises from ¼
/// (ℓ → 0) to 1 (ℓ → ∞) and is solved by bisection on [0.5, 50] px. `None` unless both are
/// positive.
fn correlation_length(d1: f64, d2: f64) -> Option<f64> {
    if !(d1 > 0.0 && d2 > 0.0) {
        return None;
    }
    let ratio = |l: f64| {
        let l2 = l * l;
        (1.0 - (-4.0 / l2).exp()) / (4.0 * (1.0 - (-1.0 / l2).exp()))
    };
    let want = d2 / d1;
    let (mut lo, mut hi) = (0.5, 50.0);
    if want <= ratio(lo) {
        return Some(lo);
    }
    if want >= ratio(hi) {
        return Some(hi);
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if ratio(mid) < want {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// The stencil's mean G² of a texture ξ of correlation length ℓ (`correlation_px`) per a² I²:
/// with ⟨ξ(x) ξ(x + r)⟩ = exp(−r²/(4ℓ²)), each axis term ((ξ(x+1) − ξ(x−1))/2)² averages
/// (1 − e^(−1/ℓ²))/2 and each diagonal one (1 − e^(−2/ℓ²))/4, and G² is the mean of the four.
fn texture_g2(correlation_px: f64) -> f64 {
    let l2 = correlation_px * correlation_px;
    0.25 * (1.0 - (-1.0 / l2).exp()) + 0.125 * (1.0 - (-2.0 / l2).exp())
}
/// The white-light colours of a colour photo (see [`look`]).
fn white_light_of(
    photo: &image::DynamicImage,
    disks: &[[f64; 3]],
    quiet: &[usize],
    optics: &Optics,
) -> WhiteLight {
    let quiet_disks: Vec<[f64; 3]> = quiet.iter().map(|&k| disks[k]).collect();
    let unloaded = match optics.polariscope {
        Polariscope::BrightField => optics.light_leak + optics.intensity,
        Polariscope::DarkField => optics.light_leak,
    };
    let channels = [Channel::Red, Channel::Green, Channel::Blue];
    let levels = channels.map(|c| {
        let plane = picture::channel(photo, c);
        [between(&plane, disks), level_inside(&plane, &quiet_disks)]
    });
    let illuminant = levels.map(|[bg, _]| (bg / optics.background.max(1e-3)).clamp(0.0, 1.0));
    let tint = std::array::from_fn(|c| {
        (levels[c][1] / (illuminant[c] * unloaded).max(1e-3)).clamp(0.0, 1.0)
    });
    WhiteLight {
        illuminant,
        tint,
        ..WhiteLight::DEFAULT
    }
}

/// The median of `values` (0 for none).
fn median(mut values: Vec<f64>) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    values.sort_unstable_by(f64::total_cmp);
    crate::detect::median(&values)
}

/// The median level more than 1.15 r from every centre.
fn between(image: &GreyImage, disks: &[[f64; 3]]) -> f64 {
    let mut near = vec![false; image.width * image.height];
    for &[x, y, r] in disks {
        for (col, row) in image.pixels_within(x, y, 1.15 * r) {
            near[row * image.width + col] = true;
        }
    }
    median(
        image
            .data
            .iter()
            .zip(&near)
            .filter(|(_, &n)| !n)
            .map(|(&v, _)| f64::from(v))
            .collect(),
    )
}

/// The median level within 0.8 r of the centres of `disks`.
fn level_inside(image: &GreyImage, disks: &[[f64; 3]]) -> f64 {
    median(
        disks
            .iter()
            .flat_map(|&[x, y, r]| {
                image
                    .pixels_within(x, y, 0.8 * r)
                    .map(|(col, row)| f64::from(image.data[row * image.width + col]))
            })
            .collect(),
    )
}

/// The profile of `value` (at a pixel's column and row) by depth below the rims of `disks`, in
/// the rings of [`Figures::rim_profile`]: per ring the median over the disks of each one's
/// median there.
fn profile_by_depth(
    image: &GreyImage,
    disks: &[[f64; 3]],
    value: impl Fn(usize, usize) -> f64,
) -> Vec<f64> {
    let r_min = disks.iter().map(|d| d[2]).fold(f64::INFINITY, f64::min);
    let inside = PROFILE_INSIDE_PX.min((0.3 * r_min) as usize);
    let rings = PROFILE_OUTSIDE_PX + inside;
    let mut per_ring: Vec<Vec<f64>> = vec![Vec::new(); rings];
    for &[x, y, r] in disks {
        let mut levels: Vec<Vec<f64>> = vec![Vec::new(); rings];
        for (col, row) in image.pixels_within(x, y, r + PROFILE_OUTSIDE_PX as f64) {
            let depth = r - (col as f64 + 0.5 - x).hypot(row as f64 + 0.5 - y);
            let ring = (depth + PROFILE_OUTSIDE_PX as f64).floor();
            if (0.0..rings as f64).contains(&ring) {
                levels[ring as usize].push(value(col, row));
            }
        }
        for (ring, values) in levels.into_iter().enumerate() {
            if !values.is_empty() {
                per_ring[ring].push(median(values));
            }
        }
    }
    per_ring.into_iter().map(median).collect()
}

/// The outline (O, w) of a rim profile about a disk's `interior` level I (see [`Figures`]): the
/// renderer's outline fitted to the rings inside the rim but the first [`PROFILE_BLURRED_PX`]
/// (which a blur of a pixel or so mixes with the background), p_k = I − A (1 − s(δ_k/w)) at
/// depths δ_k = k + ½ px with A = I (1 − O): for each w on a grid of quarter pixels up to twice the profile's depth, A by
/// least squares, and the w that fits best. (1, 0) where |A| < [`OUTLINE_MIN_STEP`].
fn outline(profile: &[f64], interior: f64) -> (f64, f64) {
    let rings: Vec<(f64, f64)> = profile
        .iter()
        .enumerate()
        .skip(PROFILE_OUTSIDE_PX + PROFILE_BLURRED_PX)
        .map(|(k, &p)| ((k - PROFILE_OUTSIDE_PX) as f64 + 0.5, interior - p))
        .collect();
    let smoothstep = |t: f64| {
        let t = t.clamp(0.0, 1.0);
        t * t * (3.0 - 2.0 * t)
    };
    let widths = (4..=8 * (rings.len() + 1)).map(|q| 0.25 * q as f64);
    let best = widths
        .map(|w| {
            let basis: Vec<f64> = rings.iter().map(|(d, _)| 1.0 - smoothstep(d / w)).collect();
            let norm: f64 = basis.iter().map(|b| b * b).sum();
            let dot: f64 = basis.iter().zip(&rings).map(|(b, (_, y))| b * y).sum();
            let a = if norm > 0.0 { dot / norm } else { 0.0 };
            let misfit: f64 = basis
                .iter()
                .zip(&rings)
                .map(|(b, (_, y))| (y - a * b).powi(2))
                .sum();
            (misfit, a, w)
        })
        .min_by(|x, y| x.0.total_cmp(&y.0));
    match best {
        Some((_, a, w)) if a.abs() >= OUTLINE_MIN_STEP => (1.0 - a / interior.max(1e-6), w),
        _ => (1.0, 0.0),
    }
}

/// A disk's mean G² within r − `margin_px`.
fn disk_g2(image: &GreyImage, [x, y, r]: [f64; 3], margin_px: f64) -> f64 {
    image.mean_g2_within(x, y, r - margin_px).unwrap_or(0.0)
}

/// The median over the disks `quiet` of their mean G² within r − `margin_px`.
fn quiet_g2(image: &GreyImage, disks: &[[f64; 3]], quiet: &[usize], margin_px: f64) -> f64 {
    median(
        quiet
            .iter()
            .map(|&k| disk_g2(image, disks[k], margin_px))
            .collect(),
    )
}

/// The figures of `image`, the texture over the disks `quiet`.
fn figures(image: &GreyImage, disks: &[[f64; 3]], quiet: &[usize], margin_px: f64) -> Figures {
    let quiet_disks: Vec<[f64; 3]> = quiet.iter().map(|&k| disks[k]).collect();
    let quiet_level = level_inside(image, &quiet_disks);
    let rim_profile = profile_by_depth(image, &quiet_disks, |col, row| {
        f64::from(image.data[row * image.width + col])
    });
    let whole: Vec<[f64; 3]> = disks
        .iter()
        .copied()
        .filter(|&[x, y, r]| image.holds_disk(x, y, r + PROFILE_OUTSIDE_PX as f64))
        .collect();
    let g2_profile = profile_by_depth(image, &whole, |col, row| image.gradient_squared(col, row));
    let (outline_level, outline_px) = outline(&rim_profile, quiet_level);
    Figures {
        background: between(image, disks),
        quiet_level,
        quiet_g2: quiet_g2(image, disks, quiet, margin_px),
        rim_band_px: rim_band_px(image, disks),
        rim_profile,
        g2_profile,
        outline_level,
        outline_px,
    }
}

/// The Spearman rank correlation of the disks' G², `a` against `b`, over the disks `whole`.
fn g2_rank(
    a: &GreyImage,
    b: &GreyImage,
    disks: &[[f64; 3]],
    whole: &[usize],
    margin_px: f64,
) -> f64 {
    let of = |image: &GreyImage| -> Vec<f64> {
        whole
            .iter()
            .map(|&k| disk_g2(image, disks[k], margin_px))
            .collect()
    };
    spearman(&of(a), &of(b))
}

/// The root-mean-square level difference of `a` and `b` within r − `margin_px` of the disks
/// `whole`.
fn rms_inside(
    a: &GreyImage,
    b: &GreyImage,
    disks: &[[f64; 3]],
    whole: &[usize],
    margin_px: f64,
) -> f64 {
    let (mut sum, mut count) = (0.0, 0usize);
    for &k in whole {
        let [x, y, r] = disks[k];
        for (col, row) in a.pixels_within(x, y, r - margin_px) {
            let at = row * a.width + col;
            sum += f64::from(a.data[at] - b.data[at]).powi(2);
            count += 1;
        }
    }
    (sum / count.max(1) as f64).sqrt()
}

/// The photo and the rendering side by side over `crop` (x0, y0, x1, y1, pixels, held to the
/// photo; the whole picture when `None`), 8 white pixels apart, as RGB.
pub fn side_by_side(
    photo: &image::DynamicImage,
    rendering: &image::DynamicImage,
    crop: Option<[u32; 4]>,
) -> image::RgbImage {
    const GAP: u32 = 8;
    let [x0, y0, x1, y1] = crop.unwrap_or([0, 0, photo.width(), photo.height()]);
    let (x1, y1) = (x1.min(photo.width()), y1.min(photo.height()));
    let (w, h) = (x1.saturating_sub(x0), y1.saturating_sub(y0));
    let mut out = image::RgbImage::from_pixel(2 * w + GAP, h, image::Rgb([255, 255, 255]));
    for (k, picture) in [photo, rendering].into_iter().enumerate() {
        let part = picture.crop_imm(x0, y0, w, h).to_rgb8();
        image::imageops::replace(&mut out, &part, i64::from(k as u32 * (w + GAP)), 0);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::{FrameMeta, Particles, Source, Units};

    /// Two touching disks, (35, 30, 25) and (80, 45, 22), in a 120 × 80 picture (not symmetric
    /// about its middle row, so that a flip would show), pushed together by `force`.
    fn pair(force: f64) -> Frame {
        let domain = Domain {
            x0: 0.0,
            y0: 0.0,
            x1: 120.0,
            y1: 80.0,
        };
        let mut particles = Particles::default();
        particles.push(0, 35.0, 30.0, 25.0, force);
        particles.push(1, 80.0, 45.0, 22.0, force);
        let mut frame = Frame {
            meta: FrameMeta::new(Source::Image, Units::Pixels, domain),
            particles,
            contacts: Default::default(),
            walls: None,
        };
        frame.contacts.push(0, 1, force, 0.0);
        frame
    }

    fn optics(polariscope: Polariscope) -> Optics {
        Optics {
            fringe_value: 1.0,
            polariscope,
            intensity: 0.8,
            light_leak: 0.1,
            background: match polariscope {
                Polariscope::DarkField => 0.05,
                Polariscope::BrightField => 0.95,
            },
            blur_px: 1.0,
            contact_blur_px: 1.0,
            supersample: 1,
        }
    }

    #[test]
    fn a_rendering_of_its_own_frame_looks_like_the_photo() {
        // The "photo" is the renderer's own picture of the frame: its look is itself, so the
        // rims, the levels and the G² ranks agree.
        let frame = pair(20.0);
        let photo = image::DynamicImage::new_luma8(120, 80);
        let first = look(
            &photo,
            &frame,
            Channel::Gray,
            optics(Polariscope::DarkField),
            2.0,
            None,
        )
        .expect("the frame lies on the picture");
        let again = look(
            &first.picture,
            &frame,
            Channel::Gray,
            optics(Polariscope::DarkField),
            2.0,
            None,
        )
        .expect("the frame lies on the picture");
        let c = &again.comparison;
        assert_eq!(c.disks, 2);
        assert!(
            (c.photo.background - c.rendering.background).abs() < 0.02,
            "{c:?}"
        );
        assert!((c.photo.quiet_g2 - c.rendering.quiet_g2).abs() < 0.2 * c.photo.quiet_g2);
        assert!(c.rms_inside < 0.02, "{c:?}");
        // The black "photo" is nothing like it.
        let c = &first.comparison;
        assert!(c.rms_inside > 0.1, "{c:?}");
    }

    #[test]
    fn a_colour_photo_is_drawn_in_its_own_colours() {
        // A light-field photo: a pink lamp, quiet disks tinted blue-green.
        let frame = pair(0.0);
        let mut rgb = image::RgbImage::from_pixel(120, 80, image::Rgb([250, 200, 220]));
        for (x, y, px) in rgb.enumerate_pixels_mut() {
            let near = [[35.0, 30.0, 25.0], [80.0, 45.0, 22.0]]
                .iter()
                .any(|[cx, cy, r]| (x as f64 + 0.5 - cx).hypot(y as f64 + 0.5 - cy) < *r);
            if near {
                *px = image::Rgb([60, 120, 150]);
            }
        }
        let photo = image::DynamicImage::ImageRgb8(rgb);
        assert!(picture::has_colour(&photo));
        let drawn = look(
            &photo,
            &frame,
            Channel::Gray,
            optics(Polariscope::BrightField),
            2.0,
            None,
        )
        .expect("the frame lies on the picture");
        let white = drawn
            .camera
            .white_light
            .expect("a colour photo is drawn in white light");
        assert!(white.illuminant[0] > white.illuminant[1], "{white:?}");
        assert!(white.tint[2] > white.tint[0], "{white:?}");
        let centre = drawn.picture.to_rgb8().get_pixel(35, 30).0;
        let between = drawn.picture.to_rgb8().get_pixel(110, 5).0;
        for (c, want) in [60u8, 120, 150].iter().enumerate() {
            assert!(
                (i32::from(centre[c]) - i32::from(*want)).abs() < 12,
                "{centre:?}"
            );
        }
        assert!((i32::from(between[0]) - 250).abs() < 12, "{between:?}");
    }

    #[test]
    fn the_outline_measured_is_the_one_drawn() {
        // A white-light rendering with a dark outline 6 px wide, passing 70% at the rim.
        let frame = camera::in_pixels(&pair(0.0), 0.0, 80.0, 1.0);
        let drawn = WhiteLight {
            outline_px: 6.0,
            outline_level: 0.7,
            ..WhiteLight::DEFAULT
        };
        let cam = Camera {
            px_per_d: 1.0,
            optics: optics(Polariscope::BrightField),
            margin: 0.0,
            lighting_gradient: 0.0,
            white_light: Some(drawn),
            ..Camera::DEFAULT
        };
        let r = camera::render(&frame, &cam, 3);
        let [red, green, blue] = r.white.as_ref().expect("drawn in white light");
        let photo = super::super::colour_photograph([red, green, blue], (120, 80), None);
        let grey = picture::channel(&photo, Channel::Gray);
        let disks = [[35.0, 30.0, 25.0], [80.0, 45.0, 22.0]];
        let f = figures(&grey, &disks, &[0, 1], 2.0);
        assert!((f.outline_level - 0.7).abs() < 0.06, "{f:?}");
        assert!((f.outline_px - 6.0).abs() < 1.5, "{f:?}");
        // Without an outline, none is measured.
        let plain = Camera {
            white_light: Some(WhiteLight {
                outline_px: 0.0,
                ..drawn
            }),
            ..cam
        };
        let r = camera::render(&frame, &plain, 3);
        let [red, green, blue] = r.white.as_ref().expect("drawn in white light");
        let photo = super::super::colour_photograph([red, green, blue], (120, 80), None);
        let f = figures(
            &picture::channel(&photo, Channel::Gray),
            &disks,
            &[0, 1],
            2.0,
        );
        assert!(f.outline_px < 1.5, "{f:?}");
    }

    #[test]
    fn the_textures_correlation_length_is_measured_back() {
        // One unloaded disk of radius 70 px, textured over ℓ = 1.5 px, no blur or noise.
        let domain = Domain {
            x0: 0.0,
            y0: 0.0,
            x1: 160.0,
            y1: 160.0,
        };
        let mut particles = Particles::default();
        particles.push(0, 80.0, 80.0, 70.0, 0.0);
        let frame = Frame {
            meta: FrameMeta::new(Source::Image, Units::Pixels, domain),
            particles,
            contacts: Default::default(),
            walls: None,
        };
        let cam = Camera {
            px_per_d: 1.0,
            optics: Optics {
                blur_px: 0.0,
                ..optics(Polariscope::BrightField)
            },
            margin: 0.0,
            lighting_gradient: 0.0,
            read_noise: 0.0,
            full_well: 0.0,
            texture: 0.1,
            texture_px: 1.5,
            ..Camera::DEFAULT
        };
        let r = camera::render(&frame, &cam, 5);
        let grey = GreyImage {
            width: r.width,
            height: r.height,
            data: r.polar,
        };
        let disks = [[80.0, 80.0, 70.0]];
        let d = |h| step_g2(&grey, &disks, &[0], 2.0, h);
        let length = correlation_length(d(1), d(2)).expect("a textured disk");
        assert!((length / 1.5 - 1.0).abs() < 0.15, "ℓ = {length}");
        // A coarser texture is told apart.
        let coarse = camera::render(
            &frame,
            &Camera {
                texture_px: 3.0,
                ..cam
            },
            5,
        );
        let grey = GreyImage {
            data: coarse.polar,
            ..grey
        };
        let d = |h| step_g2(&grey, &disks, &[0], 2.0, h);
        let length = correlation_length(d(1), d(2)).expect("a textured disk");
        assert!((length / 3.0 - 1.0).abs() < 0.15, "ℓ = {length}");
    }

    #[test]
    fn a_frame_off_the_photo_is_refused() {
        let frame = pair(1.0);
        let photo = image::DynamicImage::new_luma8(60, 60);
        let refused = look(
            &photo,
            &frame,
            Channel::Gray,
            optics(Polariscope::DarkField),
            2.0,
            None,
        );
        assert!(matches!(refused, Err(LookError::Mismatch { .. })));
    }

    #[test]
    fn side_by_side_puts_the_crops_apart() {
        let photo = image::DynamicImage::ImageLuma8(image::GrayImage::from_pixel(
            50,
            40,
            image::Luma([10]),
        ));
        let rendering = image::DynamicImage::ImageLuma8(image::GrayImage::from_pixel(
            50,
            40,
            image::Luma([200]),
        ));
        let both = side_by_side(&photo, &rendering, Some([10, 5, 30, 25]));
        assert_eq!(both.dimensions(), (48, 20));
        assert_eq!(both.get_pixel(0, 0).0, [10; 3]);
        assert_eq!(both.get_pixel(23, 0).0, [255; 3]);
        assert_eq!(both.get_pixel(28, 19).0, [200; 3]);
    }
}
