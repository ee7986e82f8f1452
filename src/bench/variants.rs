//! Variants of the development photos with their references carried along (`photonet bench
//! variants`): each photo rotated, halved, vignetted and softened, so that `photonet bench
//! photos` scores the pipeline on pictures no setting was tuned to — a tilted camera, disks half
//! the size, light falling off towards the corners, a cheaper camera.

use super::photos::RefDisk;
use image::codecs::jpeg::JpegEncoder;
use image::imageops::{self, FilterType};
use image::{DynamicImage, ImageBuffer, Pixel};
use imageproc::geometric_transformations::{rotate_about_center, Interpolation};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use std::path::Path;

/// The rotation of [`Variant::Rotated`], degrees (counter-clockwise on the screen).
pub const ROTATION_DEG: f64 = 12.0;
/// The vignette of [`Variant::Vignetted`]: the level is multiplied by 1 − `FALL` ρ², at least
/// [`VIGNETTE_FLOOR`], ρ the distance from (0.3 W, 0.35 H) in picture widths and heights.
const VIGNETTE_FALL: f64 = 0.9;
/// The vignette's darkest factor.
const VIGNETTE_FLOOR: f64 = 0.3;
/// The vignette's brightest point, fractions of the width and height (off the centre, as a lamp
/// to one side lights it).
const VIGNETTE_CENTRE: [f64; 2] = [0.3, 0.35];
/// The blur of [`Variant::Softened`]: a Gaussian of this standard deviation, pixels (a lens a
/// little out of focus) …
const SOFT_BLUR_PX: f32 = 1.5;
/// … then Gaussian noise of this standard deviation, fraction of full scale, in every channel
/// (a small sensor at a high gain) …
const SOFT_NOISE: f64 = 0.02;
/// … then 8 bits and a JPEG of this quality.
const SOFT_JPEG_QUALITY: u8 = 75;
/// The seed of the noise: the same variant every run.
const SOFT_SEED: u64 = 12;

/// One way of changing a photo.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    /// Turned by [`ROTATION_DEG`] on a canvas that holds all of it, the corners filled with the
    /// photo's border level (bicubic).
    Rotated,
    /// Half the width and height (each pixel the mean of a 2 × 2 block).
    Halved,
    /// Darkened towards the corners ([`VIGNETTE_FALL`]).
    Vignetted,
    /// Blurred ([`SOFT_BLUR_PX`]), noisy ([`SOFT_NOISE`]) and saved as an 8-bit JPEG
    /// ([`SOFT_JPEG_QUALITY`]).
    Softened,
}

impl Variant {
    /// Every variant.
    pub const ALL: [Variant; 4] = [
        Variant::Rotated,
        Variant::Halved,
        Variant::Vignetted,
        Variant::Softened,
    ];

    /// The variant's name in file and case names.
    pub fn name(self) -> &'static str {
        match self {
            Variant::Rotated => "rot12",
            Variant::Halved => "half",
            Variant::Vignetted => "vignette",
            Variant::Softened => "soft",
        }
    }

    /// The factor the variant scales the photo's lengths by.
    pub fn scale(self) -> f64 {
        match self {
            Variant::Halved => 0.5,
            Variant::Rotated | Variant::Vignetted | Variant::Softened => 1.0,
        }
    }

    /// The extension of the variant's file: `jpg` for [`Variant::Softened`], `png` (16 bits)
    /// otherwise.
    pub fn extension(self) -> &'static str {
        match self {
            Variant::Softened => "jpg",
            Variant::Rotated | Variant::Halved | Variant::Vignetted => "png",
        }
    }

    /// Writes `changed` (from [`Variant::apply`]) to `path` in the variant's format.
    pub fn write(self, changed: &DynamicImage, path: &Path) -> image::ImageResult<()> {
        match self {
            Variant::Softened => {
                let eight = if changed.color().has_color() {
                    DynamicImage::ImageRgb8(changed.to_rgb8())
                } else {
                    DynamicImage::ImageLuma8(changed.to_luma8())
                };
                let file = std::io::BufWriter::new(std::fs::File::create(path)?);
                eight.write_with_encoder(JpegEncoder::new_with_quality(file, SOFT_JPEG_QUALITY))
            }
            Variant::Rotated | Variant::Halved | Variant::Vignetted => changed.save(path),
        }
    }

    /// The photo changed, and the reference's disks where they now lie (pixel centres at
    /// half-integers, as everywhere in photonet). Grey photos stay grey; levels are 16-bit.
    pub fn apply(self, photo: &DynamicImage, disks: &[RefDisk]) -> (DynamicImage, Vec<RefDisk>) {
        if photo.color().has_color() {
            let (image, disks) = self.apply_to(&photo.to_rgb16(), disks);
            (DynamicImage::ImageRgb16(image), disks)
        } else {
            let (image, disks) = self.apply_to(&photo.to_luma16(), disks);
            (DynamicImage::ImageLuma16(image), disks)
        }
    }

    fn apply_to<P>(
        self,
        photo: &ImageBuffer<P, Vec<u16>>,
        disks: &[RefDisk],
    ) -> (ImageBuffer<P, Vec<u16>>, Vec<RefDisk>)
    where
        P: Pixel<Subpixel = u16> + Send + Sync + 'static,
    {
        let (w, h) = (photo.width() as f64, photo.height() as f64);
        match self {
            Variant::Rotated => {
                let theta = ROTATION_DEG.to_radians();
                let (cos, sin) = (theta.cos(), theta.sin());
                let side_w = (w * cos + h * sin).ceil() as u32;
                let side_h = (w * sin + h * cos).ceil() as u32;
                let fill = border_level(photo);
                let mut canvas = ImageBuffer::from_pixel(side_w, side_h, fill);
                let (ox, oy) = ((side_w - photo.width()) / 2, (side_h - photo.height()) / 2);
                imageops::replace(&mut canvas, photo, ox.into(), oy.into());
                // imageproc turns by θ about (W/2, H/2) in pixel-index coordinates (a pixel's
                // index is its centre less ½): clockwise in the picture's axes for θ > 0, which
                // is counter-clockwise on the screen for −θ.
                let turned =
                    rotate_about_center(&canvas, -theta as f32, Interpolation::Bicubic, fill);
                let (cx, cy) = (f64::from(side_w) / 2.0, f64::from(side_h) / 2.0);
                let moved = disks
                    .iter()
                    .map(|d| {
                        let (x, y) = (
                            d.x - 0.5 + f64::from(ox) - cx,
                            d.y - 0.5 + f64::from(oy) - cy,
                        );
                        RefDisk {
                            x: cx + cos * x + sin * y + 0.5,
                            y: cy - sin * x + cos * y + 0.5,
                            ..d.clone()
                        }
                    })
                    .collect();
                (turned, moved)
            }
            Variant::Halved => {
                let (half_w, half_h) = (photo.width() / 2, photo.height() / 2);
                let halved = imageops::resize(photo, half_w, half_h, FilterType::Triangle);
                let (sx, sy) = (f64::from(half_w) / w, f64::from(half_h) / h);
                let moved = disks
                    .iter()
                    .map(|d| RefDisk {
                        x: d.x * sx,
                        y: d.y * sy,
                        r: d.r * 0.5 * (sx + sy),
                        ..d.clone()
                    })
                    .collect();
                (halved, moved)
            }
            Variant::Vignetted => {
                let mut dark = photo.clone();
                for (x, y, p) in dark.enumerate_pixels_mut() {
                    let rho = ((f64::from(x) + 0.5 - VIGNETTE_CENTRE[0] * w) / w)
                        .hypot((f64::from(y) + 0.5 - VIGNETTE_CENTRE[1] * h) / h);
                    let factor = (1.0 - VIGNETTE_FALL * rho * rho).max(VIGNETTE_FLOOR);
                    for c in p.channels_mut() {
                        *c = (f64::from(*c) * factor).round() as u16;
                    }
                }
                (dark, disks.to_vec())
            }
            Variant::Softened => {
                let mut soft = imageops::blur(photo, SOFT_BLUR_PX);
                let noise = Normal::new(0.0, SOFT_NOISE * f64::from(u16::MAX))
                    .expect("a positive standard deviation");
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(SOFT_SEED);
                for p in soft.pixels_mut() {
                    for c in p.channels_mut() {
                        let v = f64::from(*c) + noise.sample(&mut rng);
                        *c = v.round().clamp(0.0, f64::from(u16::MAX)) as u16;
                    }
                }
                (soft, disks.to_vec())
            }
        }
    }
}

/// The median level of the photo's outermost rows and columns, channel by channel: the fill of a
/// rotated photo's corners.
fn border_level<P: Pixel<Subpixel = u16>>(photo: &ImageBuffer<P, Vec<u16>>) -> P {
    let (w, h) = (photo.width(), photo.height());
    let border: Vec<&P> = photo
        .enumerate_pixels()
        .filter(|(x, y, _)| *x == 0 || *y == 0 || *x + 1 == w || *y + 1 == h)
        .map(|(_, _, p)| p)
        .collect();
    let mut fill = *border[0];
    for (c, level) in fill.channels_mut().iter_mut().enumerate() {
        let mut values: Vec<u16> = border.iter().map(|p| p.channels()[c]).collect();
        values.sort_unstable();
        *level = values[values.len() / 2];
    }
    fill
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::{Luma, Rgb};

    /// A dark photo with a bright 2 × 2 spot centred at (x, y) (pixel corners, so integers).
    fn spot(w: u32, h: u32, x: u32, y: u32) -> DynamicImage {
        let img = ImageBuffer::from_fn(w, h, |px, py| {
            let on = (px == x || px + 1 == x) && (py == y || py + 1 == y);
            Luma([if on { 60000u16 } else { 1000 }])
        });
        DynamicImage::ImageLuma16(img)
    }

    /// The level-weighted centroid of the pixels well above the background (and its noise in
    /// the softened variant), pixel centres at half-integers.
    fn centroid(img: &DynamicImage) -> (f64, f64) {
        let grey = img.to_luma16();
        let (mut sx, mut sy, mut sw) = (0.0, 0.0, 0.0);
        for (x, y, p) in grey.enumerate_pixels() {
            let w = (f64::from(p[0]) - 7000.0).max(0.0);
            sx += w * (f64::from(x) + 0.5);
            sy += w * (f64::from(y) + 0.5);
            sw += w;
        }
        (sx / sw, sy / sw)
    }

    #[test]
    fn each_variant_carries_a_reference_point_to_where_the_picture_moved_it() {
        let photo = spot(90, 60, 61, 19);
        let disk = RefDisk {
            x: 61.0,
            y: 19.0,
            r: 10.0,
            ..RefDisk::default()
        };
        for variant in Variant::ALL {
            let (changed, moved) = variant.apply(&photo, std::slice::from_ref(&disk));
            let (x, y) = centroid(&changed);
            let d = (x - moved[0].x).hypot(y - moved[0].y);
            assert!(
                d < 0.3,
                "{variant:?}: spot at ({x}, {y}), reference at {:?}",
                moved[0]
            );
        }
        // The rotated spot lies above its place turned clockwise: a turn counter-clockwise on the
        // screen (y down) lifts a point right of the centre.
        let (turned, moved) = Variant::Rotated.apply(&photo, std::slice::from_ref(&disk));
        let (w, h) = (f64::from(turned.width()), f64::from(turned.height()));
        let (dx, dy) = (moved[0].x - w / 2.0, moved[0].y - h / 2.0);
        let (ux, uy) = (disk.x - 45.0, disk.y - 30.0);
        let turn = (ux * dy - uy * dx).atan2(ux * dx + uy * dy).to_degrees();
        assert!((turn + ROTATION_DEG).abs() < 2.0, "turned by {turn}°");
        assert_eq!(moved[0].r, 10.0);
        let (halved, moved) = Variant::Halved.apply(&photo, &[disk]);
        assert_eq!((halved.width(), halved.height()), (45, 30));
        assert_eq!(moved[0].r, 5.0);
    }

    #[test]
    fn the_softened_photo_has_its_noise_and_blurred_edges_and_is_written_as_a_jpeg() {
        // A step from 0.2 to 0.8 of full scale across x = 40.
        let step = DynamicImage::ImageLuma16(ImageBuffer::from_fn(80, 60, |x, _| {
            Luma([if x < 40 { 13_107u16 } else { 52_428 }])
        }));
        let (soft, _) = Variant::Softened.apply(&step, &[]);
        let grey = soft.to_luma16();
        let level = |x: u32| {
            (0..60)
                .map(|y| f64::from(grey.get_pixel(x, y)[0]))
                .sum::<f64>()
                / 60.0
        };
        // The noise on the flat side, as a fraction of full scale.
        let flat: Vec<f64> = (0..60)
            .map(|y| f64::from(grey.get_pixel(10, y)[0]) / f64::from(u16::MAX))
            .collect();
        let mean = flat.iter().sum::<f64>() / 60.0;
        let sd = (flat.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 59.0).sqrt();
        assert!((sd - SOFT_NOISE).abs() < 0.006, "noise {sd}");
        // Blurred: over the two pixels across the step the level rises by about half of it
        // (0.47 with a Gaussian of 1.5 px); sharp, it would rise by all of it.
        let rise = (level(41) - level(39)) / (52_428.0 - 13_107.0);
        assert!(rise > 0.35 && rise < 0.65, "rise over two pixels {rise}");
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("soft.jpg");
        Variant::Softened.write(&soft, &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[..2], &[0xFF, 0xD8], "a JPEG's start of image");
        assert_eq!(Variant::Softened.extension(), "jpg");
    }

    #[test]
    fn the_vignette_darkens_the_corners_and_keeps_the_lit_side() {
        let flat = DynamicImage::ImageRgb16(ImageBuffer::from_pixel(100, 100, Rgb([40000u16; 3])));
        let (dark, _) = Variant::Vignetted.apply(&flat, &[]);
        let rgb = dark.to_rgb16();
        let lit = rgb.get_pixel(30, 35)[0];
        let corner = rgb.get_pixel(99, 99)[0];
        assert!(lit > 39_900, "{lit}");
        assert!(corner < 40_000 / 2, "{corner}");
        assert!(dark.color().has_color());
    }
}
