//! Reading pictures: PNG, JPEG or TIFF, 8 or 16 bits, grey or colour, one channel at a time.

use crate::stress::g2::GreyImage;
use anyhow::{bail, Context};
use image::DynamicImage;
use std::path::Path;

/// Which channel of a picture to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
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

/// Decodes the picture at `path`; the error names the file and what is wrong with it.
pub fn read(path: &Path) -> anyhow::Result<DynamicImage> {
    let meta = std::fs::metadata(path)
        .with_context(|| format!("{}: cannot open the image", path.display()))?;
    if meta.is_dir() {
        bail!("{}: is a directory, not an image", path.display());
    }
    if meta.len() == 0 {
        bail!("{}: empty file", path.display());
    }
    let mut head = [0u8; 16];
    let read = std::fs::File::open(path)
        .and_then(|mut f| std::io::Read::read(&mut f, &mut head))
        .with_context(|| format!("{}: cannot open the image", path.display()))?;
    if image::guess_format(&head[..read]).is_err() {
        bail!(
            "{}: not an image (PNG, JPEG or TIFF expected)",
            path.display()
        );
    }
    let reader = image::io::Reader::open(path)
        .and_then(|r| r.with_guessed_format())
        .with_context(|| format!("{}: cannot open the image", path.display()))?;
    let image = reader.decode().map_err(|e| {
        anyhow::anyhow!(
            "{}: cannot decode the image (truncated or corrupt?): {e}",
            path.display()
        )
    })?;
    if image.width() < MIN_SIDE || image.height() < MIN_SIDE {
        bail!(
            "{}: image of {} × {} pixels is too small (at least {MIN_SIDE} a side)",
            path.display(),
            image.width(),
            image.height()
        );
    }
    Ok(image)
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
