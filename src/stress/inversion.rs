//! Photoelastic force inversion: the contact forces of each disk fitted to its fringe pattern.
//!
//! Where G² only ranks disks, the pattern itself fixes the forces once the optics are known
//! (Majmudar & Behringer, Nature 435, 1079 (2005); Daniels, Kollmer & Puckett, Rev. Sci.
//! Instrum. 88, 051808 (2017)). The model of a disk of radius R with contacts c at rim angles
//! β_c is the renderer's ([`photonet_sim::render::stress`] for the stress, the same optics): for
//! normal and tangential forces (f_n,c, f_t,c), pushing with f_n,c (−n̂_c) + f_t,c t̂_c at the rim
//! point R n̂_c (n̂_c = (cos β_c, sin β_c), t̂_c = (−sin β_c, cos β_c)), the stress is linear in the
//! forces, σ(x) = Σ_c f_n,c B_n,c(x) + f_t,c B_t,c(x), with B the stress of a unit load. The
//! intensity of a sample point inside the disk is I = g (I_leak + I₀ sin²(π N)) with
//! N = (σ₁ − σ₂)/f_σ (cos² for a bright-field polariscope), g a gain for uneven lighting, g I_bg
//! outside; a pixel averages its supersample² points, and the Gaussian point-spread function
//! blurs the pixels. The forces f_n ≥ 0, f_t and g ∈ [`GAIN_RANGE`] minimise
//! Σ (I_model − I_image)² over the pixels within R − margin of the centre: Levenberg–Marquardt
//! with the exact Jacobian, from loads shaped like the contacts' G² shares and, where those
//! fit poorly, from uniform loads. The sin² makes the fit multimodal (from loads of the wrong
//! shape a fit of a few fringes falls into a false minimum even at the right total: the basin
//! is about ±15% of each load wide), so a fit that stays poor is redone from a ladder of loads,
//! each fitted first to the picture and model blurred further (coarser fringes, fewer false
//! minima), and then ([`refit`]) from its neighbours' fits of the contacts they share. Written
//! here because no Rust crate does photoelastic inversion, and these bounded 3–20 parameter
//! problems need only nalgebra's Cholesky solve.

use crate::picture::GreyImage;
use nalgebra::{DMatrix, DVector};
use photonet_sim::render::optics::gaussian_weights;
pub use photonet_sim::render::optics::Optics;
use photonet_sim::render::stress::{principal_difference, DiskLoads, Load};
use std::f64::consts::PI;

/// The fitted loads of one disk: one per rim point, the disk's contact points first in their
/// order, then the second points of wall contacts the fit found touching at two.
#[derive(Clone, Debug, PartialEq)]
pub struct DiskFit {
    /// f_n of each load (≥ 0, pushing inward), force units of f_σ × px.
    pub normal: Vec<f64>,
    /// f_t of each load along t̂ = (−sin β, cos β) in the picture's axes.
    pub tangential: Vec<f64>,
    /// The rim point of each load, pixels: a contact point, or where the fit placed a wall
    /// contact ([`place_wall_contacts`]).
    pub points: Vec<[f64; 2]>,
    /// The contact point (index in the disk's list) each load belongs to.
    pub contact: Vec<usize>,
    /// The lighting gain g.
    pub gain: f64,
    /// Root-mean-square residual, fraction of full scale.
    pub rms: f64,
}

impl DiskFit {
    /// The fit of parameters p = (f_n,1, f_t,1, …, f_n,K, f_t,K, g) at rim `points`, each
    /// belonging to `contact`, with residual `rms`.
    fn new(p: &[f64], rms: f64, points: Vec<[f64; 2]>, contact: Vec<usize>) -> DiskFit {
        let loads = p.len() / 2;
        DiskFit {
            normal: (0..loads).map(|c| p[2 * c]).collect(),
            tangential: (0..loads).map(|c| p[2 * c + 1]).collect(),
            points,
            contact,
            gain: p[2 * loads],
            rms,
        }
    }

    /// The fit at the disk's contact `points`, one load each.
    fn at_contacts(p: &[f64], rms: f64, points: &[[f64; 2]]) -> DiskFit {
        DiskFit::new(p, rms, points.to_vec(), (0..points.len()).collect())
    }

    /// Each contact's (f_n, f_t), in the order of its contact points: the sums over its loads.
    pub fn loads(&self) -> Vec<[f64; 2]> {
        let contacts = self.contact.iter().max().map_or(0, |&c| c + 1);
        let mut out = vec![[0.0; 2]; contacts];
        for (k, &c) in self.contact.iter().enumerate() {
            out[c][0] += self.normal[k];
            out[c][1] += self.tangential[k];
        }
        out
    }

    /// The disk's total normal force Σ f_n over its loads (the simulator's per-particle
    /// `force`, which counts each wall disk a disk touches).
    pub fn total(&self) -> f64 {
        self.normal.iter().sum()
    }

    /// The parameters p of the fit with each contact's loads replaced by `starts` (one
    /// (f_n, f_t) per contact point), shared evenly among the contact's rim points.
    fn start_from(&self, starts: &[[f64; 2]]) -> Vec<f64> {
        let mut count = vec![0usize; starts.len()];
        self.contact.iter().for_each(|&c| count[c] += 1);
        let mut p: Vec<f64> = self
            .contact
            .iter()
            .flat_map(|&c| starts[c].map(|v| v / count[c] as f64))
            .collect();
        p.push(self.gain);
        p
    }
}

/// A disk's fixed part of the model: its pixels, sample points and unit-load stresses.
struct Model<'a> {
    optics: &'a Optics,
    contacts: usize,
    /// Pixels of the patch (row-major, `cols` wide) and the weight of each sample.
    cols: usize,
    pixels: usize,
    /// Per sample point inside the disk: its pixel, then its 2·contacts unit-load stresses.
    inside: Vec<(usize, Vec<[f64; 3]>)>,
    /// Points outside the disk per pixel (their level is g I_bg).
    outside: Vec<f64>,
    /// Fitted pixels: patch index and observed intensity.
    targets: Vec<(usize, f64)>,
    /// Normalized 1D Gaussian kernel of the point-spread function, radius `kernel.len() / 2`.
    kernel: Vec<f64>,
    /// Patch pixels whose blur along the rows the targets' blur down the columns reads.
    across: Vec<usize>,
}

/// The normalized point-spread function of standard deviation `sigma` pixels.
fn gaussian_kernel(sigma: f64) -> Vec<f64> {
    let k = gaussian_weights(sigma);
    let total: f64 = k.iter().sum();
    k.into_iter().map(|v| v / total).collect()
}

impl<'a> Model<'a> {
    /// The model of a disk; with `smoothing` > 0 both the model and the picture are blurred
    /// by a further Gaussian of that standard deviation (pixels).
    fn new(
        image: &GreyImage,
        (x, y, radius): (f64, f64, f64),
        margin: f64,
        points: &[[f64; 2]],
        optics: &'a Optics,
        smoothing: f64,
    ) -> Option<Model<'a>> {
        let kernel = gaussian_kernel(optics.blur_px.hypot(smoothing));
        let smooth = gaussian_kernel(smoothing);
        let half = (smooth.len() / 2) as isize;
        let at = |col: usize, row: usize| -> f64 {
            let mut v = 0.0;
            for (a, wa) in smooth.iter().enumerate() {
                for (b, wb) in smooth.iter().enumerate() {
                    let r = (row as isize + a as isize - half).clamp(0, image.height as isize - 1);
                    let c = (col as isize + b as isize - half).clamp(0, image.width as isize - 1);
                    v += wa * wb * image.data[r as usize * image.width + c as usize] as f64;
                }
            }
            v
        };
        // The patch: the disk and the kernel's reach around it, clipped to the picture; the
        // targets are the pixels whose blurred model the patch holds.
        let reach = kernel.len() / 2;
        let span = radius + reach as f64 + 1.0;
        let last = |n: usize| (n - 1) as f64;
        let c0 = (x - span).floor().clamp(0.0, last(image.width)) as usize;
        let r0 = (y - span).floor().clamp(0.0, last(image.height)) as usize;
        let c1 = (x + span).ceil().clamp(0.0, last(image.width)) as usize;
        let r1 = (y + span).ceil().clamp(0.0, last(image.height)) as usize;
        let (cols, rows) = (c1 - c0 + 1, r1 - r0 + 1);
        let held = |c: usize, r: usize| {
            c >= c0 + reach && c + reach <= c1 && r >= r0 + reach && r + reach <= r1
        };
        let targets: Vec<(usize, f64)> = image
            .pixels_within(x, y, radius - margin)
            .filter(|&(col, row)| held(col, row))
            .map(|(col, row)| ((row - r0) * cols + (col - c0), at(col, row)))
            .collect();
        if targets.is_empty() || points.is_empty() {
            return None;
        }
        let mut needed = vec![false; cols * rows];
        for &(k, _) in &targets {
            for a in 0..kernel.len() {
                needed[k + a * cols - reach * cols] = true;
            }
        }
        let across = (0..cols * rows).filter(|&k| needed[k]).collect();
        // One prepared disk per unit load: inward normal, then tangential, for each contact.
        let unit: Vec<_> = points
            .iter()
            .flat_map(|p| {
                let beta = (p[1] - y).atan2(p[0] - x);
                let (c, s) = (beta.cos(), beta.sin());
                [[-c, -s], [-s, c]].map(|force| {
                    DiskLoads {
                        radius,
                        loads: vec![Load { angle: beta, force }],
                    }
                    .prepare()
                })
            })
            .collect();
        let ss = optics.supersample;
        let mut inside = Vec::new();
        let mut outside = vec![0.0; cols * rows];
        for row in 0..rows {
            for col in 0..cols {
                let k = row * cols + col;
                for a in 0..ss {
                    for b in 0..ss {
                        let px = (c0 + col) as f64 + (b as f64 + 0.5) / ss as f64 - x;
                        let py = (r0 + row) as f64 + (a as f64 + 0.5) / ss as f64 - y;
                        if px * px + py * py < radius * radius {
                            let basis = unit
                                .iter()
                                .map(|d| d.stress([px, py], optics.contact_blur_px))
                                .collect();
                            inside.push((k, basis));
                        } else {
                            outside[k] += 1.0;
                        }
                    }
                }
            }
        }
        Some(Model {
            optics,
            contacts: points.len(),
            cols,
            pixels: cols * rows,
            inside,
            outside,
            targets,
            kernel,
            across,
        })
    }

    /// Residuals (model − image) at the targets and their Jacobian for parameters
    /// p = (f_n,1, f_t,1, …, f_n,C, f_t,C, g).
    fn evaluate(&self, p: &[f64]) -> (DVector<f64>, DMatrix<f64>) {
        let params = p.len();
        let (residual, by_rows) = self.blurred(p, true);
        let jac = DMatrix::from_row_slice(self.targets.len(), params, &by_rows);
        (residual, jac)
    }

    /// The sum of squared residuals alone, without the Jacobian (a scan's cost).
    fn misfit(&self, p: &[f64]) -> f64 {
        self.blurred(p, false).0.norm_squared()
    }

    /// The least sum of squared residuals over the gain at the loads of `p` (its own gain
    /// unused), and that gain: the model is linear in g, I = g m, so the best g is
    /// Σ m I / Σ m², held within [`GAIN_RANGE`]. A scan run at a poor fit's gain (which a false
    /// minimum pulls to the range's edge) misjudges every load it tries.
    fn misfit_at_best_gain(&self, p: &[f64]) -> (f64, f64) {
        let mut unit = p.to_vec();
        if let Some(g) = unit.last_mut() {
            *g = 1.0;
        }
        let residual = self.blurred(&unit, false).0;
        let (mut mm, mut mo) = (0.0, 0.0);
        for (r, &(_, observed)) in residual.iter().zip(&self.targets) {
            let m = r + observed;
            mm += m * m;
            mo += m * observed;
        }
        let gain = if mm > 0.0 { mo / mm } else { 1.0 }.clamp(GAIN_RANGE[0], GAIN_RANGE[1]);
        let cost = residual
            .iter()
            .zip(&self.targets)
            .map(|(r, &(_, observed))| (gain * (r + observed) - observed).powi(2))
            .sum();
        (cost, gain)
    }

    /// Residuals at the targets and, with `derivatives`, the Jacobian's rows (row-major).
    fn blurred(&self, p: &[f64], derivatives: bool) -> (DVector<f64>, Vec<f64>) {
        let o = self.optics;
        let params = p.len();
        let gain = p[params - 1];
        let weight = 1.0 / (o.supersample * o.supersample) as f64;
        // Per pixel: with derivatives those of the unblurred intensity first, then the
        // intensity itself (last).
        let width = if derivatives { params + 1 } else { 1 };
        let level_at = width - 1;
        let mut field = vec![0.0; self.pixels * width];
        for (k, basis) in &self.inside {
            let mut s = [0.0; 3];
            for (b, &f) in basis.iter().zip(p) {
                s[0] += f * b[0];
                s[1] += f * b[1];
                s[2] += f * b[2];
            }
            let diff = principal_difference(s);
            let n = o.fringe_order(diff);
            let (level, slope) = o.level_and_slope(n);
            let g = &mut field[k * width..(k + 1) * width];
            g[level_at] += weight * gain * level;
            if derivatives {
                g[params - 1] += weight * level;
                if diff > 0.0 {
                    // dI/dN · dN/dσ along each unit load.
                    let scale = weight * gain * slope / (o.fringe_value * diff);
                    for (gi, b) in g.iter_mut().zip(basis) {
                        *gi += scale * ((s[0] - s[1]) * (b[0] - b[1]) + 4.0 * s[2] * b[2]);
                    }
                }
            }
        }
        for (k, &count) in self.outside.iter().enumerate() {
            let level = weight * count * o.background;
            field[k * width + level_at] += gain * level;
            if derivatives {
                field[k * width + params - 1] += level;
            }
        }
        // The Gaussian blur is separable: along the rows where the targets' blur down the
        // columns reads, then down the columns at the targets only. No target is within the
        // kernel's reach of the patch's edge.
        let reach = self.kernel.len() / 2;
        let mut rows_blurred = vec![0.0; self.pixels * width];
        for &q in &self.across {
            let out = &mut rows_blurred[q * width..(q + 1) * width];
            for (b, wb) in self.kernel.iter().enumerate() {
                let src = q + b - reach;
                for (o, v) in out.iter_mut().zip(&field[src * width..(src + 1) * width]) {
                    *o += wb * v;
                }
            }
        }
        let mut residual = DVector::zeros(self.targets.len());
        let mut by_rows = vec![
            0.0;
            if derivatives {
                self.targets.len() * params
            } else {
                0
            }
        ];
        let mut blurred = vec![0.0; width];
        for (t, &(k, observed)) in self.targets.iter().enumerate() {
            blurred.fill(0.0);
            for (a, wa) in self.kernel.iter().enumerate() {
                let src = k + a * self.cols - reach * self.cols;
                for (o, v) in blurred
                    .iter_mut()
                    .zip(&rows_blurred[src * width..(src + 1) * width])
                {
                    *o += wa * v;
                }
            }
            residual[t] = blurred[level_at] - observed;
            if derivatives {
                by_rows[t * params..(t + 1) * params].copy_from_slice(&blurred[..params]);
            }
        }
        (residual, by_rows)
    }
}

/// The uniform contact loads a fit starts from, in diametral loads that show one fringe at the
/// centre …
const QUICK_STARTS: [f64; 2] = [0.15, 0.5];
/// … and, when neither fits to within this root-mean-square residual (fraction of full scale,
/// a few times the noise of a typical camera), …
pub const RETRY_RMS: f64 = 0.04;
/// … from this ladder of loads, fitted first with an extra blur of [`SMOOTHING_PX`].
const STARTS: [f64; 4] = [0.1, 0.3, 1.0, 3.0];
/// A balanced start's loads are scanned from and to these many fringes at the centre per
/// contact …
const SCAN_RANGE: (f64, f64) = (0.1, 5.0);
/// … in steps of this factor …
const SCAN_STEP: f64 = 1.15;
/// … and fitted from this many of the scan's deepest dips.
const SCAN_KEPT: usize = 1;
/// The extra blur of the first, coarse fit, pixels.
const SMOOTHING_PX: f64 = 1.5;

/// The lighting gain's bounds: without them a disk can trade its light for extra fringes.
pub const GAIN_RANGE: [f64; 2] = [0.7, 1.4];

/// The exponent that turns a contact's G² share S_c into its part of a shaped start's load,
/// S_c^2 / Σ S^2: chosen on a rendered packing at 40 px/d and 1.5 fringes, where (beside
/// uniform starts) 2 left 56 of 451 single-disk fits more than 20% off, against 57 for 1.5, 69
/// for 1, 74 for 0.5 and 118 with uniform starts alone.
const SHARE_EXPONENT: f64 = 2.0;

/// Iterations of [`minimise`] at most: a fit from a good start converges in 5–20.
const LM_ITERATIONS: usize = 60;
/// The damping λ of the first step: nearly Gauss–Newton, as the starts are near a minimum.
const LM_LAMBDA_START: f64 = 1e-3;
/// λ after an accepted step is divided by this (towards Gauss–Newton) …
const LM_LAMBDA_DOWN: f64 = 3.0;
/// … and after a rejected one multiplied by this (towards gradient descent); the asymmetry
/// (Nielsen's) avoids oscillating between the two.
const LM_LAMBDA_UP: f64 = 4.0;
/// λ when the damped normal equations are not positive definite: a large jump.
const LM_LAMBDA_SINGULAR: f64 = 10.0;
/// λ never falls below this, …
const LM_LAMBDA_MIN: f64 = 1e-9;
/// … and the fit stops when it rises above this: no step lowers the cost.
const LM_LAMBDA_MAX: f64 = 1e8;
/// The fit stops when a step lowers the cost by less than this fraction: the noise floor.
const LM_RELATIVE_GAIN: f64 = 1e-7;
/// Floor of the diagonal JᵀJ entries the damping scales (a load no pixel sees still moves).
const LM_DIAGONAL_FLOOR: f64 = 1e-12;

/// Levenberg–Marquardt from `start`, keeping every f_n ≥ 0 and the gain within
/// [`GAIN_RANGE`]: the parameters and the sum of squared residuals. Written here rather than
/// taken from a crate because the bounds are enforced by projecting each step (the crates at
/// hand, such as `levenberg-marquardt`, are unconstrained).
fn minimise(model: &Model, start: Vec<f64>) -> (Vec<f64>, f64) {
    let mut p = start;
    let (mut r, mut j) = model.evaluate(&p);
    let mut cost = r.norm_squared();
    let mut lambda = LM_LAMBDA_START;
    for _ in 0..LM_ITERATIONS {
        let jt = j.transpose();
        let jtj = &jt * &j;
        let g = &jt * &r;
        let mut a = jtj.clone();
        for k in 0..p.len() {
            a[(k, k)] += lambda * jtj[(k, k)].max(LM_DIAGONAL_FLOOR);
        }
        let Some(step) = a.cholesky().map(|c| c.solve(&(-&g))) else {
            lambda *= LM_LAMBDA_SINGULAR;
            continue;
        };
        let mut trial = p.clone();
        let last = p.len() - 1;
        for (k, (t, d)) in trial.iter_mut().zip(step.iter()).enumerate() {
            *t += d;
            if k == last {
                *t = t.clamp(GAIN_RANGE[0], GAIN_RANGE[1]);
            } else if k % 2 == 0 {
                *t = t.max(0.0);
            }
        }
        let (r_new, j_new) = model.evaluate(&trial);
        let cost_new = r_new.norm_squared();
        if cost_new < cost {
            let gain = (cost - cost_new) / cost.max(f64::MIN_POSITIVE);
            p = trial;
            r = r_new;
            j = j_new;
            cost = cost_new;
            lambda = (lambda / LM_LAMBDA_DOWN).max(LM_LAMBDA_MIN);
            if gain < LM_RELATIVE_GAIN {
                break;
            }
        } else {
            lambda *= LM_LAMBDA_UP;
            if lambda > LM_LAMBDA_MAX {
                break;
            }
        }
    }
    (p, cost)
}

/// Fits the loads of the disk of radius `radius` at (x, y) (pixels) on `image`, one per
/// contact point, over its pixels within `radius − margin`, from loads shaped like the
/// contacts' G² `shares` (one per point, else unused) and from uniform loads; `None` for a disk
/// without contacts, or without pixels whose blurred model the picture holds.
pub fn fit_disk(
    image: &GreyImage,
    (x, y, radius): (f64, f64, f64),
    margin: f64,
    points: &[[f64; 2]],
    optics: &Optics,
    shares: &[f64],
) -> Option<DiskFit> {
    let model = Model::new(image, (x, y, radius), margin, points, optics, 0.0)?;
    // The diametral load that shows one fringe at the centre, N = 8F/(π D f_σ) = 1.
    let one_fringe = PI * 2.0 * radius * optics.fringe_value / 8.0;
    let contacts = model.contacts;
    let params = 2 * contacts + 1;
    let uniform = |scale: f64| {
        let mut p = vec![0.0; params];
        for c in 0..contacts {
            p[2 * c] = scale * one_fringe;
        }
        p[params - 1] = 1.0;
        p
    };
    // The same mean load shared out in proportion to S_c^SHARE_EXPONENT, S_c the contacts' G²
    // shares: at a few fringes a fit converges only from loads of about the right shape.
    let weights: Vec<f64> = shares
        .iter()
        .map(|s| s.max(0.0).powf(SHARE_EXPONENT))
        .collect();
    let total: f64 = weights.iter().sum();
    let shaped = |scale: f64| {
        let mut p = uniform(scale);
        if total > 0.0 && weights.len() == contacts {
            for (c, w) in weights.iter().enumerate() {
                p[2 * c] = scale * one_fringe * contacts as f64 * w / total;
            }
        }
        p
    };
    // Two shaped starts, then, where neither fits to within RETRY_RMS, two uniform ones; where
    // none does, the ladder of both kinds fitted first to the smoothed picture, whose coarser
    // fringes leave fewer false minima, then to the picture itself.
    let targets = model.targets.len() as f64;
    let best = |fits: Vec<(Vec<f64>, f64)>| fits.into_iter().min_by(|a, b| a.1.total_cmp(&b.1));
    let quick = |start: &dyn Fn(f64) -> Vec<f64>| {
        best(
            QUICK_STARTS
                .iter()
                .map(|&load| minimise(&model, start(load)))
                .collect(),
        )
    };
    let (mut p, mut cost) = quick(&shaped)?;
    if (cost / targets).sqrt() > RETRY_RMS {
        if let Some((q, c)) = quick(&uniform).filter(|(_, c)| *c < cost) {
            (p, cost) = (q, c);
        }
    }
    if (cost / targets).sqrt() > RETRY_RMS {
        let coarse = Model::new(image, (x, y, radius), margin, points, optics, SMOOTHING_PX)?;
        let ladder = STARTS
            .iter()
            .flat_map(|&load| [uniform(load), shaped(load)])
            .map(|start| minimise(&model, minimise(&coarse, start).0))
            .collect();
        if let Some((q, c)) = best(ladder).filter(|(_, c)| *c < cost) {
            (p, cost) = (q, c);
        }
    }
    Some(DiskFit::at_contacts(&p, (cost / targets).sqrt(), points))
}

/// The scales (loads in fringes at the centre, per contact) of `start` where the misfit is
/// least along a geometric scan over [`SCAN_RANGE`] in steps of [`SCAN_STEP`]: the
/// [`SCAN_KEPT`] deepest dips. Along a load shape of the right proportions the true minimum's
/// basin is about ±15% of the loads wide, so a coarser ladder of scales steps over it.
fn scanned_scales(model: &Model, start: &dyn Fn(f64) -> Vec<f64>) -> Vec<f64> {
    let steps = ((SCAN_RANGE.1 / SCAN_RANGE.0).ln() / SCAN_STEP.ln()).ceil() as i32;
    let scan: Vec<(f64, f64)> = (0..=steps)
        .map(|k| {
            let scale = SCAN_RANGE.0 * SCAN_STEP.powi(k);
            (scale, model.misfit(&start(scale)))
        })
        .collect();
    let mut dips: Vec<(f64, f64)> = (0..scan.len())
        .filter(|&k| {
            (k == 0 || scan[k].1 <= scan[k - 1].1)
                && (k + 1 == scan.len() || scan[k].1 <= scan[k + 1].1)
        })
        .map(|k| scan[k])
        .collect();
    dips.sort_by(|a, b| a.1.total_cmp(&b.1));
    dips.iter().take(SCAN_KEPT).map(|d| d.0).collect()
}

/// The normal loads nearest `shape` (one per contact point) that balance a disk centred at
/// `centre`: Σ_c f_c n̂_c = 0 with n̂_c the outward normal at each point, f = s − Aᵀ(AAᵀ)⁻¹A s
/// for A the 2 × K matrix of the normals; loads that would pull are set to 0. `shape` itself
/// where the points lie on one line (AAᵀ singular).
fn balancing(points: &[[f64; 2]], centre: [f64; 2], shape: &[f64]) -> Vec<f64> {
    let normals: Vec<[f64; 2]> = points
        .iter()
        .map(|p| {
            let (dx, dy) = (p[0] - centre[0], p[1] - centre[1]);
            let d = dx.hypot(dy).max(f64::MIN_POSITIVE);
            [dx / d, dy / d]
        })
        .collect();
    let a = nalgebra::Matrix2xX::from_fn(normals.len(), |row, c| normals[c][row]);
    let s = DVector::from_column_slice(shape);
    let Some(inverse) = (&a * a.transpose()).try_inverse() else {
        return shape.to_vec();
    };
    let f = &s - a.transpose() * (inverse * (&a * &s));
    f.iter().map(|v| v.max(0.0)).collect()
}

/// The least relative fall of the residual for which a refit replaces the fit: a refit from
/// the same minimum's neighbourhood lands on it again within rounding, and taking that as a
/// change would set off another round of its neighbours' refits.
const REFIT_GAIN: f64 = 1e-6;

/// Fits the disk again from each of `starts` (one (f_n, f_t) per contact point), directly and
/// through the smoothed picture first, at the rim points of `previous`, and keeps `previous`
/// unless a new fit is better: where none of a disk's own starts found the right minimum, its
/// neighbours' fits of the contacts it shares with them (Newton's third law) start it near it.
pub fn refit(
    image: &GreyImage,
    (x, y, radius): (f64, f64, f64),
    margin: f64,
    optics: &Optics,
    starts: &[Vec<[f64; 2]>],
    previous: DiskFit,
) -> DiskFit {
    let points = &previous.points;
    let Some(model) = Model::new(image, (x, y, radius), margin, points, optics, 0.0) else {
        return previous;
    };
    let coarse = Model::new(image, (x, y, radius), margin, points, optics, SMOOTHING_PX);
    let best = starts
        .iter()
        .flat_map(|start| {
            let p = previous.start_from(start);
            let smoothed = coarse
                .as_ref()
                .map(|coarse| minimise(&model, minimise(coarse, p.clone()).0));
            [Some(minimise(&model, p)), smoothed]
        })
        .flatten()
        .min_by(|a, b| a.1.total_cmp(&b.1));
    match best.map(|(p, cost)| (p, (cost / model.targets.len() as f64).sqrt())) {
        Some((p, rms)) if rms < (1.0 - REFIT_GAIN) * previous.rms => {
            DiskFit::new(&p, rms, previous.points.clone(), previous.contact.clone())
        }
        _ => previous,
    }
}

/// The turns from the facing point at which [`fit_balanced_family`] tries each wall contact,
/// degrees …
const FAMILY_TURNS_DEG: [f64; 7] = [-30.0, -20.0, -10.0, 0.0, 10.0, 20.0, 30.0];
/// … the loads along the family it scans at each placement (the true minimum's basin is about
/// ±5% of the loads wide along it; a tenth of a fringe per step where the range spans
/// [`FAMILY_MAX_FRINGES`]) …
const FAMILY_STEPS: usize = 115;
/// … the largest |f_t| / f_n it admits (a Coulomb bound loose enough for any grain) …
const FAMILY_MAX_FRICTION: f64 = 1.0;
/// … the largest load per unknown contact, in fringes at the centre as a diametral pair (a
/// disk pinched in a corner of the simulator's box carries about 9 at each wall) …
const FAMILY_MAX_FRINGES: f64 = 12.0;
/// … the scan's best placements it refines …
const FAMILY_KEPT: usize = 2;
/// … by turning each wall contact by these steps while the scan's least misfit falls (within
/// [`WALL_TURN_MAX_DEG`]), degrees, before fitting each.
const FAMILY_REFINE_DEG: [f64; 2] = [5.0, 2.5];
/// A refining move scans the family only where the unknowns' total normal load is within this
/// fraction of the best placement's: a turn of a few degrees moves the loads little.
const FAMILY_REFINE_WINDOW: f64 = 0.25;
/// The most unknown rim points [`fit_balanced_family`] solves: the balance's three equations
/// leave two points' four loads one free parameter.
pub const FAMILY_UNKNOWNS: usize = 2;
/// A balanced fit replaces a disk's fit only where its residual is below this fraction of the
/// old one: among fits that stay poor, a slightly lower residual is no evidence of truer loads.
const FAMILY_GAIN: f64 = 0.8;

/// A disk's rim points for [`fit_balanced_family`]: one per load.
#[derive(Clone, Debug, PartialEq)]
pub struct RimPoints {
    /// Where each touches, pixels (a wall contact's at the point facing its wall).
    pub at: Vec<[f64; 2]>,
    /// The contact (index in the disk's list) each belongs to: two points of one wall contact
    /// belong to the same.
    pub contact: Vec<usize>,
    /// Its (f_n, f_t) where known.
    pub known: Vec<Option<[f64; 2]>>,
    /// Whether it may be turned along the rim (a wall contact's point).
    pub turnable: Vec<bool>,
}

/// The fit of a disk one or two of whose rim points are unknown and the rest known ((f_n, f_t)
/// from well-fitted neighbours, Newton's third law), among the loads that hold it in balance:
/// the net force Σ_c (−f_n,c n̂_c + f_t,c t̂_c) = 0 and the torque R Σ_c f_t,c = 0 give one
/// unknown point's loads (in the least-squares sense) and leave two unknowns' four loads one
/// free parameter. Each turnable point among them is tried at each of [`FAMILY_TURNS_DEG`]
/// from the point facing its wall (two points of one wall in order along the rim), the family
/// scanned at each placement ([`FAMILY_STEPS`] loads within the Coulomb bound
/// [`FAMILY_MAX_FRICTION`] and [`FAMILY_MAX_FRINGES`], each at its best gain), the
/// [`FAMILY_KEPT`] best placements refined and fitted. A disk pressed into a corner by two
/// sliding wall contacts shows its fringes only near loads of the right shape *and*
/// tangential forces of the right sign, which no start with f_t = 0 reaches; the balance gives
/// both. `previous` is kept unless the new fit is better by [`FAMILY_GAIN`] (or the unknowns
/// are not one or two).
pub fn fit_balanced_family(
    image: &GreyImage,
    (x, y, radius): (f64, f64, f64),
    margin: f64,
    optics: &Optics,
    rim: &RimPoints,
    previous: DiskFit,
) -> DiskFit {
    let (points, known, turnable) = (&rim.at, &rim.known, &rim.turnable);
    let unknown: Vec<usize> = (0..points.len()).filter(|&c| known[c].is_none()).collect();
    if !(1..=FAMILY_UNKNOWNS).contains(&unknown.len()) {
        return previous;
    }
    // The scans sample each pixel once, a quarter of the sample points: they rank placements
    // and loads, which the fits then refine at the full supersampling.
    let scanning = Optics {
        supersample: 1,
        ..*optics
    };
    let one_fringe = PI * 2.0 * radius * optics.fringe_value / 8.0;
    let placed = |turns: &[f64]| {
        let mut at = points.to_vec();
        for (&c, turn) in unknown.iter().zip(turns) {
            let a = (points[c][1] - y).atan2(points[c][0] - x) + turn.to_radians();
            at[c] = [x + radius * a.cos(), y + radius * a.sin()];
        }
        at
    };
    // The unknowns' total normal load of parameters p.
    let unknown_load = |p: &[f64]| unknown.iter().map(|&c| p[2 * c]).sum::<f64>();
    // The least misfit along the family with the unknowns at `turns`, and its parameters;
    // with `near`, only where the unknowns' total normal load is within FAMILY_REFINE_WINDOW
    // of it.
    let scan = |turns: &[f64], near: Option<f64>| -> Option<(f64, Vec<f64>)> {
        let at = placed(turns);
        let family = BalancedFamily::of(&at, [x, y], known, &unknown)?;
        let (t0, t1) = family.range(FAMILY_MAX_FRICTION, FAMILY_MAX_FRINGES * one_fringe)?;
        let model = Model::new(image, (x, y, radius), margin, &at, &scanning, 0.0)?;
        let steps = if family.is_line() { FAMILY_STEPS } else { 1 };
        let within = |p: &[f64]| {
            near.map_or(true, |n| {
                (unknown_load(p) - n).abs() <= FAMILY_REFINE_WINDOW * n.max(f64::MIN_POSITIVE)
            })
        };
        (0..steps)
            .map(|step| t0 + (t1 - t0) * (step as f64 + 0.5) / steps as f64)
            .map(|t| family.loads(t))
            .filter(|p| steps == 1 || within(p))
            .map(|mut p| {
                p.push(1.0);
                let (cost, gain) = model.misfit_at_best_gain(&p);
                if let Some(g) = p.last_mut() {
                    *g = gain;
                }
                (cost, p)
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
    };
    // Every combination of the unknowns' turns, scanned.
    let combinations = combinations_of(
        &unknown
            .iter()
            .map(|&c| {
                if turnable[c] {
                    FAMILY_TURNS_DEG.to_vec()
                } else {
                    vec![0.0]
                }
            })
            .collect::<Vec<_>>(),
    );
    let one_contact = unknown.len() == 2 && rim.contact[unknown[0]] == rim.contact[unknown[1]];
    let mut scanned: Vec<(f64, Vec<f64>, Vec<f64>)> = combinations
        .into_iter()
        .filter(|turns| !one_contact || turns[0] < turns[1])
        .filter_map(|turns| scan(&turns, None).map(|(cost, p)| (cost, turns, p)))
        .collect();
    scanned.sort_by(|a, b| a.0.total_cmp(&b.0));
    scanned.truncate(FAMILY_KEPT);
    // Each kept placement refined by a pattern search on the scan's misfit (the basin is a few
    // degrees wide in each turn, and narrow across them: diagonal moves too), then fitted from
    // its best loads.
    let moves: Vec<Vec<f64>> = combinations_of(
        &unknown
            .iter()
            .map(|&c| {
                if turnable[c] {
                    vec![-1.0, 0.0, 1.0]
                } else {
                    vec![0.0]
                }
            })
            .collect::<Vec<_>>(),
    )
    .into_iter()
    .filter(|m| m.iter().any(|&d| d != 0.0))
    .collect();
    let best = scanned
        .into_iter()
        .filter_map(|mut best| {
            for step in FAMILY_REFINE_DEG {
                for _ in 0..WALL_REFINE_SWEEPS {
                    let before = best.0;
                    for m in &moves {
                        let turns: Vec<f64> = best
                            .1
                            .iter()
                            .zip(m)
                            .map(|(t, d)| {
                                (t + d * step).clamp(-WALL_TURN_MAX_DEG, WALL_TURN_MAX_DEG)
                            })
                            .collect();
                        let near = Some(unknown_load(&best.2));
                        if let Some((cost, p)) = scan(&turns, near).filter(|s| s.0 < best.0) {
                            best = (cost, turns, p);
                        }
                    }
                    if best.0 >= before {
                        break;
                    }
                }
            }
            let at = placed(&best.1);
            let model = Model::new(image, (x, y, radius), margin, &at, optics, 0.0)?;
            let (p, cost) = minimise(&model, best.2);
            let rms = (cost / model.targets.len() as f64).sqrt();
            Some(DiskFit::new(&p, rms, at, rim.contact.clone()))
        })
        .min_by(|a, b| a.rms.total_cmp(&b.rms));
    match best {
        Some(f) if f.rms < FAMILY_GAIN * previous.rms => f,
        _ => previous,
    }
}

/// Every choice of one value from each of `options`, in order.
fn combinations_of(options: &[Vec<f64>]) -> Vec<Vec<f64>> {
    options.iter().fold(vec![Vec::new()], |heads, values| {
        heads
            .iter()
            .flat_map(|head| {
                values.iter().map(move |&v| {
                    let mut next = head.clone();
                    next.push(v);
                    next
                })
            })
            .collect()
    })
}

/// The loads that balance a disk with one or two unknown contacts: every contact's
/// (f_n, f_t) = `base` + t · `direction`, the direction zero along the known contacts (and
/// everywhere for one unknown).
struct BalancedFamily {
    base: Vec<f64>,
    direction: Vec<f64>,
    unknown: Vec<usize>,
}

impl BalancedFamily {
    /// The family of a disk centred at `centre` with contact `points`, `known` loads and the
    /// `unknown` contacts: with A the 3 × 2K matrix of the net force's and the torque's terms,
    /// the unknowns' loads x solve A_U x = −A_K k; one unknown's by least squares, two
    /// unknowns' as x = x₀ + t v, x₀ the least-norm solution and v spanning A_U's null space.
    /// `None` where the system is singular (contacts in line with the centre).
    fn of(
        points: &[[f64; 2]],
        centre: [f64; 2],
        known: &[Option<[f64; 2]>],
        unknown: &[usize],
    ) -> Option<BalancedFamily> {
        let terms = |p: [f64; 2]| {
            let b = (p[1] - centre[1]).atan2(p[0] - centre[0]);
            let (n, t) = ([b.cos(), b.sin()], [-b.sin(), b.cos()]);
            // Columns f_n, f_t; rows force x, force y, torque / R.
            [[-n[0], t[0]], [-n[1], t[1]], [0.0, 1.0]]
        };
        let mut base = vec![0.0; 2 * points.len()];
        let mut rhs = DVector::zeros(3);
        for (c, k) in known.iter().enumerate() {
            if let Some([fn_, ft]) = *k {
                let a = terms(points[c]);
                for row in 0..3 {
                    rhs[row] -= a[row][0] * fn_ + a[row][1] * ft;
                }
                base[2 * c] = fn_;
                base[2 * c + 1] = ft;
            }
        }
        let columns = 2 * unknown.len();
        let au = DMatrix::from_fn(3, columns, |row, col| {
            terms(points[unknown[col / 2]])[row][col % 2]
        });
        let (x0, v) = if unknown.len() == 1 {
            let x = (au.transpose() * &au).try_inverse()? * au.transpose() * &rhs;
            (x, DVector::zeros(columns))
        } else {
            let x = au.transpose() * (&au * au.transpose()).try_inverse()? * &rhs;
            let eig = (au.transpose() * &au).symmetric_eigen();
            let least = (0..columns).min_by(|&a, &b| {
                eig.eigenvalues[a]
                    .abs()
                    .total_cmp(&eig.eigenvalues[b].abs())
            })?;
            let mut v = eig.eigenvectors.column(least).into_owned();
            // Oriented so that growing t loads the unknowns.
            if (0..unknown.len()).map(|s| v[2 * s]).sum::<f64>() < 0.0 {
                v = -v;
            }
            (x, v)
        };
        let mut direction = vec![0.0; 2 * points.len()];
        for (slot, &c) in unknown.iter().enumerate() {
            for part in 0..2 {
                base[2 * c + part] = x0[2 * slot + part];
                direction[2 * c + part] = v[2 * slot + part];
            }
        }
        Some(BalancedFamily {
            base,
            direction,
            unknown: unknown.to_vec(),
        })
    }

    /// Whether the family is a line (two unknowns) rather than one point.
    fn is_line(&self) -> bool {
        self.direction.iter().any(|d| *d != 0.0)
    }

    /// The parameters (f_n, f_t per contact) at `t`.
    fn loads(&self, t: f64) -> Vec<f64> {
        self.base
            .iter()
            .zip(&self.direction)
            .map(|(b, d)| b + t * d)
            .collect()
    }

    /// The range of t where the unknowns push (f_n ≥ 0) within |f_t| ≤ `friction` f_n and
    /// f_n ≤ `max_load` (t = 0 alone for one point); `None` where it is empty.
    fn range(&self, friction: f64, max_load: f64) -> Option<(f64, f64)> {
        let (mut lo, mut hi) = if self.is_line() {
            (f64::NEG_INFINITY, f64::INFINITY)
        } else {
            (0.0, 0.0)
        };
        let mut feasible = true;
        // Each condition a + t b ≥ 0.
        let mut at_least = |a: f64, b: f64| {
            if b == 0.0 {
                feasible &= a >= 0.0;
            } else if b > 0.0 {
                lo = lo.max(-a / b);
            } else {
                hi = hi.min(-a / b);
            }
        };
        for &c in &self.unknown {
            let (n0, nd) = (self.base[2 * c], self.direction[2 * c]);
            let (t0, td) = (self.base[2 * c + 1], self.direction[2 * c + 1]);
            at_least(n0, nd);
            at_least(max_load - n0, -nd);
            at_least(friction * n0 - t0, friction * nd - td);
            at_least(friction * n0 + t0, friction * nd + td);
        }
        (feasible && lo.is_finite() && hi.is_finite() && lo <= hi).then_some((lo, hi))
    }
}

/// How far from the point facing the wall a wall contact is tried, degrees: one point at each
/// of these turns …
const WALL_TURNS_DEG: [f64; 8] = [-40.0, -30.0, -20.0, -10.0, 10.0, 20.0, 30.0, 40.0];
/// … and two points, one on either side at each pair of these; …
const WALL_PAIR_DEG: [f64; 3] = [20.0, 30.0, 40.0];
/// … the best then refined by these steps (at most [`WALL_REFINE_SWEEPS`] sweeps each), and
/// kept within [`WALL_TURN_MAX_DEG`].
const WALL_REFINE_DEG: [f64; 3] = [5.0, 2.5, 1.25];
/// Sweeps over the points per refining step.
const WALL_REFINE_SWEEPS: usize = 3;
/// The farthest turn: a disk in the dip between two wall disks of its own size touches them
/// 30° from the wall's normal, a smaller one up to 40°.
const WALL_TURN_MAX_DEG: f64 = 45.0;

/// The fit with the disk's wall contacts placed where its fringes are. A wall of disks (the
/// simulator's, after the paper) or a bumpy or uneven one touches a disk away from the point
/// facing it, and often at two points; the fit at the facing point then stays poor. Where
/// `fit` is poorer than [`RETRY_RMS`], each wall contact in turn (`walls`: their indices in
/// the disk's contact points, which face the walls) is tried at one point turned by each of
/// [`WALL_TURNS_DEG`] and at two points either side, each fit started from `fit`'s loads with
/// the wall's force shared among its points, and each one-point fit also from loads that
/// balance the disk at the scale a scan finds best ([`balancing`], [`scanned_scales`]), taken
/// where it fits to [`RETRY_RMS`]: under a few fringes the loads of the facing fit are often a
/// fringe order off, and so is every placement started from them. The best is refined from its own loads, and kept if it fits
/// better.
pub fn place_wall_contacts(
    image: &GreyImage,
    (x, y, radius): (f64, f64, f64),
    margin: f64,
    walls: &[usize],
    optics: &Optics,
    fit: DiskFit,
) -> DiskFit {
    let mut best = fit;
    for &w in walls {
        if best.rms <= RETRY_RMS {
            break;
        }
        let base = best.clone();
        let facing = (base.points[w][1] - y).atan2(base.points[w][0] - x);
        let one_fringe = PI * 2.0 * radius * optics.fringe_value / 8.0;
        // The fit with wall contact w at `turns`, from `from`'s loads, and where `scan`, from
        // balancing loads at the scale a scan finds best: the first fit's loads may be a fringe
        // order off, and then so is every placement started from them.
        let attempt = |turns: &[f64], from: &DiskFit, scan: bool| -> Option<DiskFit> {
            let (points, contact, start) = with_wall_at(from, w, (x, y, radius), facing, turns);
            let model = Model::new(image, (x, y, radius), margin, &points, optics, 0.0)?;
            let shape = balancing(&points, [x, y], &vec![1.0; points.len()]);
            let total: f64 = shape.iter().sum();
            let loads = points.len() as f64;
            let balanced = |scale: f64| {
                let mut p: Vec<f64> = shape
                    .iter()
                    .flat_map(|f| [scale * one_fringe * loads * f / total, 0.0])
                    .collect();
                p.push(from.gain);
                p
            };
            let scales = if scan && total > 0.0 {
                scanned_scales(&model, &balanced)
            } else {
                Vec::new()
            };
            // A balanced start is taken only where it reaches RETRY_RMS: on a disk no fit
            // resolves (a pinched corner, tens of fringes) its poor minimum is no better a guess.
            let targets = model.targets.len() as f64;
            let own = minimise(&model, start);
            let (p, cost) = scales
                .into_iter()
                .map(|s| minimise(&model, balanced(s)))
                .filter(|(_, c)| *c < own.1 && (c / targets).sqrt() <= RETRY_RMS)
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap_or(own);
            let rms = (cost / targets).sqrt();
            Some(DiskFit::new(&p, rms, points, contact))
        };
        let pairs = WALL_PAIR_DEG
            .iter()
            .flat_map(|&a| WALL_PAIR_DEG.iter().map(move |&b| vec![-a, b]));
        let mut found: Option<(Vec<f64>, DiskFit)> = None;
        let consider = |turns: Vec<f64>,
                        from: &DiskFit,
                        scan: bool,
                        found: &mut Option<(Vec<f64>, DiskFit)>| {
            if let Some(f) = attempt(&turns, from, scan) {
                if found.as_ref().map_or(true, |(_, g)| f.rms < g.rms) {
                    *found = Some((turns, f));
                }
            }
        };
        // One point at each turn, scanned from balancing loads too; two points from the loads
        // so far.
        for &t in &WALL_TURNS_DEG {
            consider(vec![t], &base, true, &mut found);
        }
        for turns in pairs {
            consider(turns, &base, false, &mut found);
        }
        // A pattern search: each point moved by ± the step while that improves the fit, from
        // the best fit's loads.
        for step in WALL_REFINE_DEG {
            for _ in 0..WALL_REFINE_SWEEPS {
                let Some((turns, before)) = found.clone() else {
                    break;
                };
                for k in 0..turns.len() {
                    for sign in [-1.0, 1.0] {
                        let mut moved = found.as_ref().map_or(turns.clone(), |f| f.0.clone());
                        moved[k] =
                            (moved[k] + sign * step).clamp(-WALL_TURN_MAX_DEG, WALL_TURN_MAX_DEG);
                        consider(moved, &before, false, &mut found);
                    }
                }
                if found.as_ref().is_some_and(|f| f.1.rms >= before.rms) {
                    break;
                }
            }
        }
        if let Some((_, f)) = found.filter(|(_, f)| f.rms < best.rms) {
            best = f;
        }
    }
    best
}

/// The rim points, their contacts and the start parameters of `fit` with wall contact `w`
/// placed at the rim points turned by `turns` (degrees) from the angle `facing` (radians), its
/// force shared evenly among them: the first stays at index w, the others go last.
fn with_wall_at(
    fit: &DiskFit,
    w: usize,
    (x, y, radius): (f64, f64, f64),
    facing: f64,
    turns: &[f64],
) -> (Vec<[f64; 2]>, Vec<usize>, Vec<f64>) {
    let rim = |turn: f64| {
        let a = facing + turn.to_radians();
        [x + radius * a.cos(), y + radius * a.sin()]
    };
    let share = [fit.loads()[w][0] / turns.len() as f64, 0.0];
    let (mut points, mut contact, mut loads) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..fit.contact.len() {
        if k == w {
            points.push(rim(turns[0]));
            contact.push(w);
            loads.extend(share);
        } else if fit.contact[k] != w {
            points.push(fit.points[k]);
            contact.push(fit.contact[k]);
            loads.extend([fit.normal[k], fit.tangential[k]]);
        }
    }
    for &turn in &turns[1..] {
        points.push(rim(turn));
        contact.push(w);
        loads.extend(share);
    }
    loads.push(fit.gain);
    (points, contact, loads)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::{Column, Domain, Frame, FrameMeta, Source, Units, Wall, WallContacts};
    use photonet_sim::render::camera::{self, Camera};

    /// One disk of diameter 1 pressed by the walls with the given loads (frame units: lengths
    /// in diameters).
    fn squeezed(loads: &[(Wall, f64)]) -> Frame {
        let mut frame = Frame {
            meta: FrameMeta::new(
                Source::Sim,
                Units::Diameters,
                Domain {
                    x0: 0.0,
                    y0: 0.0,
                    x1: 1.0,
                    y1: 1.0,
                },
            ),
            particles: Default::default(),
            contacts: Default::default(),
            walls: Some(WallContacts::default()),
        };
        let total = loads.iter().map(|l| l.1).sum();
        frame.particles.push(0, 0.5, 0.5, 0.5, total);
        let w = frame.walls.as_mut().unwrap();
        for &(wall, force) in loads {
            w.particle.push(0);
            w.wall.push(wall);
            w.normal.push(force);
            w.tangential.push(0.0);
        }
        frame
    }

    /// Puts the frame's wall contacts at the rim points `touching` (the `cx`, `cy` columns the
    /// renderer draws each wall load at), one per wall contact.
    fn touching_at(frame: &mut Frame, touching: &[[f64; 2]]) {
        frame.walls.as_mut().unwrap().extra = ["cx", "cy"]
            .iter()
            .enumerate()
            .map(|(axis, name)| Column {
                name: name.to_string(),
                values: touching.iter().map(|p| p[axis]).collect(),
            })
            .collect();
    }

    /// The disk pressed by `loads` rendered without noise, a diametral pair of `f` showing
    /// `fringes`: the picture, the disk (x, y, R) and its contact points, one per load (the
    /// frame's top wall is the picture's y0 side).
    fn rendered(
        loads: &[(Wall, f64)],
        f: f64,
        fringes: f64,
    ) -> (GreyImage, (f64, f64, f64), Vec<[f64; 2]>, Optics) {
        let walls: Vec<Wall> = loads.iter().map(|l| l.0).collect();
        picture(&squeezed(loads), &walls, f, fringes)
    }

    /// `frame` (one disk) rendered without noise, a diametral pair of `f` showing `fringes`:
    /// the picture, the disk (x, y, R) and the points facing each of `walls`.
    fn picture(
        frame: &Frame,
        walls: &[Wall],
        f: f64,
        fringes: f64,
    ) -> (GreyImage, (f64, f64, f64), Vec<[f64; 2]>, Optics) {
        let default = Camera::default();
        let cam = Camera {
            px_per_d: 30.0,
            optics: Optics {
                fringe_value: 8.0 * f / PI / fringes,
                ..default.optics
            },
            read_noise: 0.0,
            full_well: 0.0,
            bits: 16,
            lighting_gradient: 0.0,
            ..default
        };
        let r = camera::render(frame, &cam, 1);
        let image = GreyImage {
            width: r.width,
            height: r.height,
            data: r.polar,
        };
        let p = &r.truth.particles;
        let (x, y, radius) = (p.x[0], p.y[0], p.r[0]);
        let points = walls
            .iter()
            .map(|wall| match wall {
                Wall::Left => [x - radius, y],
                Wall::Right => [x + radius, y],
                Wall::Top => [x, y - radius],
                Wall::Bottom => [x, y + radius],
            })
            .collect();
        (image, (x, y, radius), points, cam.pixel_optics())
    }

    /// A disk squeezed by `f` from the left and right and pressed by `g` from the top, f
    /// showing 0.8 fringes.
    fn pressed(f: f64, g: f64) -> (GreyImage, (f64, f64, f64), Vec<[f64; 2]>, Optics) {
        rendered(&[(Wall::Left, f), (Wall::Right, f), (Wall::Top, g)], f, 0.8)
    }

    /// A noise-free rendered disk gives back the loads it was rendered with.
    #[test]
    fn recovers_the_wall_loads_of_a_rendered_disk() {
        let (f, g) = (1.0, 0.4);
        let (image, disk, points, optics) = pressed(f, g);
        let fit = fit_disk(&image, disk, 1.0, &points, &optics, &[]).unwrap();
        let expected = [f, f, g];
        for (got, want) in fit.normal.iter().zip(expected) {
            assert!((got - want).abs() < 0.03 * f, "{fit:?}");
        }
        assert!(fit.tangential.iter().all(|t| t.abs() < 0.03 * f), "{fit:?}");
        assert!((fit.gain - 1.0).abs() < 0.01, "{fit:?}");
        assert!(fit.rms < 2e-3, "{fit:?}");
        assert!((fit.total() - (2.0 * f + g)).abs() < 0.05 * f);
    }

    #[test]
    fn the_misfit_at_the_best_gain_finds_the_pictures_gain() {
        // Rendered at gain 1: at the true loads, whatever gain the parameters carry, the best
        // gain is 1 and its misfit that of the exact model; off the loads, a poorer one.
        let (f, g) = (1.0, 0.4);
        let (image, disk, points, optics) = pressed(f, g);
        let model = Model::new(&image, disk, 1.0, &points, &optics, 0.0).unwrap();
        let truth = [f, 0.0, f, 0.0, g, 0.0, 1.0];
        let exact = model.misfit(&truth);
        let mut at_edge = truth;
        at_edge[6] = GAIN_RANGE[0];
        let (cost, gain) = model.misfit_at_best_gain(&at_edge);
        assert!((gain - 1.0).abs() < 1e-3, "{gain}");
        assert!(cost <= exact * 1.001 + 1e-12, "{cost} {exact}");
        assert!(model.misfit(&at_edge) > 10.0 * cost.max(1e-9));
        let mut off = truth;
        off[4] = 2.0 * g;
        assert!(model.misfit_at_best_gain(&off).0 > 10.0 * cost.max(1e-9));
    }

    /// A disk in a force chain, a strong pair of one fringe along it and a weak pair across: its
    /// G² shares give the starts the shape that finds the loads (from uniform starts alone the
    /// fit ends at an RMS residual of 0.16).
    #[test]
    fn shaped_starts_find_the_loads_of_a_force_chain() {
        let (f, g) = (1.0, 0.15);
        let loads = [
            (Wall::Left, f),
            (Wall::Right, f),
            (Wall::Top, g),
            (Wall::Bottom, g),
        ];
        let (image, disk, points, optics) = rendered(&loads, f, 1.0);
        let shares = crate::stress::shares::shares(&image, disk.0, disk.1, disk.2 - 1.0, &points);
        let fit = fit_disk(&image, disk, 1.0, &points, &optics, &shares.sums).unwrap();
        for (got, (_, want)) in fit.normal.iter().zip(loads) {
            assert!((got - want).abs() < 0.03 * f, "{fit:?}");
        }
        assert!(fit.rms < 2e-3, "{fit:?}");
    }

    /// A refit from the right loads replaces a poor fit; one from no load keeps a good fit.
    #[test]
    fn a_refit_is_kept_only_when_it_fits_better() {
        let (f, g) = (1.0, 0.4);
        let (image, disk, points, optics) = pressed(f, g);
        let poor = DiskFit::at_contacts(&[3.0, 0.0, 0.1, 0.0, 0.0, 0.0, 1.0], 1.0, &points);
        let start = vec![[0.9, 0.0], [0.9, 0.0], [0.5, 0.0]];
        let better = refit(&image, disk, 1.0, &optics, &[start], poor);
        assert!(better.rms < 2e-3, "{better:?}");
        assert!(
            (better.total() - (2.0 * f + g)).abs() < 0.05 * f,
            "{better:?}"
        );
        let kept = refit(
            &image,
            disk,
            1.0,
            &optics,
            &[vec![[0.0; 2]; 3]],
            better.clone(),
        );
        assert_eq!(kept, better);
    }

    /// A disk in the dip of a wall of disks touches it at two points 28° either side of the
    /// point facing it, and is pressed down by g from the top: from the facing points the fit
    /// stays poor; with the wall contact placed, its two loads are found.
    #[test]
    fn a_wall_touching_at_two_points_is_placed_where_its_fringes_are() {
        let (f, turn) = (1.0, 28f64);
        let g = 2.0 * f * turn.to_radians().cos();
        let mut frame = squeezed(&[(Wall::Bottom, f), (Wall::Bottom, f), (Wall::Top, g)]);
        let at = |degrees: f64| {
            let a = (degrees - 90.0).to_radians();
            [0.5 + 0.5 * a.cos(), 0.5 + 0.5 * a.sin()]
        };
        let touching = [at(-turn), at(turn), [0.5, 1.0]];
        touching_at(&mut frame, &touching);
        let (image, disk, facing, optics) = picture(&frame, &[Wall::Bottom, Wall::Top], f, 1.0);
        let fit = fit_disk(&image, disk, 1.0, &facing, &optics, &[]).unwrap();
        assert!(fit.rms > RETRY_RMS, "{fit:?}");
        let placed = place_wall_contacts(&image, disk, 1.0, &[0, 1], &optics, fit);
        // The refinement's last step is 1.25°: the points end within it, the residual a
        // quarter of the facing fit's.
        assert!(placed.rms < 0.01, "{placed:?}");
        assert_eq!(placed.contact, vec![0, 1, 0], "{placed:?}");
        let (x, y, _) = disk;
        let mut turns: Vec<f64> = [0, 2]
            .iter()
            .map(|&k| {
                let p = placed.points[k];
                (p[1] - y).atan2(p[0] - x).to_degrees() - 90.0
            })
            .collect();
        turns.sort_by(f64::total_cmp);
        assert!(
            (turns[0] + turn).abs() < 1.25 && (turns[1] - turn).abs() < 1.25,
            "{turns:?}"
        );
        let loads = placed.loads();
        assert!((loads[0][0] - 2.0 * f).abs() < 0.05 * f, "{placed:?}");
        assert!((loads[1][0] - g).abs() < 0.05 * f, "{placed:?}");
    }

    #[test]
    fn a_wall_contact_away_from_its_facing_point_is_found_under_several_fringes() {
        // A disk pressed by the bottom wall 26° off its normal (f_b), balanced by the left and
        // top walls; f_b shows about two fringes. Started at the facing point, the loads land a
        // fringe order off, and every placement started from them stays there.
        let (f, turn) = (1.0, 26f64);
        let (nx, ny) = (
            (turn - 90.0).to_radians().cos(),
            (turn - 90.0).to_radians().sin(),
        );
        let f_b = 1.5 * f;
        let (f_l, f_t) = (f_b * nx, -f_b * ny);
        let mut frame = squeezed(&[(Wall::Bottom, f_b), (Wall::Left, f_l), (Wall::Top, f_t)]);
        let touching = [[0.5 + 0.5 * nx, 0.5 + 0.5 * ny], [0.0, 0.5], [0.5, 1.0]];
        touching_at(&mut frame, &touching);
        let walls = [Wall::Bottom, Wall::Left, Wall::Top];
        let (image, disk, facing, optics) = picture(&frame, &walls, f, 1.5);
        let fit = fit_disk(&image, disk, 1.0, &facing, &optics, &[]).unwrap();
        assert!(fit.rms > RETRY_RMS, "{fit:?}");
        let placed = place_wall_contacts(&image, disk, 1.0, &[0, 1, 2], &optics, fit);
        assert!(placed.rms < 0.02, "{placed:?}");
        let loads = placed.loads();
        for (k, want) in [f_b, f_l, f_t].iter().enumerate() {
            assert!((loads[k][0] - want).abs() < 0.05 * f_b, "{k}: {placed:?}");
        }
    }

    #[test]
    fn the_balanced_family_holds_the_disk_in_balance_and_meets_the_truth() {
        // A disk of radius 1 at the origin with four contacts balanced by construction: two
        // known, the other two's loads found along the family.
        let points = [[1.0, 0.0], [0.0, -1.0], [-1.0, 0.1f64], [-0.3, 0.95]]
            .map(|p| {
                let n = p[0].hypot(p[1]);
                [p[0] / n, p[1] / n]
            })
            .to_vec();
        let net = |loads: &[f64]| {
            let (mut fx, mut fy, mut torque) = (0.0, 0.0, 0.0);
            for (c, p) in points.iter().enumerate() {
                let (fn_, ft) = (loads[2 * c], loads[2 * c + 1]);
                fx += -fn_ * p[0] - ft * p[1];
                fy += -fn_ * p[1] + ft * p[0];
                torque += ft;
            }
            (fx, fy, torque)
        };
        let known = [None, None, Some([0.4, 0.05]), Some([0.7, -0.1])];
        let family = BalancedFamily::of(&points, [0.0, 0.0], &known, &[0, 1]).unwrap();
        assert!(family.is_line());
        for t in [-2.0, 0.0, 0.5, 3.0] {
            let (fx, fy, torque) = net(&family.loads(t));
            assert!(
                fx.abs() + fy.abs() + torque.abs() < 1e-12,
                "{t}: {fx} {fy} {torque}"
            );
        }
        let (t0, t1) = family.range(1.0, 10.0).unwrap();
        for t in [t0, t1] {
            let l = family.loads(t);
            for c in [0, 1] {
                assert!(
                    l[2 * c] >= -1e-12 && l[2 * c + 1].abs() <= l[2 * c] + 1e-12,
                    "{l:?}"
                );
            }
        }
        // One unknown: the balance gives its loads, the ones that made the disk balanced.
        let full = family.loads(0.5 * (t0 + t1));
        let known = [
            Some([full[0], full[1]]),
            None,
            Some([full[4], full[5]]),
            Some([full[6], full[7]]),
        ];
        let one = BalancedFamily::of(&points, [0.0, 0.0], &known, &[1]).unwrap();
        assert!(!one.is_line());
        assert_eq!(one.range(1.0, 10.0), Some((0.0, 0.0)));
        let l = one.loads(0.0);
        assert!(
            (l[2] - full[2]).abs() + (l[3] - full[3]).abs() < 1e-9,
            "{l:?} {full:?}"
        );
    }

    #[test]
    fn a_disk_pressed_into_a_corner_by_two_sliding_contacts_is_fitted_among_its_balanced_loads() {
        pressed_into_a_corner(1.5, None, 0.02);
    }

    #[test]
    fn a_disk_pinched_in_a_corner_under_many_fringes_is_fitted_from_a_poor_fits_gain() {
        // Seven fringes, as the corner disks of the simulator's box carry, and a previous fit
        // fallen into a false minimum at the gain range's edge.
        pressed_into_a_corner(7.0, Some(GAIN_RANGE[0]), RETRY_RMS);
    }

    #[test]
    fn a_wall_touching_at_two_sliding_points_is_split_among_the_balanced_loads() {
        // A disk in the dip between two wall disks: the bottom wall touches 35° and 20° either
        // side of its normal, with tangential loads ∓τ (no net torque) that, with the top
        // wall's known load f, hold the disk: F₁ + F₂ = (0, f) in the frame's axes. Its
        // balanced loads at one point stay poor; split in two, they meet the truth.
        let (f, tau) = (1.0, 0.2);
        let angles = [(-125f64).to_radians(), (-70f64).to_radians()];
        let inward = |a: f64| [-a.cos(), -a.sin()];
        let tangent = |a: f64| [-a.sin(), a.cos()];
        // fn₁ n₁ + fn₂ n₂ = (0, f) − τ (t₁ − t₂), n the inward normals: Cramer's rule.
        let (n1, n2) = (inward(angles[0]), inward(angles[1]));
        let (t1, t2) = (tangent(angles[0]), tangent(angles[1]));
        let rhs = [-tau * (t1[0] - t2[0]), f - tau * (t1[1] - t2[1])];
        let det = n1[0] * n2[1] - n1[1] * n2[0];
        let fn1 = (rhs[0] * n2[1] - rhs[1] * n2[0]) / det;
        let fn2 = (n1[0] * rhs[1] - n1[1] * rhs[0]) / det;
        assert!(fn1 > 2.0 * tau && fn2 > 2.0 * tau, "{fn1} {fn2}");
        let mut frame = squeezed(&[(Wall::Bottom, fn1), (Wall::Bottom, fn2), (Wall::Top, f)]);
        // The frame's f_t is along −t̂.
        frame.walls.as_mut().unwrap().tangential = vec![-tau, tau, 0.0];
        let rim = |a: f64| [0.5 + 0.5 * a.cos(), 0.5 + 0.5 * a.sin()];
        touching_at(&mut frame, &[rim(angles[0]), rim(angles[1]), [0.5, 1.0]]);
        let (image, disk, facing, optics) = picture(&frame, &[Wall::Bottom, Wall::Top], f, 3.0);
        let fit = fit_disk(&image, disk, 1.0, &facing, &optics, &[]).unwrap();
        assert!(fit.rms > RETRY_RMS, "{fit:?}");
        let one_point = RimPoints {
            at: facing.clone(),
            contact: vec![0, 1],
            known: vec![None, Some([f, 0.0])],
            turnable: vec![true, false],
        };
        let alone = fit_balanced_family(&image, disk, 1.0, &optics, &one_point, fit.clone());
        assert!(alone.rms > RETRY_RMS, "{alone:?}");
        let split = RimPoints {
            at: vec![facing[0], facing[1], facing[0]],
            contact: vec![0, 1, 0],
            known: vec![None, Some([f, 0.0]), None],
            turnable: vec![true, false, true],
        };
        let fitted = fit_balanced_family(&image, disk, 1.0, &optics, &split, fit);
        assert!(fitted.rms < 0.02, "{fitted:?}");
        let mut bottom: Vec<[f64; 2]> = [0, 2]
            .iter()
            .map(|&k| [fitted.normal[k], fitted.tangential[k].abs()])
            .collect();
        bottom.sort_by(|a, b| a[0].total_cmp(&b[0]));
        let mut want = [[fn1, tau], [fn2, tau]];
        want.sort_by(|a, b| a[0].total_cmp(&b[0]));
        for (got, want) in bottom.iter().zip(want) {
            assert!(
                (got[0] - want[0]).abs() < 0.05 * f && (got[1] - want[1]).abs() < 0.05 * f,
                "{fitted:?} against {want:?}"
            );
        }
    }

    /// A disk pressed into a corner by two sliding wall contacts, `fringes` at the centre for
    /// its load, fitted among its balanced loads from the wall placement's fit (its gain
    /// replaced by `gain` where given) to below `residual` and within 5% of its loads.
    fn pressed_into_a_corner(fringes: f64, gain: Option<f64>, residual: f64) {
        // The right and bottom walls touch 15° off their normals, away from the corner, as
        // the simulator's rows of wall disks do; two contacts alone hold a disk only along the
        // chord between them, 30° off each normal: f_t = f_n tan 30°, a sliding contact.
        let f = 1.0;
        let rim = |degrees: f64| {
            let a = degrees.to_radians();
            [0.5 + 0.5 * a.cos(), 0.5 + 0.5 * a.sin()]
        };
        let touching = [rim(15.0), rim(-105.0)];
        let chord = {
            let d = [
                touching[1][0] - touching[0][0],
                touching[1][1] - touching[0][1],
            ];
            let n = d[0].hypot(d[1]);
            [d[0] / n, d[1] / n]
        };
        // Each contact's (f_n, f_t) in the renderer's convention: n̂ inward, t̂ = (−n_y, n_x).
        let loads: Vec<[f64; 2]> = touching
            .iter()
            .zip([1.0, -1.0])
            .map(|(p, sign)| {
                let n = [(0.5 - p[0]) * 2.0, (0.5 - p[1]) * 2.0];
                let force = [sign * f * chord[0], sign * f * chord[1]];
                [
                    force[0] * n[0] + force[1] * n[1],
                    -force[0] * n[1] + force[1] * n[0],
                ]
            })
            .collect();
        let mut frame = squeezed(&[(Wall::Right, loads[0][0]), (Wall::Bottom, loads[1][0])]);
        frame.walls.as_mut().unwrap().tangential = loads.iter().map(|l| l[1]).collect();
        touching_at(&mut frame, &touching);
        let walls = [Wall::Right, Wall::Bottom];
        let (image, disk, facing, optics) = picture(&frame, &walls, f, fringes);
        let fit = fit_disk(&image, disk, 1.0, &facing, &optics, &[]).unwrap();
        let mut placed = place_wall_contacts(&image, disk, 1.0, &[0, 1], &optics, fit);
        assert!(placed.rms > RETRY_RMS, "{placed:?}");
        if let Some(gain) = gain {
            placed.gain = gain;
        }
        let rim = RimPoints {
            at: facing.clone(),
            contact: vec![0, 1],
            known: vec![None, None],
            turnable: vec![true, true],
        };
        let balanced = fit_balanced_family(&image, disk, 1.0, &optics, &rim, placed);
        // The placements are refined to 2.5° on scans that sample each pixel once: under seven
        // fringes the contacts end a degree or two off, and the residual at 0.035.
        assert!(balanced.rms < residual, "{balanced:?}");
        for (k, want) in loads.iter().enumerate() {
            let got = balanced.loads()[k];
            assert!((got[0] - want[0]).abs() < 0.05 * f, "{k}: {balanced:?}");
            assert!(
                (got[1].abs() - want[1].abs()).abs() < 0.05 * f,
                "{k}: {balanced:?}"
            );
        }
    }
}
