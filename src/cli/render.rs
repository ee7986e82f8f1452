//! `photonet render FRAME... --out DIR`: synthetic photoelastic and bright-field images of frames.

use super::analyze::find_frames;
use super::output::OutputDir;
use super::progress;
use super::values::PolariscopeArg;
use anyhow::{bail, Context};
use clap::Args;
use image::{ImageBuffer, Luma, Rgb};
use photonet_sim::frame::Frame;
use photonet_sim::memory;
use photonet_sim::render::camera::{self, Camera, Rendered};
use photonet_sim::render::optics::Optics;
use photonet_sim::render::white_light::WhiteLight;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// The renderer's defaults, which the flags show.
const DEFAULT: Camera = Camera::DEFAULT;
const WHITE: WhiteLight = WhiteLight::DEFAULT;

/// Arguments of `photonet render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Frame directories, or roots searched recursively (the simulator's output root keeps its
    /// folder structure under --out).
    #[arg(required = true, value_name = "FRAMES")]
    pub frames: Vec<PathBuf>,
    /// Output root: one folder per frame with polar.png, bright.png (color.png, white.png when
    /// asked for), network.png (the contact forces drawn on the same pixels), truth/,
    /// render.json and optics.json (the optics in pixel units, for `photonet detect --optics`).
    #[arg(long, default_value = "rendered")]
    pub out: PathBuf,
    /// Pixels per frame length unit (per mean diameter for simulator frames).
    #[arg(long, default_value_t = DEFAULT.px_per_d)]
    pub px_per_d: f64,
    /// Samples per pixel side.
    #[arg(long, default_value_t = DEFAULT.optics.supersample)]
    pub supersample: usize,
    /// Gaussian point-spread function, standard deviation in pixels (0 = none).
    #[arg(long, default_value_t = DEFAULT.optics.blur_px)]
    pub blur_px: f64,
    /// Material fringe value f_σ: stress difference per fringe, in the frame's force per length
    /// (m g / d_ave for simulator frames). Default, per frame: the value at which a disk carrying
    /// the frame's mean total force as a diametral pair (F = ⟨force⟩/2) shows one fringe at its
    /// centre, f_σ = 8F/(π d̄) — real images of moderately loaded packings look like that.
    #[arg(long)]
    pub fringe_value: Option<f64>,
    /// Polariscope of the photoelastic image.
    #[arg(long, value_enum, default_value_t = DEFAULT.optics.polariscope.into())]
    pub polariscope: PolariscopeArg,
    /// Polariscope intensity I0, fraction of full scale.
    #[arg(long, default_value_t = DEFAULT.optics.intensity)]
    pub intensity: f64,
    /// Light leaking through crossed polarizers inside disks, fraction of full scale.
    #[arg(long, default_value_t = DEFAULT.optics.light_leak)]
    pub light_leak: f64,
    /// Photoelastic image level between disks, fraction of full scale.
    #[arg(long, default_value_t = DEFAULT.optics.background)]
    pub background: f64,
    /// Bright-field level inside disks, fraction of full scale.
    #[arg(long, default_value_t = DEFAULT.disk_level)]
    pub disk_level: f64,
    /// Bright-field level in the gaps between disks, fraction of full scale.
    #[arg(long, default_value_t = DEFAULT.gap_level)]
    pub gap_level: f64,
    /// Uneven lighting: relative growth of the illumination from top-left to bottom-right.
    #[arg(long, default_value_t = DEFAULT.lighting_gradient)]
    pub lighting_gradient: f64,
    /// Gaussian read noise, standard deviation as a fraction of full scale.
    #[arg(long, default_value_t = DEFAULT.read_noise)]
    pub read_noise: f64,
    /// Photons at full scale for shot noise (0 = none).
    #[arg(long, default_value_t = DEFAULT.full_well)]
    pub full_well: f64,
    /// Bits per channel: 8 or 16.
    #[arg(long, default_value_t = DEFAULT.bits)]
    pub bits: u8,
    /// Also write color.png: red the bright-field image, green the photoelastic one.
    #[arg(long)]
    pub color: bool,
    /// Margin around the domain, frame length units.
    #[arg(long, default_value_t = DEFAULT.margin)]
    pub margin: f64,
    /// Point loads are spread over this distance from their contact point, pixels.
    #[arg(long, default_value_t = DEFAULT.optics.contact_blur_px)]
    pub contact_blur_px: f64,
    /// Parallax of a lens that is not telecentric, t/H: each disk's faces appear offset by this
    /// times its distance from the picture's centre, and the bright field shows both.
    #[arg(long, default_value_t = DEFAULT.parallax)]
    pub parallax: f64,
    /// The bright field shows each disk's face inset from its edge by this, pixels (a dark
    /// band at the rim, as a chamfered or roughly cut disk's side refracts the light away).
    #[arg(long, default_value_t = DEFAULT.face_inset_px)]
    pub face_inset_px: f64,
    /// The polarized picture shows a ring this bright (fraction of full scale) just inside each
    /// disk's rim, as a dark-field photo's bright rims (0: none).
    #[arg(long, default_value_t = DEFAULT.rim_glow)]
    pub rim_glow: f64,
    /// Width of that ring, pixels.
    #[arg(long, default_value_t = DEFAULT.rim_glow_px)]
    pub rim_glow_px: f64,
    /// Also write white.png: a colour camera's photograph of the polariscope in white light,
    /// each channel's fringes at its own wavelengths, disks tinted and outlined. With
    /// `--polariscope bright-field --background 0.95` it looks like a light-field colour
    /// polariscope's photo.
    #[arg(long)]
    pub white_light: bool,
    /// White light: the lamp's level per channel, R,G,B (fraction of full scale).
    #[arg(long, value_delimiter = ',', requires = "white_light",
          default_values_t = WHITE.illuminant)]
    pub illuminant: Vec<f64>,
    /// White light: the disk material's transmission per channel, R,G,B.
    #[arg(long, value_delimiter = ',', requires = "white_light",
          default_values_t = WHITE.tint)]
    pub tint: Vec<f64>,
    /// White light: width of each disk's darker outline inside its rim, over which it fades
    /// softly back to the disk's light, pixels.
    #[arg(long, requires = "white_light", default_value_t = WHITE.outline_px)]
    pub outline_px: f64,
    /// White light: the fraction of the disk's light its outline passes at the rim.
    #[arg(long, requires = "white_light", default_value_t = WHITE.outline_level)]
    pub outline_level: f64,
    /// The disks' texture (scratches, mottling): every level inside a disk is multiplied by
    /// 1 + a ξ, ξ a smooth Gaussian random field of unit variance; a, this (0: none).
    #[arg(long, default_value_t = DEFAULT.texture)]
    pub texture: f64,
    /// The texture's correlation length, pixels (the standard deviation of the Gaussian that
    /// smooths white noise into ξ).
    #[arg(long, default_value_t = DEFAULT.texture_px)]
    pub texture_px: f64,
    /// Seed of the noise; each frame mixes it with its path below the root.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

impl RenderArgs {
    /// The checked camera.
    pub fn camera(&self) -> anyhow::Result<Camera> {
        let cam = Camera {
            px_per_d: self.px_per_d,
            optics: Optics {
                fringe_value: self.fringe_value.unwrap_or(DEFAULT.optics.fringe_value),
                polariscope: self.polariscope.into(),
                intensity: self.intensity,
                light_leak: self.light_leak,
                background: self.background,
                blur_px: self.blur_px,
                contact_blur_px: self.contact_blur_px,
                supersample: self.supersample,
            },
            disk_level: self.disk_level,
            gap_level: self.gap_level,
            lighting_gradient: self.lighting_gradient,
            read_noise: self.read_noise,
            full_well: self.full_well,
            bits: self.bits,
            color: self.color,
            margin: self.margin,
            parallax: self.parallax,
            parallax_centre_px: None,
            face_inset_px: self.face_inset_px,
            rim_glow: self.rim_glow,
            rim_glow_px: self.rim_glow_px,
            texture: self.texture,
            texture_px: self.texture_px,
            white_light: match self.white_light {
                true => Some(WhiteLight {
                    illuminant: three("--illuminant", &self.illuminant)?,
                    tint: three("--tint", &self.tint)?,
                    outline_px: self.outline_px,
                    outline_level: self.outline_level,
                }),
                false => None,
            },
        };
        cam.check()?;
        Ok(cam)
    }
}

/// The red, green and blue values of a flag.
fn three(flag: &str, values: &[f64]) -> anyhow::Result<[f64; 3]> {
    match values {
        &[r, g, b] => Ok([r, g, b]),
        _ => bail!("{flag} takes three values R,G,B, got {values:?}"),
    }
}

/// A stable 64-bit hash of a path (FNV-1a; written out because the standard library's hasher
/// may change between Rust versions, and the noise must not).
fn path_hash(path: &str) -> u64 {
    path.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The default fringe value of `frame` ([`camera::one_fringe_value`]).
fn auto_fringe_value(frame: &Frame) -> anyhow::Result<f64> {
    camera::one_fringe_value(frame).context("no force in the frame: give --fringe-value")
}

/// Quantises intensities in [0, 1] to `bits`.
fn quantise(values: &[f32], bits: u8) -> Vec<u16> {
    let top = if bits == 8 { 255.0 } else { 65535.0 };
    values
        .iter()
        .map(|v| (v.clamp(0.0, 1.0) * top).round() as u16)
        .collect()
}

/// Writes one grey image.
fn save_grey(path: &Path, values: &[f32], w: usize, h: usize, bits: u8) -> anyhow::Result<()> {
    let q = quantise(values, bits);
    let result = if bits == 8 {
        let data: Vec<u8> = q.iter().map(|&v| v as u8).collect();
        ImageBuffer::<Luma<u8>, _>::from_raw(w as u32, h as u32, data)
            .context("image size")?
            .save(path)
    } else {
        ImageBuffer::<Luma<u16>, _>::from_raw(w as u32, h as u32, q)
            .context("image size")?
            .save(path)
    };
    result.with_context(|| format!("cannot write {}", path.display()))
}

/// Writes an RGB image of three planes.
fn save_rgb(path: &Path, planes: [&[f32]; 3], r: &Rendered, bits: u8) -> anyhow::Result<()> {
    let [red, green, blue] = planes.map(|p| quantise(p, bits));
    let data: Vec<u16> = (0..red.len())
        .flat_map(|k| [red[k], green[k], blue[k]])
        .collect();
    let (w, h) = (r.width as u32, r.height as u32);
    let result = if bits == 8 {
        let data: Vec<u8> = data.iter().map(|&v| v as u8).collect();
        ImageBuffer::<Rgb<u8>, _>::from_raw(w, h, data)
            .context("image size")?
            .save(path)
    } else {
        ImageBuffer::<Rgb<u16>, _>::from_raw(w, h, data)
            .context("image size")?
            .save(path)
    };
    result.with_context(|| format!("cannot write {}", path.display()))
}

/// Renders one frame into `target` (replaced whole, written in a temporary folder first; a
/// folder that photonet did not write is refused).
pub fn render_one(
    frame: &Frame,
    source: &Path,
    cam: &Camera,
    seed: u64,
    target: &Path,
) -> anyhow::Result<()> {
    let tmp = OutputDir::new(target, &[source.to_path_buf()], "render")?;
    let image = camera::render(frame, cam, seed);
    save_grey(
        &tmp.path().join("polar.png"),
        &image.polar,
        image.width,
        image.height,
        cam.bits,
    )?;
    save_grey(
        &tmp.path().join("bright.png"),
        &image.bright,
        image.width,
        image.height,
        cam.bits,
    )?;
    if cam.color {
        let empty = vec![0.0; image.polar.len()];
        let planes = [&image.bright[..], &image.polar[..], &empty[..]];
        save_rgb(&tmp.path().join("color.png"), planes, &image, cam.bits)?;
    }
    if let Some([red, green, blue]) = &image.white {
        let planes = [&red[..], &green[..], &blue[..]];
        save_rgb(&tmp.path().join("white.png"), planes, &image, cam.bits)?;
    }
    image.truth.write(&tmp.path().join("truth"))?;
    crate::plot::draw_network(
        &image.truth,
        image.width as u32,
        image.height as u32,
        &tmp.path().join("network.png"),
    )?;
    let settings = serde_json::json!({
        "camera": cam,
        "seed": seed,
        "source": source.display().to_string(),
        "width": image.width,
        "height": image.height,
        "pixel_mapping": "x_px = (x - x_min) * px_per_d, y_px = (y_max - y) * px_per_d; pixel (c, r) covers [c, c+1) x [r, r+1)",
        "x_min": frame.meta.domain.x0 - cam.margin,
        "y_max": frame.meta.domain.y1 + cam.margin,
    });
    std::fs::write(
        tmp.path().join("render.json"),
        serde_json::to_string_pretty(&settings)? + "\n",
    )
    .context("cannot write render.json")?;
    let optics = cam.pixel_optics();
    std::fs::write(
        tmp.path().join("optics.json"),
        serde_json::to_string_pretty(&optics)? + "\n",
    )
    .context("cannot write optics.json")?;
    tmp.commit()?;
    Ok(())
}

/// Renders every frame, keeping the folder structure below each root.
pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    let cam = args.camera()?;
    photonet_sim::output::check_apart(&args.out, &args.frames)?;
    // (frame, output folder, path relative to the output root: it seeds the noise).
    let mut jobs: Vec<(PathBuf, PathBuf, String)> = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for root in &args.frames {
        for frame in find_frames(std::slice::from_ref(root))? {
            if !seen.insert(frame.canonicalize()?) {
                continue;
            }
            let rel = match frame.strip_prefix(root) {
                Ok(r) if !r.as_os_str().is_empty() => r.to_path_buf(),
                _ => PathBuf::from(frame.file_name().unwrap_or(frame.as_os_str())),
            };
            if let Some(other) = jobs.iter().find(|j| j.2 == rel.display().to_string()) {
                bail!(
                    "{} and {} would both be rendered to {}: render them into separate --out folders",
                    other.0.display(),
                    frame.display(),
                    args.out.join(&rel).display()
                );
            }
            jobs.push((frame, args.out.join(&rel), rel.display().to_string()));
        }
    }
    let threads = rayon::current_num_threads().min(jobs.len());
    let bar = progress::bar(jobs.len(), "rendering");
    let failures: Vec<String> = jobs
        .par_iter()
        .filter_map(|(source, target, rel)| {
            let result = Frame::read(source)
                .map_err(anyhow::Error::from)
                .and_then(|frame| {
                    memory::check(
                        || {
                            format!(
                                "rendering at {} px per length unit ({} at a time)",
                                cam.px_per_d, threads
                            )
                        },
                        threads as f64 * camera::memory_bytes(&frame.meta.domain, &cam),
                    )?;
                    let seed = args.seed ^ path_hash(rel);
                    let mut cam = cam;
                    if args.fringe_value.is_none() {
                        cam.optics.fringe_value = auto_fringe_value(&frame)?;
                    }
                    render_one(&frame, source, &cam, seed, target)
                });
            bar.inc(1);
            result.err().map(|e| {
                let message = format!("{}: {}", source.display(), super::error_text(&e));
                bar.suspend(|| eprintln!("error: {message}"));
                message
            })
        })
        .collect();
    bar.finish_and_clear();
    if !failures.is_empty() {
        bail!(
            "{} of {} frames could not be rendered",
            failures.len(),
            jobs.len()
        );
    }
    println!(
        "rendered {} frames ({:.0} px per length unit) under {}",
        jobs.len(),
        cam.px_per_d,
        args.out.display()
    );
    Ok(())
}
