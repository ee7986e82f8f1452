//! The camera: turns the stress field of a frame into polarized and bright-field images.

use super::optics::{gaussian_weights, Optics, Polariscope};
use super::stress::{principal_difference, DiskLoads, Load};
use super::white_light::WhiteLight;
use crate::frame::{Column, Domain, Frame, Units, Wall};
use crate::params::InvalidSetting;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Poisson, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Every setting of the camera, with its optics. Intensities are fractions of full scale.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    /// Pixels per frame length unit (per d_ave for simulator frames).
    pub px_per_d: f64,
    /// The polariscope and lens, with the material fringe value f_σ in the frame's force per
    /// length ([`Camera::pixel_optics`] gives it per pixel).
    pub optics: Optics,
    /// Bright-field image: level inside disks.
    pub disk_level: f64,
    /// Bright-field image: level in the gaps between disks (darker than the disks).
    pub gap_level: f64,
    /// Uneven lighting: the illumination grows linearly by this fraction from the image's
    /// top-left to its bottom-right corner.
    pub lighting_gradient: f64,
    /// Standard deviation of Gaussian read noise.
    pub read_noise: f64,
    /// Photons at full scale for Poisson shot noise (0 = none).
    pub full_well: f64,
    /// 8 or 16 bits per channel.
    pub bits: u8,
    /// Also write an RGB image: red the bright-field image, green the photoelastic one.
    pub color: bool,
    /// Margin around the domain, frame length units.
    pub margin: f64,
    /// Parallax of a lens that is not telecentric, k = t/H (disk thickness over the camera's
    /// height): a disk's faces appear offset by **u** = k (**c** − **p**₀), **p**₀ the
    /// parallax's centre ([`Camera::parallax_centre_px`]), about its mid-plane at **c**. The
    /// bright-field image shows the disk's silhouette, the convex hull of both faces, with each
    /// face's edge a dark line [`FACE_EDGE_PX`] wide (it refracts the light away), so that
    /// neighbours whose silhouettes overlap stay apart; the polarized image shows the
    /// mid-plane; the white-light photograph shows the disk where the light crosses both
    /// faces, its outline below the nearer face's rim, and the rest of its silhouette as dark
    /// as the outline at the rim (the side wall refracts the light away). 0: telecentric.
    #[serde(default)]
    pub parallax: f64,
    /// **p**₀ of the parallax, pixels (x right, y down; `None`: the picture's centre).
    #[serde(default)]
    pub parallax_centre_px: Option<[f64; 2]>,
    /// Bright-field image: each disk's face shows inset from its edge by this, pixels (light
    /// meeting the disk's side near its rim, a chamfer or a rough cut, is refracted away), so
    /// that touching disks show a dark line twice this wide between them (0: faces reach the
    /// edges).
    #[serde(default)]
    pub face_inset_px: f64,
    /// Polarized image: a ring this bright (fraction of full scale) added just inside each
    /// disk's rim, light its side scatters past the analyser (the bright rims of a dark-field
    /// photo, which show every disk, loaded or not; 0: none).
    #[serde(default)]
    pub rim_glow: f64,
    /// Width of the rim's ring, pixels.
    #[serde(default)]
    pub rim_glow_px: f64,
    /// Also a colour photograph of the polariscope in white light, with these colours (`None`:
    /// none).
    #[serde(default)]
    pub white_light: Option<WhiteLight>,
    /// The disks' texture (scratches, mottling, dust on the material): every level inside a
    /// disk, in each picture, is multiplied by 1 + a ξ, ξ a Gaussian random field of zero mean
    /// and unit variance correlated over [`Camera::texture_px`], a this amplitude (0: none).
    /// For a level I it adds G² = ½ a² I² ⟨|∇ξ|²⟩ = ½ a² I² / ℓ² to a disk.
    #[serde(default)]
    pub texture: f64,
    /// ℓ, the texture's correlation length: ξ is white noise blurred by a Gaussian of this
    /// standard deviation, so that ⟨ξ(x) ξ(x + r)⟩ = exp(−r²/(4ℓ²)); pixels.
    #[serde(default = "default_texture_px")]
    pub texture_px: f64,
}

fn default_texture_px() -> f64 {
    Camera::DEFAULT.texture_px
}

impl Default for Camera {
    fn default() -> Self {
        Camera::DEFAULT
    }
}

impl Camera {
    /// The renderer's defaults: 40 px per diameter, a dark-field polariscope, 0.7 px blur, 8
    /// bits with read and shot noise, 15% uneven lighting.
    pub const DEFAULT: Camera = Camera {
        px_per_d: 40.0,
        optics: Optics {
            fringe_value: 50.0,
            polariscope: Polariscope::DarkField,
            intensity: 0.85,
            light_leak: 0.06,
            background: 0.03,
            blur_px: 0.7,
            contact_blur_px: 1.0,
            supersample: 2,
        },
        disk_level: 0.8,
        gap_level: 0.12,
        lighting_gradient: 0.15,
        read_noise: 0.005,
        full_well: 4000.0,
        bits: 8,
        color: false,
        margin: 0.5,
        parallax: 0.0,
        parallax_centre_px: None,
        face_inset_px: 0.0,
        rim_glow: 0.0,
        rim_glow_px: 2.0,
        white_light: None,
        texture: 0.0,
        texture_px: 2.0,
    };

    /// The optics with the fringe value per pixel (force per pixel, stresses in pixels), as
    /// `optics.json` holds them for the force inversion.
    pub fn pixel_optics(&self) -> Optics {
        Optics {
            fringe_value: self.optics.fringe_value / self.px_per_d,
            ..self.optics
        }
    }

    /// Checks every setting; the message names it.
    pub fn check(&self) -> Result<(), InvalidSetting> {
        self.check_ranges().map_err(InvalidSetting)
    }

    fn check_ranges(&self) -> Result<(), String> {
        self.optics.check().map_err(|e| e.0)?;
        for (name, v) in [
            ("disk-level", self.disk_level),
            ("gap-level", self.gap_level),
            ("rim-glow", self.rim_glow),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(format!("{name} = {v}: must lie in [0, 1]"));
            }
        }
        if !(self.px_per_d > 0.5 && self.px_per_d <= 1000.0) {
            return Err(format!(
                "px-per-d = {}: must lie in (0.5, 1000]",
                self.px_per_d
            ));
        }
        if self.bits != 8 && self.bits != 16 {
            return Err(format!("bits = {}: must be 8 or 16", self.bits));
        }
        for (name, v) in [
            ("lighting-gradient", self.lighting_gradient),
            ("read-noise", self.read_noise),
            ("full-well", self.full_well),
            ("margin", self.margin),
            ("parallax", self.parallax),
            ("face-inset-px", self.face_inset_px),
            ("rim-glow-px", self.rim_glow_px),
            ("texture", self.texture),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(format!("{name} = {v}: must be ≥ 0"));
            }
        }
        if let Some(w) = &self.white_light {
            w.check()?;
        }
        if !(self.texture_px >= 0.5 && self.texture_px <= 50.0) {
            return Err(format!(
                "texture-px = {}: must lie in [0.5, 50] pixels",
                self.texture_px
            ));
        }
        if self.face_inset_px >= 0.25 * self.px_per_d {
            return Err(format!(
                "face-inset-px = {}: must be under a quarter of px-per-d ({})",
                self.face_inset_px, self.px_per_d
            ));
        }
        Ok(())
    }
}

/// The fringe value f_σ = 8F/(π d̄) with F = ⟨force⟩/2, at which a disk carrying the frame's
/// mean total force as a diametral pair shows one fringe at its centre; `None` without forces.
pub fn one_fringe_value(frame: &Frame) -> Option<f64> {
    let p = &frame.particles;
    let mean = p.force.iter().sum::<f64>() / p.len() as f64;
    (mean > 0.0).then(|| 8.0 * (mean / 2.0) / (PI * frame.mean_diameter()))
}

/// Images of one frame, as intensities in [0, 1], row-major, and the frame in pixel units.
#[derive(Clone, Debug)]
pub struct Rendered {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// The photoelastic (polarized) image.
    pub polar: Vec<f32>,
    /// The bright-field image of the same packing.
    pub bright: Vec<f32>,
    /// With [`Camera::white_light`], the white-light photograph's red, green and blue planes.
    pub white: Option<[Vec<f32>; 3]>,
    /// The frame in pixel coordinates (x right, y down).
    pub truth: Frame,
}

/// The rim loads of every particle of `frame`, from its contacts and wall contacts.
///
/// A particle–particle contact (i, j) with normal **n** = (**r**_i − **r**_j)/r_ij and
/// **t** = (−n_y, n_x) pushes i with fn **n** + ft **t** at its rim point facing j, and j with the
/// opposite force at its rim point facing i. A wall contact with a contact point **c** (the
/// simulator's `cx`, `cy`: its walls are rows of disks) pushes with fn **n** + ft **t** at the
/// rim point facing **c**, **n** = (**r**_i − **c**)/|**r**_i − **c**|; without one the wall is
/// flat: **n** is its inward normal, at the rim point facing it.
pub fn loads(frame: &Frame) -> Vec<DiskLoads> {
    let p = &frame.particles;
    let mut disks: Vec<DiskLoads> =
        p.r.iter()
            .map(|&r| DiskLoads {
                radius: r,
                loads: Vec::new(),
            })
            .collect();
    let mut push = |k: usize, n: [f64; 2], normal: f64, tangential: f64| {
        let t = [-n[1], n[0]];
        disks[k].loads.push(Load {
            angle: (-n[1]).atan2(-n[0]),
            force: [
                normal * n[0] + tangential * t[0],
                normal * n[1] + tangential * t[1],
            ],
        });
    };
    let unit = |d: [f64; 2]| {
        let len = d[0].hypot(d[1]);
        (len > 0.0).then(|| [d[0] / len, d[1] / len])
    };
    let c = &frame.contacts;
    for k in 0..c.len() {
        let (i, j) = (c.i[k], c.j[k]);
        if let Some(n) = unit([p.x[i] - p.x[j], p.y[i] - p.y[j]]) {
            push(i, n, c.normal[k], c.tangential[k]);
            // j is pushed by −f = fn (−n) + ft (−t), and −t is the tangent of −n.
            push(j, [-n[0], -n[1]], c.normal[k], c.tangential[k]);
        }
    }
    if let Some(w) = &frame.walls {
        let point = Column::find(&w.extra, "cx").zip(Column::find(&w.extra, "cy"));
        for k in 0..w.particle.len() {
            let i = w.particle[k];
            let flat = match w.wall[k] {
                Wall::Left => [1.0, 0.0],
                Wall::Right => [-1.0, 0.0],
                Wall::Bottom => [0.0, 1.0],
                Wall::Top => [0.0, -1.0],
            };
            let n = point
                .and_then(|(cx, cy)| unit([p.x[i] - cx.values[k], p.y[i] - cy.values[k]]))
                .unwrap_or(flat);
            push(i, n, w.normal[k], w.tangential[k]);
        }
    }
    disks
}

/// Width of a face's edge line in a picture with parallax, pixels.
pub const FACE_EDGE_PX: f64 = 1.0;

/// A uniform grid over the particles for finding the disk under a point.
struct DiskGrid {
    x0: f64,
    y0: f64,
    cell: f64,
    nx: usize,
    ny: usize,
    start: Vec<u32>,
    members: Vec<u32>,
}

impl DiskGrid {
    /// The grid of `frame`'s disks, each listed in every cell within `reach` of its circle.
    fn new(frame: &Frame, reach: f64) -> DiskGrid {
        let p = &frame.particles;
        let r_max = p.r.iter().copied().fold(0.0, f64::max) + reach;
        let cell = 2.0 * r_max;
        let Domain { x0, y0, x1, y1 } = p.bounding_box();
        let (x0, y0, x1, y1) = (x0 - reach, y0 - reach, x1 + reach, y1 + reach);
        let nx = ((x1 - x0) / cell) as usize + 1;
        let ny = ((y1 - y0) / cell) as usize + 1;
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
        for k in 0..p.len() {
            // Every cell the disk's bounding box touches holds it.
            let r = p.r[k] + reach;
            let (cx0, cx1) = (
                ((p.x[k] - r - x0) / cell) as usize,
                ((p.x[k] + r - x0) / cell) as usize,
            );
            let (cy0, cy1) = (
                ((p.y[k] - r - y0) / cell) as usize,
                ((p.y[k] + r - y0) / cell) as usize,
            );
            for cy in cy0..=cy1.min(ny - 1) {
                for cx in cx0..=cx1.min(nx - 1) {
                    lists[cy * nx + cx].push(k as u32);
                }
            }
        }
        let mut start = vec![0u32];
        let mut members = Vec::new();
        for l in lists {
            members.extend(l);
            start.push(members.len() as u32);
        }
        DiskGrid {
            x0,
            y0,
            cell,
            nx,
            ny,
            start,
            members,
        }
    }

    /// The disks listed in the cell of (x, y).
    fn near(&self, x: f64, y: f64) -> impl Iterator<Item = usize> + '_ {
        let (fx, fy) = ((x - self.x0) / self.cell, (y - self.y0) / self.cell);
        let cell = (fx >= 0.0 && fy >= 0.0)
            .then_some((fx as usize, fy as usize))
            .filter(|&(cx, cy)| cx < self.nx && cy < self.ny)
            .map(|(cx, cy)| cy * self.nx + cx);
        let members = cell.map_or(&self.members[..0], |c| {
            &self.members[self.start[c] as usize..self.start[c + 1] as usize]
        });
        members.iter().map(|&k| k as usize)
    }

    /// The disk containing (x, y), if any.
    fn find(&self, frame: &Frame, x: f64, y: f64) -> Option<usize> {
        let p = &frame.particles;
        self.near(x, y)
            .find(|&k| (x - p.x[k]).powi(2) + (y - p.y[k]).powi(2) < p.r[k] * p.r[k])
    }

    /// Whether the bright field shows a disk at (x, y), the disks' faces at **c** ± **u**/2, **u**
    /// = k (**c** − `centre`): inside a silhouette (within r − `inset` of the segment between
    /// the faces' centres) and on no face's edge (within `edge` of its rim).
    fn in_silhouette(
        &self,
        frame: &Frame,
        (x, y): (f64, f64),
        (k, centre): (f64, [f64; 2]),
        edge: f64,
        inset: f64,
    ) -> bool {
        let p = &frame.particles;
        let mut inside = false;
        for i in self.near(x, y) {
            let half = [
                0.5 * k * (p.x[i] - centre[0]),
                0.5 * k * (p.y[i] - centre[1]),
            ];
            let (dx, dy) = (x - p.x[i], y - p.y[i]);
            let on_edge = [1.0, -1.0].iter().any(|side| {
                let d = (dx - side * half[0]).hypot(dy - side * half[1]);
                (d - p.r[i]).abs() < 0.5 * edge
            });
            if on_edge {
                return false;
            }
            let len2 = half[0] * half[0] + half[1] * half[1];
            let t = if len2 > 0.0 {
                ((dx * half[0] + dy * half[1]) / len2).clamp(-1.0, 1.0)
            } else {
                0.0
            };
            let face = p.r[i] - inset;
            inside |= (dx - t * half[0]).powi(2) + (dy - t * half[1]).powi(2) < face * face;
        }
        inside
    }
}

/// What white light meets at a point of a picture with parallax.
enum Faces {
    /// Both faces of disk k, the given depth (frame units) below the nearer face's rim: the
    /// light crosses the disk.
    Through(usize, f64),
    /// Disk k's silhouette but not both faces: its side wall refracts the light away.
    Side,
    /// No disk.
    Outside,
}

impl DiskGrid {
    /// What white light meets at (x, y) with the disks' faces at **c** ± **u**/2, **u** =
    /// k (**c** − `centre`) ([`Camera::parallax`]).
    fn faces(&self, frame: &Frame, (x, y): (f64, f64), lens: (f64, [f64; 2])) -> Faces {
        let p = &frame.particles;
        let (k, centre) = lens;
        for i in self.near(x, y) {
            let half = [
                0.5 * k * (p.x[i] - centre[0]),
                0.5 * k * (p.y[i] - centre[1]),
            ];
            let (dx, dy) = (x - p.x[i], y - p.y[i]);
            let far = (dx - half[0])
                .hypot(dy - half[1])
                .max((dx + half[0]).hypot(dy + half[1]));
            if far < p.r[i] {
                return Faces::Through(i, p.r[i] - far);
            }
        }
        if self.in_silhouette(frame, (x, y), lens, 0.0, 0.0) {
            Faces::Side
        } else {
            Faces::Outside
        }
    }
}

/// Bytes a rendering of `domain` allocates: about 24 per pixel (the polarized and bright-field
/// images as f32, their quantised copies, the colour image and the encoder's buffers; 12
/// measured at 16 Mpx without colour), 24 more for a white-light photograph's three planes
/// and their copies, and 8 for a texture field and its blur.
pub fn memory_bytes(domain: &Domain, cam: &Camera) -> f64 {
    let side = |len: f64| (len + 2.0 * cam.margin) * cam.px_per_d + 1.0;
    let white = if cam.white_light.is_some() { 24.0 } else { 0.0 };
    let texture = if cam.texture > 0.0 { 8.0 } else { 0.0 };
    (24.0 + white + texture) * side(domain.width()) * side(domain.height())
}

/// The image's extent in frame coordinates: (x_min, y_max, width px, height px).
fn extent(domain: &Domain, cam: &Camera) -> (f64, f64, usize, usize) {
    let x_min = domain.x0 - cam.margin;
    let y_max = domain.y1 + cam.margin;
    let width = ((domain.width() + 2.0 * cam.margin) * cam.px_per_d).ceil() as usize;
    let height = ((domain.height() + 2.0 * cam.margin) * cam.px_per_d).ceil() as usize;
    (x_min, y_max, width, height)
}

/// Renders `frame`; noise is drawn from `seed`.
pub fn render(frame: &Frame, cam: &Camera, seed: u64) -> Rendered {
    let (x_min, y_max, width, height) = extent(&frame.meta.domain, cam);
    let s = cam.px_per_d;
    let disks: Vec<_> = loads(frame).iter().map(|d| d.prepare()).collect();
    // The picture's centre, frame units, and the farthest a silhouette reaches past its disk.
    let [cx, cy] = cam
        .parallax_centre_px
        .unwrap_or([0.5 * width as f64, 0.5 * height as f64]);
    let centre = [x_min + cx / s, y_max - cy / s];
    let farthest = cx.max(width as f64 - cx).hypot(cy.max(height as f64 - cy));
    let reach = 0.5 * cam.parallax * farthest / s;
    let grid = DiskGrid::new(frame, reach);
    let optics = cam.optics;
    let r_min = optics.contact_blur_px / s;
    let rim_glow = cam.rim_glow_px / s;
    let ss = optics.supersample;
    let weight = 1.0 / (ss * ss) as f64;
    let mut polar = vec![0f32; width * height];
    let mut bright = vec![0f32; width * height];
    // The white light's planes interleaved per pixel while drawn (one placeholder value per
    // row without it).
    let white_row_len = if cam.white_light.is_some() {
        3 * width
    } else {
        1
    };
    let mut white = vec![0f32; white_row_len * height];
    let texture = (cam.texture > 0.0)
        .then(|| texture_field(width, height, cam.texture_px, seed ^ TEXTURE_SEEDS));
    polar
        .par_chunks_mut(width)
        .zip(bright.par_chunks_mut(width))
        .zip(white.par_chunks_mut(white_row_len))
        .enumerate()
        .for_each(|(row, ((polar_row, bright_row), white_row))| {
            for col in 0..width {
                let textured = texture.as_ref().map_or(1.0, |t| {
                    (1.0 + cam.texture * t[row * width + col] as f64).max(0.0)
                });
                let (mut pol, mut bri) = (0.0, 0.0);
                let mut colour = [0.0; 3];
                for a in 0..ss {
                    for b in 0..ss {
                        let px = col as f64 + (b as f64 + 0.5) / ss as f64;
                        let py = row as f64 + (a as f64 + 0.5) / ss as f64;
                        let (x, y) = (x_min + px / s, y_max - py / s);
                        let inside = grid.find(frame, x, y);
                        let p = &frame.particles;
                        let order_at = |k: usize| {
                            let (dx, dy) = (x - p.x[k], y - p.y[k]);
                            optics.fringe_order(principal_difference(
                                disks[k].stress([dx, dy], r_min),
                            ))
                        };
                        let mid_plane = inside
                            .map(|k| (k, order_at(k), p.r[k] - (x - p.x[k]).hypot(y - p.y[k])));
                        pol += match mid_plane {
                            Some((_, order, from_rim)) => {
                                let glow = if from_rim < rim_glow {
                                    cam.rim_glow
                                } else {
                                    0.0
                                };
                                textured * (optics.level(order) + glow)
                            }
                            None => optics.background,
                        };
                        if let Some(w) = &cam.white_light {
                            let seen = if cam.parallax > 0.0 {
                                grid.faces(frame, (x, y), (cam.parallax, centre))
                            } else {
                                match mid_plane {
                                    Some((k, _, from_rim)) => Faces::Through(k, from_rim),
                                    None => Faces::Outside,
                                }
                            };
                            let c = match seen {
                                Faces::Through(k, depth) => {
                                    let order = match mid_plane {
                                        Some((m, order, _)) if m == k => order,
                                        _ => order_at(k),
                                    };
                                    w.disk(&optics, order, depth * s).map(|v| textured * v)
                                }
                                Faces::Side => w.disk(&optics, 0.0, 0.0).map(|v| textured * v),
                                Faces::Outside => w.background(&optics),
                            };
                            (0..3).for_each(|i| colour[i] += c[i]);
                        }
                        let lit = if cam.parallax > 0.0 || cam.face_inset_px > 0.0 {
                            let edge = if cam.parallax > 0.0 {
                                FACE_EDGE_PX / s
                            } else {
                                0.0
                            };
                            let lens = (cam.parallax, centre);
                            grid.in_silhouette(frame, (x, y), lens, edge, cam.face_inset_px / s)
                        } else {
                            inside.is_some()
                        };
                        bri += if lit {
                            textured * cam.disk_level
                        } else {
                            cam.gap_level
                        };
                    }
                }
                let light = 1.0
                    + cam.lighting_gradient
                        * ((col as f64 / width as f64 + row as f64 / height as f64) * 0.5 - 0.5);
                polar_row[col] = (pol * weight * light) as f32;
                bright_row[col] = (bri * weight * light) as f32;
                if cam.white_light.is_some() {
                    for (i, v) in colour.iter().enumerate() {
                        white_row[3 * col + i] = (v * weight * light) as f32;
                    }
                }
            }
        });
    let mut white = cam.white_light.map(|_| {
        std::array::from_fn::<_, 3, _>(|i| white.iter().skip(i).step_by(3).copied().collect())
    });
    let planes = [&mut polar, &mut bright]
        .into_iter()
        .chain(white.iter_mut().flat_map(|w| w.iter_mut()));
    for (k, image) in planes.enumerate() {
        if optics.blur_px > 0.0 {
            blur(image, width, height, optics.blur_px);
        }
        // Polarized and bright field draw from seeds 2 seed and 2 seed + 1, the white light's
        // planes from streams of their own.
        let plane_seed = if k < 2 {
            seed.wrapping_mul(2).wrapping_add(k as u64)
        } else {
            (seed ^ WHITE_LIGHT_SEEDS).wrapping_add(k as u64)
        };
        add_noise(image, width, cam, plane_seed);
    }
    Rendered {
        width,
        height,
        polar,
        bright,
        white,
        truth: in_pixels(frame, x_min, y_max, s),
    }
}

/// Mixed into the seed of the texture, so that it draws apart from the pictures' noise.
const TEXTURE_SEEDS: u64 = 0x5851_f42d_4c95_7f2d;

/// ξ of [`Camera::texture`] over the picture's pixels: white Gaussian noise blurred by a
/// Gaussian of standard deviation `correlation_px` and scaled to unit variance over the picture.
fn texture_field(width: usize, height: usize, correlation_px: f64, seed: u64) -> Vec<f32> {
    let mut field = vec![0f32; width * height];
    per_row_streams(&mut field, width, seed, |line, rng| {
        for v in line.iter_mut() {
            let g: f64 = StandardNormal.sample(rng);
            *v = g as f32;
        }
    });
    blur(&mut field, width, height, correlation_px);
    let n = field.len() as f64;
    let mean = field.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
    let var = field
        .iter()
        .map(|&v| (f64::from(v) - mean).powi(2))
        .sum::<f64>()
        / n;
    let scale = if var > 0.0 { 1.0 / var.sqrt() } else { 0.0 };
    field
        .iter_mut()
        .for_each(|v| *v = ((f64::from(*v) - mean) * scale) as f32);
    field
}

/// Mixed into the seed of the white light's noise, so that its planes draw apart from the grey
/// pictures of this seed and of any other.
const WHITE_LIGHT_SEEDS: u64 = 0x9e37_79b9_7f4a_7c15;

/// The frame in pixel coordinates: x_px = (x − x_min)s, y_px = (y_max − y)s, r_px = r s. The y
/// flip reverses the tangential forces' sign and swaps the names of the walls at y0 and y1 (the
/// frame's top wall is the truth frame's `bottom`, its y0 side). With x_min = 0 and s = 1 it is
/// its own inverse: it turns a picture's frame (y down) of height y_max into one that
/// [`render`], with one pixel per unit and no margin, draws back onto the same pixels.
pub fn in_pixels(frame: &Frame, x_min: f64, y_max: f64, s: f64) -> Frame {
    let mut t = frame.clone();
    let p = &mut t.particles;
    for k in 0..p.len() {
        p.x[k] = (p.x[k] - x_min) * s;
        p.y[k] = (y_max - p.y[k]) * s;
        p.r[k] *= s;
    }
    p.extra
        .retain(|c| c.name != "fx" && c.name != "fy" && c.name != "torque");
    contact_points_to_pixels(&mut t.contacts.extra, x_min, y_max, s);
    for ft in t.contacts.tangential.iter_mut() {
        *ft = -*ft;
    }
    if let Some(w) = &mut t.walls {
        contact_points_to_pixels(&mut w.extra, x_min, y_max, s);
        // A reflection reverses every tangent t = (−n_y, n_x).
        for ft in w.tangential.iter_mut() {
            *ft = -*ft;
        }
        for wall in w.wall.iter_mut() {
            *wall = match *wall {
                Wall::Bottom => Wall::Top,
                Wall::Top => Wall::Bottom,
                other => other,
            };
        }
    }
    let d = frame.meta.domain;
    t.meta.domain = Domain {
        x0: (d.x0 - x_min) * s,
        y0: (y_max - d.y1) * s,
        x1: (d.x1 - x_min) * s,
        y1: (y_max - d.y0) * s,
    };
    t.meta.units = Units::Pixels;
    t
}

/// The contact point columns `cx`, `cy` among `extra` in pixel coordinates.
fn contact_points_to_pixels(extra: &mut [Column], x_min: f64, y_max: f64, s: f64) {
    for column in extra.iter_mut() {
        match column.name.as_str() {
            "cx" => column.values.iter_mut().for_each(|v| *v = (*v - x_min) * s),
            "cy" => column.values.iter_mut().for_each(|v| *v = (y_max - *v) * s),
            _ => {}
        }
    }
}

/// Separable Gaussian blur of standard deviation `sigma` pixels, edges clamped; both passes run
/// over output rows in parallel.
fn blur(image: &mut [f32], width: usize, height: usize, sigma: f64) {
    let kernel: Vec<f32> = gaussian_weights(sigma).iter().map(|&w| w as f32).collect();
    let radius = (kernel.len() / 2) as isize;
    let total: f32 = kernel.iter().sum();
    let kernel: Vec<f32> = kernel.iter().map(|v| v / total).collect();
    let clamp = |i: isize, len: usize| i.clamp(0, len as isize - 1) as usize;
    let mut tmp = vec![0f32; image.len()];
    tmp.par_chunks_mut(width)
        .enumerate()
        .for_each(|(row, out)| {
            let src = &image[row * width..(row + 1) * width];
            for (i, o) in out.iter_mut().enumerate() {
                *o = kernel
                    .iter()
                    .enumerate()
                    .map(|(k, w)| w * src[clamp(i as isize + k as isize - radius, width)])
                    .sum();
            }
        });
    image
        .par_chunks_mut(width)
        .enumerate()
        .for_each(|(row, out)| {
            out.fill(0.0);
            for (k, w) in kernel.iter().enumerate() {
                let r = clamp(row as isize + k as isize - radius, height);
                for (o, s) in out.iter_mut().zip(&tmp[r * width..(r + 1) * width]) {
                    *o += w * s;
                }
            }
        });
}

/// Poisson shot noise and Gaussian read noise, then clipping to [0, 1].
fn add_noise(image: &mut [f32], width: usize, cam: &Camera, seed: u64) {
    per_row_streams(image, width, seed, |line, rng| noise_line(line, cam, rng));
}

/// Runs `fill` on each row of `image` (`width` pixels) in parallel, each with a generator of its
/// own stream (seed, row), so that the result does not depend on the thread count.
fn per_row_streams(
    image: &mut [f32],
    width: usize,
    seed: u64,
    fill: impl Fn(&mut [f32], &mut ChaCha8Rng) + Sync,
) {
    image
        .par_chunks_mut(width)
        .enumerate()
        .for_each(|(row, line)| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(row as u64);
            fill(line, &mut rng);
        });
}

fn noise_line(line: &mut [f32], cam: &Camera, rng: &mut ChaCha8Rng) {
    for v in line.iter_mut() {
        let mut x = *v as f64;
        if cam.full_well > 0.0 && x > 0.0 {
            let mean = x * cam.full_well;
            // Above 1000 photons the Poisson law is Gaussian to within its skewness 1/√1000 ≈ 3%,
            // and drawing it as such halves the rendering time.
            let photons = if mean < 1000.0 {
                Poisson::new(mean).map_or(0.0, |p| p.sample(rng))
            } else {
                let g: f64 = StandardNormal.sample(rng);
                mean + g * mean.sqrt()
            };
            x = photons / cam.full_well;
        }
        if cam.read_noise > 0.0 {
            let g: f64 = StandardNormal.sample(rng);
            x += g * cam.read_noise;
        }
        *v = x.clamp(0.0, 1.0) as f32;
    }
}
