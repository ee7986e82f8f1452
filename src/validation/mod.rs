//! The image pipeline against rendered packings whose truth is known (`photonet validate`).
//!
//! A case is a simulated packing (the simulator's frictional disks, monodisperse or the
//! bidisperse mixture, compressed to ρ = 0.86), rendered with noise, blur and uneven lighting
//! at a given number of pixels per diameter and quantized to the camera's bit depth. Two
//! packings are made per case: the first calibrates G² against force, the second is measured,
//! so the Spearman correlation is judged in a linear range the measured packing did not choose.
//! A detected disk matches the true disk nearest to it when their centres are closer than half
//! the true radius; each true disk is matched at most once.

pub mod ensemble;
pub mod look;

use crate::analysis::network::{Network, SideRule, SpanRule};
use crate::analysis::sweep::{self, Levels};
use crate::detect::contacts::ContactRule;
use crate::detect::disks::{RadiusRange, Region};
use crate::detect::{DetectSettings, PictureKind};
use crate::frame::Frame;
use crate::picture::Channel;
use crate::picture::GreyImage;
use crate::pipeline::{self, analyse, Analysed, Settings};
use crate::stress::calibration::{self, Calibration, DiskSample, MeasureSettings};
use crate::stress::inversion::Optics;
use crate::stress::StressSettings;
use photonet_sim::params::{NamedSystem, Params};
use photonet_sim::protocol::{Observer, Run, SimError};
use photonet_sim::render::camera::{self, Camera, Rendered};
use photonet_sim::render::optics::Polariscope;
use photonet_sim::render::white_light::WhiteLight;
use serde::Serialize;
use std::collections::HashSet;
use std::path::Path;

/// Why a case could not be run.
#[derive(Debug, thiserror::Error)]
pub enum ValidationError {
    /// The case's numbers are out of range.
    #[error(transparent)]
    Setting(#[from] photonet_sim::params::InvalidSetting),
    /// The packing's simulation failed.
    #[error(transparent)]
    Simulation(#[from] SimError),
    /// Detection found nothing.
    #[error(transparent)]
    Detection(#[from] crate::detect::DetectError),
    /// A frame cannot be analysed.
    #[error(transparent)]
    Analysis(#[from] crate::analysis::AnalysisError),
    /// A frame could not be written.
    #[error(transparent)]
    Frame(#[from] photonet_sim::frame::FrameError),
    /// A picture could not be written.
    #[error("{path}: cannot write: {message}")]
    Write {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        message: String,
    },
    /// The case gave nothing to measure.
    #[error("{0}")]
    Empty(&'static str),
    /// A folder of kept packings belongs to another case, or a kept packing cannot be read.
    #[error("{path}: {message}")]
    Kept {
        /// The file.
        path: std::path::PathBuf,
        /// What is wrong with it.
        message: String,
    },
}

/// How a rendering's pictures reach the pipeline.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Pictures {
    /// Two grey pictures: bright field for the disks, polarized for the fringes.
    #[default]
    TwoPictures,
    /// One colour picture, the bright field in its red channel and the fringes in its green one
    /// (8 bits, as a colour camera writes it), split again by the pipeline's channel reader.
    Rgb,
    /// One colour photograph of a light-field polariscope in white light
    /// ([`photonet_sim::render::white_light`]: tinted, outlined disks on a bright background,
    /// coloured fringes), 8 bits: the disks are found on its grey levels by `--picture auto`,
    /// the forces read off its green channel with optics measured on the photograph, as on a
    /// real one.
    WhiteLight,
}

impl Pictures {
    fn is_two_pictures(&self) -> bool {
        *self == Pictures::TwoPictures
    }

    /// The channel the stress is read from.
    pub fn stress_channel(self) -> Channel {
        match self {
            Pictures::WhiteLight => Channel::Green,
            _ => Channel::Gray,
        }
    }
}

/// One validation case.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Case {
    /// Pixels per mean diameter.
    pub px_per_d: f64,
    /// Diameter ratio of the bidisperse mixture (1 = monodisperse).
    pub size_ratio: f64,
    /// Wall length of the simulated box, mean diameters.
    pub l: usize,
    /// Seed of the packings and of the camera noise.
    pub seed: u64,
    /// Fringes at the centre of a disk carrying the mean force as a diametral pair (sets the
    /// material's fringe value).
    pub fringes: f64,
    /// G² margin, pixels (`None`: `photonet detect`'s default).
    pub margin_px: Option<f64>,
    /// Packing fraction of the rendered packings.
    pub rho: f64,
    /// The bright field's face inset, pixels ([`Camera::face_inset_px`]).
    pub face_inset_px: f64,
    /// The pictures are saved as 8-bit JPEG files of this quality (1–100) and read back
    /// (`None`: lossless, at the camera's bit depth).
    pub jpeg_quality: Option<u8>,
    /// How the pictures reach the pipeline (left out of the JSON for two pictures).
    #[serde(skip_serializing_if = "Pictures::is_two_pictures")]
    pub pictures: Pictures,
    /// The disks' texture, a of [`Camera::texture`] (left out of the JSON when 0).
    #[serde(skip_serializing_if = "is_zero")]
    pub texture: f64,
    /// The texture's correlation length ℓ, pixels ([`Camera::texture_px`]; `None`: the
    /// renderer's default).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub texture_px: Option<f64>,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// How well the pipeline did on one case.
#[derive(Clone, Debug, Serialize)]
pub struct Metrics {
    /// The case.
    pub case: Case,
    /// True disks in the measured image.
    pub true_disks: usize,
    /// Disks the pipeline kept.
    pub detected: usize,
    /// Detected disks matched to a true one.
    pub matched: usize,
    /// matched / true_disks.
    pub recall: f64,
    /// matched / detected.
    pub precision: f64,
    /// Root-mean-square centre error of matched disks, pixels.
    pub centre_rms_px: f64,
    /// Root-mean-square radius error of matched disks, pixels, against the radius of the face
    /// the bright field shows (the true radius less [`Case::face_inset_px`]).
    pub radius_rms_px: f64,
    /// Mean radius error (detected − face) of matched disks, pixels.
    pub radius_bias_px: f64,
    /// The calibration fitted on the first packing.
    pub calibration: Calibration,
    /// Spearman correlation of the G²-derived force and the true force over the measured
    /// packing's disks inside the calibration's linear range.
    pub spearman: f64,
    /// Disks in that range.
    pub spearman_disks: usize,
    /// The same over every disk not cut by the image edge, saturated ones included.
    pub spearman_all: f64,
    /// Spearman correlation of the disk's mean G² (times r², as the calibration before contact
    /// shares) and the true force over the disks of `spearman`: what the shares add.
    pub spearman_g2: f64,
    /// Spearman correlation of the fitted total normal force and the true force over the matched
    /// disks not cut by the image edge that were fitted (`photonet detect --optics`).
    pub spearman_fitted: f64,
    /// Disks of `spearman_fitted`.
    pub fitted_disks: usize,
    /// Spearman correlation of the fitted and true normal forces of the true contacts found
    /// between two fitted disks.
    pub contact_spearman_fitted: f64,
    /// [`Metrics::f_span`] of the image frame with fitted forces.
    pub f_span_fitted: f64,
    /// True contacts between matched disks that were found.
    pub contact_recall: f64,
    /// Contacts found between matched disks that are true.
    pub contact_precision: f64,
    /// The largest F̄ at which the frame still has a spanning cluster, true frame and image
    /// frame: the one-frame stand-in for the ensemble's f_p (where half the realizations span),
    /// which one frame cannot give.
    pub f_span: [f64; 2],
    /// S_max of the true frame and of the image frame.
    pub s_max: [f64; 2],
    /// F̄ at S_max, true and image.
    pub f_at_s_max: [f64; 2],
}

/// The camera of the validation: the renderer's defaults (noise, 0.7 px blur, 15% lighting
/// gradient, 8 bits) at the case's resolution and fringe value; for a white-light photograph,
/// a light-field polariscope (parallel polarizers, [`LIGHT_FIELD_BACKGROUND`] between disks)
/// with the renderer's white-light colours.
pub fn camera(case: &Case, frame: &Frame) -> Result<Camera, ValidationError> {
    let fringe_value = camera::one_fringe_value(frame)
        .ok_or(ValidationError::Empty("a packing without forces"))?
        / case.fringes;
    Ok(Camera {
        optics: Optics {
            fringe_value,
            ..look_camera(case).optics
        },
        ..look_camera(case)
    })
}

/// The level between disks in a light-field polariscope's photograph, fraction of full scale.
pub const LIGHT_FIELD_BACKGROUND: f64 = 0.95;

/// The camera of a case before its fringe value is known.
fn look_camera(case: &Case) -> Camera {
    let base = Camera {
        px_per_d: case.px_per_d,
        face_inset_px: case.face_inset_px,
        texture: case.texture,
        texture_px: case.texture_px.unwrap_or(Camera::DEFAULT.texture_px),
        ..Camera::DEFAULT
    };
    match case.pictures {
        Pictures::WhiteLight => Camera {
            optics: Optics {
                polariscope: Polariscope::BrightField,
                background: LIGHT_FIELD_BACKGROUND,
                ..base.optics
            },
            white_light: Some(WhiteLight::DEFAULT),
            ..base
        },
        _ => base,
    }
}

/// A rendering as the pipeline receives it.
pub struct Delivered {
    /// The picture the disks are found on.
    pub bright: GreyImage,
    /// The picture the stress is read from.
    pub polar: GreyImage,
    /// Whether `bright` is a bright-field partner of `polar`.
    pub partner: bool,
    /// The colour picture both were read from, if one was.
    pub colour: Option<image::DynamicImage>,
}

impl Delivered {
    /// Creates `dir` and writes bright.png and polar.png there (8 bits), and colour.png when
    /// the case delivered one.
    pub fn write(&self, dir: &Path) -> Result<(), ValidationError> {
        std::fs::create_dir_all(dir).map_err(|e| write_failed(dir, e))?;
        for (name, image) in [("bright.png", &self.bright), ("polar.png", &self.polar)] {
            let path = dir.join(name);
            image
                .to_luma8()
                .save(&path)
                .map_err(|e| write_failed(&path, e))?;
        }
        if let Some(colour) = &self.colour {
            let path = dir.join("colour.png");
            colour.save(&path).map_err(|e| write_failed(&path, e))?;
        }
        Ok(())
    }
}

/// The rendering `r` by camera `cam` as the case delivers it.
pub fn deliver(r: &Rendered, cam: &Camera, case: &Case) -> Delivered {
    let jpeg = case.jpeg_quality;
    let (w, h) = (r.width, r.height);
    let from_colour =
        |colour: image::DynamicImage, channels: [Channel; 2], partner: bool| Delivered {
            bright: crate::picture::channel(&colour, channels[0]),
            polar: crate::picture::channel(&colour, channels[1]),
            partner,
            colour: Some(colour),
        };
    match (case.pictures, &r.white) {
        (Pictures::Rgb, _) => {
            let empty = vec![0.0; r.polar.len()];
            let colour = colour_photograph([&r.bright, &r.polar, &empty], (w, h), jpeg);
            from_colour(colour, [Channel::Red, Channel::Green], true)
        }
        (Pictures::WhiteLight, Some([red, green, blue])) => {
            let colour = colour_photograph([red, green, blue], (w, h), jpeg);
            let stress = Pictures::WhiteLight.stress_channel();
            from_colour(colour, [Channel::Gray, stress], false)
        }
        _ => Delivered {
            bright: photograph(r.bright.clone(), w, h, cam.bits, jpeg),
            polar: photograph(r.polar.clone(), w, h, cam.bits, jpeg),
            partner: true,
            colour: None,
        },
    }
}

/// Three planes packed into one 8-bit RGB picture, as a colour camera writes it, saved as a JPEG
/// of quality `jpeg` and read back when set.
fn colour_photograph(
    planes: [&[f32]; 3],
    (width, height): (usize, usize),
    jpeg: Option<u8>,
) -> image::DynamicImage {
    let byte = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    let pixels: Vec<u8> = (0..planes[0].len())
        .flat_map(|k| planes.map(|p| byte(p[k])))
        .collect();
    let rgb = image::RgbImage::from_raw(width as u32, height as u32, pixels)
        .expect("the buffer holds width × height pixels");
    let picture = image::DynamicImage::ImageRgb8(rgb);
    match jpeg {
        Some(quality) => crate::picture::jpeg_round_trip(&picture, quality),
        None => picture,
    }
}

/// Checks a case's numbers before any work; returns the bytes it will need at most (its packing,
/// two renderings and the pipeline's images, about three times one rendering).
pub fn check_case(case: &Case) -> Result<f64, ValidationError> {
    let params = Params {
        size_ratio: case.size_ratio,
        vc: 1e-3,
        rho_end: case.rho,
        ..Params::named(NamedSystem::MonoFrictional, case.l)
    };
    params.check()?;
    let cam = look_camera(case);
    cam.check()?;
    let side = case.l as f64;
    let domain = photonet_sim::frame::Domain {
        x0: 0.0,
        y0: 0.0,
        x1: side,
        y1: side,
    };
    Ok(params.memory_bytes() + 3.0 * camera::memory_bytes(&domain, &cam))
}

/// Keeps the one frame a run writes.
struct Keep(Option<Frame>);

impl Observer for Keep {
    fn frame(&mut self, _index: usize, frame: Frame) -> Result<(), SimError> {
        self.0 = Some(frame);
        Ok(())
    }
}

/// The default packing fraction of the validation's packings.
pub const RHO: f64 = 0.86;

/// A frictional packing compressed to `rho` at 40 v0 (the demo's speed).
pub fn packing(size_ratio: f64, l: usize, rho: f64, seed: u64) -> Result<Frame, ValidationError> {
    let params = Params {
        size_ratio,
        vc: 1e-3,
        rho_end: rho,
        ..Params::named(NamedSystem::MonoFrictional, l)
    };
    let mut keep = Keep(None);
    Run::new(params, &[rho], seed, 0)?.advance(&mut keep)?;
    keep.0
        .ok_or(ValidationError::Empty("the compression wrote no frame"))
}

/// The size classes of a case, ±10% around each true radius in pixels.
pub fn classes(case: &Case) -> Vec<RadiusRange> {
    let p = Params {
        size_ratio: case.size_ratio,
        ..Params::named(NamedSystem::MonoFrictional, case.l)
    };
    let diameters = if case.size_ratio > 1.0 {
        let (s, l) = p.bidisperse_diameters();
        vec![s, l]
    } else {
        vec![1.0]
    };
    diameters
        .into_iter()
        .map(|d| {
            let r = 0.5 * d * case.px_per_d;
            RadiusRange {
                min: 0.9 * r,
                max: 1.1 * r,
            }
        })
        .collect()
}

/// The pipeline's settings for a case, fitting the forces with `optics` when given. A white-light
/// photograph is not the renderer's one-wavelength picture: its disks are found by `auto`, and
/// only the fringe value of `optics` is used, the rest measured on the photograph.
pub fn settings(case: &Case, calibration: Option<Calibration>, optics: Option<Optics>) -> Settings {
    let classes = classes(case);
    let smallest = crate::detect::disks::smallest_diameter(&classes);
    let white_light = case.pictures == Pictures::WhiteLight;
    let (picture, optics, optics_from_picture) = if white_light {
        (PictureKind::Auto, None, optics.map(|o| o.fringe_value))
    } else {
        (PictureKind::BrightField, optics, None)
    };
    Settings {
        detect: DetectSettings {
            classes: classes.clone(),
            region: Region::LargestCluster,
            picture,
            contacts: ContactRule::defaults(&classes),
        },
        stress: StressSettings {
            margin_px: case
                .margin_px
                .or(calibration.as_ref().map(|c| c.settings.margin_px))
                .unwrap_or_else(|| crate::stress::default_margin_px(smallest)),
            widen_to_rim_band: case.margin_px.is_none() && calibration.is_none(),
            calibration,
            optics,
            optics_from_picture,
        },
    }
}

/// `values` as the camera writes them: quantized to `bits`, or with `jpeg` saved as an 8-bit
/// JPEG of that quality and read back.
pub fn photograph(
    values: Vec<f32>,
    width: usize,
    height: usize,
    bits: u8,
    jpeg: Option<u8>,
) -> GreyImage {
    let Some(quality) = jpeg else {
        return quantize(values, width, height, bits);
    };
    let bytes = values
        .iter()
        .map(|&v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)
        .collect();
    let grey = image::GrayImage::from_raw(width as u32, height as u32, bytes)
        .expect("the buffer holds width × height pixels");
    let saved = crate::picture::jpeg_round_trip(&image::DynamicImage::ImageLuma8(grey), quality);
    crate::picture::channel(&saved, Channel::Gray)
}

/// `values` quantized to `bits` as the camera writes them.
pub fn quantize(values: Vec<f32>, width: usize, height: usize, bits: u8) -> GreyImage {
    let full = ((1u32 << bits) - 1) as f32;
    GreyImage {
        width,
        height,
        data: values
            .into_iter()
            .map(|v| (v.clamp(0.0, 1.0) * full).round() / full)
            .collect(),
    }
}

/// A rendered packing run through the pipeline.
pub struct Trial {
    /// The truth, in pixels.
    pub truth: Frame,
    /// The pictures the pipeline read.
    pub pictures: Delivered,
    /// What the pipeline made of it.
    pub analysed: Analysed,
}

impl Trial {
    /// Writes the pictures ([`Delivered::write`]), overlay.png, truth/ and detected/ into `dir`.
    pub fn write(&self, dir: &Path) -> Result<(), ValidationError> {
        self.pictures.write(dir)?;
        let path = dir.join("overlay.png");
        crate::detect::overlay::draw(
            &self.pictures.bright,
            &self.analysed.found.detection,
            &self.analysed.found.contacts,
            &self.analysed.frame.meta.domain,
        )
        .save(&path)
        .map_err(|e| write_failed(&path, e))?;
        self.truth.write(&dir.join("truth"))?;
        self.analysed.frame.write(&dir.join("detected"))?;
        Ok(())
    }
}

/// The error of a file that could not be written.
fn write_failed(path: &Path, error: impl std::fmt::Display) -> ValidationError {
    ValidationError::Write {
        path: path.to_path_buf(),
        message: error.to_string(),
    }
}

/// Renders `frame` and runs the pipeline on its bright-field and polarized images.
pub fn render_and_analyse(
    frame: &Frame,
    case: &Case,
    seed: u64,
    calibration: Option<Calibration>,
) -> Result<Trial, ValidationError> {
    let cam = camera(case, frame)?;
    let r = camera::render(frame, &cam, seed);
    let pictures = deliver(&r, &cam, case);
    let analysed = analyse(
        &pictures.bright,
        &pictures.polar,
        pictures.partner,
        &settings(case, calibration, None),
        |_| Default::default(),
    )?;
    Ok(Trial {
        truth: r.truth,
        pictures,
        analysed,
    })
}

/// For each detected disk, the index of the true disk it matches.
pub fn match_disks(truth: &Frame, analysed: &Analysed) -> Vec<Option<usize>> {
    let p = &truth.particles;
    let mut taken = vec![false; p.len()];
    analysed
        .found
        .detection
        .disks
        .iter()
        .map(|d| {
            let c = d.circle;
            let best = (0..p.len())
                .filter(|&k| !taken[k])
                .map(|k| (k, (p.x[k] - c.x).hypot(p.y[k] - c.y)))
                .filter(|&(k, dist)| dist < 0.5 * p.r[k])
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(k, _)| k);
            if let Some(k) = best {
                taken[k] = true;
            }
            best
        })
        .collect()
}

/// (the largest F̄ with a spanning cluster, S_max, F̄ at S_max) of one frame over the default
/// levels.
pub(crate) fn percolation_summary(frame: &Frame) -> Result<[f64; 3], ValidationError> {
    let net = Network::from_frame(frame, SideRule::DEFAULT)?;
    let levels = Levels::default();
    let stats = sweep::sweep(&net, &levels, SpanRule::Any);
    let fp = (0..levels.count)
        .rev()
        .find(|&k| stats[k].spanning > 0)
        .map_or(0.0, |k| levels.value(k));
    let (k_max, s_max) = stats
        .iter()
        .enumerate()
        .map(|(k, s)| (k, s.mean_cluster_size()))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((0, 0.0));
    Ok([fp, s_max, levels.value(k_max)])
}

/// The normal force of every contact of `frame`, by its pair of particles (smaller index first).
pub fn normal_forces(frame: &Frame) -> std::collections::HashMap<(usize, usize), f64> {
    let c = &frame.contacts;
    c.i.iter()
        .zip(&c.j)
        .zip(&c.normal)
        .map(|((&i, &j), &f)| ((i.min(j), i.max(j)), f))
        .collect()
}

/// Runs one case; with `keep`, the measured packing's images and frames are written there.
pub fn run_case(case: &Case, keep: Option<&Path>) -> Result<Metrics, ValidationError> {
    // Calibration on a first packing, with the true positions' matches.
    let train = packing(case.size_ratio, case.l, case.rho, case.seed.wrapping_mul(2))?;
    let Trial {
        truth, analysed, ..
    } = render_and_analyse(&train, case, case.seed, None)?;
    let samples: Vec<DiskSample> = match_disks(&truth, &analysed)
        .iter()
        .enumerate()
        .filter_map(|(d, m)| {
            let k = (*m)?;
            let disk = &analysed.found.detection.disks[d];
            (!disk.edge).then(|| DiskSample {
                force: truth.particles.force[k],
                shares: analysed.forces.shares[d].sums.clone(),
                radius_px: disk.circle.r,
            })
        })
        .collect();
    let measure = MeasureSettings::new(analysed.forces.margin_px, case.pictures.stress_channel());
    let cal = calibration::calibrate(&samples, measure).ok_or(ValidationError::Empty(
        "too few matched disks to calibrate G² on the first packing",
    ))?;

    let test = packing(
        case.size_ratio,
        case.l,
        case.rho,
        case.seed.wrapping_mul(2) + 1,
    )?;
    let trial = render_and_analyse(&test, case, case.seed + 1, Some(cal.clone()))?;
    if let Some(dir) = keep {
        trial.write(dir)?;
    }
    // The same detection with the contact forces fitted under the camera's optics.
    let optics = camera(case, &test)?.pixel_optics();
    let fitted = pipeline::measure(
        trial.analysed.found.clone(),
        &trial.pictures.polar,
        &settings(case, Some(cal.clone()), Some(optics)).stress,
        Default::default(),
    );
    let fitted_frame = fitted.frame;
    let fits = fitted.forces.fits.unwrap_or_default();
    let Trial {
        truth, analysed, ..
    } = trial;
    let matches = match_disks(&truth, &analysed);
    let p = &truth.particles;
    let disks = &analysed.found.detection.disks;
    let matched = matches.iter().flatten().count();
    let (mut centre2, mut radius2, mut radius1) = (0.0, 0.0, 0.0);
    for (d, m) in matches.iter().enumerate() {
        if let Some(k) = *m {
            let c = disks[d].circle;
            centre2 += (c.x - p.x[k]).powi(2) + (c.y - p.y[k]).powi(2);
            let face = p.r[k] - case.face_inset_px;
            radius2 += (c.r - face).powi(2);
            radius1 += c.r - face;
        }
    }
    let in_range: Vec<(f64, f64, f64)> = matches
        .iter()
        .enumerate()
        .filter_map(|(d, m)| {
            let k = (*m)?;
            let f = p.force[k];
            (!disks[d].edge && f >= cal.linear_range[0] && f <= cal.linear_range[1]).then(|| {
                let r = disks[d].circle.r;
                (
                    f,
                    analysed.frame.particles.force[d],
                    analysed.forces.g2[d] * r * r,
                )
            })
        })
        .collect();
    let (f, g): (Vec<f64>, Vec<f64>) = in_range.iter().map(|r| (r.0, r.1)).unzip();
    let g2: Vec<f64> = in_range.iter().map(|r| r.2).collect();
    let (ff, fg): (Vec<f64>, Vec<f64>) = matches
        .iter()
        .enumerate()
        .filter_map(|(d, m)| {
            let k = (*m)?;
            fits[d].as_ref().map(|fit| (p.force[k], fit.total()))
        })
        .unzip();
    let (fa, ga): (Vec<f64>, Vec<f64>) = matches
        .iter()
        .enumerate()
        .filter_map(|(d, m)| {
            let k = (*m)?;
            (!disks[d].edge).then(|| (p.force[k], analysed.frame.particles.force[d]))
        })
        .unzip();

    // Contacts, compared between matched disks only.
    let to_truth = |d: usize| matches[d];
    let true_set: HashSet<(usize, usize)> = truth
        .contacts
        .i
        .iter()
        .zip(&truth.contacts.j)
        .map(|(&i, &j)| (i.min(j), i.max(j)))
        .collect();
    let mut matched_truth = vec![false; p.len()];
    for k in matches.iter().flatten() {
        matched_truth[*k] = true;
    }
    let true_between: Vec<&(usize, usize)> = true_set
        .iter()
        .filter(|(i, j)| matched_truth[*i] && matched_truth[*j])
        .collect();
    let found: HashSet<(usize, usize)> = analysed
        .found
        .contacts
        .iter()
        .filter_map(|c| {
            let (a, b) = (to_truth(c.i)?, to_truth(c.j)?);
            Some((a.min(b), a.max(b)))
        })
        .collect();
    let hits = found.intersection(&true_set).count();
    // Fitted normal forces of the contacts found that are true, against the true ones.
    let true_fn = normal_forces(&truth);
    let fc = &fitted_frame.contacts;
    let (cf_true, cf_fit): (Vec<f64>, Vec<f64>) =
        fc.i.iter()
            .zip(&fc.j)
            .zip(&fc.normal)
            .filter_map(|((&i, &j), &f)| {
                let (a, b) = (to_truth(i)?, to_truth(j)?);
                let both = fits[i].is_some() && fits[j].is_some();
                both.then(|| true_fn.get(&(a.min(b), a.max(b))).map(|&t| (t, f)))
                    .flatten()
            })
            .unzip();
    let [fp_t, s_t, f_t] = percolation_summary(&truth)?;
    let [fp_i, s_i, f_i] = percolation_summary(&analysed.frame)?;
    let [fp_fit, ..] = percolation_summary(&fitted_frame)?;
    let ratio = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    Ok(Metrics {
        case: *case,
        true_disks: p.len(),
        detected: disks.len(),
        matched,
        recall: ratio(matched, p.len()),
        precision: ratio(matched, disks.len()),
        centre_rms_px: (centre2 / matched.max(1) as f64).sqrt(),
        radius_rms_px: (radius2 / matched.max(1) as f64).sqrt(),
        radius_bias_px: radius1 / matched.max(1) as f64,
        calibration: cal,
        spearman: calibration::spearman(&f, &g),
        spearman_disks: f.len(),
        spearman_all: calibration::spearman(&fa, &ga),
        spearman_g2: calibration::spearman(&f, &g2),
        spearman_fitted: calibration::spearman(&ff, &fg),
        fitted_disks: ff.len(),
        contact_spearman_fitted: calibration::spearman(&cf_true, &cf_fit),
        f_span_fitted: fp_fit,
        contact_recall: ratio(hits, true_between.len()),
        contact_precision: ratio(hits, found.len()),
        f_span: [fp_t, fp_i],
        s_max: [s_t, s_i],
        f_at_s_max: [f_t, f_i],
    })
}

/// The targets a case must meet (`photonet validate` and the tests hold these).
pub struct Targets;

impl Targets {
    /// Detection recall and precision.
    pub const DETECTION: f64 = 0.995;
    /// Centre RMS error, pixels.
    pub const CENTRE_PX: f64 = 0.25;
    /// Radius RMS error, pixels.
    pub const RADIUS_PX: f64 = 0.3;
    /// Spearman correlation of G² and force in the linear range.
    pub const SPEARMAN: f64 = 0.95;
    /// Contact recall and precision.
    pub const CONTACTS: f64 = 0.95;
}

/// Which targets `m` misses.
pub fn misses(m: &Metrics) -> Vec<String> {
    let mut out = Vec::new();
    let mut check = |ok: bool, what: String| {
        if !ok {
            out.push(what);
        }
    };
    check(
        m.recall >= Targets::DETECTION,
        format!("recall {:.4}", m.recall),
    );
    check(
        m.precision >= Targets::DETECTION,
        format!("precision {:.4}", m.precision),
    );
    check(
        m.centre_rms_px <= Targets::CENTRE_PX,
        format!("centre RMS {:.3} px", m.centre_rms_px),
    );
    check(
        m.radius_rms_px <= Targets::RADIUS_PX,
        format!("radius RMS {:.3} px", m.radius_rms_px),
    );
    check(
        m.spearman >= Targets::SPEARMAN,
        format!("Spearman {:.3}", m.spearman),
    );
    check(
        m.contact_recall >= Targets::CONTACTS,
        format!("contact recall {:.3}", m.contact_recall),
    );
    check(
        m.contact_precision >= Targets::CONTACTS,
        format!("contact precision {:.3}", m.contact_precision),
    );
    out
}
