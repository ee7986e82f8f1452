//! Pictures: decoding PNG, JPEG and TIFF files (8 or 16 bits, grey or colour, the format sniffed
//! from the bytes, not the name) into grey images of one channel, intensities as fractions of
//! full scale. Detection, the stress measures and the readers of rendered pictures all start here.

use image::DynamicImage;
use std::path::{Path, PathBuf};

/// A grey image with intensities as fractions of full scale (0 … 1), row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct GreyImage {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// Intensities.
    pub data: Vec<f32>,
}

impl GreyImage {
    /// The picture with its grey levels inverted, v → 1 − v.
    pub fn inverted(&self) -> GreyImage {
        GreyImage {
            data: self.data.iter().map(|v| 1.0 - v).collect(),
            ..self.clone()
        }
    }

    /// The centred window of at most `width` × `height` pixels.
    pub fn centre_crop(&self, width: usize, height: usize) -> GreyImage {
        let (w, h) = (width.min(self.width), height.min(self.height));
        let (c0, r0) = ((self.width - w) / 2, (self.height - h) / 2);
        let data = (r0..r0 + h)
            .flat_map(|row| self.data[row * self.width + c0..row * self.width + c0 + w].iter())
            .copied()
            .collect();
        GreyImage {
            width: w,
            height: h,
            data,
        }
    }

    /// The picture shrunk by an integer `factor`, each pixel the mean of a factor × factor
    /// block (the partial blocks of the right and bottom edges left out).
    pub fn shrunk(&self, factor: usize) -> GreyImage {
        let factor = factor.max(1);
        let (width, height) = (self.width / factor, self.height / factor);
        let mut data = vec![0.0f32; width * height];
        for row in 0..height * factor {
            let out = &mut data[(row / factor) * width..(row / factor + 1) * width];
            let line = &self.data[row * self.width..row * self.width + width * factor];
            for (k, v) in line.iter().enumerate() {
                out[k / factor] += v;
            }
        }
        let scale = 1.0 / (factor * factor) as f32;
        data.iter_mut().for_each(|v| *v *= scale);
        GreyImage {
            width,
            height,
            data,
        }
    }

    /// Reads the grey level (the luminance of a colour picture) of the picture at `path`.
    pub fn read(path: &Path) -> Result<GreyImage, PictureError> {
        Ok(channel(&read(path)?, Channel::Gray))
    }

    /// The image as 8-bit grey levels (intensities clamped to [0, 1]), to save it.
    pub fn to_luma8(&self) -> image::GrayImage {
        image::GrayImage::from_fn(self.width as u32, self.height as u32, |x, y| {
            let v = self.data[y as usize * self.width + x as usize];
            image::Luma([(v.clamp(0.0, 1.0) * 255.0).round() as u8])
        })
    }

    /// Whether the disk of radius `radius` at (x, y) lies wholly inside the image, away from
    /// its border pixels (where the stencil is not defined).
    pub fn holds_disk(&self, x: f64, y: f64, radius: f64) -> bool {
        x - radius >= 1.0
            && y - radius >= 1.0
            && x + radius <= (self.width - 1) as f64
            && y + radius <= (self.height - 1) as f64
    }

    /// The pixels (col, row) away from the image's border whose centres lie within `reach` of
    /// (x, y); none for a reach that is not positive.
    pub fn pixels_within(
        &self,
        x: f64,
        y: f64,
        reach: f64,
    ) -> impl Iterator<Item = (usize, usize)> + '_ {
        let reach = if reach > 0.0 { reach } else { 0.0 };
        let last_col = (self.width - 2) as f64;
        let last_row = (self.height - 2) as f64;
        let c0 = (x - reach - 0.5).floor().clamp(1.0, last_col) as usize;
        let c1 = (x + reach - 0.5).ceil().clamp(1.0, last_col) as usize;
        let r0 = (y - reach - 0.5).floor().clamp(1.0, last_row) as usize;
        let r1 = (y + reach - 0.5).ceil().clamp(1.0, last_row) as usize;
        (r0..=r1)
            .flat_map(move |row| (c0..=c1).map(move |col| (col, row)))
            .filter(move |&(col, row)| {
                let (dx, dy) = (col as f64 + 0.5 - x, row as f64 + 0.5 - y);
                reach > 0.0 && dx * dx + dy * dy <= reach * reach
            })
    }
}

/// Which channel of a picture to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Channel {
    /// The luminance (Rec. 709 weights) of a colour picture, or a grey picture itself.
    Gray,
    /// Red.
    Red,
    /// Green.
    Green,
    /// Blue.
    Blue,
}

/// Smallest picture side, pixels.
const MIN_SIDE: u32 = 16;

/// Why a picture cannot be read. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum PictureError {
    /// The file could not be opened or read.
    #[error("{path}: cannot open the image: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// A folder where a picture was expected.
    #[error("{0}: is a directory, not an image")]
    Directory(PathBuf),
    /// A file of zero bytes.
    #[error("{0}: empty file")]
    Empty(PathBuf),
    /// The bytes are not those of a PNG, JPEG or TIFF file, whatever the extension says.
    #[error("{0}: not an image (PNG, JPEG or TIFF expected)")]
    NotAnImage(PathBuf),
    /// The decoder failed: a truncated or corrupt file, or one too large for the memory.
    #[error("{path}: cannot decode the image (truncated or corrupt?): {message}")]
    Decode {
        /// The file.
        path: PathBuf,
        /// The decoder's error.
        message: String,
    },
    /// Fewer than [`MIN_SIDE`] pixels a side.
    #[error(
        "{path}: image of {width} × {height} pixels is too small (at least {MIN_SIDE} a side)"
    )]
    TooSmall {
        /// The file.
        path: PathBuf,
        /// Width, pixels.
        width: u32,
        /// Height, pixels.
        height: u32,
    },
}

/// Decodes the picture at `path`; the error names the file and what is wrong with it.
pub fn read(path: &Path) -> Result<DynamicImage, PictureError> {
    let meta = std::fs::metadata(path).map_err(|source| PictureError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    if meta.is_dir() {
        return Err(PictureError::Directory(path.to_path_buf()));
    }
    let bytes = std::fs::read(path).map_err(|source| PictureError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    decode(&bytes, path)
}

/// Decodes a picture from its bytes, its format sniffed from them (not from the name); `path`
/// names it in errors. The decoder may allocate at most a quarter of the memory available, so a file
/// whose header claims an enormous picture is refused instead of exhausting the machine.
pub fn decode(bytes: &[u8], path: &Path) -> Result<DynamicImage, PictureError> {
    if bytes.is_empty() {
        return Err(PictureError::Empty(path.to_path_buf()));
    }
    let format = image::guess_format(bytes)
        .ok()
        .filter(|f| {
            matches!(
                f,
                image::ImageFormat::Png | image::ImageFormat::Jpeg | image::ImageFormat::Tiff
            )
        })
        .ok_or_else(|| PictureError::NotAnImage(path.to_path_buf()))?;
    if format == image::ImageFormat::Png {
        check_png_palette(bytes, path)?;
    }
    let mut reader = image::io::Reader::with_format(std::io::Cursor::new(bytes), format);
    let mut limits = image::io::Limits::default();
    limits.max_alloc = Some((0.25 * photonet_sim::memory::available()) as u64);
    reader.limits(limits);
    let image = reader.decode().map_err(|e| PictureError::Decode {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    if image.width() < MIN_SIDE || image.height() < MIN_SIDE {
        return Err(PictureError::TooSmall {
            path: path.to_path_buf(),
            width: image.width(),
            height: image.height(),
        });
    }
    Ok(image)
}

/// Refuses a PNG whose palette (PLTE chunk) is not a whole number of RGB triples: the png crate
/// (0.17.16, and 0.18.1 by image-rs/image-png#694) panics on one instead of returning an error,
/// so the chunks are walked here first (length, type, data, CRC each; a short file ends the walk
/// and is left to the decoder to report).
fn check_png_palette(bytes: &[u8], path: &Path) -> Result<(), PictureError> {
    let mut at = 8;
    while let Some(head) = bytes.get(at..at + 8) {
        let len = u32::from_be_bytes([head[0], head[1], head[2], head[3]]) as usize;
        match &head[4..8] {
            b"PLTE" if len % 3 != 0 => {
                return Err(PictureError::Decode {
                    path: path.to_path_buf(),
                    message: format!(
                        "its palette of {len} bytes is not a whole number of RGB entries"
                    ),
                })
            }
            b"IDAT" | b"IEND" => return Ok(()),
            _ => at = at.saturating_add(12).saturating_add(len),
        }
    }
    Ok(())
}

/// `image` (8 bits per channel) as a camera saving JPEG files of `quality` (1–100) gives it
/// back: encoded, with its block artefacts and, in colour, its subsampled chroma, and decoded.
pub fn jpeg_round_trip(image: &DynamicImage, quality: u8) -> DynamicImage {
    let mut bytes = Vec::new();
    image
        .write_with_encoder(image::codecs::jpeg::JpegEncoder::new_with_quality(
            &mut bytes, quality,
        ))
        .expect("an 8-bit picture encodes to memory");
    image::load_from_memory_with_format(&bytes, image::ImageFormat::Jpeg)
        .expect("the encoder's own bytes decode")
}

/// Whether `image` holds colour: three channels that are not all equal.
pub fn has_colour(image: &DynamicImage) -> bool {
    use image::GenericImageView;
    let (width, height) = (image.width() as usize, image.height() as usize);
    image.color().has_color()
        && (0..width * height).step_by(97).any(|k| {
            let p = image.get_pixel((k % width) as u32, (k / width) as u32).0;
            p[0] != p[1] || p[1] != p[2]
        })
}

/// Added to R + G + B in [`chromaticity`], about eight grey levels a channel: the darkest
/// fringes' ratio stays bounded instead of amplifying their noise.
const CHROMATICITY_FLOOR: f32 = 0.03;

/// The chromaticity of `channel` in a colour picture, c / (R + G + B + ε) with
/// ε = [`CHROMATICITY_FLOOR`]: a ratio that a factor common to the three channels (the disks'
/// texture, uneven lighting, vignetting) leaves unchanged, while the white-light fringes, each
/// channel's at its own wavelengths, change it. `None` for a grey picture.
pub fn chromaticity(image: &DynamicImage, channel: Channel) -> Option<GreyImage> {
    if !has_colour(image) {
        return None;
    }
    let planes = [Channel::Red, Channel::Green, Channel::Blue].map(|c| self::channel(image, c));
    let grey;
    let own = match channel {
        Channel::Gray => {
            grey = self::channel(image, Channel::Gray);
            &grey
        }
        c => &planes[c as usize - 1],
    };
    let data = (0..own.data.len())
        .map(|k| {
            let sum: f32 = planes.iter().map(|p| p.data[k]).sum();
            own.data[k] / (sum + CHROMATICITY_FLOOR)
        })
        .collect();
    Some(GreyImage {
        width: own.width,
        height: own.height,
        data,
    })
}

/// One channel of `image` as intensities in [0, 1] (16-bit values kept at full precision).
pub fn channel(image: &DynamicImage, channel: Channel) -> GreyImage {
    let (width, height) = (image.width() as usize, image.height() as usize);
    let deep = !matches!(
        image.color(),
        image::ColorType::L8
            | image::ColorType::La8
            | image::ColorType::Rgb8
            | image::ColorType::Rgba8
    );
    let data: Vec<f32> = match (channel, deep) {
        (Channel::Gray, false) => image
            .to_luma8()
            .into_raw()
            .into_iter()
            .map(|v| v as f32 / 255.0)
            .collect(),
        (Channel::Gray, true) => image
            .to_luma16()
            .into_raw()
            .into_iter()
            .map(|v| v as f32 / 65535.0)
            .collect(),
        (c, false) => {
            let k = c as usize - 1;
            image
                .to_rgb8()
                .pixels()
                .map(|p| p.0[k] as f32 / 255.0)
                .collect()
        }
        (c, true) => {
            let k = c as usize - 1;
            image
                .to_rgb16()
                .pixels()
                .map(|p| p.0[k] as f32 / 65535.0)
                .collect()
        }
    };
    GreyImage {
        width,
        height,
        data,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A colour picture whose every pixel is `base` times a factor that varies across it.
    fn textured(base: [f32; 3]) -> DynamicImage {
        let rgb = image::RgbImage::from_fn(40, 30, |x, _| {
            let factor = 0.6 + 0.4 * (x as f32 / 39.0);
            image::Rgb(base.map(|c| (c * factor * 255.0).round() as u8))
        });
        DynamicImage::ImageRgb8(rgb)
    }

    #[test]
    fn chromaticity_ignores_a_factor_common_to_the_channels_and_sees_a_change_of_colour() {
        let teal = textured([0.3, 0.9, 0.8]);
        let chroma = chromaticity(&teal, Channel::Green).expect("a colour picture");
        let grey = channel(&teal, Channel::Gray);
        let spread = |v: &[f32]| {
            let (lo, hi) = v
                .iter()
                .fold((f32::MAX, f32::MIN), |(a, b), &x| (a.min(x), b.max(x)));
            hi - lo
        };
        // The luminance follows the factor (0.6 to 1); the chromaticity stays within the
        // quantization's and the floor's reach.
        assert!(spread(&grey.data) > 0.25);
        assert!(spread(&chroma.data) < 0.02, "{}", spread(&chroma.data));
        // A fringe's colour (more red, less green) moves it.
        let purple = chromaticity(&textured([0.8, 0.3, 0.8]), Channel::Green).unwrap();
        assert!(chroma.data[0] - purple.data[0] > 0.2);
        // A grey picture has none.
        let plain =
            DynamicImage::ImageLuma8(image::GrayImage::from_pixel(20, 20, image::Luma([90])));
        assert!(chromaticity(&plain, Channel::Green).is_none());
    }
}
