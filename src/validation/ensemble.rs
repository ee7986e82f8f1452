//! Does the image route give the truth's statistics? An ensemble of packings of several sizes is
//! rendered, read back by the pipeline, and analysed three ways on the same packings: with the
//! true forces, with the forces fitted to each disk's fringes (the pipeline's force where the
//! optics are known), and with G² alone. What the paper's analysis sees — S_max and f_p per size,
//! φ and D_f — is compared route against truth. A fourth route puts the fitted forces on the true
//! contact network (each true disk takes the force fitted to the disk detected on it), which
//! separates what the forces change from what the detected contacts and walls change.

use super::{
    camera, deliver, match_disks, packing, settings, write_failed, Case, Delivered, ValidationError,
};
use crate::analysis::network::Network;
use crate::analysis::{self, corners, AnalysisOptions, Report, SizeGroup};
use crate::frame::Frame;
use crate::pipeline;
use crate::stress::StressSettings;
use photonet_sim::protocol::realization_seed;
use photonet_sim::render::camera as render;
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// An ensemble case: the look of the pictures and the ensemble.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EnsembleCase {
    /// Resolution, fringes, size ratio, seed, packing fraction and pictures (its `l` is unused).
    pub look: Case,
    /// Wall lengths L of the sizes.
    pub sizes: Vec<usize>,
    /// Realizations per size.
    pub realizations: usize,
    /// Where each packing's pictures, optics and frames are written (`L<l>/r<NNN>/`), if anywhere.
    pub keep: Option<PathBuf>,
}

/// What the analysis sees of one route.
#[derive(Clone, Debug, Serialize)]
pub struct RouteSummary {
    /// S_max per size, smallest first.
    pub s_max: Vec<f64>,
    /// f_p per size.
    pub f_p: Vec<Option<f64>>,
    /// φ.
    pub phi: Option<f64>,
    /// D_f of the largest size.
    pub d_f: Option<f64>,
}

impl RouteSummary {
    fn of(report: &Report) -> RouteSummary {
        RouteSummary {
            s_max: report.sizes.iter().map(|s| s.curves.s_max).collect(),
            f_p: report.sizes.iter().map(|s| s.curves.f_p).collect(),
            phi: report.phi.map(|p| p.phi),
            d_f: report.fractal.as_ref().map(|f| f.summary.mean),
        }
    }
}

/// A route's differences from the truth.
#[derive(Clone, Debug, Serialize)]
pub struct Agreement {
    /// Largest |f_p − f_p(truth)| over sizes (infinite when one side has no f_p).
    pub f_p: f64,
    /// Largest |S_max / S_max(truth) − 1| over sizes.
    pub s_max: f64,
    /// |φ − φ(truth)|.
    pub phi: f64,
    /// |D_f − D_f(truth)|.
    pub d_f: f64,
}

impl Agreement {
    fn between(route: &RouteSummary, truth: &RouteSummary) -> Agreement {
        let diff = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) => (a - b).abs(),
            _ => f64::INFINITY,
        };
        Agreement {
            f_p: route
                .f_p
                .iter()
                .zip(&truth.f_p)
                .map(|(a, b)| diff(*a, *b))
                .fold(0.0, f64::max),
            s_max: route
                .s_max
                .iter()
                .zip(&truth.s_max)
                .map(|(a, b)| (a / b - 1.0).abs())
                .fold(0.0, f64::max),
            phi: diff(route.phi, truth.phi),
            d_f: diff(route.d_f, truth.d_f),
        }
    }

    /// The targets it misses (empty: all met).
    pub fn misses(&self) -> Vec<String> {
        let mut out = Vec::new();
        for (ok, what) in [
            (
                // f_p is read on the sweep's grid of thresholds: two grid values 0.03 apart
                // differ by 0.03 plus a rounding error.
                self.f_p <= EnsembleTargets::F_P + GRID_ROUNDING,
                format!("f_p off by {:.3}", self.f_p),
            ),
            (
                self.s_max <= EnsembleTargets::S_MAX,
                format!("S_max off by {:.0}%", 100.0 * self.s_max),
            ),
            (
                self.phi <= EnsembleTargets::PHI,
                format!("φ off by {:.3}", self.phi),
            ),
            (
                self.d_f <= EnsembleTargets::D_F,
                format!("D_f off by {:.3}", self.d_f),
            ),
        ] {
            if !ok {
                out.push(what);
            }
        }
        out
    }
}

/// The image route's targets against the truth, with the fitted forces at 40 px per diameter
/// or more and at most 2 fringes at the mean force.
pub struct EnsembleTargets;

/// Rounding allowed in a difference of two thresholds of the sweep's grid.
const GRID_ROUNDING: f64 = 1e-9;

impl EnsembleTargets {
    /// |Δf_p| per size.
    pub const F_P: f64 = 0.03;
    /// |ΔS_max| / S_max per size.
    pub const S_MAX: f64 = 0.10;
    /// |Δφ|.
    pub const PHI: f64 = 0.05;
    /// |ΔD_f|.
    pub const D_F: f64 = 0.03;

    /// Whether a case's look is one the targets hold for.
    pub fn apply(case: &Case) -> bool {
        case.px_per_d >= 40.0 && case.fringes <= 2.0
    }
}

/// The routes of one ensemble analysed on one set of disks, and how they agree with the truth.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    /// The true forces.
    pub truth: RouteSummary,
    /// The fitted forces.
    pub fitted: RouteSummary,
    /// G² alone.
    pub g2: RouteSummary,
    /// The fitted forces on the true contact network.
    pub fitted_on_truth: RouteSummary,
    /// Fitted against truth.
    pub fitted_agreement: Agreement,
    /// G² against truth.
    pub g2_agreement: Agreement,
    /// Fitted forces on the true network against truth.
    pub fitted_on_truth_agreement: Agreement,
    /// Per size, each realization's shift of its spanning threshold from the truth's.
    pub span_shifts: Vec<SpanShifts>,
}

/// An ensemble's routes, with every disk and with the pinched corner disks left out.
#[derive(Clone, Debug, Serialize)]
pub struct EnsembleMetrics {
    /// The case.
    pub case: EnsembleCase,
    /// True disks over the ensemble.
    pub true_disks: usize,
    /// Disks the pipeline found.
    pub found_disks: usize,
    /// Per disk, with each frame's forces in units of its mean: the fraction of true disks
    /// whose fitted force is 0 (not detected, cut by the picture's edge, or not fitted).
    pub unfitted_fraction: f64,
    /// The median of |f_fitted − f_true| over the true disks, in units of the mean force.
    pub median_force_error: f64,
    /// Every disk (the targets are judged here).
    pub all: Comparison,
    /// Without the disks the true frame has pressed by two perpendicular walls
    /// ([`corners::corner_disks`]) — in every route, with their contacts: the protocol's wall
    /// rows pass through each other at the corners and load those disks with 5–8 ⟨f⟩, tens of
    /// fringes that no fit resolves, and each one's missing force lowers its frame's mean.
    pub corners_left_out: Comparison,
}

/// How far each realization of one size moves its spanning threshold (the largest F̄ at which
/// the frame spans, [`super::Metrics::f_span`]) from its true frame's: f_p averages these
/// thresholds over the realizations, so one realization that moves far moves f_p.
#[derive(Clone, Debug, Serialize)]
pub struct SpanShifts {
    /// The wall length L.
    pub size: usize,
    /// Image frame with the fitted forces minus truth, per realization.
    pub fitted: Vec<f64>,
    /// With G² alone minus truth.
    pub g2: Vec<f64>,
    /// The image frame's mean fitted force over its true frame's, per realization: F̄ is in
    /// units of the frame's mean, so a mean 5% low moves every F̄ and the threshold 5% up.
    pub mean_force_ratio: Vec<f64>,
}

/// The three frames of one packing: truth, fitted forces, G².
struct Triple {
    l: usize,
    truth: Frame,
    fitted: Frame,
    g2: Frame,
    fitted_on_truth: Frame,
    /// For each detected disk, the true disk it was matched to.
    matched: Vec<Option<usize>>,
}

impl Triple {
    /// The triple of a packing; its fourth frame puts each detected disk's fitted force on the
    /// true disk it was `matched` to.
    fn new(
        l: usize,
        truth: Frame,
        fitted: Frame,
        g2: Frame,
        matched: Vec<Option<usize>>,
    ) -> Triple {
        let mut fitted_on_truth = truth.clone();
        fitted_on_truth
            .particles
            .force
            .iter_mut()
            .for_each(|f| *f = 0.0);
        for (d, k) in matched.iter().enumerate() {
            if let Some(k) = *k {
                fitted_on_truth.particles.force[k] = fitted.particles.force[d];
            }
        }
        Triple {
            l,
            truth,
            fitted,
            g2,
            fitted_on_truth,
            matched,
        }
    }

    /// The frames without the true frame's corner disks and the detected disks on them.
    fn without_corners(&self) -> Triple {
        let corners = corners::corner_disks(&self.truth);
        let on_corners: Vec<usize> = (0..self.matched.len())
            .filter(|&d| self.matched[d].is_some_and(|k| corners.binary_search(&k).is_ok()))
            .collect();
        let kept: Vec<usize> = (0..self.truth.particles.len())
            .filter(|k| corners.binary_search(k).is_err())
            .collect();
        let renumber = |k: usize| kept.binary_search(&k).ok();
        let matched = (0..self.matched.len())
            .filter(|d| on_corners.binary_search(d).is_err())
            .map(|d| self.matched[d]);
        Triple {
            l: self.l,
            truth: corners::without(&self.truth, &corners),
            fitted: corners::without(&self.fitted, &on_corners),
            g2: corners::without(&self.g2, &on_corners),
            fitted_on_truth: corners::without(&self.fitted_on_truth, &corners),
            matched: matched.map(|m| m.and_then(renumber)).collect(),
        }
    }
}

/// Renders `truth` at the case's look and reads it back twice; with `keep`, writes there what
/// `photonet detect` needs to read the packing again and the three frames.
fn read_back(
    truth: Frame,
    l: usize,
    case: &EnsembleCase,
    seed: u64,
    keep: Option<&Path>,
) -> Result<Triple, ValidationError> {
    let cam = camera(&case.look, &truth)?;
    let r = render::render(&truth, &cam, seed);
    let pictures = deliver(&r, &cam, &case.look);
    let with_optics = settings(&case.look, None, Some(cam.pixel_optics()));
    let analysed = pipeline::analyse(
        &pictures.bright,
        &pictures.polar,
        pictures.partner,
        &with_optics,
        |_| Default::default(),
    )?;
    let g2_only = StressSettings {
        optics: None,
        optics_from_picture: None,
        ..with_optics.stress.clone()
    };
    let g2 = pipeline::measure(
        analysed.found.clone(),
        &pictures.polar,
        &g2_only,
        Default::default(),
    );
    if let Some(dir) = keep {
        write_packing(
            dir,
            &pictures,
            &cam.pixel_optics(),
            &r.truth,
            &analysed.frame,
            &g2.frame,
        )?;
    }
    let matched = match_disks(&r.truth, &analysed);
    if let Some(dir) = keep {
        // Written last: it marks the packing as complete for a resumed run.
        let path = dir.join(MATCHED_FILE);
        let json = serde_json::to_string(&matched).map_err(|e| write_failed(&path, e))?;
        std::fs::write(&path, json + "\n").map_err(|e| write_failed(&path, e))?;
    }
    Ok(Triple::new(l, r.truth, analysed.frame, g2.frame, matched))
}

/// In a kept packing's folder, which true disk each detected disk was matched to; written last,
/// so that a resumed run takes the packings holding it and reads the others back again.
const MATCHED_FILE: &str = "matched.json";

/// In a folder of kept packings, the case they belong to.
const CASE_FILE: &str = "case.json";

/// The packing kept in `dir` by an earlier run of the same case, when it is complete.
fn kept_packing(dir: &Path, l: usize) -> Option<Result<Triple, ValidationError>> {
    let path = dir.join(MATCHED_FILE);
    let text = std::fs::read_to_string(&path).ok()?;
    let read = || -> Result<Triple, ValidationError> {
        let matched = serde_json::from_str(&text).map_err(|e| ValidationError::Kept {
            path: path.clone(),
            message: e.to_string(),
        })?;
        let truth = Frame::read(&dir.join("truth"))?;
        let fitted = Frame::read(&dir.join("fitted"))?;
        let g2 = Frame::read(&dir.join("g2"))?;
        Ok(Triple::new(l, truth, fitted, g2, matched))
    };
    Some(read())
}

/// Checks that the packings kept in `keep` are of this case's look (resolution, fringes,
/// packing, seeds, delivery; the sizes and realizations may differ), or records the look in a
/// new folder.
fn check_kept_case(keep: &Path, case: &EnsembleCase) -> Result<(), ValidationError> {
    let path = keep.join(CASE_FILE);
    let look = serde_json::json!({ "look": case.look, "pictures": case.look.pictures });
    match std::fs::read_to_string(&path) {
        Ok(text) => {
            let same = serde_json::from_str::<serde_json::Value>(&text).is_ok_and(|v| v == look);
            if same {
                Ok(())
            } else {
                Err(ValidationError::Kept {
                    path,
                    message: format!(
                        "the packings kept here are of another case; this one is {look} \
                         (choose another --keep folder)"
                    ),
                })
            }
        }
        Err(_) => {
            std::fs::create_dir_all(keep).map_err(|e| write_failed(keep, e))?;
            let json = serde_json::to_string_pretty(&look).map_err(|e| write_failed(&path, e))?;
            std::fs::write(&path, json + "\n").map_err(|e| write_failed(&path, e))
        }
    }
}

/// One packing's pictures, optics.json (as `photonet render` writes it), and its true, fitted
/// and G² frames.
fn write_packing(
    dir: &Path,
    pictures: &Delivered,
    optics: &photonet_sim::render::optics::Optics,
    truth: &Frame,
    fitted: &Frame,
    g2: &Frame,
) -> Result<(), ValidationError> {
    pictures.write(dir)?;
    let path = dir.join("optics.json");
    let json = serde_json::to_string_pretty(optics).map_err(|e| write_failed(&path, e))?;
    std::fs::write(&path, json + "\n").map_err(|e| write_failed(&path, e))?;
    truth.write(&dir.join("truth"))?;
    fitted.write(&dir.join("fitted"))?;
    g2.write(&dir.join("g2"))?;
    Ok(())
}

/// Analyses one route's frames by size.
fn analyse_route(
    frames: &[(usize, &Frame)],
    sizes: &[usize],
    options: &AnalysisOptions,
) -> Result<Report, ValidationError> {
    let mut groups = Vec::new();
    for &l in sizes {
        let systems = frames
            .iter()
            .filter(|(fl, _)| *fl == l)
            .map(|(_, f)| Network::from_frame(f, options.sides))
            .collect::<Result<Vec<_>, _>>()?;
        groups.push(SizeGroup {
            label: format!("L{l}"),
            systems,
        });
    }
    Ok(analysis::analyze(groups, options, &|| {})?)
}

/// Runs an ensemble case; `tick` is called once per packing read back.
pub fn run_ensemble(
    case: &EnsembleCase,
    tick: &(dyn Fn() + Sync),
) -> Result<EnsembleMetrics, ValidationError> {
    if case.sizes.len() < 2 || case.realizations < 1 {
        return Err(ValidationError::Empty(
            "an ensemble needs two sizes or more and one realization or more",
        ));
    }
    let jobs: Vec<(usize, usize)> = case
        .sizes
        .iter()
        .flat_map(|&l| (0..case.realizations).map(move |r| (l, r)))
        .collect();
    let look = &case.look;
    if let Some(keep) = &case.keep {
        check_kept_case(keep, case)?;
    }
    let triples: Vec<Triple> = jobs
        .par_iter()
        .map(|&(l, r)| {
            let keep = case
                .keep
                .as_ref()
                .map(|k| k.join(format!("L{l}")).join(format!("r{r:03}")));
            if let Some(kept) = keep.as_deref().and_then(|dir| kept_packing(dir, l)) {
                tick();
                return kept;
            }
            let seed = realization_seed(look.seed, l as u64, r as u64);
            let truth = packing(look.size_ratio, l, look.rho, seed)?;
            let t = read_back(truth, l, case, seed ^ 0x5eed, keep.as_deref());
            tick();
            t
        })
        .collect::<Result<_, _>>()?;
    let (mut errors, mut unfitted) = (Vec::new(), 0usize);
    for t in &triples {
        let normalised = |f: &[f64]| {
            let mean = f.iter().sum::<f64>() / f.len().max(1) as f64;
            f.iter().map(|v| v / mean).collect::<Vec<f64>>()
        };
        let truth_f = normalised(&t.truth.particles.force);
        let fit_f = normalised(&t.fitted_on_truth.particles.force);
        for (a, b) in truth_f.iter().zip(&fit_f) {
            unfitted += usize::from(*b == 0.0);
            errors.push((a - b).abs());
        }
    }
    errors.sort_by(f64::total_cmp);
    let median_force_error = errors.get(errors.len() / 2).copied().unwrap_or(f64::NAN);
    let unfitted_fraction = unfitted as f64 / errors.len().max(1) as f64;
    let without: Vec<Triple> = triples.iter().map(Triple::without_corners).collect();
    Ok(EnsembleMetrics {
        unfitted_fraction,
        median_force_error,
        case: case.clone(),
        true_disks: triples.iter().map(|t| t.truth.particles.len()).sum(),
        found_disks: triples.iter().map(|t| t.fitted.particles.len()).sum(),
        all: compare(&triples, &case.sizes)?,
        corners_left_out: compare(&without, &case.sizes)?,
    })
}

/// The four routes of `triples` analysed by size and compared with the truth.
fn compare(triples: &[Triple], sizes: &[usize]) -> Result<Comparison, ValidationError> {
    let options = AnalysisOptions::default();
    let route = |pick: fn(&Triple) -> &Frame| -> Result<RouteSummary, ValidationError> {
        let frames: Vec<(usize, &Frame)> = triples.iter().map(|t| (t.l, pick(t))).collect();
        Ok(RouteSummary::of(&analyse_route(&frames, sizes, &options)?))
    };
    let truth = route(|t| &t.truth)?;
    let fitted = route(|t| &t.fitted)?;
    let g2 = route(|t| &t.g2)?;
    let fitted_on_truth = route(|t| &t.fitted_on_truth)?;
    let mean = |f: &Frame| f.particles.force.iter().sum::<f64>() / f.particles.len().max(1) as f64;
    let mut span_shifts = Vec::new();
    for &l in sizes {
        let mut shifts = SpanShifts {
            size: l,
            fitted: Vec::new(),
            g2: Vec::new(),
            mean_force_ratio: Vec::new(),
        };
        for t in triples.iter().filter(|t| t.l == l) {
            let [truth_span, ..] = super::percolation_summary(&t.truth)?;
            shifts
                .fitted
                .push(super::percolation_summary(&t.fitted)?[0] - truth_span);
            shifts
                .g2
                .push(super::percolation_summary(&t.g2)?[0] - truth_span);
            shifts
                .mean_force_ratio
                .push(mean(&t.fitted_on_truth) / mean(&t.truth));
        }
        span_shifts.push(shifts);
    }
    Ok(Comparison {
        fitted_agreement: Agreement::between(&fitted, &truth),
        g2_agreement: Agreement::between(&g2, &truth),
        fitted_on_truth_agreement: Agreement::between(&fitted_on_truth, &truth),
        truth,
        fitted,
        g2,
        fitted_on_truth,
        span_shifts,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::{Wall, WallContacts};
    use crate::synthetic;

    #[test]
    fn leaving_the_corners_out_drops_them_from_every_route_and_keeps_the_matching() {
        // A 4 × 4 crystal pressed into its bottom-left (disk 0) and bottom-right (disk 3)
        // corners; the "detected" frame lists the disks in reverse order and misses disk 5.
        let mut truth = synthetic::square_crystal(4, 1.0);
        truth.walls = Some(WallContacts {
            particle: vec![0, 0, 1, 3, 3],
            wall: vec![
                Wall::Left,
                Wall::Bottom,
                Wall::Bottom,
                Wall::Bottom,
                Wall::Right,
            ],
            normal: vec![1.0; 5],
            tangential: vec![0.0; 5],
            extra: Vec::new(),
        });
        let order: Vec<usize> = (0..16).rev().filter(|&k| k != 5).collect();
        let mut detected = truth.clone();
        detected.particles = Default::default();
        for &k in &order {
            let p = &truth.particles;
            detected
                .particles
                .push(k as u64, p.x[k], p.y[k], p.r[k], p.force[k]);
        }
        detected.contacts = Default::default();
        detected.walls = None;
        let triple = Triple {
            l: 4,
            truth: truth.clone(),
            fitted: detected.clone(),
            g2: detected,
            fitted_on_truth: truth,
            matched: order.iter().map(|&k| Some(k)).collect(),
        };
        let cut = triple.without_corners();
        assert_eq!(cut.truth.particles.len(), 14);
        assert_eq!(cut.fitted_on_truth.particles.len(), 14);
        assert_eq!(cut.fitted.particles.len(), 13);
        assert_eq!(cut.g2.particles.len(), 13);
        for (d, k) in cut.matched.iter().enumerate() {
            let k = k.expect("every detected disk left is matched");
            assert_eq!(cut.fitted.particles.x[d], cut.truth.particles.x[k]);
            assert_eq!(cut.fitted.particles.y[d], cut.truth.particles.y[k]);
        }
        assert!(corners::corner_disks(&cut.truth).is_empty());
    }
}
