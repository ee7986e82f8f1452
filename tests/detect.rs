//! The image pipeline on rendered packings whose truth is known, and on bad pictures.

use crate::util;
use photonet::frame::Column;
use photonet::validation::{self as validate, Case, Metrics, Pictures, Targets};
use std::path::Path;

fn case(px_per_d: f64, size_ratio: f64) -> Metrics {
    let c = Case {
        px_per_d,
        size_ratio,
        l: 20,
        seed: 1,
        fringes: 0.5,
        margin_px: None,
        rho: validate::RHO,
        face_inset_px: 0.0,
        jpeg_quality: None,
        texture: 0.0,
        texture_px: None,
        pictures: Pictures::TwoPictures,
    };
    validate::run_case(&c, None).unwrap()
}

/// The geometric targets of the issue, which hold at every resolution, and the percolation
/// threshold of the image frame (from G² forces) within `fp_bound` of the true one.
fn assert_geometry(m: &Metrics, fp_bound: f64) {
    let label = format!("{} px/d, q = {}", m.case.px_per_d, m.case.size_ratio);
    assert!(
        m.recall >= Targets::DETECTION,
        "{label}: recall {}",
        m.recall
    );
    assert!(
        m.precision >= Targets::DETECTION,
        "{label}: precision {}",
        m.precision
    );
    assert!(
        m.centre_rms_px <= Targets::CENTRE_PX,
        "{label}: centre {}",
        m.centre_rms_px
    );
    assert!(
        m.radius_rms_px <= Targets::RADIUS_PX,
        "{label}: radius {}",
        m.radius_rms_px
    );
    assert!(m.contact_recall >= Targets::CONTACTS, "{label}: {m:?}");
    assert!(m.contact_precision >= Targets::CONTACTS, "{label}: {m:?}");
    assert!(
        (m.f_span[0] - m.f_span[1]).abs() <= fp_bound,
        "{label}: F_span {} against {}",
        m.f_span[1],
        m.f_span[0]
    );
}

#[test]
fn at_40_and_60_px_per_diameter_disks_contacts_and_g2_meet_the_targets() {
    for (px, q) in [(40.0, 1.0), (60.0, 1.0), (40.0, 1.4), (60.0, 1.4)] {
        let m = case(px, q);
        assert_geometry(&m, 0.15);
        // The Spearman target (0.96–0.99 over packings, mono- and bidisperse), for the G²
        // measure and for the fitted forces.
        assert!(m.spearman >= Targets::SPEARMAN, "{px} px/d, q = {q}: {m:?}");
        assert!(
            m.spearman_fitted >= Targets::SPEARMAN,
            "{px} px/d, q = {q}: {m:?}"
        );
    }
}

/// Real disks' faces often show inset from their edges in the bright field (a chamfered or
/// rough side refracts the light away: PeGS2's Step09 photos, 2 px at 100 px per diameter), so
/// that a dark line divides touching disks. The contact gap is read off the packing and the gap
/// test is left out: the contacts are found (with the gap test 14% of them were, at 40 px/d).
/// The pictures are also saved as JPEG files of quality 75, as most cameras deliver them.
/// (Bidisperse, one small rattler of 153 at the top wall, 0.3 r from its neighbours' faces,
/// falls out of the packing's cluster: recall 0.993.)
#[test]
fn every_target_holds_on_jpeg_pictures_of_disks_whose_faces_show_inset() {
    let c = Case {
        px_per_d: 40.0,
        size_ratio: 1.0,
        l: 14,
        seed: 2,
        fringes: 0.5,
        margin_px: None,
        rho: validate::RHO,
        face_inset_px: 1.0,
        jpeg_quality: Some(75),
        texture: 0.0,
        texture_px: None,
        pictures: Pictures::TwoPictures,
    };
    assert_geometry(&validate::run_case(&c, None).unwrap(), 0.15);
}

/// A light-field colour photograph in white light (tinted disks with dark outlines on a bright
/// background, each channel's fringes at its own wavelengths; 8 bits), read as a user reads a
/// real one: the disks by `--picture auto` on its grey levels, the forces off its green channel
/// with optics measured on the photograph and the material's fringe value. Unloaded disks among
/// fringed ones fall below the local mean there (found through the light field's second mask),
/// the outline's G² is left out by the rim band, and the grey levels show the fringes (no gap
/// test). At 1.5 fringes G² alone ranks the forces at 0.87–0.94, the fitted forces at 0.99.
#[test]
fn every_target_holds_on_a_white_light_photograph_of_a_light_field_polariscope() {
    let c = Case {
        px_per_d: 40.0,
        size_ratio: 1.0,
        l: 14,
        seed: 2,
        fringes: 0.5,
        margin_px: None,
        rho: validate::RHO,
        face_inset_px: 0.0,
        jpeg_quality: None,
        texture: 0.0,
        texture_px: None,
        pictures: Pictures::WhiteLight,
    };
    let m = validate::run_case(&c, None).unwrap();
    assert_geometry(&m, 0.15);
    assert!(m.spearman >= Targets::SPEARMAN, "{m:?}");
    assert!(m.spearman_fitted >= Targets::SPEARMAN, "{m:?}");
}

#[test]
fn at_20_px_per_diameter_disks_and_contacts_are_found_and_g2_ranks_the_forces() {
    for q in [1.0, 1.4] {
        let m = case(20.0, q);
        assert_geometry(&m, 0.25);
        // Resolution-limited: a disk of 8–12 px radius does not resolve the fringes near its
        // contacts, and the contact shares rank the forces at only 0.91–0.95 over packings
        // (README), better than the disk's mean G².
        assert!(m.spearman >= 0.85, "q = {q}: {m:?}");
        assert!(m.spearman > m.spearman_g2, "the shares rank better: {m:?}");
        // The fitted forces meet the target where G² cannot.
        assert!(m.spearman_fitted >= Targets::SPEARMAN, "q = {q}: {m:?}");
    }
}

/// Simulates a small packing and renders it (colour and 16-bit too) under `root`; returns the
/// rendered folder.
fn rendered(root: &Path) -> std::path::PathBuf {
    pictured(root, "0.86", &["--color", "--bits", "16"]).join("rho0.860")
}

/// One mono-frictional L = 12 packing compressed to the packing fractions `rho` (a list) and
/// rendered with `render_flags`: the rendered realization's folder (one folder per ρ).
fn pictured(root: &Path, rho: &str, render_flags: &[&str]) -> std::path::PathBuf {
    let runs = root.join("runs");
    let out = util::run(&[
        "simulate",
        "--system",
        "mono-frictional",
        "--L",
        "12",
        "--realizations",
        "1",
        "--vc",
        "0.002",
        "--rho",
        rho,
        "--out",
        runs.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", util::text(&out).1);
    let rendered = root.join("rendered");
    let mut args = vec![
        "render",
        runs.to_str().unwrap(),
        "--out",
        rendered.to_str().unwrap(),
    ];
    args.extend_from_slice(render_flags);
    let out = util::run(&args);
    assert!(out.status.success(), "{}", util::text(&out).1);
    rendered.join("L12/r000")
}

/// `out` failed with a message naming `file` and `problem`, and nothing was written to `dir`.
fn assert_refused(out: &std::process::Output, file: &str, problem: &str, dir: &Path) {
    let stderr = util::text(out).1;
    assert!(!out.status.success());
    assert!(
        stderr.contains(file) && stderr.contains(problem),
        "{stderr}"
    );
    assert!(!dir.exists(), "nothing written");
}

fn frame_particles(dir: &Path) -> usize {
    photonet::frame::Frame::read(dir).unwrap().particles.len()
}

#[test]
fn detect_writes_frames_that_analyze_reads_from_grey_colour_and_tiff_pictures() {
    let tmp = util::tempdir();
    let dir = rendered(tmp.path());
    let truth = frame_particles(&dir.join("truth"));
    // Grey polarized picture with its bright-field partner.
    let out_dir = tmp.path().join("detected");
    let out = util::run(&[
        "detect",
        dir.join("polar.png").to_str().unwrap(),
        "--bright",
        "bright.png",
        "--diameter-px",
        "40",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let (stdout, stderr) = util::text(&out);
    assert!(out.status.success(), "{stderr}");
    assert!(stdout.contains("detected on"), "{stdout}");
    let frame = out_dir.join("polar");
    for file in [
        "frame.json",
        "particles.csv",
        "contacts.csv",
        "walls.csv",
        "overlay.png",
        "rejected.csv",
    ] {
        assert!(frame.join(file).is_file(), "{file}");
    }
    assert_eq!(frame_particles(&frame), truth);
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(frame.join("frame.json")).unwrap()).unwrap();
    assert_eq!(meta["source"], "image");
    assert_eq!(meta["units"], "px");
    let analysis = tmp.path().join("analysis");
    let out = util::run(&[
        "analyze",
        out_dir.to_str().unwrap(),
        "--subdomains",
        "4",
        "--no-plots",
        "--out",
        analysis.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", util::text(&out).1);
    assert!(analysis.join("summary.json").is_file());

    // The colour picture: red shows the disks, green the fringes.
    let out_dir = tmp.path().join("colour");
    let out = util::run(&[
        "detect",
        dir.join("color.png").to_str().unwrap(),
        "--channel",
        "red",
        "--stress-channel",
        "green",
        "--diameter-px",
        "40",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", util::text(&out).1);
    assert_eq!(frame_particles(&out_dir.join("color")), truth);
    // A colour picture's disks also get their G² on the green chromaticity, and its contacts
    // their evidence on it; a grey one's not.
    let has_chroma = |dir: &Path| {
        let header = |file: &str| {
            let text = std::fs::read_to_string(dir.join(file)).unwrap();
            text.lines().next().unwrap_or_default().to_string()
        };
        let (particles, contacts) = (header("particles.csv"), header("contacts.csv"));
        assert_eq!(
            particles.contains("g2_chroma"),
            contacts.contains("g2c_i,g2c_j")
        );
        particles.contains("g2_chroma")
    };
    assert!(has_chroma(&out_dir.join("color")));
    assert!(!has_chroma(&frame));

    // The 16-bit bright-field picture as TIFF, and as an 8-bit JPEG.
    let tiff = tmp.path().join("tiff");
    std::fs::create_dir_all(&tiff).unwrap();
    let picture = image::open(dir.join("bright.png")).unwrap();
    picture.save(tiff.join("packing.tif")).unwrap();
    picture.to_luma8().save(tiff.join("photo.jpg")).unwrap();
    let out_dir = tmp.path().join("from-tiff");
    let out = util::run(&[
        "detect",
        tiff.to_str().unwrap(),
        "--radius",
        "18:22",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", util::text(&out).1);
    assert_eq!(frame_particles(&out_dir.join("packing")), truth);
    assert_eq!(frame_particles(&out_dir.join("photo")), truth);
}

/// Rows of a frame's CSV file as maps from column to value.
fn rows(path: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let mut reader = csv::Reader::from_path(path).unwrap();
    let header = reader.headers().unwrap().clone();
    reader
        .records()
        .map(|r| {
            header
                .iter()
                .zip(r.unwrap().iter())
                .map(|(h, v)| (h.to_string(), v.to_string()))
                .collect()
        })
        .collect()
}

#[test]
fn the_packing_region_edge_flags_calibration_and_contact_rules_do_what_they_say() {
    let tmp = util::tempdir();
    let dir = rendered(tmp.path());
    let truth = frame_particles(&dir.join("truth"));
    let bright = image::open(dir.join("bright.png")).unwrap().to_luma8();
    let (w, h) = bright.dimensions();
    // A spare disk lying beside the container, 3 diameters away from the packing.
    let mut wide = image::GrayImage::from_pixel(w + 160, h, image::Luma([31]));
    image::imageops::replace(&mut wide, &bright, 0, 0);
    imageproc::drawing::draw_filled_circle_mut(
        &mut wide,
        ((w + 100) as i32, (h / 2) as i32),
        20,
        image::Luma([204]),
    );
    let pictures = tmp.path().join("pictures");
    std::fs::create_dir_all(&pictures).unwrap();
    wide.save(pictures.join("spare.png")).unwrap();
    // The left half of the packing: disks cut by the picture's edge.
    image::imageops::crop_imm(&bright, 0, 0, w / 2, h)
        .to_image()
        .save(pictures.join("half.png"))
        .unwrap();
    let detect = |extra: &[&str], out: &Path| {
        let mut args = vec![
            "detect",
            pictures.to_str().unwrap(),
            "--diameter-px",
            "40",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let out = util::run(&args);
        assert!(out.status.success(), "{}", util::text(&out).1);
    };
    let masked = tmp.path().join("masked");
    detect(&[], &masked);
    assert_eq!(
        frame_particles(&masked.join("spare")),
        truth,
        "the spare disk is left out"
    );
    let outside: Vec<_> = rows(&masked.join("spare/rejected.csv"))
        .into_iter()
        .filter(|r| r["reason"] == "outside")
        .collect();
    assert_eq!(outside.len(), 1, "and reported as outside the packing");
    assert!((outside[0]["x"].parse::<f64>().unwrap() - (w + 100) as f64 - 0.5).abs() < 1.0);
    let half = rows(&masked.join("half/particles.csv"));
    let cut = half.iter().filter(|r| r["edge"] == "1").count();
    assert!(cut >= 3, "disks cut by the right edge are flagged ({cut})");
    for r in &half {
        let (x, rad) = (
            r["x"].parse::<f64>().unwrap(),
            r["r"].parse::<f64>().unwrap(),
        );
        let crosses = x + rad > (w / 2) as f64 - 0.5 || x - rad < 0.5;
        assert_eq!(r["edge"] == "1", crosses, "{r:?}");
    }
    let everything = tmp.path().join("everything");
    detect(&["--no-mask"], &everything);
    assert_eq!(frame_particles(&everything.join("spare")), truth + 1);
    let roi = tmp.path().join("roi");
    let right = format!("{},0,{},{}", w / 2, w, h);
    detect(&["--roi", &right], &roi);
    let inside = frame_particles(&roi.join("spare"));
    assert!(
        inside > truth / 3 && inside < 2 * truth / 3,
        "{inside} of {truth}"
    );
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(roi.join("spare/frame.json")).unwrap())
            .unwrap();
    assert_eq!(meta["domain"]["x0"].as_f64(), Some((w / 2) as f64));
    // A contact rule that asks for an impossible G² keeps no contact.
    let strict = tmp.path().join("strict");
    detect(&["--contact-g2-min", "1e9"], &strict);
    assert!(rows(&strict.join("spare/contacts.csv")).is_empty());
    assert!(!rows(&masked.join("spare/contacts.csv")).is_empty());

    // Calibrated forces: force = (G² r² − intercept)/slope, with the saturated flag.
    let calibration = tmp.path().join("calibration.json");
    let out = util::run(&[
        "calibrate",
        dir.to_str().unwrap(),
        "--out",
        calibration.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", util::text(&out).1);
    let cal: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&calibration).unwrap()).unwrap();
    let calibrated = tmp.path().join("calibrated");
    let polar = dir.join("polar.png");
    let out = util::run(&[
        "detect",
        polar.to_str().unwrap(),
        "--bright",
        "bright.png",
        "--diameter-px",
        "40",
        "--calibration",
        calibration.to_str().unwrap(),
        "--out",
        calibrated.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", util::text(&out).1);
    let number = |k: &str| cal[k].as_f64().unwrap();
    let (slope, intercept) = (number("slope"), number("intercept"));
    let (alpha, beta, gamma) = (number("alpha"), number("beta"), number("gamma"));
    let particles = rows(&calibrated.join("polar/particles.csv"));
    // Each disk's contact shares from contacts.csv; disks against a wall or without contacts
    // have shares that file does not list.
    let mut shares: Vec<Vec<f64>> = vec![Vec::new(); particles.len()];
    for c in rows(&calibrated.join("polar/contacts.csv")) {
        for (disk, share) in [("i", "share_i"), ("j", "share_j")] {
            shares[c[disk].parse::<usize>().unwrap()].push(c[share].parse().unwrap());
        }
    }
    let mut walled = vec![false; particles.len()];
    for w in rows(&calibrated.join("polar/walls.csv")) {
        walled[w["i"].parse::<usize>().unwrap()] = true;
    }
    let mut checked = 0;
    for (k, r) in particles.iter().enumerate() {
        let get = |k: &str| r[k].parse::<f64>().unwrap();
        let f = ((get("measure") - intercept) / slope).max(0.0);
        assert!(
            (get("force") - f).abs() <= 1e-6 * (1.0 + get("force")),
            "{r:?}"
        );
        assert!(r["saturated"] == "0" || r["saturated"] == "1");
        if !walled[k] && !shares[k].is_empty() {
            let sum: f64 = shares[k].iter().map(|s| s.powf(alpha)).sum();
            let y = (sum * get("r").powf(beta)).powf(gamma);
            assert!((get("measure") - y).abs() <= 1e-6 * y, "{r:?}");
            checked += 1;
        }
    }
    assert!(checked > particles.len() / 2, "{checked} disks checked");

    // A calibration of another model (as an older photonet wrote) is refused, naming the file.
    let mut old = cal.clone();
    old["model"] = "G2 r^2 = slope * F + intercept, r the radius in px".into();
    old.as_object_mut().unwrap().remove("alpha");
    let old_file = tmp.path().join("old_calibration.json");
    std::fs::write(&old_file, old.to_string()).unwrap();
    let refused = tmp.path().join("refused");
    let out = util::run(&[
        "detect",
        polar.to_str().unwrap(),
        "--diameter-px",
        "40",
        "--calibration",
        old_file.to_str().unwrap(),
        "--out",
        refused.to_str().unwrap(),
    ]);
    assert_refused(&out, "old_calibration.json", "another version", &refused);

    // The calibration records the margin and channel of its measure; detection adopts its
    // margin and refuses another margin or channel, naming both values.
    let made = cal["settings"]["margin_px"].as_f64().unwrap();
    let meta: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(calibrated.join("polar/frame.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(meta["g2_margin_px"].as_f64(), Some(made));
    for (flag, value, message) in [
        (
            "--margin-px",
            "3.5",
            format!("margin_px = {made}, but this run uses 3.5"),
        ),
        (
            "--stress-channel",
            "green",
            "channel = gray, but this run uses green".to_string(),
        ),
    ] {
        let out = util::run(&[
            "detect",
            polar.to_str().unwrap(),
            "--diameter-px",
            "40",
            "--calibration",
            calibration.to_str().unwrap(),
            flag,
            value,
            "--out",
            refused.to_str().unwrap(),
        ]);
        assert_refused(&out, "calibration.json", &message, &refused);
    }
}

/// For each disk of `found`, the disk of `truth` whose centre is nearest.
fn nearest_true_disks(
    truth: &photonet::frame::Frame,
    found: &photonet::frame::Frame,
) -> Vec<usize> {
    let (t, p) = (&truth.particles, &found.particles);
    (0..p.len())
        .map(|k| {
            (0..t.len())
                .min_by(|&a, &b| {
                    let da = (t.x[a] - p.x[k]).hypot(t.y[a] - p.y[k]);
                    da.total_cmp(&(t.x[b] - p.x[k]).hypot(t.y[b] - p.y[k]))
                })
                .expect("the true frame has disks")
        })
        .collect()
}

/// The true and fitted forces of the disks of `found` that were fitted, each against the true
/// disk `matched` gives it.
fn fitted_against_truth(
    truth: &photonet::frame::Frame,
    found: &photonet::frame::Frame,
    matched: &[usize],
) -> (Vec<f64>, Vec<f64>) {
    let p = &found.particles;
    let fitted = &Column::find(&p.extra, "fitted").unwrap().values;
    (0..p.len())
        .filter(|&k| fitted[k] == 1.0)
        .map(|k| (truth.particles.force[matched[k]], p.force[k]))
        .unzip()
}

#[test]
fn detect_with_the_optics_fits_the_contact_forces_of_a_rendered_picture() {
    let tmp = util::tempdir();
    let dir = rendered(tmp.path());
    let out_dir = tmp.path().join("fitted");
    let detect = |optics: &Path, out_dir: &Path| {
        util::run(&[
            "detect",
            dir.join("polar.png").to_str().unwrap(),
            "--bright",
            "bright.png",
            "--diameter-px",
            "40",
            "--optics",
            optics.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ])
    };
    let out = detect(&dir.join("optics.json"), &out_dir);
    assert!(out.status.success(), "{}", util::text(&out).1);
    let truth = photonet::frame::Frame::read(&dir.join("truth")).unwrap();
    let found = photonet::frame::Frame::read(&out_dir.join("polar")).unwrap();
    let p = &found.particles;
    let matched = nearest_true_disks(&truth, &found);
    let fitted = &Column::find(&p.extra, "fitted").unwrap().values;
    let (true_f, fit_f) = fitted_against_truth(&truth, &found, &matched);
    assert!(true_f.len() > p.len() * 3 / 4, "{} fitted", true_f.len());
    // One fringe at the centre of a disk carrying the mean force (the renderer's default) leaves
    // the heaviest disks with several fringes and the fit more false minima; the neighbours'
    // refits find them (0.985 measured, 0.94 without).
    let disks = photonet::stress::calibration::spearman(&true_f, &fit_f);
    assert!(disks > 0.95, "disk forces rank at {disks}");
    // Contact forces: the fitted fn of each true contact found, against the true fn.
    let true_fn = validate::normal_forces(&truth);
    let c = &found.contacts;
    let (a, b): (Vec<f64>, Vec<f64>) = (0..c.len())
        .filter_map(|k| {
            let (i, j) = (matched[c.i[k]], matched[c.j[k]]);
            true_fn
                .get(&(i.min(j), i.max(j)))
                .map(|&f| (f, c.normal[k]))
        })
        .unzip();
    assert!(a.len() > c.len() * 9 / 10);
    let contacts = photonet::stress::calibration::spearman(&a, &b);
    assert!(contacts > 0.9, "contact forces rank at {contacts}");
    // Either disk's fit of a contact gives its fn (Newton's third law): contacts.csv has both,
    // and where both disks were fitted they agree (median relative difference 0.004 measured;
    // the real-photo target is 20%).
    let side = |name: &str| &c.extra.iter().find(|col| col.name == name).unwrap().values;
    let (fn_i, fn_j) = (side("fn_i"), side("fn_j"));
    let mut differences: Vec<f64> = (0..c.len())
        .filter(|&k| fitted[c.i[k]] == 1.0 && fitted[c.j[k]] == 1.0)
        .filter(|&k| fn_i[k] + fn_j[k] > 0.0)
        .map(|k| 2.0 * (fn_i[k] - fn_j[k]).abs() / (fn_i[k] + fn_j[k]))
        .collect();
    differences.sort_by(f64::total_cmp);
    let median = differences[differences.len() / 2];
    assert!(median < 0.05, "both sides differ by {median} (median)");
    let rms = &Column::find(&p.extra, "fit_rms").unwrap().values;
    assert!((0..p.len()).all(|k| (fitted[k] == 1.0) == (rms[k] > 0.0)));
    // The fitted forces are forces: their scale is the truth's.
    let ratio = fit_f.iter().sum::<f64>() / true_f.iter().sum::<f64>();
    assert!((ratio - 1.0).abs() < 0.1, "fitted / true = {ratio}");

    // An optics file with an impossible fringe value is refused, naming it.
    let bad = tmp.path().join("bad_optics.json");
    let mut optics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("optics.json")).unwrap()).unwrap();
    optics["fringe_value"] = (-1.0).into();
    std::fs::write(&bad, optics.to_string()).unwrap();
    let refused = tmp.path().join("refused");
    let out = detect(&bad, &refused);
    assert_refused(&out, "bad_optics.json", "fringe_value", &refused);
}

/// Without an optics file, `--fringe-value` (N/m) and `--px-per-m` fit the forces with optics
/// measured on the picture: the polariscope, the levels between and inside the disks come out as
/// the renderer's, the forces rank like the truth in the truth's units (the renderer's fringe
/// value, per pixel, is the ratio of the two flags), both sides of a contact agree, and
/// `--fit-forces` alone gives the same forces in fringe units.
#[test]
fn detect_without_optics_measures_them_on_the_picture_and_fits_the_forces() {
    let tmp = util::tempdir();
    let dir = rendered(tmp.path());
    let given: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("optics.json")).unwrap()).unwrap();
    let per_px = given["fringe_value"].as_f64().unwrap();
    let polar = dir.join("polar.png");
    let detect = |flags: &[&str], out_dir: &Path| {
        let mut args = vec![
            "detect",
            polar.to_str().unwrap(),
            "--bright",
            "bright.png",
            "--diameter-px",
            "40",
            "--out",
            out_dir.to_str().unwrap(),
        ];
        args.extend(flags);
        util::run(&args)
    };
    let (fringe_value, px_per_m) = (format!("{}", per_px * 2000.0), "2000");
    let newtons = tmp.path().join("newtons");
    let out = detect(
        &["--fringe-value", &fringe_value, "--px-per-m", px_per_m],
        &newtons,
    );
    assert!(out.status.success(), "{}", util::text(&out).1);
    let meta: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(newtons.join("polar").join("frame.json")).unwrap(),
    )
    .unwrap();
    let measured = &meta["fit_optics"];
    assert_eq!(measured["polariscope"], given["polariscope"]);
    for level in ["background", "light_leak", "intensity"] {
        let (m, g) = (
            measured[level].as_f64().unwrap(),
            given[level].as_f64().unwrap(),
        );
        assert!((m - g).abs() < 0.04, "{level}: measured {m}, rendered {g}");
    }
    let truth = photonet::frame::Frame::read(&dir.join("truth")).unwrap();
    let found = photonet::frame::Frame::read(&newtons.join("polar")).unwrap();
    let p = &found.particles;
    let (true_f, fit_f) = fitted_against_truth(&truth, &found, &nearest_true_disks(&truth, &found));
    assert!(true_f.len() > p.len() * 3 / 4, "{} fitted", true_f.len());
    let ranks = photonet::stress::calibration::spearman(&true_f, &fit_f);
    assert!(ranks > 0.9, "disk forces rank at {ranks}");
    let ratio = fit_f.iter().sum::<f64>() / true_f.iter().sum::<f64>();
    assert!((ratio - 1.0).abs() < 0.2, "fitted / true = {ratio}");
    let two_sided = photonet::bench::photos::two_sided_difference(&found).unwrap();
    assert!(two_sided < 0.1, "both sides differ by {two_sided} (median)");

    // Fringe units: the same fits, divided by the fringe value per pixel.
    let units = tmp.path().join("units");
    let out = detect(&["--fit-forces"], &units);
    assert!(out.status.success(), "{}", util::text(&out).1);
    let in_units = photonet::frame::Frame::read(&units.join("polar")).unwrap();
    let total = |f: &photonet::frame::Frame| f.particles.force.iter().sum::<f64>();
    let scale = total(&found) / total(&in_units);
    assert!(
        (scale / per_px - 1.0).abs() < 0.02,
        "{scale} against {per_px}"
    );

    let refused = tmp.path().join("refused");
    let out = detect(&["--fringe-value", "0", "--px-per-m", "2000"], &refused);
    assert_refused(&out, "--fringe-value", "must be > 0", &refused);

    // `photonet look` draws the fitted frame back onto the picture's pixels: the rendering of
    // the fits ranks the disks' G² as the picture does (0.89 measured; a flipped or shifted
    // rendering ranks near 0), at the same levels.
    let frame_dir = units.join("polar");
    let look_dir = tmp.path().join("look");
    let out = util::run(&[
        "look",
        frame_dir.to_str().unwrap(),
        "--out",
        look_dir.to_str().unwrap(),
        "--crop",
        "10,10,200,150",
    ]);
    assert!(out.status.success(), "{}", util::text(&out).1);
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(look_dir.join("look.json")).unwrap())
            .unwrap();
    let c = &record["comparison"];
    assert!(c["g2_spearman"].as_f64().unwrap() > 0.8, "{c}");
    let level = |side: &str, name: &str| c[side][name].as_f64().unwrap();
    assert!((level("photo", "background") - level("rendering", "background")).abs() < 0.03);
    let side_by_side = image::open(look_dir.join("look.png")).unwrap();
    assert_eq!(
        (side_by_side.width(), side_by_side.height()),
        (2 * 190 + 8, 140)
    );
    // A frame whose forces were not fitted is refused, naming it and what to do.
    let unfitted = tmp.path().join("unfitted");
    std::fs::create_dir_all(&unfitted).unwrap();
    for file in ["particles.csv", "contacts.csv", "walls.csv"] {
        std::fs::copy(frame_dir.join(file), unfitted.join(file)).unwrap();
    }
    let mut meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(frame_dir.join("frame.json")).unwrap())
            .unwrap();
    meta.as_object_mut().unwrap().remove("fit_optics");
    std::fs::write(unfitted.join("frame.json"), meta.to_string()).unwrap();
    let none = tmp.path().join("none");
    let out = util::run(&[
        "look",
        unfitted.to_str().unwrap(),
        "--out",
        none.to_str().unwrap(),
    ]);
    assert_refused(&out, "unfitted", "--fit-forces", &none);
}

#[test]
fn each_bad_picture_is_reported_and_the_rest_of_the_batch_is_processed() {
    let tmp = util::tempdir();
    let dir = rendered(tmp.path());
    let images = tmp.path().join("images");
    std::fs::create_dir_all(&images).unwrap();
    let good = std::fs::read(dir.join("polar.png")).unwrap();
    std::fs::write(images.join("good.png"), &good).unwrap();
    std::fs::copy(dir.join("bright.png"), images.join("good_bright.png")).unwrap();
    std::fs::write(images.join("truncated.png"), &good[..good.len() / 3]).unwrap();
    std::fs::write(images.join("notes.png"), "not a picture\n").unwrap();
    std::fs::write(images.join("empty.png"), "").unwrap();
    image::GrayImage::from_pixel(200, 200, image::Luma([90]))
        .save(images.join("blank.png"))
        .unwrap();
    // A bright-field partner of another size.
    std::fs::write(images.join("odd.png"), &good).unwrap();
    image::GrayImage::from_pixel(100, 80, image::Luma([200]))
        .save(images.join("odd_bright.png"))
        .unwrap();
    let out_dir = tmp.path().join("out");
    let pattern = images.join("*.png");
    let missing = images.join("nothing-*.png");
    let out = util::run(&[
        "detect",
        pattern.to_str().unwrap(),
        missing.to_str().unwrap(),
        "--bright",
        "{stem}_bright.png",
        "--diameter-px",
        "40",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let (stdout, stderr) = util::text(&out);
    assert!(!out.status.success(), "a failed picture fails the run");
    for (name, problem) in [
        ("truncated.png", "cannot decode"),
        ("notes.png", "not an image"),
        ("empty.png", "empty file"),
        ("blank.png", "no disks found"),
        ("odd.png", "bright-field image"),
        ("nothing-*.png", "matches no file"),
    ] {
        let line = stderr
            .lines()
            .find(|l| l.contains(name))
            .unwrap_or_else(|| panic!("no message names {name}:\n{stderr}"));
        assert!(line.contains(problem), "{name}: `{line}`");
        if !name.contains('*') {
            let stem = name.trim_end_matches(".png");
            assert!(!out_dir.join(stem).exists(), "{name}: nothing written");
        }
    }
    assert!(stdout.contains("good.png"), "{stdout}");
    assert!(
        out_dir.join("good/frame.json").is_file(),
        "the good picture"
    );
    assert!(
        !out_dir.join("good_bright").exists(),
        "a bright-field partner is not a picture of its own"
    );
    let leftovers: Vec<_> = std::fs::read_dir(&out_dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(leftovers, vec![std::ffi::OsString::from("good")]);
}

/// What the analysis sees, image route against truth on one small seeded ensemble per look
/// (L = 6, 8, two realizations each, 30 px per diameter, one fringe at the mean force): every
/// disk found; with the fitted forces f_p within 0.05 and S_max within 15% of the truth at each
/// size (0.11 and 8% monodisperse before the disks on the walls were fitted from their balance), closer in f_p than G² alone, each frame's mean force within 15% of its truth's (with
/// the pinched corners and without); and one colour picture (disks in red, fringes in green)
/// giving exactly what the two grey pictures give. The issue's targets (f_p 0.03, S_max 10%, φ
/// 0.05, D_f 0.03) need 40 px/d and larger ensembles: `photonet validate --ensemble`.
#[test]
fn the_image_route_gives_the_truths_cluster_statistics_mono_bidisperse_and_rgb() {
    use photonet::validation::ensemble::{self, EnsembleCase};
    let run = |size_ratio: f64, pictures: Pictures| {
        let look = Case {
            px_per_d: 30.0,
            size_ratio,
            l: 0,
            seed: 1,
            fringes: 1.0,
            margin_px: None,
            rho: validate::RHO,
            face_inset_px: 0.0,
            jpeg_quality: None,
            texture: 0.0,
            texture_px: None,
            pictures,
        };
        let case = EnsembleCase {
            look,
            sizes: vec![6, 8],
            realizations: 2,
            keep: None,
        };
        ensemble::run_ensemble(&case, &|| {}).unwrap()
    };
    for (q, m) in [
        (1.0, run(1.0, Pictures::TwoPictures)),
        (1.4, run(1.4, Pictures::Rgb)),
    ] {
        assert_eq!(m.found_disks, m.true_disks, "q = {q}");
        // Each size lists one spanning-threshold shift per realization, and the fitted forces
        // move no realization's threshold by more than half the mean force.
        let sizes: Vec<usize> = m.all.span_shifts.iter().map(|s| s.size).collect();
        assert_eq!(sizes, vec![6, 8]);
        for s in m
            .all
            .span_shifts
            .iter()
            .chain(&m.corners_left_out.span_shifts)
        {
            assert_eq!((s.fitted.len(), s.g2.len()), (2, 2));
            assert!(s.fitted.iter().all(|d| d.abs() <= 0.5), "q = {q}: {s:?}");
            // The fitted forces keep each frame's mean force, which sets the units of F̄.
            assert!(
                s.mean_force_ratio.iter().all(|r| (r - 1.0).abs() < 0.15),
                "q = {q}: {s:?}"
            );
        }
        let fitted = &m.all.fitted_agreement;
        assert!(
            fitted.f_p <= 0.05,
            "q = {q}: fitted f_p off by {}",
            fitted.f_p
        );
        assert!(
            fitted.s_max <= 0.15,
            "q = {q}: fitted S_max off by {}",
            fitted.s_max
        );
        let mean_fp_error = |route: &ensemble::RouteSummary| {
            route
                .f_p
                .iter()
                .zip(&m.all.truth.f_p)
                .map(|(a, b)| (a.unwrap() - b.unwrap()).abs())
                .sum::<f64>()
        };
        assert!(
            mean_fp_error(&m.all.fitted) < mean_fp_error(&m.all.g2),
            "q = {q}: the fitted forces place f_p better than G²: {:?} {:?} {:?}",
            m.all.truth.f_p,
            m.all.fitted.f_p,
            m.all.g2.f_p
        );
        if q > 1.0 {
            let grey = run(1.4, Pictures::TwoPictures);
            assert_eq!(
                grey.all.fitted.s_max, m.all.fitted.s_max,
                "RGB and grey pictures agree"
            );
            assert_eq!(grey.all.fitted.f_p, m.all.fitted.f_p);
        }
    }
}

/// An ensemble whose packings are kept resumes from them: a rerun reads each complete packing
/// back instead of simulating it again and gives the same figures, and a folder kept for another
/// case is refused.
#[test]
fn an_ensemble_resumes_from_its_kept_packings_and_only_its_own() {
    use photonet::validation::ensemble::{self, EnsembleCase};
    use photonet::validation::ValidationError;
    let dir = util::tempdir();
    let case = |seed: u64| EnsembleCase {
        look: Case {
            px_per_d: 30.0,
            size_ratio: 1.0,
            l: 0,
            seed,
            fringes: 1.0,
            margin_px: None,
            rho: validate::RHO,
            face_inset_px: 0.0,
            jpeg_quality: None,
            texture: 0.0,
            texture_px: None,
            pictures: Pictures::TwoPictures,
        },
        sizes: vec![6, 8],
        realizations: 1,
        keep: Some(dir.path().to_path_buf()),
    };
    let first = ensemble::run_ensemble(&case(1), &|| {}).unwrap();
    let marker = dir.path().join("L8/r000/matched.json");
    assert!(marker.is_file());
    let again = ensemble::run_ensemble(&case(1), &|| {}).unwrap();
    assert_eq!(
        serde_json::to_value(&first.all).unwrap(),
        serde_json::to_value(&again.all).unwrap()
    );
    let other = ensemble::run_ensemble(&case(2), &|| {});
    assert!(matches!(other, Err(ValidationError::Kept { .. })));
}

/// `--picture auto` tries every model and keeps the one that finds the most disks: on one
/// rendered packing (L = 12, 30 px per diameter) it takes the bright-field picture as
/// bright-field and the same picture inverted (a light field: bright background, dark disks)
/// as light-field, finding ≥ 98% of the disks each time. (The polarized picture alone, where
/// unloaded disks barely glow, gives 42 of 116: the dark-field model is the real-photographs
/// issue's work.)
#[test]
fn auto_picks_the_picture_model_that_finds_the_disks() {
    use photonet::detect::{self, DetectSettings, PictureKind};
    let look = Case {
        px_per_d: 30.0,
        size_ratio: 1.0,
        l: 12,
        seed: 3,
        fringes: 1.0,
        margin_px: None,
        rho: validate::RHO,
        face_inset_px: 0.0,
        jpeg_quality: None,
        texture: 0.0,
        texture_px: None,
        pictures: Pictures::TwoPictures,
    };
    let truth = validate::packing(1.0, 12, validate::RHO, 3).unwrap();
    let cam = validate::camera(&look, &truth).unwrap();
    let r = photonet_sim::render::camera::render(&truth, &cam, 3);
    let bright = validate::quantize(r.bright, r.width, r.height, cam.bits);
    let polar = validate::quantize(r.polar, r.width, r.height, cam.bits);
    let settings = DetectSettings {
        picture: PictureKind::Auto,
        ..validate::settings(&look, None, None).detect
    };
    for (picture, model) in [
        (bright.clone(), PictureKind::BrightField),
        (bright.inverted(), PictureKind::LightField),
    ] {
        let found = detect::find(&picture, &polar, false, &settings).unwrap();
        assert_eq!(found.picture, model);
        let n = found.detection.disks.len() as f64;
        let want = truth.particles.len() as f64;
        assert!(
            n >= 0.98 * want && n <= want,
            "{model:?}: {n} of {want} disks"
        );
    }
}

/// A dark-field photo's disks show by their bright rims (light their sides scatter past the
/// analyser) whether loaded or not: on a rendering with rims as bright as Bellybutton's (a 3 px
/// ring at 0.6 of full scale; L = 12, 30 px per diameter, ½ fringe), the polarized picture
/// alone gives 111 of 116 disks, centres within 0.5 px RMS. That is short of the 98% the real
/// photo reaches (0.985): fringe edges draw circles between disks there. With a 2 px ring at
/// 0.25 it gave 81. (`auto` reads it as bright-field, as it reads Bellybutton's photo: the rims
/// and the leak make every disk brighter than the gaps.)
#[test]
fn a_dark_field_picture_with_bright_rims_is_read_alone() {
    use photonet::detect::{self, DetectSettings, PictureKind};
    let look = Case {
        px_per_d: 30.0,
        size_ratio: 1.0,
        l: 12,
        seed: 3,
        fringes: 0.5,
        margin_px: None,
        rho: validate::RHO,
        face_inset_px: 0.0,
        jpeg_quality: None,
        texture: 0.0,
        texture_px: None,
        pictures: Pictures::TwoPictures,
    };
    let truth = validate::packing(1.0, 12, validate::RHO, 3).unwrap();
    let cam = photonet_sim::render::camera::Camera {
        rim_glow: 0.6,
        rim_glow_px: 3.0,
        ..validate::camera(&look, &truth).unwrap()
    };
    let r = photonet_sim::render::camera::render(&truth, &cam, 3);
    let polar = validate::quantize(r.polar, r.width, r.height, cam.bits);
    let settings = DetectSettings {
        picture: PictureKind::Auto,
        ..validate::settings(&look, None, None).detect
    };
    let found = detect::find(&polar, &polar, false, &settings).unwrap();
    let disks = &found.detection.disks;
    let p = &r.truth.particles;
    let mut matched = 0;
    let mut sq = 0.0;
    for k in 0..p.len() {
        let nearest = disks
            .iter()
            .map(|d| (d.circle.x - p.x[k]).hypot(d.circle.y - p.y[k]))
            .fold(f64::INFINITY, f64::min);
        if nearest < 0.25 * p.r[k] {
            matched += 1;
            sq += nearest * nearest;
        }
    }
    let want = p.len() as f64;
    assert!(
        matched as f64 >= 0.95 * want && disks.len() as f64 <= 1.01 * want,
        "{matched} of {want} disks matched, {} found",
        disks.len()
    );
    let rms = (sq / matched as f64).sqrt();
    assert!(rms < 0.5, "centre RMS {rms} px");
}

/// Without --radius the sizes are read off the picture: one class for a monodisperse packing,
/// two for a bidisperse one, each holding its true radii, and `photonet detect` reports them in
/// a form `--radius` takes back.
#[test]
fn the_disks_sizes_are_estimated_when_none_are_given() {
    use photonet::detect::{sizes, PictureKind};
    for (size_ratio, seed) in [(1.0, 5), (1.4, 6)] {
        let look = Case {
            px_per_d: 30.0,
            size_ratio,
            l: 12,
            seed,
            fringes: 1.0,
            margin_px: None,
            rho: validate::RHO,
            face_inset_px: 0.0,
            jpeg_quality: None,
            texture: 0.0,
            texture_px: None,
            pictures: Pictures::TwoPictures,
        };
        let truth = validate::packing(size_ratio, 12, validate::RHO, seed).unwrap();
        let cam = validate::camera(&look, &truth).unwrap();
        let r = photonet_sim::render::camera::render(&truth, &cam, seed);
        let bright = validate::quantize(r.bright, r.width, r.height, cam.bits);
        let radii: Vec<f64> = r.truth.particles.r.clone();
        let estimate = sizes::estimate(&bright.inverted(), &PictureKind::MODELS).unwrap();
        assert_eq!(estimate.picture, PictureKind::LightField);
        let classes = estimate.classes;
        assert_eq!(
            classes.len(),
            if size_ratio > 1.0 { 2 } else { 1 },
            "{classes:?}"
        );
        for r in &radii {
            assert!(
                classes.iter().any(|c| c.min <= *r && *r <= c.max),
                "true radius {r} outside {classes:?}"
            );
        }
        for c in &classes {
            assert!(c.max / c.min < 1.3, "{classes:?} too wide");
        }
        let tmp = util::tempdir();
        let png = tmp.path().join("bright.png");
        bright.to_luma8().save(&png).unwrap();
        let out_dir = tmp.path().join("out");
        let out = util::run(&[
            "detect",
            png.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        let (stdout, stderr) = util::text(&out);
        assert!(out.status.success(), "{stderr}");
        assert!(
            stdout.contains("radii estimated from the picture"),
            "{stdout}"
        );
        let found = frame_particles(&out_dir.join("bright"));
        assert!(
            found as f64 >= 0.98 * radii.len() as f64,
            "{found} of {}",
            radii.len()
        );
        // The reported classes, given back as --radius (touching ones too), are taken.
        let reported = stdout
            .split("radii estimated from the picture: ")
            .nth(1)
            .and_then(|rest| rest.split(" px").next())
            .unwrap_or_else(|| panic!("no classes in {stdout}"));
        let mut given = vec!["detect", png.to_str().unwrap(), "--out"];
        let given_dir = tmp.path().join("given");
        given.push(given_dir.to_str().unwrap());
        for class in reported.split(", ") {
            given.extend(["--radius", class]);
        }
        let out = util::run(&given);
        assert!(out.status.success(), "{reported}: {}", util::text(&out).1);
        let given_found = frame_particles(&given_dir.join("bright"));
        assert!(
            given_found as f64 >= 0.98 * radii.len() as f64,
            "{given_found} of {} with {reported}",
            radii.len()
        );
        if let [small, large] = classes[..] {
            // Touching classes are taken; overlapping ones refused.
            let cut = (small.max * large.min).sqrt();
            for (upper, ok) in [(cut, true), (cut + 1.0, false)] {
                let (a, b) = (
                    format!("{:.3}:{upper:.3}", small.min),
                    format!("{cut:.3}:{:.3}", large.max),
                );
                let out = util::run(&[
                    "detect",
                    png.to_str().unwrap(),
                    "--out",
                    tmp.path().join("touching").to_str().unwrap(),
                    "--radius",
                    &a,
                    "--radius",
                    &b,
                ]);
                let (_, stderr) = util::text(&out);
                assert_eq!(out.status.success(), ok, "{a} {b}: {stderr}");
                assert!(ok || stderr.contains("overlap"), "{stderr}");
            }
        } else {
            // A picture without disks is refused by name, and nothing is written.
            let blank = tmp.path().join("blank.png");
            image::GrayImage::from_pixel(200, 200, image::Luma([90]))
                .save(&blank)
                .unwrap();
            let blank_out = tmp.path().join("blank-out");
            let out = util::run(&[
                "detect",
                blank.to_str().unwrap(),
                "--out",
                blank_out.to_str().unwrap(),
            ]);
            assert_refused(&out, "blank.png", "cannot tell the disks' size", &blank_out);
        }
    }
}

/// A compressed packing pictured at two packing fractions and detected with `--track`: every
/// disk keeps its id from one picture to the next (the simulator's ids are the truth), and
/// tracks are never swapped.
#[test]
fn track_keeps_each_disks_id_through_a_compression() {
    let tmp = util::tempdir();
    let realization = pictured(tmp.path(), "0.84,0.86", &[]);
    let frames = ["rho0.840", "rho0.860"].map(|f| realization.join(f));
    let detected = tmp.path().join("detected");
    let mut args = vec!["detect".to_string()];
    args.extend(
        frames
            .iter()
            .map(|f| f.join("bright.png").display().to_string()),
    );
    args.extend(
        [
            "--diameter-px",
            "40",
            "--track",
            "--out",
            detected.to_str().unwrap(),
        ]
        .map(String::from),
    );
    let out = util::run(&args.iter().map(String::as_str).collect::<Vec<_>>());
    let (stdout, stderr) = util::text(&out);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stdout.contains("linked the frames in this order"),
        "{stdout}"
    );
    // Per frame: the simulator's id of each true disk → the track of the detected disk on it.
    let tracks: Vec<std::collections::HashMap<String, String>> = frames
        .iter()
        .zip(["rho0.840", "rho0.860"])
        .map(|(frame, name)| {
            let truth = rows(&frame.join("truth/particles.csv"));
            let found = rows(&detected.join(name).join("bright/particles.csv"));
            let num = |row: &std::collections::HashMap<String, String>, k: &str| -> f64 {
                row[k].parse().unwrap()
            };
            truth
                .iter()
                .filter_map(|t| {
                    let f = found.iter().find(|f| {
                        (num(f, "x") - num(t, "x")).hypot(num(f, "y") - num(t, "y"))
                            < 0.25 * num(t, "r")
                    })?;
                    Some((t["id"].clone(), f["track"].clone()))
                })
                .collect()
        })
        .collect();
    let truth = rows(&frames[0].join("truth/particles.csv")).len();
    assert!(tracks[0].len() >= truth - 1 && tracks[1].len() >= truth - 1);
    let kept = tracks[0]
        .iter()
        .filter(|(id, track)| tracks[1].get(*id) == Some(*track))
        .count();
    assert!(kept >= truth - 2, "{kept} of {truth} ids kept");
    let swapped = tracks[0]
        .iter()
        .filter(|(id, track)| tracks[1].iter().any(|(i, t)| t == *track && i != *id))
        .count();
    assert_eq!(swapped, 0);
}

/// Small bidisperse disks (radii 7.5 and 10.5 px, 9.2 and 12.8, then 10.8 and 15.2) in a
/// dark-field picture whose rims glow, JPEG-compressed: the estimate finds both sizes. Over the
/// estimate's range three times wide the transform found 19 of the 200 disks of 9.2 and 12.8
/// px, whose radii gave one class of 1.4–63 px (it now searches the range as three classes);
/// with the scan's small bins read at the picture's own scale, the disks of 7.5 and 10.5 px
/// gave one class of 6.9–26.8 px (they are now enlarged to 12 px).
#[test]
fn the_sizes_of_small_disks_are_estimated_on_a_dark_field_picture_with_glowing_rims() {
    use photonet::detect::{sizes, PictureKind};
    for (px_per_d, seed) in [(18.0, 5), (22.0, 3), (26.0, 4)] {
        let look = Case {
            px_per_d,
            size_ratio: 1.4,
            l: 16,
            seed,
            fringes: 1.5,
            margin_px: None,
            rho: validate::RHO,
            face_inset_px: 0.0,
            jpeg_quality: Some(85),
            texture: 0.0,
            texture_px: None,
            pictures: Pictures::TwoPictures,
        };
        let truth = validate::packing(1.4, 16, validate::RHO, seed).unwrap();
        let cam = photonet_sim::render::camera::Camera {
            rim_glow: 0.6,
            rim_glow_px: 2.0,
            ..validate::camera(&look, &truth).unwrap()
        };
        let r = photonet_sim::render::camera::render(&truth, &cam, seed);
        let polar = validate::quantize(r.polar, r.width, r.height, cam.bits);
        let classes = sizes::estimate(&polar, &PictureKind::MODELS)
            .unwrap()
            .classes;
        assert_eq!(classes.len(), 2, "{px_per_d} px/d: {classes:?}");
        for r in &r.truth.particles.r {
            assert!(
                classes.iter().any(|c| c.min <= *r && *r <= c.max),
                "{px_per_d} px/d: true radius {r} outside {classes:?}"
            );
        }
    }
}
