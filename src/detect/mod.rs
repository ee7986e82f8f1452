//! Detection: a picture of a packing → its disks, their contacts and the disks touching the
//! container ([`Found`]); the stress stage ([`crate::stress`]) then gives them forces.
//!
//! * [`hough`]: candidate circles from OpenCV's Hough transform (the only OpenCV code).
//! * [`refine`]: sub-pixel rim location and a robust circle fit.
//! * [`disks`]: size classes, duplicates and overlaps, the packing's region, edge flags.
//! * [`contacts`]: the contact graph and the disks touching the container.
//! * [`overlay`]: the picture to check it all by eye.

pub mod contacts;
pub mod disks;
pub mod hough;
pub mod overlay;
pub mod parallax;
pub mod refine;
pub mod sizes;
pub mod track;

/// Pictures drawn for the detection's tests.
#[cfg(test)]
pub(crate) mod test_pictures {
    use crate::picture::GreyImage;

    /// A `width` × `height` picture at 0.1 plus 0.7 times the fraction of each pixel's
    /// `sub` × `sub` sample points (pixel (c, r) spans [c, c + 1] × [r, r + 1]) where `inside`
    /// holds: bright shapes on a dark background.
    pub fn covered(
        width: usize,
        height: usize,
        sub: usize,
        inside: impl Fn(f64, f64) -> bool,
    ) -> GreyImage {
        let mut data = vec![0.1f32; width * height];
        for row in 0..height {
            for col in 0..width {
                let mut hits = 0;
                for a in 0..sub {
                    for b in 0..sub {
                        let px = col as f64 + (b as f64 + 0.5) / sub as f64;
                        let py = row as f64 + (a as f64 + 0.5) / sub as f64;
                        hits += usize::from(inside(px, py));
                    }
                }
                data[row * width + col] += 0.7 * hits as f32 / (sub * sub) as f32;
            }
        }
        GreyImage {
            width,
            height,
            data,
        }
    }
}

use crate::frame::{Domain, Wall};
use crate::layout::ContactLayout;
use crate::picture::GreyImage;
use contacts::{Contact, ContactRule};
use disks::{Detection, RadiusRange, Region};
use hough::Foreground;

/// The fraction-`q` percentiles of `values`, from one sorted subsample of at most 200 000
/// (0 for no values).
pub(crate) fn percentiles<const N: usize>(values: &[f32], qs: [f64; N]) -> [f32; N] {
    let step = (values.len() / 200_000).max(1);
    let mut sample: Vec<f32> = values.iter().step_by(step).copied().collect();
    if sample.is_empty() {
        return [0.0; N];
    }
    sample.sort_unstable_by(f32::total_cmp);
    qs.map(|q| sample[((sample.len() - 1) as f64 * q).round() as usize])
}

/// The median of the ascending `xs` (not empty).
pub(crate) fn median(xs: &[f64]) -> f64 {
    0.5 * (xs[(xs.len() - 1) / 2] + xs[xs.len() / 2])
}

/// The robust standard deviation of the ascending `xs`: 1.4826 × their median absolute
/// deviation (a Gaussian's σ; a few stray values do not move it).
pub(crate) fn robust_spread(xs: &[f64]) -> f64 {
    let m = median(xs);
    let mut dev: Vec<f64> = xs.iter().map(|x| (x - m).abs()).collect();
    dev.sort_by(f64::total_cmp);
    1.4826 * median(&dev)
}

/// What a detection picture shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PictureKind {
    /// Each model is tried and the one that finds the most disks is kept (bright-field for a
    /// bright-field partner of a polarized picture).
    Auto,
    /// Disks bright, gaps dark.
    BrightField,
    /// Dark background; disks glow faintly or show fringes.
    Polarized,
    /// Light field: a bright background and darker (tinted, fringed) disks. Detected as a
    /// bright-field picture of the inverted grey levels, where the gaps are dark.
    LightField,
}

impl PictureKind {
    /// The models `auto` chooses among.
    pub const MODELS: [PictureKind; 3] = [
        PictureKind::BrightField,
        PictureKind::LightField,
        PictureKind::Polarized,
    ];

    /// The models to try for this choice: every one for `auto` (only bright-field when the
    /// picture is the bright-field partner of a polarized one), else this one.
    pub fn candidates(self, partner: bool) -> Vec<PictureKind> {
        match self {
            PictureKind::Auto if partner => vec![PictureKind::BrightField],
            PictureKind::Auto => PictureKind::MODELS.to_vec(),
            kind => vec![kind],
        }
    }

    /// The picture this model detects on: the light field's inverted, where the gaps are
    /// dark; the others' as it is.
    pub fn view(self, image: &GreyImage) -> GreyImage {
        if self == PictureKind::LightField {
            image.inverted()
        } else {
            image.clone()
        }
    }

    /// How the disks stand out of the picture under this model (`auto` is resolved before).
    fn foreground(self) -> Foreground {
        match self {
            PictureKind::Polarized => Foreground::AboveBackground,
            _ => Foreground::LocalMean,
        }
    }

    /// The foreground of a second read of the picture under this model: a light field is read
    /// again above its local background, where unloaded disks among fringed ones show
    /// ([`Foreground::AboveLocalBackground`]).
    fn second_foreground(self) -> Option<Foreground> {
        (self == PictureKind::LightField).then_some(Foreground::AboveLocalBackground)
    }

    /// The name written in frame.json.
    pub fn name(self) -> &'static str {
        match self {
            PictureKind::Auto => "auto",
            PictureKind::BrightField => "bright-field",
            PictureKind::Polarized => "polarized",
            PictureKind::LightField => "light-field",
        }
    }
}

/// How disks and contacts are found.
#[derive(Clone, Debug)]
pub struct DetectSettings {
    /// Size classes (one for a monodisperse packing, two for a bidisperse one).
    pub classes: Vec<RadiusRange>,
    /// Where the packing is.
    pub region: Region,
    /// What the detection picture shows.
    pub picture: PictureKind,
    /// The contact rule; without a darkness limit of its own, a bright-field picture gets
    /// [`contacts::DEFAULT_DARKNESS_MAX`] unless it is the stress picture too (fringes make a
    /// polarized disk's inside uneven and look like gaps beside loaded contacts, so the gap
    /// test is off there).
    pub contacts: ContactRule,
}

/// Why a picture gave no disks.
#[derive(Debug, thiserror::Error)]
pub enum DetectError {
    /// The two pictures of one packing differ in size.
    #[error("the detection image is {0} × {1} pixels but the stress image {2} × {3}")]
    Sizes(usize, usize, usize, usize),
    /// No circle survived.
    #[error("no disks found (radius range {ranges} px; {rejected} candidate circles rejected)")]
    NoDisks {
        /// The size classes, `min:max` each.
        ranges: String,
        /// Candidates left out.
        rejected: usize,
    },
    /// The size classes do not fit in the picture.
    #[error("disks of radius {r_min} px or more cannot be found in a {width} × {height} picture")]
    TooLarge {
        /// The smallest radius asked for, pixels.
        r_min: f64,
        /// Width, pixels.
        width: usize,
        /// Height, pixels.
        height: usize,
    },
    /// The size scan found no packing of disks.
    #[error(
        "cannot tell the disks' size: the scan of radii {scanned} px found {found} disks of one \
         packing; give --radius MIN:MAX"
    )]
    NoSizes {
        /// The radii scanned, pixels.
        scanned: String,
        /// Disks the final detection found.
        found: usize,
    },
    /// OpenCV failed.
    #[error("OpenCV failed: {0}")]
    OpenCv(#[from] opencv::Error),
}

/// What detection found on one picture.
#[derive(Clone, Debug)]
pub struct Found {
    /// The disks and what was left out.
    pub detection: Detection,
    /// Contacts between disks.
    pub contacts: Vec<Contact>,
    /// Disks touching a side of the domain, with the side.
    pub walls: Vec<(usize, Wall)>,
    /// The packing's domain: the region of interest, or the disks' bounding box.
    pub domain: Domain,
    /// The model of the detection picture (the one `auto` chose).
    pub picture: PictureKind,
    /// How the disks stood out of the detection picture.
    pub foreground: Foreground,
    /// The contact rule applied.
    pub rule: ContactRule,
    /// The stress picture's rim band ([`crate::stress::g2::rim_band_px`]), pixels: the contacts'
    /// evidence keeps clear of it, and the stress stage may widen G²'s margin to it.
    pub rim_band_px: f64,
}

impl Found {
    /// The geometry the stress stage works on.
    pub fn layout(&self) -> ContactLayout {
        ContactLayout {
            disks: self
                .detection
                .disks
                .iter()
                .map(|d| [d.circle.x, d.circle.y, d.circle.r])
                .collect(),
            pairs: self.contacts.iter().map(|c| [c.i, c.j]).collect(),
            walls: self.walls.clone(),
        }
    }

    /// Whether each disk is cut by the picture's edge.
    pub fn edges(&self) -> Vec<bool> {
        self.detection.disks.iter().map(|d| d.edge).collect()
    }
}

/// One read of the detection picture: its model, foreground and picture (the model's view),
/// the disks found, and those of them in the region.
type Read = (
    PictureKind,
    Foreground,
    GreyImage,
    Detection,
    Vec<disks::Disk>,
);

/// Finds the disks on `detect_on`, their contacts (with G² evidence from `stress`, the
/// polarized picture of the same packing) and the disks touching the container; `partner`
/// says `detect_on` is a bright-field picture taken beside `stress`.
pub fn find(
    detect_on: &GreyImage,
    stress: &GreyImage,
    partner: bool,
    settings: &DetectSettings,
) -> Result<Found, DetectError> {
    if (detect_on.width, detect_on.height) != (stress.width, stress.height) {
        return Err(DetectError::Sizes(
            detect_on.width,
            detect_on.height,
            stress.width,
            stress.height,
        ));
    }
    let r_min = settings
        .classes
        .iter()
        .map(|c| c.min)
        .fold(f64::INFINITY, f64::min);
    if 2.0 * r_min > detect_on.width.min(detect_on.height) as f64 {
        return Err(DetectError::TooLarge {
            r_min,
            width: detect_on.width,
            height: detect_on.height,
        });
    }
    // Each model on its own picture (the light field's inverted), then the second reads; the
    // one that finds the most disks in the region wins, the first listed on a tie. A disk another model reads where the
    // winner finds none joins it when the winner's picture confirms it: its rim shows there
    // (it is read again), or it stands out of its surroundings as the winner's disks commonly
    // do. A light-field model sees a disk's outline, a bright-field one the edge of its face
    // inside a dark side wall, and at a container's walls only one of them shows.
    let photo = detect_on;
    // Large and small disks are found on the picture resized to radii the rim search is made
    // for.
    let factor = detection_factor(r_min, photo.width, photo.height);
    let rescaled = (factor != 1.0)
        .then(|| resized(photo, factor))
        .transpose()?;
    let detect_on = rescaled.as_ref().unwrap_or(photo);
    let classes: Vec<RadiusRange> = settings
        .classes
        .iter()
        .map(|c| RadiusRange {
            min: c.min / factor,
            max: c.max / factor,
        })
        .collect();
    let region = match settings.region {
        Region::Roi(roi) => Region::Roi(Domain {
            x0: roi.x0 / factor,
            y0: roi.y0 / factor,
            x1: roi.x1 / factor,
            y1: roi.y1 / factor,
        }),
        other => other,
    };
    let (mut reads, mut second_reads): (Vec<Read>, Vec<Read>) = (Vec::new(), Vec::new());
    let mut last_error = None;
    let kinds = settings.picture.candidates(partner);
    let main = kinds.iter().map(|&k| (k, k.foreground(), false));
    let second = kinds
        .iter()
        .filter_map(|&k| k.second_foreground().map(|f| (k, f, true)));
    for (kind, foreground, is_second) in main.chain(second) {
        let picture = kind.view(detect_on);
        match disks::detect(&picture, &classes, region, foreground, true) {
            Ok(read) => {
                let inside = disks::disks_in(&read, region);
                let to = if is_second {
                    &mut second_reads
                } else {
                    &mut reads
                };
                to.push((kind, foreground, picture, read, inside));
            }
            Err(e) => last_error = Some(e),
        }
    }
    let count = |k: usize| {
        let read = reads
            .get(k)
            .unwrap_or_else(|| &second_reads[k - reads.len()]);
        read.4.len()
    };
    let Some(winner) =
        (0..reads.len() + second_reads.len())
            .reduce(|b, k| if count(k) > count(b) { k } else { b })
    else {
        return Err(last_error.expect("one model at least was tried"));
    };
    let (picture_kind, foreground, detect_on, mut detection, inside) = if winner < reads.len() {
        reads.swap_remove(winner)
    } else {
        second_reads.swap_remove(winner - reads.len())
    };
    let common = disks::common_contrast(&detect_on, &inside);
    for (_, _, _, other, _) in reads.iter().chain(&second_reads) {
        disks::add_unclashed(&mut detection, other, |found, disk| {
            let stands_out = common.is_some_and(|t| disks::stands_out(&detect_on, disk.circle, t));
            disks::reread(&detect_on, found, disk).or(stands_out.then_some(*disk))
        });
    }
    disks::keep_region(&mut detection, region);
    let detect_on = if factor != 1.0 {
        detection = detection.in_full_pixels(factor, photo.width, photo.height);
        picture_kind.view(photo)
    } else {
        detect_on
    };
    if picture_kind == PictureKind::LightField {
        disks::drop_opaque(&mut detection, photo);
    }
    let detect_on = &detect_on;
    if detection.disks.is_empty() {
        let ranges: Vec<String> = settings
            .classes
            .iter()
            .map(|c| format!("{}:{}", c.min, c.max))
            .collect();
        return Err(DetectError::NoDisks {
            ranges: ranges.join(", "),
            rejected: detection.rejected.len(),
        });
    }
    let mut rule = settings.contacts;
    let circles: Vec<_> = detection.disks.iter().map(|d| d.circle).collect();
    let gap = rule
        .gap_px
        .unwrap_or_else(|| contacts::apparent_gap_px(&circles, &settings.classes, rule.tol_px));
    rule.gap_px = Some(gap);
    // Where the detection picture shows the fringes, one beside a loaded contact looks like a
    // gap: the gap test would drop the contacts that carry load.
    if matches!(
        foreground,
        Foreground::LocalMean | Foreground::AboveLocalBackground
    ) && (partner || !shows_fringes(detect_on, stress, &detection.disks))
        && rule.darkness_max.is_none()
        && contacts::faces_merge(detect_on, &detection.disks, gap, rule.tol_px)
    {
        rule.darkness_max = Some(contacts::DEFAULT_DARKNESS_MAX);
    }
    let rim_band_px = crate::stress::g2::rim_band_px(
        stress,
        &detection
            .disks
            .iter()
            .map(|d| [d.circle.x, d.circle.y, d.circle.r])
            .collect::<Vec<_>>(),
    );
    let contacts = contacts::contacts(
        &detection.disks,
        detection.parallax,
        detect_on,
        stress,
        rim_band_px,
        rule,
    );
    let domain = domain(&detection, settings.region);
    let walls = contacts::wall_contacts(&detection.disks, &domain, rule.wall_tol_px + 0.5 * gap);
    Ok(Found {
        detection,
        contacts,
        walls,
        domain,
        picture: picture_kind,
        foreground,
        rule,
        rim_band_px,
    })
}

/// Disks are found on the picture shrunk by the smallest integer factor that brings the smallest
/// class's lower radius to at most this, pixels. The rim search measures a rim's fall over ±1
/// px: on a picture whose rims are blurred over several pixels (a large sensor behind a lens,
/// or any picture enlarged) the real rims' falls shrink while the pixel noise's do not, and
/// circles in a dark wall's noise pass (a bright-field photo of 208 disks enlarged 2.7× gave 297,
/// the extra ones in its walls). Shrinking restores the rims' steepness and averages the noise
/// down.
const DETECTION_RADIUS_MAX_PX: f64 = 60.0;
/// Disks are found on the picture enlarged (bicubic) by the factor that brings the smallest
/// class's lower radius up to this, pixels, where it is smaller. The rim search's scales are
/// pixels (a fall over ±1 px, a search window of at least 3 px, a support tolerance of 1 px):
/// about a small disk they span more of its rim and its texture, and circles straddling two
/// disks gather support. Bellybutton's photo halved (radii 10–17 px), its sizes given, gave
/// recall 0.83 and precision 0.88 read as it is, 0.89 / 0.94, 0.93 / 0.95, 0.97 / 0.98 and
/// 0.98 / 0.98 enlarged beforehand by 1.25, 1.5, 1.75 and 2 (smallest radius 12, 14, 17 and
/// 19 px), and 0.96 / 0.97 enlarged here.
const DETECTION_RADIUS_MIN_PX: f64 = 16.0;
/// The enlarged picture holds at most this many pixels (its copies, one per picture model,
/// stay within a laptop's memory).
const ENLARGED_PIXELS_MAX: f64 = 50e6;

/// The picture's pixels per pixel of the picture the disks are found on ([`resized`]): an
/// integer above 1 where the smallest class's lower radius `r_min` exceeds
/// [`DETECTION_RADIUS_MAX_PX`], below 1 where it is under [`DETECTION_RADIUS_MIN_PX`] (at most
/// [`ENLARGED_PIXELS_MAX`] pixels from `width` × `height`), 1 otherwise.
fn detection_factor(r_min: f64, width: usize, height: usize) -> f64 {
    if r_min > DETECTION_RADIUS_MAX_PX {
        (r_min / DETECTION_RADIUS_MAX_PX).ceil()
    } else {
        enlargement(r_min, DETECTION_RADIUS_MIN_PX, width, height)
    }
}

/// The factor (at most 1) that brings a radius `r` up to `target` pixels on a picture `width` ×
/// `height` enlarged by its inverse, the enlarged picture at most [`ENLARGED_PIXELS_MAX`]: 1
/// where `r` is no smaller than `target`.
pub(super) fn enlargement(r: f64, target: f64, width: usize, height: usize) -> f64 {
    let smallest = (width as f64 * height as f64 / ENLARGED_PIXELS_MAX).sqrt();
    (r / target).max(smallest).min(1.0)
}

/// `photo` resized by 1/`factor` ([`detection_factor`]): shrunk by block means where `factor`
/// is an integer above 1, enlarged by bicubic interpolation where it is below 1 (pixel (c, r)
/// of the enlarged picture samples the photo at ((c + ½) `factor`, (r + ½) `factor`)).
pub(super) fn resized(photo: &GreyImage, factor: f64) -> Result<GreyImage, DetectError> {
    if factor >= 1.0 {
        return Ok(photo.shrunk(factor as usize));
    }
    use opencv::prelude::*;
    let full = opencv::core::Mat::new_rows_cols_with_data(
        photo.height as i32,
        photo.width as i32,
        &photo.data,
    )?;
    let mut large = opencv::core::Mat::default();
    // With no size given, OpenCV maps the pixels by exactly this scale.
    opencv::imgproc::resize(
        &full,
        &mut large,
        opencv::core::Size::new(0, 0),
        1.0 / factor,
        1.0 / factor,
        opencv::imgproc::INTER_CUBIC,
    )?;
    Ok(GreyImage {
        width: large.cols() as usize,
        height: large.rows() as usize,
        data: large.data_typed::<f32>()?.to_vec(),
    })
}

/// |Pearson r| of the two pictures' levels inside the disks above which the detection picture
/// shows the stress picture's fringes.
const FRINGES_SHOWN_CORRELATION: f64 = 0.5;

/// Whether `detect_on` shows the fringes of `stress`: their levels within 0.8 r of the disks'
/// centres correlate, |r| ≥ [`FRINGES_SHOWN_CORRELATION`] (one picture, or its inverse; a
/// colour photograph's grey levels and its green channel), where a bright-field partner's
/// uniform faces or a red channel taken through a red filter show none.
fn shows_fringes(detect_on: &GreyImage, stress: &GreyImage, disks: &[disks::Disk]) -> bool {
    let (mut n, mut sa, mut sb, mut saa, mut sbb, mut sab) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for d in disks {
        let c = d.circle;
        for (col, row) in detect_on.pixels_within(c.x, c.y, 0.8 * c.r) {
            let k = row * detect_on.width + col;
            let (a, b) = (f64::from(detect_on.data[k]), f64::from(stress.data[k]));
            n += 1.0;
            (sa, sb) = (sa + a, sb + b);
            (saa, sbb, sab) = (saa + a * a, sbb + b * b, sab + a * b);
        }
    }
    let covariance = sab / n - (sa / n) * (sb / n);
    let spread = ((saa / n - (sa / n).powi(2)) * (sbb / n - (sb / n).powi(2))).sqrt();
    n > 0.0 && spread > 0.0 && (covariance / spread).abs() >= FRINGES_SHOWN_CORRELATION
}

/// The packing's domain: the region of interest, or the box of the packing's outer layers.
fn domain(detection: &Detection, region: Region) -> Domain {
    match region {
        Region::Roi(roi) => roi,
        _ => outer_layers_box(
            &detection
                .disks
                .iter()
                .map(|d| [d.circle.x, d.circle.y, d.circle.r])
                .collect::<Vec<_>>(),
        ),
    }
}

/// The box whose sides lie along the packing's outer layers: each side at the median rim of
/// the disks whose rims come within one mean radius of the outermost rim on that side. The
/// bounding box would be set by the one disk pushed furthest out: in the simulator's corners,
/// where two wall rows cross, a squeezed disk sits a third of a diameter past both walls and
/// would move two sides off the whole wall row (and its wall contacts with them).
fn outer_layers_box(disks: &[[f64; 3]]) -> Domain {
    let bounds = Domain::around(disks.iter().copied());
    if disks.is_empty() {
        return bounds;
    }
    let reach = disks.iter().map(|d| d[2]).sum::<f64>() / disks.len() as f64;
    // Each side as the rims' distances inward from the bounding box's side.
    let side = |depth: &dyn Fn(&[f64; 3]) -> f64| {
        let mut layer: Vec<f64> = disks.iter().map(depth).filter(|&d| d <= reach).collect();
        layer.sort_by(f64::total_cmp);
        layer[layer.len() / 2]
    };
    // Every centre stays inside, as the frame format requires.
    let centres = Domain::around(disks.iter().map(|&[x, y, _]| [x, y, 0.0]));
    Domain {
        x0: (bounds.x0 + side(&|d| d[0] - d[2] - bounds.x0)).min(centres.x0),
        y0: (bounds.y0 + side(&|d| d[1] - d[2] - bounds.y0)).min(centres.y0),
        x1: (bounds.x1 - side(&|d| bounds.x1 - d[0] - d[2])).max(centres.x1),
        y1: (bounds.y1 - side(&|d| bounds.y1 - d[1] - d[2])).max(centres.y1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Smooth noise in [−½, ½] at (x, y): blobs about `cell` pixels across (hashes of a grid
    /// interpolated bilinearly).
    fn blobs(x: f64, y: f64, cell: f64) -> f64 {
        let h = |i: i64, j: i64| {
            ((i.wrapping_mul(73_856_093) ^ j.wrapping_mul(19_349_663)).rem_euclid(1000)) as f64
                / 1000.0
                - 0.5
        };
        let (u, v) = (x / cell, y / cell);
        let (i, j) = (u.floor() as i64, v.floor() as i64);
        let (a, b) = (u - u.floor(), v - v.floor());
        (1.0 - a) * (1.0 - b) * h(i, j)
            + a * (1.0 - b) * h(i + 1, j)
            + (1.0 - a) * b * h(i, j + 1)
            + a * b * h(i + 1, j + 1)
    }

    /// A `width` × `height` picture whose level at each pixel is `level(x, y, d, noise)`: (x, y)
    /// the pixel's centre, d its distance from the nearest of `centres`, noise a hash of its
    /// place in [0, 1).
    fn drawn(
        width: usize,
        height: usize,
        centres: &[[f64; 2]],
        level: impl Fn(f64, f64, f64, f64) -> f64,
    ) -> GreyImage {
        let data = (0..width * height)
            .map(|k| {
                let (x, y) = ((k % width) as f64 + 0.5, (k / width) as f64 + 0.5);
                let d = centres
                    .iter()
                    .map(|c| (x - c[0]).hypot(y - c[1]))
                    .fold(f64::INFINITY, f64::min);
                let noise = ((k as u64).wrapping_mul(2_654_435_761) % 1000) as f64 / 1000.0;
                level(x, y, d, noise) as f32
            })
            .collect();
        GreyImage {
            width,
            height,
            data,
        }
    }

    /// Every disk of `classes` on the whole picture, read with the `picture` model and the
    /// default contact rule.
    fn settings(classes: Vec<RadiusRange>, picture: PictureKind) -> DetectSettings {
        DetectSettings {
            contacts: ContactRule::defaults(&classes),
            classes,
            region: Region::Everything,
            picture,
        }
    }

    #[test]
    fn small_textured_disks_are_found_on_the_enlarged_picture_in_full_pixels() {
        // A triangular crystal of bright disks of radius 9 px, 0.6 px apart, on a dark
        // background; their faces are mottled by dark blobs about 3 px across, as deep as a
        // third of the face's level (scratches, dirt, the glow of a dark field), and every pixel
        // carries noise of ±0.02. The class's smallest radius, 8 px, has the picture enlarged
        // twofold.
        let (width, height) = (200, 180);
        let pitch = 18.6;
        let mut truth = Vec::new();
        for row in 0..9 {
            for col in 0..10 {
                let x = 15.0 + pitch * (col as f64 + 0.5 * (row % 2) as f64);
                let y = 15.0 + pitch * 0.75f64.sqrt() * row as f64;
                if x + 9.0 < width as f64 && y + 9.0 < height as f64 {
                    truth.push([x, y]);
                }
            }
        }
        let image = drawn(width, height, &truth, |x, y, d, noise| {
            let face = (9.0 - d + 0.5).clamp(0.0, 1.0);
            let mottle = 1.0 - (0.33 * (2.0 * blobs(x, y, 3.0)).abs());
            0.05 + 0.7 * face * mottle + 0.04 * (noise - 0.5)
        });
        assert_eq!(detection_factor(8.0, width, height), 0.5);
        let classes = vec![RadiusRange {
            min: 8.0,
            max: 10.5,
        }];
        let settings = settings(classes, PictureKind::BrightField);
        // Placed: centre and radius within 0.3 px of a disk's.
        let placed = |disks: &[disks::Disk]| {
            truth
                .iter()
                .filter(|[x, y]| {
                    disks.iter().any(|d| {
                        (d.circle.x - x).hypot(d.circle.y - y) < 0.3
                            && (d.circle.r - 9.0).abs() < 0.3
                    })
                })
                .count()
        };
        let found = find(&image, &image, false, &settings).unwrap().detection;
        assert_eq!(found.disks.len(), truth.len(), "{:?}", found.disks);
        assert_eq!(placed(&found.disks), truth.len(), "{:?}", found.disks);
        // Read as it is, the same picture places 38 of the 86.
        let raw = disks::detect(
            &image,
            &settings.classes,
            Region::Everything,
            Foreground::LocalMean,
            true,
        )
        .unwrap();
        assert!(placed(&raw.disks) < truth.len() / 2, "{:?}", raw.disks);
    }

    #[test]
    fn a_flat_picture_read_enlarged_has_no_disks() {
        // Enlarging leaves ripples of about 1e-8 on a flat picture: no rims.
        let classes = vec![RadiusRange { min: 5.0, max: 7.0 }];
        let image = GreyImage {
            width: 200,
            height: 200,
            data: vec![0.35; 200 * 200],
        };
        let settings = settings(classes, PictureKind::Auto);
        let found = find(&image, &image, false, &settings);
        assert!(
            matches!(found, Err(DetectError::NoDisks { .. })),
            "{:?}",
            found.map(|f| f.detection.disks.len())
        );
    }

    #[test]
    fn large_disks_with_blurred_rims_are_found_on_the_shrunk_picture_in_full_pixels() {
        // Five bright disks of radius 80 px whose rims ramp over 10 px, one cut by the right
        // edge, on a dark background, above a wall whose level wanders by ±0.05 in blobs about
        // 3 px across; every pixel carries noise of ±0.04 (hashes of the pixel's place). The
        // smallest radius of the class, 70 px, has the picture shrunk twofold: read at full
        // size, the rims' falls over ±1 px are no steeper than the wall's blobs, and three
        // circles in the wall pass as disks.
        let truth = [
            [100.0, 100.0],
            [280.0, 100.0],
            [460.0, 100.0],
            [190.0, 280.0],
            [540.0, 280.0],
        ];
        let (width, height) = (580, 620);
        let image = drawn(width, height, &truth, |x, y, d, noise| {
            let face = ((80.0 - d) / 10.0 + 0.5).clamp(0.0, 1.0);
            let wall = if y > 380.0 {
                0.1 * blobs(x, y, 3.0)
            } else {
                0.0
            };
            0.1 + 0.7 * face + 0.08 * (noise - 0.5) + wall
        });
        let classes = vec![RadiusRange {
            min: 70.0,
            max: 90.0,
        }];
        let settings = settings(classes, PictureKind::BrightField);
        let found = find(&image, &image, false, &settings).unwrap();
        let disks = &found.detection.disks;
        assert_eq!(disks.len(), truth.len(), "{disks:?}");
        for [x, y] in truth {
            let d = disks
                .iter()
                .find(|d| (d.circle.x - x).hypot(d.circle.y - y) < 0.5)
                .unwrap_or_else(|| panic!("({x}, {y}) within 0.5 px: {disks:?}"));
            assert!((d.circle.r - 80.0).abs() < 0.5, "{d:?}");
            assert_eq!(d.edge, x + 80.0 > width as f64, "{d:?}");
        }
    }

    #[test]
    fn a_disk_squeezed_past_two_walls_does_not_move_the_sides() {
        // A 6 × 6 square crystal of radius-10 disks filling [0, 120]², its bottom-left disk
        // squeezed 6 px past the left and bottom walls, and one disk of the top row 4 px past
        // the top wall, as in the dip between two wall disks.
        let mut disks: Vec<[f64; 3]> = (0..36)
            .map(|k| {
                [
                    10.0 + 20.0 * (k % 6) as f64,
                    10.0 + 20.0 * (k / 6) as f64,
                    10.0,
                ]
            })
            .collect();
        disks[0] = [4.0, 4.0, 10.0];
        disks[33][1] += 4.0;
        let b = outer_layers_box(&disks);
        for (side, want) in [(b.x0, 0.0), (b.y0, 0.0), (b.x1, 120.0), (b.y1, 120.0)] {
            assert!((side - want).abs() < 1e-9, "{b:?}");
        }
        assert!(outer_layers_box(&[]).x0.is_infinite());
        // Every centre stays inside the box, whatever sticks out.
        disks.extend([[-3.0, 60.0, 2.0], [-2.0, 80.0, 2.0], [-2.5, 100.0, 2.0]]);
        let b = outer_layers_box(&disks);
        assert!(disks.iter().all(|d| d[0] >= b.x0), "{b:?}");
    }
}
