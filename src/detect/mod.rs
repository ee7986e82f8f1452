//! The image pipeline: a picture of a packing → disks → G² per disk → contacts → a frame.
//!
//! * [`input`]: decoding PNG/JPEG/TIFF pictures, one channel at a time.
//! * [`hough`]: candidate circles from OpenCV's Hough transform (the only OpenCV code).
//! * [`refine`]: sub-pixel rim location and a robust circle fit.
//! * [`disks`]: size classes, duplicates and overlaps, the packing's region, edge flags.
//! * [`contacts`]: the contact graph and the disks touching the container.
//! * [`overlay`]: the picture to check it all by eye.
//! * [`validate`]: the pipeline against rendered packings whose truth is known.

pub mod contacts;
pub mod disks;
pub mod hough;
pub mod input;
pub mod overlay;
pub mod refine;
pub mod validate;

use crate::frame::{Column, Contacts, Domain, Frame, FrameMeta, Source, Units, WallContacts};
use crate::stress::calibration::Calibration;
use crate::stress::g2::GreyImage;
use crate::stress::inversion::{self, DiskFit, Optics};
use crate::stress::shares::{self, Shares};
use anyhow::bail;
use contacts::{Contact, ContactRule};
use disks::{Detection, RadiusRange, Region};
use rayon::prelude::*;
use serde_json::{json, Value};

/// The default G² margin: 2.5% of the smallest class's middle diameter, at least 1 px.
pub fn default_margin_px(classes: &[RadiusRange]) -> f64 {
    (0.025 * disks::smallest_diameter(classes)).max(1.0)
}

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

/// Everything `photonet detect` decides, apart from the files.
#[derive(Clone, Debug)]
pub struct Settings {
    /// Size classes (one for a monodisperse packing, two for a bidisperse one).
    pub classes: Vec<RadiusRange>,
    /// Where the packing is.
    pub region: Region,
    /// How the disks stand out of the detection picture.
    pub foreground: hough::Foreground,
    /// Pixels next to the rim left out of each disk's G².
    pub margin_px: f64,
    /// The contact rule.
    pub contacts: ContactRule,
    /// G² → force, when calibrated.
    pub calibration: Option<Calibration>,
    /// The optics, to fit each disk's contact forces to its fringe pattern (then the force).
    pub optics: Option<Optics>,
}

/// One analysed picture.
#[derive(Clone, Debug)]
pub struct Analysed {
    /// The disks and what was left out.
    pub detection: Detection,
    /// G² of each disk, (full scale)² per px².
    pub g2: Vec<f64>,
    /// Each disk's G² shared among its contacts, in the order of
    /// [`crate::stress::shares::contact_points`] of `frame`.
    pub shares: Vec<Shares>,
    /// Each disk's fitted loads in the same order, when the optics were given (`None` for a
    /// disk cut by the image edge or that could not be fitted); empty without optics.
    pub fits: Vec<Option<DiskFit>>,
    /// Contacts between disks.
    pub contacts: Vec<Contact>,
    /// The frame (pixel units, y down).
    pub frame: Frame,
}

/// Runs the pipeline on a detection image and the stress (polarized) image of the same
/// packing; `describe` goes into frame.json (the source files and settings).
pub fn analyse(
    detect_on: &GreyImage,
    stress: &GreyImage,
    settings: &Settings,
    describe: serde_json::Map<String, Value>,
) -> anyhow::Result<Analysed> {
    if (detect_on.width, detect_on.height) != (stress.width, stress.height) {
        bail!(
            "the detection image is {} × {} pixels but the stress image {} × {}",
            detect_on.width,
            detect_on.height,
            stress.width,
            stress.height
        );
    }
    let detection = disks::detect(
        detect_on,
        &settings.classes,
        settings.region,
        settings.foreground,
    )?;
    if detection.disks.is_empty() {
        let ranges: Vec<String> = settings
            .classes
            .iter()
            .map(|c| format!("{}:{}", c.min, c.max))
            .collect();
        bail!(
            "no disks found (radius range {} px; {} candidate circles rejected)",
            ranges.join(", "),
            detection.rejected.len()
        );
    }
    let contacts = contacts::contacts(&detection.disks, detect_on, stress, settings.contacts);
    let mut frame = to_frame(&detection, &contacts, settings, describe);
    let points = shares::contact_points(&frame);
    let shares: Vec<Shares> = detection
        .disks
        .par_iter()
        .zip(&points)
        .map(|(d, points)| {
            let c = d.circle;
            shares::shares(stress, c.x, c.y, c.r - settings.margin_px, points)
        })
        .collect();
    let g2 = set_forces(&mut frame, &shares, settings.calibration.as_ref());
    let fits = match &settings.optics {
        Some(optics) => fit_forces(stress, &detection, &mut frame, settings.margin_px, optics),
        None => Vec::new(),
    };
    Ok(Analysed {
        detection,
        g2,
        shares,
        fits,
        contacts,
        frame,
    })
}

/// Rounds of [`refit_from_neighbours`].
const NEIGHBOUR_PASSES: usize = 3;

/// Fits every disk's contact forces on the stress picture (none for disks cut by the picture's
/// edge) and writes them into `frame` ([`set_fitted_forces`]); `frame` is the detection's,
/// with its contacts and wall contacts.
pub fn fit_forces(
    stress: &GreyImage,
    detection: &Detection,
    frame: &mut Frame,
    margin_px: f64,
    optics: &Optics,
) -> Vec<Option<DiskFit>> {
    let points = shares::contact_points(frame);
    let mut fits: Vec<Option<DiskFit>> = detection
        .disks
        .par_iter()
        .zip(&points)
        .map(|(d, points)| {
            let c = d.circle;
            let disk = (c.x, c.y, c.r);
            (!d.edge)
                .then(|| inversion::fit_disk(stress, disk, margin_px, points, optics))
                .flatten()
        })
        .collect();
    for _ in 0..NEIGHBOUR_PASSES {
        fits = refit_from_neighbours(stress, detection, &points, margin_px, optics, frame, fits);
    }
    set_fitted_forces(frame, &fits);
    fits
}

/// Refits every disk whose fit stayed poor (RMS residual above [`inversion::RETRY_RMS`]) from
/// its neighbours' fitted loads on the contacts they share (its own for its wall contacts).
fn refit_from_neighbours(
    stress: &GreyImage,
    detection: &Detection,
    points: &[Vec<[f64; 2]>],
    margin_px: f64,
    optics: &Optics,
    frame: &Frame,
    fits: Vec<Option<DiskFit>>,
) -> Vec<Option<DiskFit>> {
    let mut starts: Vec<Vec<f64>> = fits
        .iter()
        .map(|f| f.as_ref().map_or(Vec::new(), |f| f.normal.clone()))
        .collect();
    let c = &frame.contacts;
    for ((&i, &j), &[a, b]) in c.i.iter().zip(&c.j).zip(&shares::slots(frame).0) {
        if let (Some(fi), Some(fj)) = (&fits[i], &fits[j]) {
            starts[i][a] = fj.normal[b];
            starts[j][b] = fi.normal[a];
        }
    }
    fits.into_par_iter()
        .zip(&detection.disks)
        .zip(points)
        .zip(&starts)
        .map(|(((fit, d), points), start)| {
            let fit = fit?;
            if fit.rms <= inversion::RETRY_RMS {
                return Some(fit);
            }
            let c = d.circle;
            let disk = (c.x, c.y, c.r);
            Some(inversion::refit(
                stress, disk, margin_px, points, optics, start, fit,
            ))
        })
        .collect()
}

/// Writes the fitted contact forces into `frame`: each disk's force is its total fitted normal
/// force (0 where no fit, column `fitted` 0); a contact's fn and ft are the means of its two
/// disks' fits (the one fit where only one disk was fitted), a wall contact's its disk's.
fn set_fitted_forces(frame: &mut Frame, fits: &[Option<DiskFit>]) {
    let loads: Vec<Vec<[f64; 2]>> = fits
        .iter()
        .map(|f| match f {
            // The frame's tangent of a contact is minus the fit's t̂ (see `inversion`).
            Some(f) => f
                .normal
                .iter()
                .zip(&f.tangential)
                .map(|(&n, &t)| [n, -t])
                .collect(),
            None => Vec::new(),
        })
        .collect();
    let lists: Vec<&[[f64; 2]]> = loads.iter().map(Vec::as_slice).collect();
    let (pairs, walls) = shares::by_contact(frame, &lists);
    let p = &mut frame.particles;
    p.force = fits
        .iter()
        .map(|f| f.as_ref().map_or(0.0, DiskFit::total))
        .collect();
    p.extra.push(Column {
        name: "fitted".into(),
        values: fits.iter().map(|f| f64::from(f.is_some())).collect(),
    });
    let c = &mut frame.contacts;
    for (k, sides) in pairs.iter().enumerate() {
        let known: Vec<[f64; 2]> = sides.iter().flatten().copied().collect();
        if !known.is_empty() {
            let n = known.len() as f64;
            c.normal[k] = known.iter().map(|v| v[0]).sum::<f64>() / n;
            c.tangential[k] = known.iter().map(|v| v[1]).sum::<f64>() / n;
        }
    }
    if let Some(w) = &mut frame.walls {
        for (k, load) in walls.iter().enumerate() {
            if let Some([n, t]) = load {
                w.normal[k] = *n;
                w.tangential[k] = *t;
            }
        }
    }
    frame.meta.extra.insert(
        "contact_forces".into(),
        json!("fitted to each disk's fringe pattern (--optics): a contact's fn, ft are the means of its two disks' fits"),
    );
}

/// Writes each disk's G² (`g2`) and force into `frame`, with the contacts' G² shares
/// (`share_i`, `share_j`) and, when calibrated, each disk's force measure and whether it lies
/// beyond saturation (`measure`, `saturated`); force = G² without a calibration. Returns G².
fn set_forces(frame: &mut Frame, shares: &[Shares], calibration: Option<&Calibration>) -> Vec<f64> {
    let column = |name: &str, values: Vec<f64>| Column {
        name: name.to_string(),
        values,
    };
    let g2: Vec<f64> = shares.iter().map(Shares::mean).collect();
    let p = &mut frame.particles;
    p.extra.insert(0, column("g2", g2.clone()));
    match calibration {
        Some(cal) => {
            let measures: Vec<f64> = shares
                .iter()
                .zip(&p.r)
                .map(|(s, &r)| cal.measure(&s.sums, r))
                .collect();
            let (forces, beyond): (Vec<f64>, Vec<f64>) = measures
                .iter()
                .map(|&y| {
                    let (f, beyond) = cal.force_of(y);
                    (f, f64::from(beyond))
                })
                .unzip();
            p.force = forces;
            p.extra.push(column("measure", measures));
            p.extra.push(column("saturated", beyond));
        }
        None => p.force.clone_from(&g2),
    }
    let lists: Vec<&[f64]> = shares.iter().map(|s| s.sums.as_slice()).collect();
    let (pairs, _) = shares::by_contact(frame, &lists);
    let c = &mut frame.contacts;
    for (side, name) in [(0, "share_i"), (1, "share_j")] {
        let values = pairs.iter().map(|s| s[side].unwrap_or(0.0)).collect();
        c.extra.push(column(name, values));
    }
    g2
}

/// The packing's domain: the region of interest, or the bounding box of the disks.
fn domain(detection: &Detection, region: Region) -> Domain {
    if let Region::Roi(r) = region {
        return Domain {
            x0: r.x0,
            y0: r.y0,
            x1: r.x1,
            y1: r.y1,
        };
    }
    let mut d = Domain {
        x0: f64::INFINITY,
        y0: f64::INFINITY,
        x1: f64::NEG_INFINITY,
        y1: f64::NEG_INFINITY,
    };
    for disk in &detection.disks {
        let c = disk.circle;
        d.x0 = d.x0.min(c.x - c.r);
        d.y0 = d.y0.min(c.y - c.r);
        d.x1 = d.x1.max(c.x + c.r);
        d.y1 = d.y1.max(c.y + c.r);
    }
    d
}

/// The frame of a detection, with zero forces.
fn to_frame(
    detection: &Detection,
    found: &[Contact],
    settings: &Settings,
    describe: serde_json::Map<String, Value>,
) -> Frame {
    let domain = domain(detection, settings.region);
    let mut meta = FrameMeta::new(Source::Image, Units::Pixels, domain);
    let area: f64 = detection
        .disks
        .iter()
        .map(|d| std::f64::consts::PI * d.circle.r * d.circle.r)
        .sum();
    meta.extra = describe;
    meta.extra
        .insert("area_fraction".into(), json!(area / domain.area()));
    meta.extra.insert(
        "contact_forces".into(),
        json!("not measured: fn = ft = 0 in contacts.csv and walls.csv"),
    );
    let count = |reason| {
        detection
            .rejected
            .iter()
            .filter(|r| r.reason == reason)
            .count()
    };
    meta.extra.insert(
        "rejected".into(),
        json!({
            "weak_rim": count(disks::Rejection::WeakRim),
            "duplicate": count(disks::Rejection::Duplicate),
            "overlap": count(disks::Rejection::Overlap),
            "outside": count(disks::Rejection::Outside),
        }),
    );
    let mut particles = crate::frame::Particles::default();
    for (k, d) in detection.disks.iter().enumerate() {
        particles.push(k as u64, d.circle.x, d.circle.y, d.circle.r, 0.0);
    }
    let column = |name: &str, values: Vec<f64>| Column {
        name: name.to_string(),
        values,
    };
    let disks = &detection.disks;
    particles.extra = vec![
        column("class", disks.iter().map(|d| d.class as f64).collect()),
        column("edge", disks.iter().map(|d| f64::from(d.edge)).collect()),
        column("support", disks.iter().map(|d| d.support).collect()),
    ];
    let mut contacts = Contacts::default();
    for c in found {
        contacts.push(c.i, c.j, 0.0, 0.0);
    }
    contacts.extra = vec![
        column("cx", found.iter().map(|c| c.x).collect()),
        column("cy", found.iter().map(|c| c.y).collect()),
        column("g2", found.iter().map(|c| c.g2).collect()),
        column("darkness", found.iter().map(|c| c.darkness).collect()),
    ];
    let mut walls = WallContacts::default();
    for (k, wall) in contacts::wall_contacts(disks, &domain, settings.contacts.wall_tol_px) {
        walls.particle.push(k);
        walls.wall.push(wall);
        walls.normal.push(0.0);
        walls.tangential.push(0.0);
    }
    Frame {
        meta,
        particles,
        contacts,
        walls: Some(walls),
    }
}
