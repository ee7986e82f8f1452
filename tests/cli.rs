//! The command line end to end: help, analysis of frame folders, subdomains, atomic output.

use crate::util;
use photonet::synthetic::{triangular, ForceModel, Triangular};

#[test]
fn help_lists_the_subcommands_with_units() {
    let (stdout, _) = util::text(&util::run(&["--help"]));
    for sub in ["analyze", "demo", "bench"] {
        assert!(stdout.contains(sub), "{stdout}");
    }
    let (stdout, _) = util::text(&util::run(&["analyze", "--help"]));
    for text in [
        "--subdomains",
        "--span",
        "mean radii",
        "units of the mean force",
    ] {
        assert!(
            stdout.contains(text),
            "analyze --help lacks `{text}`:\n{stdout}"
        );
    }
}

/// Writes `realizations` frames of each lattice side under `root/L<side>/r<k>`.
fn write_frames(root: &std::path::Path, sides: &[usize], realizations: u64) {
    for &side in sides {
        for r in 0..realizations {
            let frame = triangular(&Triangular::square(
                side,
                ForceModel::Contact,
                77 * r + side as u64,
            ));
            frame.write(&root.join(format!("L{side}/r{r}"))).unwrap();
        }
    }
}

#[test]
fn analyze_writes_the_report_with_the_fixed_keys() {
    let tmp = util::tempdir();
    let frames = tmp.path().join("frames");
    write_frames(&frames, &[16, 24, 32], 4);
    let out_dir = tmp.path().join("out");
    let out = util::run(&[
        "analyze",
        frames.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let (stdout, stderr) = util::text(&out);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stdout.contains("summary.json"),
        "says where the outputs went: {stdout}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
            .unwrap();
    for key in [
        "phi", "phi_ci95", "f_c", "nu", "err_min", "D_f", "D_f_se", "tau", "sizes",
    ] {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}");
    }
    let sizes = summary["sizes"].as_array().unwrap();
    assert_eq!(sizes.len(), 3);
    for s in sizes {
        for key in ["label", "N", "frames", "S_max", "F_at_S_max", "f_p"] {
            assert!(s.get(key).is_some(), "size lacks {key}");
        }
        assert_eq!(s["frames"], 4);
    }
    assert_eq!(summary["phi_ci95"].as_array().unwrap().len(), 2);
    let curves = std::fs::read_to_string(out_dir.join("curves.csv")).unwrap();
    assert_eq!(curves.lines().count(), 1 + 3 * 501);
    for png in [
        "s_curves.png",
        "phi_fit.png",
        "collapse.png",
        "err_landscape.png",
        "boxcount.png",
        "structure.png",
    ] {
        let bytes = std::fs::read(out_dir.join(png)).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{png}");
    }
}

#[test]
fn subdomains_make_one_size_per_cut_plus_the_whole() {
    let tmp = util::tempdir();
    let frames = tmp.path().join("frames");
    write_frames(&frames, &[48], 3);
    let out_dir = tmp.path().join("out");
    let out = util::run(&[
        "analyze",
        frames.to_str().unwrap(),
        "--subdomains",
        "4,8,16",
        "--out",
        out_dir.to_str().unwrap(),
        "--no-plots",
    ]);
    assert!(out.status.success(), "{}", util::text(&out).1);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
            .unwrap();
    let sizes = summary["sizes"].as_array().unwrap();
    let labels: Vec<&str> = sizes.iter().map(|s| s["label"].as_str().unwrap()).collect();
    assert_eq!(labels, ["1/16", "1/8", "1/4", "full"]);
    let frames_per: Vec<u64> = sizes
        .iter()
        .map(|s| s["frames"].as_u64().unwrap())
        .collect();
    assert_eq!(frames_per, [48, 24, 12, 3]);
    // Contacts per part shrink with the part: N(1/16) < N(1/8) < N(1/4) < N(full).
    let n: Vec<f64> = sizes.iter().map(|s| s["N"].as_f64().unwrap()).collect();
    assert!(n.windows(2).all(|w| w[0] < w[1]), "{n:?}");
    assert!(summary["phi"].as_f64().is_some());

    let out = util::run(&[
        "analyze",
        frames.to_str().unwrap(),
        "--subdomains",
        "4",
        "--no-full",
        "--out",
        out_dir.to_str().unwrap(),
        "--no-plots",
    ]);
    assert!(out.status.success());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(
        summary["sizes"].as_array().unwrap().len(),
        1,
        "the earlier report was replaced whole"
    );
    assert!(summary["phi"].is_null(), "one size has no φ");
}

fn simulate(out: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "simulate",
        "--L",
        "10,12",
        "--realizations",
        "2",
        "--vc",
        "0.05",
        "--rho",
        "0.75,0.82",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    util::run(&args)
}

#[test]
fn simulate_gives_the_same_frames_whatever_the_thread_count_and_skips_finished_work() {
    let tmp = util::tempdir();
    let (one, two) = (tmp.path().join("one"), tmp.path().join("two"));
    let out = simulate(&one, &["--threads", "1"]);
    assert!(out.status.success(), "{}", util::text(&out).1);
    assert!(simulate(&two, &["--threads", "2"]).status.success());
    let (a, b) = (util::tree(&one), util::tree(&two));
    assert_eq!(
        a.len(),
        2 * 2 * 2 * 4,
        "8 frames of 4 files: {:?}",
        a.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    let differing: Vec<_> = a
        .iter()
        .zip(&b)
        .filter(|(x, y)| x != y)
        .map(|(x, _)| &x.0)
        .collect();
    assert!(
        differing.is_empty(),
        "frames differ between 1 and 2 threads: {differing:?}"
    );
    assert!(one.join("L12/r001/rho0.820/walls.csv").is_file());
    let (stdout, _) = util::text(&simulate(&one, &["--threads", "2"]));
    assert!(stdout.contains("4 already finished, 0 to run"), "{stdout}");
    // The analysis reads the simulator's frames.
    let report = tmp.path().join("report");
    let out = util::run(&[
        "analyze",
        one.to_str().unwrap(),
        "--rho",
        "0.82",
        "--out",
        report.to_str().unwrap(),
        "--no-plots",
    ]);
    assert!(out.status.success(), "{}", util::text(&out).1);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(report.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["sizes"].as_array().unwrap().len(), 2);
    assert!(summary["sizes"][0]["pressure"].as_f64().unwrap() > 0.0);
}

#[test]
fn simulate_shards_split_the_realizations() {
    let tmp = util::tempdir();
    let (stdout, _) = util::text(&simulate(tmp.path(), &["--shard", "1/3"]));
    assert!(stdout.contains("1 realizations in this shard"), "{stdout}");
    assert!(tmp.path().join("L10/r001/rho0.750/frame.json").is_file());
    assert!(!tmp.path().join("L10/r000").exists());
}

#[test]
fn a_blow_up_is_reported_with_its_parameters() {
    let tmp = util::tempdir();
    let out = simulate(tmp.path(), &["--dt", "0.1", "--rho", "0.9"]);
    let (_, stderr) = util::text(&out);
    assert!(!out.status.success());
    assert!(
        stderr.contains("blow-up") && stderr.contains("\"dt\":0.1"),
        "{stderr}"
    );
    assert!(stderr.contains("4 of 4 realizations failed"), "{stderr}");
    assert!(
        !tmp.path().join("L10/r000/rho0.900").exists(),
        "no frame of a broken state"
    );
}

#[test]
fn render_writes_images_truth_and_settings_reproducibly() {
    let tmp = util::tempdir();
    let runs = tmp.path().join("runs");
    let out = util::run(&[
        "simulate",
        "--L",
        "10",
        "--vc",
        "0.05",
        "--rho",
        "0.85",
        "--out",
        runs.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", util::text(&out).1);
    let render = |dir: &std::path::Path, extra: &[&str]| {
        let mut args = vec![
            "render",
            runs.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "--px-per-d",
            "20",
        ];
        args.extend_from_slice(extra);
        util::run(&args)
    };
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    assert!(render(&a, &[]).status.success());
    assert!(render(&b, &[]).status.success());
    let frame = a.join("L10/r000/rho0.850");
    for file in [
        "polar.png",
        "bright.png",
        "network.png",
        "render.json",
        "optics.json",
        "truth/frame.json",
        "truth/contacts.csv",
    ] {
        assert!(frame.join(file).is_file(), "{file}");
    }
    let (ta, tb) = (util::tree(&a), util::tree(&b));
    let differing: Vec<_> = ta
        .iter()
        .zip(&tb)
        .filter(|(x, y)| x != y)
        .map(|(x, _)| &x.0)
        .collect();
    assert!(
        ta.len() == tb.len() && differing.is_empty(),
        "the same seed gives other bytes: {differing:?}"
    );
    // 16-bit colour output.
    let c = tmp.path().join("c");
    assert!(render(&c, &["--bits", "16", "--color", "--seed", "5"])
        .status
        .success());
    let png = std::fs::read(c.join("L10/r000/rho0.850/color.png")).unwrap();
    // IHDR: bit depth at byte 24, colour type 2 (RGB) at byte 25.
    assert_eq!((png[24], png[25]), (16, 2));
    // A white-light photograph of a light-field polariscope: near-white between the disks,
    // tinted (red weakest) at the centre of the least loaded one.
    let w = tmp.path().join("w");
    let light_field = [
        "--white-light",
        "--polariscope",
        "bright-field",
        "--background",
        "0.95",
        "--lighting-gradient",
        "0",
    ];
    assert!(render(&w, &light_field).status.success());
    let white = image::open(w.join("L10/r000/rho0.850/white.png"))
        .unwrap()
        .to_rgb8();
    let corner = white.get_pixel(1, 1).0;
    assert!(corner.iter().all(|&v| v > 200), "{corner:?}");
    let p = photonet::frame::Frame::read(&w.join("L10/r000/rho0.850/truth"))
        .unwrap()
        .particles;
    let k = (0..p.len())
        .min_by(|&a, &b| p.force[a].total_cmp(&p.force[b]))
        .unwrap();
    let [r, g, _] = white.get_pixel(p.x[k] as u32, p.y[k] as u32).0;
    assert!(r < g && g < 200, "inside a disk: {r} {g}");
    let truth = photonet::frame::Frame::read(&frame.join("truth")).unwrap();
    assert_eq!(truth.meta.units, photonet::frame::Units::Pixels);
    let settings: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(frame.join("render.json")).unwrap()).unwrap();
    assert!(
        settings["camera"]["optics"]["fringe_value"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    assert_eq!(
        settings["width"].as_u64().unwrap() as f64,
        (truth.meta.domain.x1 - truth.meta.domain.x0 + 20.0).ceil()
    );
}

#[test]
fn render_reports_a_bad_frame_and_renders_the_others() {
    let tmp = util::tempdir();
    let good = tmp.path().join("frames/good");
    photonet::synthetic::square_crystal(6, 1.0)
        .write(&good)
        .unwrap();
    let bad = tmp.path().join("frames/bad");
    std::fs::create_dir_all(&bad).unwrap();
    for f in ["frame.json", "particles.csv", "contacts.csv"] {
        std::fs::copy(util::testdata().join("bad/nan").join(f), bad.join(f)).unwrap();
    }
    let out_dir = tmp.path().join("out");
    let out = util::run(&[
        "render",
        tmp.path().join("frames").to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let (_, stderr) = util::text(&out);
    assert!(!out.status.success());
    assert!(
        stderr.contains("bad") && stderr.contains("`NaN` is not a finite number"),
        "{stderr}"
    );
    assert!(
        stderr.contains("1 of 2 frames could not be rendered"),
        "{stderr}"
    );
    assert!(out_dir.join("good/polar.png").is_file());
    assert!(!out_dir.join("bad").exists());
}

#[test]
fn calibrate_fits_g2_against_the_rendered_forces() {
    let tmp = util::tempdir();
    let runs = tmp.path().join("runs");
    let out = util::run(&[
        "simulate",
        "--L",
        "14",
        "--realizations",
        "3",
        "--vc",
        "0.02",
        "--rho",
        "0.84,0.88",
        "--out",
        runs.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", util::text(&out).1);
    let rendered = tmp.path().join("rendered");
    let out = util::run(&[
        "render",
        runs.to_str().unwrap(),
        "--out",
        rendered.to_str().unwrap(),
        "--fringe-value",
        "300",
    ]);
    assert!(out.status.success(), "{}", util::text(&out).1);
    let file = tmp.path().join("calibration.json");
    let out = util::run(&[
        "calibrate",
        rendered.to_str().unwrap(),
        "--out",
        file.to_str().unwrap(),
    ]);
    let (stdout, stderr) = util::text(&out);
    assert!(out.status.success(), "{stderr}");
    assert!(stdout.contains("Spearman"), "{stdout}");
    let c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    assert!(c["slope"].as_f64().unwrap() > 0.0, "G² grows with force");
    // Measured 0.88 on such packings at 40 px per diameter with the default noise.
    assert!(c["spearman"].as_f64().unwrap() > 0.8, "{c}");
    assert!(c["disks"].as_u64().unwrap() > 500);
    let out = util::run(&[
        "calibrate",
        runs.to_str().unwrap(),
        "--out",
        file.to_str().unwrap(),
    ]);
    assert!(
        util::text(&out).1.contains("no rendered images"),
        "frames are not rendered images"
    );
}

#[test]
fn the_mission_demo_reads_its_own_pictures_back_and_reports_both_routes() {
    let tmp = util::tempdir();
    let report = tmp.path().join("report");
    let out = util::run(&[
        "demo",
        "--sizes",
        "6,8",
        "--realizations",
        "2",
        "--out",
        report.to_str().unwrap(),
    ]);
    let (stdout, stderr) = util::text(&out);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stdout
            .trim_end()
            .ends_with(&format!("{}", report.join("index.html").display())),
        "the last line says where the report is: {stdout}"
    );
    let html = std::fs::read_to_string(report.join("index.html")).unwrap();
    for needle in [
        "truth/s_curves.png",
        "images/s_curves.png",
        "<table>",
        "photonet simulate",
    ] {
        assert!(html.contains(needle), "index.html lacks {needle}");
    }
    let summary = |route: &str| -> serde_json::Value {
        serde_json::from_str(
            &std::fs::read_to_string(report.join(route).join("summary.json")).unwrap(),
        )
        .unwrap()
    };
    let labels = |v: &serde_json::Value| -> Vec<String> {
        v["sizes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["label"].as_str().unwrap().to_string())
            .collect()
    };
    assert_eq!(labels(&summary("truth")), ["L6", "L8"]);
    assert_eq!(
        labels(&summary("images")),
        ["L6", "L8"],
        "image frames keep their sizes"
    );
    assert_eq!(
        labels(&summary("images-subdomains")).len(),
        4,
        "1/16, 1/8, 1/4 and full"
    );
    // The pictures were read back: every true disk found, in frames of their own.
    let truth = photonet::frame::Frame::read(&report.join("runs/L8/r000/rho0.860")).unwrap();
    let image =
        photonet::frame::Frame::read(&report.join("image-frames/L8/r000/rho0.860")).unwrap();
    assert_eq!(image.meta.source, photonet::frame::Source::Image);
    assert_eq!(image.particles.len(), truth.particles.len());
    assert!(report.join("pictures/L8/overlay.png").is_file());
}

/// A small study of one system in two batches: every ρ of Table I analysed by size and cut into
/// parts, the tables written after each batch, the second batch resuming the first's frames,
/// wall contacts deciding percolation.
#[test]
fn the_study_writes_the_tables_in_batches_and_resumes() {
    let tmp = util::tempdir();
    let (out, runs) = (tmp.path().join("results"), tmp.path().join("runs"));
    let args = [
        "study",
        "--systems",
        "reference",
        "--L",
        "8,12",
        "--realizations",
        "2",
        "--batch",
        "1",
        "--vc",
        "2e-3",
        "--out",
        out.to_str().unwrap(),
        "--runs",
        runs.to_str().unwrap(),
    ];
    let first = util::run(&args);
    let (stdout, stderr) = util::text(&first);
    assert!(first.status.success(), "{stderr}");
    assert!(stdout.contains("1 of 2 realizations") && stdout.contains("2 of 2 realizations"));
    assert!(
        stdout.contains("4 realizations in this shard: 2 already finished, 2 to run"),
        "the second batch keeps the first's frames: {stdout}"
    );
    let table = std::fs::read_to_string(out.join("reference/table.csv")).unwrap();
    let rows: Vec<&str> = table.lines().skip(1).collect();
    assert_eq!(rows.len(), 5, "ρ = 0.82 … 0.90: {table}");
    assert!(rows.iter().all(|r| r.split(',').nth(1) == Some("2")));
    for rho in ["0.820", "0.900"] {
        for dir in [
            format!("reference/rho{rho}"),
            format!("reference/subdomains/rho{rho}"),
        ] {
            let summary: serde_json::Value = serde_json::from_str(
                &std::fs::read_to_string(out.join(&dir).join("summary.json")).unwrap(),
            )
            .unwrap();
            for size in summary["sizes"].as_array().unwrap() {
                // Cut 4×4, the four inner parts of each frame have no wall.
                let frames = size["frames"].as_u64().unwrap();
                let walled = if size["label"] == "1/16" {
                    frames * 12 / 16
                } else {
                    frames
                };
                assert_eq!(
                    size["sides_from_walls"].as_u64().unwrap(),
                    walled,
                    "{dir} {}: the outer sides come from walls.csv",
                    size["label"]
                );
            }
        }
    }
    for figure in ["exponents.png", "pressure.png"] {
        assert!(out.join("reference").join(figure).is_file());
    }
    let md = std::fs::read_to_string(out.join("tables.md")).unwrap();
    assert!(
        md.contains("### reference") && md.contains("| 0.900 | 2 |"),
        "{md}"
    );
    // Everything is there: a rerun simulates nothing, and its first batch is analysed on the
    // first batch's realizations only, not on all it finds.
    let first_batch = out.join("reference/batches/table-r001.csv");
    let before = std::fs::read_to_string(&first_batch).unwrap();
    let again = util::run(&args);
    let (stdout, _) = util::text(&again);
    assert!(again.status.success());
    assert!(stdout.contains("4 realizations in this shard: 4 already finished, 0 to run"));
    assert_eq!(std::fs::read_to_string(&first_batch).unwrap(), before);
}
