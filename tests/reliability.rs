//! No path, link or number destroys data, hangs or panics; two inputs never share an output.

use crate::util;
use std::path::Path;
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};

/// Runs `photonet args` in `cwd`, failing the test when it runs longer than `limit` (a hang).
fn run_within(cwd: &Path, args: &[&str], limit: Duration) -> Output {
    let mut child = util::photonet()
        .args(args)
        .current_dir(cwd)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("photonet starts");
    let start = Instant::now();
    while child.try_wait().expect("photonet is waited for").is_none() {
        if start.elapsed() > limit {
            child.kill().ok();
            panic!("photonet {args:?} still runs after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().expect("photonet's output")
}

fn run_in(cwd: &Path, args: &[&str]) -> Output {
    run_within(cwd, args, Duration::from_secs(120))
}

/// `out` failed with exit status 1 (an error, not a panic) and one line containing `message`.
fn assert_error(out: &Output, message: &str) {
    let stderr = util::text(out).1;
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(message),
        "expected `{message}` in:\n{stderr}"
    );
    assert_eq!(stderr.trim().lines().count(), 1, "one line: {stderr}");
}

/// A frame folder at `dir` (the accepted CRLF case of testdata/good).
fn frame_at(dir: &Path) {
    std::fs::create_dir_all(dir).unwrap();
    let good = util::testdata().join("good/crlf");
    for file in ["frame.json", "particles.csv", "contacts.csv", "walls.csv"] {
        std::fs::copy(good.join(file), dir.join(file)).unwrap();
    }
}

#[test]
fn analyze_never_replaces_its_input_the_working_directory_or_a_folder_of_someone_else() {
    let tmp = util::tempdir();
    let root = tmp.path();
    frame_at(&root.join("data/f1"));
    std::fs::write(root.join("data/notes.txt"), "keep me").unwrap();
    let before = util::tree(root);
    for (out, relation) in [
        ("data", "holds the input"),
        ("data/f1", "is the input"),
        ("data/f1/../f1/analysis", "lies inside the input"),
        (".", "is the working directory"),
        ("..", "is the working directory or one of its parents"),
    ] {
        let output = run_in(root, &["analyze", "data/f1", "--out", out, "--no-plots"]);
        assert_error(&output, relation);
        assert_eq!(util::tree(root), before, "--out {out}: the files survive");
    }
    // A folder photonet did not write is not replaced, even when it is not an input.
    std::fs::create_dir(root.join("thesis")).unwrap();
    std::fs::write(root.join("thesis/chapter1.tex"), "precious").unwrap();
    let output = run_in(root, &["analyze", "data/f1", "--out", "thesis"]);
    assert_error(&output, "thesis exists and was not written by photonet");
    assert_eq!(
        std::fs::read_to_string(root.join("thesis/chapter1.tex")).unwrap(),
        "precious"
    );
    // Its own output is replaced whole, run after run.
    for _ in 0..2 {
        let output = run_in(
            root,
            &["analyze", "data/f1", "--out", "report", "--no-plots"],
        );
        assert!(output.status.success(), "{}", util::text(&output).1);
        assert!(root.join("report/summary.json").is_file());
    }
    let names: Vec<_> = std::fs::read_dir(root)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(names.is_empty(), "no staging folder left: {names:?}");
}

#[test]
fn render_and_detect_refuse_outputs_over_their_inputs() {
    let tmp = util::tempdir();
    let root = tmp.path();
    frame_at(&root.join("runs/L3/r000"));
    std::fs::create_dir(root.join("pics")).unwrap();
    image::GrayImage::from_pixel(64, 64, image::Luma([40]))
        .save(root.join("pics/a.png"))
        .unwrap();
    let before = util::tree(root);
    let output = run_in(root, &["render", "runs", "--out", "runs"]);
    assert_error(&output, "output runs is the input runs");
    let output = run_in(root, &["render", "runs", "--out", "runs/rendered"]);
    assert_error(&output, "lies inside the input runs");
    let output = run_in(
        root,
        &[
            "detect",
            "pics/a.png",
            "--diameter-px",
            "20",
            "--out",
            "pics",
        ],
    );
    assert_error(&output, "output pics holds the input pics/a.png");
    assert_eq!(util::tree(root), before);
}

#[test]
fn nothing_to_do_is_one_clear_error_not_a_hang() {
    let tmp = util::tempdir();
    let root = tmp.path();
    std::fs::create_dir(root.join("empty")).unwrap();
    image::GrayImage::from_pixel(64, 64, image::Luma([40]))
        .save(root.join("a.png"))
        .unwrap();
    let limit = Duration::from_secs(20);
    for (args, message) in [
        (vec!["nothing*.png"], "the pattern matches no file"),
        (
            vec!["empty"],
            "no PNG, JPEG or TIFF pictures in this folder",
        ),
        (
            vec!["a.png", "--bright", "{stem}.png"],
            "names the picture itself",
        ),
    ] {
        let mut all = vec!["detect"];
        all.extend(&args);
        all.extend(["--diameter-px", "20", "--out", "out"]);
        let output = run_within(root, &all, limit);
        assert_error(&output, "no picture to analyse");
        assert_error(&output, message);
        assert!(!root.join("out").exists());
    }
}

#[test]
fn symbolic_link_loops_are_walked_once_and_each_frame_counts_once() {
    let tmp = util::tempdir();
    let root = tmp.path();
    frame_at(&root.join("data/f1"));
    std::os::unix::fs::symlink(".", root.join("data/self")).unwrap();
    std::os::unix::fs::symlink("..", root.join("data/f1/up")).unwrap();
    std::os::unix::fs::symlink("../data", root.join("data/again")).unwrap();
    // What a killed run may leave beside its outputs is not a frame of its own.
    frame_at(&root.join("data/.photonet-old-x1"));
    let output = run_within(
        root,
        &[
            "analyze",
            "data",
            "data",
            "./data/f1",
            "--out",
            "report",
            "--no-plots",
        ],
        Duration::from_secs(30),
    );
    assert!(output.status.success(), "{}", util::text(&output).1);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("report/summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["inputs"]["frames"], 1, "{}", summary["inputs"]);
}

/// A bright-field picture of a 6 × 6 square lattice of touching disks, 20 px across.
fn lattice_picture(path: &Path) {
    let mut img = image::GrayImage::from_pixel(160, 160, image::Luma([20]));
    for j in 0..6 {
        for i in 0..6 {
            let (cx, cy) = (20 + 20 * i, 20 + 20 * j);
            imageproc::drawing::draw_filled_circle_mut(&mut img, (cx, cy), 9, image::Luma([220]));
        }
    }
    img.save(path).unwrap();
}

#[test]
fn two_inputs_never_share_an_output() {
    let tmp = util::tempdir();
    let root = tmp.path();
    std::fs::create_dir(root.join("pics")).unwrap();
    lattice_picture(&root.join("pics/a.png"));
    lattice_picture(&root.join("pics/a.tif"));
    let detect = |pictures: &[&str]| {
        let mut args = vec!["detect"];
        args.extend(pictures);
        args.extend(["--diameter-px", "20", "--out", "out"]);
        run_in(root, &args)
    };
    let output = detect(&["pics/a.png", "./pics/a.png"]);
    let (stdout, stderr) = util::text(&output);
    assert!(output.status.success(), "{stderr}");
    assert!(
        stdout.contains("wrote 1 frame under"),
        "the same file once: {stdout}"
    );
    std::fs::remove_dir_all(root.join("out")).unwrap();
    let output = detect(&["pics/a.png", "pics/a.tif"]);
    let (stdout, stderr) = util::text(&output);
    assert!(output.status.success(), "{stderr}");
    assert!(stdout.contains("wrote 2 frames"), "{stdout}");
    assert!(root.join("out/a_png/frame.json").is_file());
    assert!(root.join("out/a_tif/frame.json").is_file());
    let output = run_in(
        root,
        &["simulate", "--rho", "0.8001,0.8004", "--out", "runs"],
    );
    assert_error(&output, "would both be written to rho0.800");
}

#[test]
fn a_lone_refused_picture_is_one_error_and_writes_nothing() {
    let tmp = util::tempdir();
    let root = tmp.path();
    image::GrayImage::from_pixel(100, 80, image::Luma([200]))
        .save(root.join("blank.png"))
        .unwrap();
    let output = run_in(
        root,
        &["detect", "blank.png", "--diameter-px", "20", "--out", "out"],
    );
    assert_error(&output, "blank.png");
    assert_error(&output, "no disks found");
    assert!(
        util::text(&output).0.is_empty(),
        "no report of frames written"
    );
    assert!(!root.join("out/blank").exists());
}

#[test]
fn simulate_refuses_to_mix_systems_in_one_output() {
    let tmp = util::tempdir();
    let root = tmp.path();
    let args = [
        "simulate", "--L", "6", "--vc", "0.05", "--rho", "0.7", "--out", "runs",
    ];
    let output = run_in(root, &args);
    assert!(output.status.success(), "{}", util::text(&output).1);
    let before = util::tree(&root.join("runs"));
    let mut other = args.to_vec();
    other.extend(["--mu", "0.1"]);
    let output = run_in(root, &other);
    assert_error(
        &output,
        "was simulated with other parameters (mu = 0.5 there, 0.1 now)",
    );
    other.extend(["--seed", "9"]);
    let output = run_in(root, &other);
    assert_error(&output, "now, seed ");
    assert_eq!(util::tree(&root.join("runs")), before);
    let output = run_in(root, &args);
    assert!(util::text(&output).0.contains("1 already finished"));
}

#[test]
fn numbers_out_of_range_are_errors_not_panics() {
    let tmp = util::tempdir();
    let root = tmp.path();
    // A frame 200 diameters wide.
    let wide = root.join("wide");
    frame_at(&wide);
    let meta = std::fs::read_to_string(wide.join("frame.json")).unwrap();
    std::fs::write(
        wide.join("frame.json"),
        meta.replace("\"x1\": 3", "\"x1\": 200")
            .replace("\"y1\": 1", "\"y1\": 200"),
    )
    .unwrap();
    for (args, message) in [
        (
            vec!["simulate", "--checkpoint-minutes", "inf"],
            "--checkpoint-minutes inf: must be",
        ),
        (
            vec!["simulate", "--checkpoint-minutes", "nan"],
            "--checkpoint-minutes NaN: must be",
        ),
        (vec!["simulate", "--relax-ke=-1"], "--relax-ke -1: must be"),
        (
            vec!["simulate", "--relax-ke", "inf"],
            "--relax-ke inf: must be",
        ),
        (vec!["simulate", "--L", "100000"], "needs about"),
        (vec!["simulate", "--L", "0"], "L = 0: must be at least 4"),
        (
            vec!["simulate", "--vc", "1e-300"],
            "vc = 1e-300: the compression would take",
        ),
        (
            vec!["bench", "render", "--px-per-d", "0"],
            "px-per-d = 0: must lie in",
        ),
        (
            vec!["bench", "detect", "--mpx", "0"],
            "--mpx 0: picture sizes must lie in",
        ),
        (
            vec!["validate", "--px-per-d", "0"],
            "px-per-d = 0: must lie in",
        ),
        (
            vec!["validate", "--face-inset-px", "10"],
            "face-inset-px = 10: must be under a quarter of px-per-d",
        ),
        (
            vec!["validate", "--size-ratio", "7"],
            "size-ratio = 7: must be",
        ),
        (
            vec!["render", "wide", "--white-light", "--tint", "1.5,0.5,0.5"],
            "tint = [1.5, 0.5, 0.5]: each must lie in [0, 1]",
        ),
        (
            vec!["render", "wide", "--px-per-d", "1000", "--out", "r"],
            "needs about",
        ),
    ] {
        let mut all = args.clone();
        if args[0] == "simulate" {
            all.extend(["--out", "runs"]);
        }
        let output = run_in(root, &all);
        let stderr = util::text(&output).1;
        assert_eq!(output.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(
            stderr.contains(message),
            "{args:?}: `{message}` in {stderr}"
        );
        assert!(
            !stderr.contains("L = 0: L = 0") && !stderr.contains("panicked"),
            "{stderr}"
        );
    }
    assert!(!root.join("runs").exists() && !root.join("r").exists());
    // A disk size that cannot fit in the picture.
    image::GrayImage::from_pixel(64, 64, image::Luma([40]))
        .save(root.join("a.png"))
        .unwrap();
    let output = run_in(
        root,
        &["detect", "a.png", "--diameter-px", "1e9", "--out", "o"],
    );
    assert_eq!(output.status.code(), Some(1));
    assert!(util::text(&output)
        .1
        .contains("cannot be found in a 64 × 64 picture"));
}
