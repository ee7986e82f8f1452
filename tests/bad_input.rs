//! Every bad frame under testdata/bad gives its one clear message, a non-zero exit and no output.

use crate::util;

#[test]
fn each_bad_frame_is_reported_and_nothing_is_written() {
    let bad = util::testdata().join("bad");
    let mut cases: Vec<_> = std::fs::read_dir(&bad)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    cases.sort();
    assert!(cases.len() >= 45, "the bad-input cases are in testdata/bad");
    for case in cases {
        let expect = std::fs::read_to_string(case.join("expect.txt")).unwrap();
        let tmp = util::tempdir();
        let out_dir = tmp.path().join("out");
        let out = util::run(&[
            "analyze",
            case.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        let (_, stderr) = util::text(&out);
        assert!(
            !out.status.success(),
            "{}: exit status {:?}",
            case.display(),
            out.status
        );
        assert!(
            stderr.contains(expect.trim()),
            "{}: expected `{}` in:\n{stderr}",
            case.display(),
            expect.trim()
        );
        assert!(
            stderr.contains(case.file_name().unwrap().to_str().unwrap()),
            "names the frame"
        );
        assert_eq!(stderr.lines().count(), 1, "one line: {stderr}");
        let first = expect.trim().split(": ").last().unwrap_or_default();
        assert_eq!(stderr.matches(first).count(), 1, "said once: {stderr}");
        assert!(!out_dir.exists(), "{}: output left behind", case.display());
        let leftovers: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().collect();
        assert!(
            leftovers.is_empty(),
            "temporary files left behind: {leftovers:?}"
        );
    }
}

#[test]
fn variants_of_a_good_frame_read_as_the_frame_itself() {
    let good = util::testdata().join("good");
    let plain = photonet::frame::Frame::read(&good.join("spaces")).unwrap();
    let mut cases = 0;
    for entry in std::fs::read_dir(&good).unwrap() {
        let case = entry.unwrap().path();
        let frame = photonet::frame::Frame::read(&case)
            .unwrap_or_else(|e| panic!("{}: {e}", case.display()));
        let (p, q) = (&frame.particles, &plain.particles);
        assert_eq!(
            (&p.id, &p.x, &p.y, &p.r, &p.force),
            (&q.id, &q.x, &q.y, &q.r, &q.force)
        );
        assert_eq!(
            frame.contacts.normal,
            plain.contacts.normal,
            "{}",
            case.display()
        );
        assert_eq!(frame.meta.domain, plain.meta.domain, "{}", case.display());
        let tmp = util::tempdir();
        let out = util::run(&[
            "analyze",
            case.to_str().unwrap(),
            "--out",
            tmp.path().join("out").to_str().unwrap(),
            "--no-plots",
        ]);
        assert!(
            out.status.success(),
            "{}: {}",
            case.display(),
            util::text(&out).1
        );
        cases += 1;
    }
    assert!(cases >= 4, "CRLF, BOM, spaces, extra keys");
}

#[test]
fn a_path_without_frames_is_an_error() {
    let tmp = util::tempdir();
    let out = util::run(&[
        "analyze",
        tmp.path().to_str().unwrap(),
        "--out",
        "/nonexistent/x",
    ]);
    let (_, stderr) = util::text(&out);
    assert!(!out.status.success());
    assert!(stderr.contains("no frames found"), "{stderr}");
    let out = util::run(&["analyze", "/no/such/dir"]);
    assert!(util::text(&out)
        .1
        .contains("/no/such/dir: no such file or directory"));
}

#[test]
fn bad_options_are_refused_before_any_work() {
    let good = util::testdata().join("bad/nan");
    for (flag, value, message) in [
        ("--levels", "1", "--levels must be at least 2"),
        ("--subdomains", "1", "--subdomains takes part counts ≥ 2"),
        (
            "--window-fraction",
            "1.5",
            "--window-fraction must lie in (0, 1)",
        ),
    ] {
        let out = util::run(&["analyze", good.to_str().unwrap(), flag, value]);
        let (_, stderr) = util::text(&out);
        assert!(!out.status.success());
        assert!(stderr.contains(message), "{stderr}");
    }
}

/// A detection of a single disk has the domain drawn around it, exactly one diameter wide: its
/// radius is half the domain's side up to rounding, and the frame reads back (it did not).
#[test]
fn a_frame_of_one_disk_in_the_domain_around_it_reads_back() {
    use photonet::frame::{Domain, Frame, FrameMeta, Particles, Source, Units};
    let (x, y, r) = (114.680235131751, 197.298119729382, 73.99823082285384);
    let mut particles = Particles::default();
    particles.push(0, x, y, r, 1.0);
    let frame = Frame {
        meta: FrameMeta::new(
            Source::Image,
            Units::Pixels,
            Domain::around(std::iter::once([x, y, r])),
        ),
        particles,
        contacts: Default::default(),
        walls: None,
    };
    let tmp = tempfile::tempdir().unwrap();
    frame.write(&tmp.path().join("f")).unwrap();
    assert_eq!(Frame::read(&tmp.path().join("f")).unwrap(), frame);
}
