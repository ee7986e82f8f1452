//! The image pipeline, in order: a picture pair → disks and contacts ([`crate::detect::find`])
//! → forces ([`crate::stress::measure`]) → one frame ([`assemble`]).

use crate::detect::{self, disks, DetectError, DetectSettings, Found};
use crate::frame::{Column, Contacts, Frame, FrameMeta, Particles, Source, Units, WallContacts};
use crate::picture::GreyImage;
use crate::stress::{self, Forces, StressSettings};
use serde_json::{json, Map, Value};

/// Everything `photonet detect` decides, apart from the files.
#[derive(Clone, Debug)]
pub struct Settings {
    /// How disks and contacts are found.
    pub detect: DetectSettings,
    /// How forces are read.
    pub stress: StressSettings,
}

/// One analysed picture.
#[derive(Clone, Debug)]
pub struct Analysed {
    /// What detection found.
    pub found: Found,
    /// The forces read off the stress picture.
    pub forces: Forces,
    /// The frame (pixel units, y down).
    pub frame: Frame,
}

/// Runs the pipeline on a detection picture and the stress (polarized) picture of the same
/// packing (`partner`: the detection picture is a bright-field picture taken beside it);
/// `describe` gives what goes into frame.json (the source files and settings) from what
/// detection found.
pub fn analyse(
    detect_on: &GreyImage,
    stress: &GreyImage,
    partner: bool,
    settings: &Settings,
    describe: impl FnOnce(&Found) -> Map<String, Value>,
) -> Result<Analysed, DetectError> {
    let found = detect::find(detect_on, stress, partner, &settings.detect)?;
    let describe = describe(&found);
    Ok(measure(found, stress, &settings.stress, describe))
}

/// The stress stage and the frame of what detection found; `stress` is the stress picture
/// `found` was read with (whose rim band it carries).
pub fn measure(
    found: Found,
    stress: &GreyImage,
    settings: &StressSettings,
    describe: Map<String, Value>,
) -> Analysed {
    let forces = stress::measure(
        stress,
        &found.layout(),
        &found.edges(),
        found.rim_band_px,
        settings,
    );
    let frame = assemble(&found, &forces, describe);
    Analysed {
        found,
        forces,
        frame,
    }
}

/// Adds the particles' column `g2_chroma`: each disk's mean G² within r − the G² margin on
/// `chroma`, a chromaticity picture ([`crate::picture::chromaticity`]) of the same photo, which
/// its disks' texture and the lighting do not reach; and the contacts' `g2c_i`, `g2c_j`: the
/// contact evidence of `g2_i`, `g2_j` ([`detect::contacts::face_evidence`]) on the same picture.
pub fn add_chromatic_g2(analysed: &mut Analysed, chroma: &GreyImage) {
    let p = &analysed.frame.particles;
    let margin = analysed.forces.margin_px;
    let values = (0..p.len())
        .map(|k| {
            chroma
                .mean_g2_within(p.x[k], p.y[k], p.r[k] - margin)
                .unwrap_or(0.0)
        })
        .collect();
    analysed
        .frame
        .particles
        .extra
        .push(column("g2_chroma", values));
    let disks = &analysed.found.detection.disks;
    let band = analysed.found.rim_band_px;
    let (on_i, on_j): (Vec<f64>, Vec<f64>) = analysed
        .found
        .contacts
        .iter()
        .map(|c| {
            let [on_i, on_j] =
                detect::contacts::face_evidence(chroma, disks[c.i].circle, disks[c.j].circle, band);
            (on_i, on_j)
        })
        .unzip();
    let extra = &mut analysed.frame.contacts.extra;
    extra.push(column("g2c_i", on_i));
    extra.push(column("g2c_j", on_j));
}

fn column(name: &str, values: Vec<f64>) -> Column {
    Column {
        name: name.to_string(),
        values,
    }
}

/// The frame of a detection with its forces: particles with `force` and the columns `g2`,
/// `class`, `edge`, `support` (and `measure`, `saturated` when calibrated, `fitted` and
/// `fit_rms` with optics); contacts with fn, ft and `cx`, `cy`, `g2_i`, `g2_j`, `darkness`, `share_i`,
/// `share_j` (and `fn_i`, `fn_j`, each disk's own fit of fn, with optics); wall
/// contacts; frame.json with `describe`, the area fraction, how contact forces were obtained
/// and the rejected circles.
pub fn assemble(found: &Found, forces: &Forces, describe: Map<String, Value>) -> Frame {
    let detection = &found.detection;
    let disks = &detection.disks;
    let mut meta = FrameMeta::new(Source::Image, Units::Pixels, found.domain);
    let area: f64 = disks
        .iter()
        .map(|d| std::f64::consts::PI * d.circle.r * d.circle.r)
        .sum();
    meta.extra = describe;
    meta.extra
        .insert("area_fraction".into(), json!(area / found.domain.area()));
    meta.extra
        .insert("g2_margin_px".into(), json!(forces.margin_px));
    meta.extra
        .insert("rim_band_px".into(), json!(forces.rim_band_px));
    if let Some(optics) = &forces.optics {
        meta.extra.insert("fit_optics".into(), json!(optics));
    }
    let how = if forces.fits.is_some() {
        "fitted to each disk's fringe pattern: a contact's fn, ft are the means of its two disks' fits"
    } else {
        "not measured: fn = ft = 0 in contacts.csv and walls.csv"
    };
    meta.extra.insert("contact_forces".into(), json!(how));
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
            "opaque": count(disks::Rejection::Opaque),
        }),
    );

    let mut particles = Particles::default();
    for (k, d) in disks.iter().enumerate() {
        particles.push(
            k as u64,
            d.circle.x,
            d.circle.y,
            d.circle.r,
            forces.force[k],
        );
    }
    particles.extra = vec![
        column("g2", forces.g2.clone()),
        column("class", disks.iter().map(|d| d.class as f64).collect()),
        column("edge", disks.iter().map(|d| f64::from(d.edge)).collect()),
        column("support", disks.iter().map(|d| d.support).collect()),
    ];
    if let Some(cal) = &forces.calibrated {
        particles
            .extra
            .push(column("measure", cal.iter().map(|c| c.measure).collect()));
        particles.extra.push(column(
            "saturated",
            cal.iter().map(|c| f64::from(c.saturated)).collect(),
        ));
    }
    if let Some(fits) = &forces.fits {
        particles.extra.push(column(
            "fitted",
            fits.iter().map(|f| f64::from(f.is_some())).collect(),
        ));
        particles.extra.push(column(
            "fit_rms",
            fits.iter()
                .map(|f| f.as_ref().map_or(0.0, |f| f.rms))
                .collect(),
        ));
    }

    let found_contacts = &found.contacts;
    let mut contacts = Contacts::default();
    for (c, load) in found_contacts.iter().zip(&forces.pair_loads) {
        contacts.push(c.i, c.j, load[0], load[1]);
    }
    contacts.extra = vec![
        column("cx", found_contacts.iter().map(|c| c.x).collect()),
        column("cy", found_contacts.iter().map(|c| c.y).collect()),
        column("g2_i", found_contacts.iter().map(|c| c.g2[0]).collect()),
        column("g2_j", found_contacts.iter().map(|c| c.g2[1]).collect()),
        column(
            "darkness",
            found_contacts.iter().map(|c| c.darkness).collect(),
        ),
        column("share_i", forces.pair_shares.iter().map(|s| s[0]).collect()),
        column("share_j", forces.pair_shares.iter().map(|s| s[1]).collect()),
    ];
    if forces.fits.is_some() {
        contacts.extra.extend([
            column("fn_i", forces.pair_sides.iter().map(|s| s[0]).collect()),
            column("fn_j", forces.pair_sides.iter().map(|s| s[1]).collect()),
        ]);
    }

    let mut walls = WallContacts::default();
    for (&(k, wall), load) in found.walls.iter().zip(&forces.wall_loads) {
        walls.particle.push(k);
        walls.wall.push(wall);
        walls.normal.push(load[0]);
        walls.tangential.push(load[1]);
    }
    Frame {
        meta,
        particles,
        contacts,
        walls: Some(walls),
    }
}
