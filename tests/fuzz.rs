//! Random bytes and random mutations of valid files against the frame reader and the picture
//! reader: each returns its value or an error, never panics, and answers in bounded time. The
//! coverage-guided fuzz targets in `fuzz/` run the same properties for longer (see its README).
//! `PROPTEST_CASES` sets the number of cases (default 256 per property).

use crate::util;
use photonet::analysis::network::{Network, SideRule, SpanRule};
use photonet::analysis::sweep::{self, Levels};
use photonet::frame::{files, Frame};
use photonet::picture::{self, Channel};
use proptest::prelude::*;
use std::path::Path;
use std::time::{Duration, Instant};

/// Longest time one case may take (a reader that loops fails here).
const CASE_LIMIT: Duration = Duration::from_secs(5);

/// Text that breaks readers: numbers at the edges, separators, quotes, encodings.
const TOKENS: [&str; 16] = [
    "nan",
    "inf",
    "-1",
    "0",
    "1e308",
    "1e-320",
    "18446744073709551616",
    ",",
    "\n",
    "\r\n",
    "\"",
    "\u{feff}",
    "\u{0}",
    "{",
    "]",
    "left",
];

/// One edit of a file's bytes.
#[derive(Clone, Debug)]
enum Edit {
    Flip(usize, u8),
    Insert(usize, usize),
    Delete(usize, usize),
    Truncate(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(at, b)| Edit::Flip(at, b)),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(at, t)| Edit::Insert(at, t)),
        (any::<usize>(), 1usize..8).prop_map(|(at, n)| Edit::Delete(at, n)),
        any::<usize>().prop_map(Edit::Truncate),
    ]
}

fn apply(bytes: &mut Vec<u8>, edits: &[Edit]) {
    for e in edits {
        let len = bytes.len().max(1);
        match *e {
            Edit::Flip(at, b) if !bytes.is_empty() => bytes[at % len] = b,
            Edit::Flip(..) => bytes.push(0),
            Edit::Insert(at, t) => {
                let at = at % (bytes.len() + 1);
                bytes.splice(at..at, TOKENS[t].bytes());
            }
            Edit::Delete(at, n) => {
                let at = at % len;
                let end = (at + n).min(bytes.len());
                bytes.drain(at.min(end)..end);
            }
            Edit::Truncate(at) => bytes.truncate(at % len),
        }
    }
}

/// Reads the frame in `dir` and, when it is accepted, sweeps its network.
fn read_and_sweep(dir: &Path) {
    let start = Instant::now();
    if let Ok(frame) = Frame::read(dir) {
        if let Ok(net) = Network::from_frame(&frame, SideRule::DEFAULT) {
            sweep::sweep(
                &net,
                &Levels {
                    max: 5.0,
                    count: 51,
                },
                SpanRule::Any,
            );
        }
    }
    assert!(start.elapsed() < CASE_LIMIT, "took {:?}", start.elapsed());
}

const FRAME_FILES: [&str; 4] = [files::META, files::PARTICLES, files::CONTACTS, files::WALLS];

proptest! {
    #[test]
    fn mutated_frames_are_read_or_refused(file in 0..4usize, edits in prop::collection::vec(edit(), 1..6)) {
        let good = util::testdata().join("good/crlf");
        let tmp = util::tempdir();
        for name in FRAME_FILES {
            let mut bytes = std::fs::read(good.join(name)).unwrap();
            if name == FRAME_FILES[file] {
                apply(&mut bytes, &edits);
            }
            std::fs::write(tmp.path().join(name), bytes).unwrap();
        }
        read_and_sweep(tmp.path());
    }

    #[test]
    fn random_frame_files_are_refused(parts in prop::collection::vec(prop::collection::vec(any::<u8>(), 0..200), 1..5)) {
        let tmp = util::tempdir();
        for (name, bytes) in FRAME_FILES.iter().zip(&parts) {
            std::fs::write(tmp.path().join(name), bytes).unwrap();
        }
        read_and_sweep(tmp.path());
    }

    #[test]
    fn mutated_pictures_are_decoded_or_refused(format in 0..3usize, edits in prop::collection::vec(edit(), 1..6)) {
        let mut bytes = picture(format).to_vec();
        apply(&mut bytes, &edits);
        let start = Instant::now();
        if let Ok(image) = picture::decode(&bytes, Path::new("mutated")) {
            picture::channel(&image, Channel::Gray);
            picture::channel(&image, Channel::Green);
        }
        prop_assert!(start.elapsed() < CASE_LIMIT);
    }

    #[test]
    fn random_bytes_are_not_a_picture(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        prop_assert!(picture::decode(&bytes, Path::new("random")).is_err());
    }
}

/// A 32 × 24 colour picture as PNG (0), JPEG (1) or TIFF (2), made once.
fn picture(format: usize) -> &'static [u8] {
    static PICTURES: std::sync::OnceLock<[Vec<u8>; 3]> = std::sync::OnceLock::new();
    &PICTURES.get_or_init(|| {
        let img = image::RgbImage::from_fn(32, 24, |x, y| {
            image::Rgb([(8 * x) as u8, (10 * y) as u8, 77])
        });
        let encode = |f: image::ImageFormat| {
            let mut out = std::io::Cursor::new(Vec::new());
            img.write_to(&mut out, f).unwrap();
            out.into_inner()
        };
        [
            encode(image::ImageFormat::Png),
            encode(image::ImageFormat::Jpeg),
            encode(image::ImageFormat::Tiff),
        ]
    })[format]
}

#[test]
fn the_pictures_the_fuzzer_found_are_refused_with_an_error() {
    // A PNG whose palette is 28 bytes (not whole RGB triples): the png crate panics on it.
    let path = util::testdata().join("pictures/palette_of_28_bytes.png");
    let err = picture::read(&path).unwrap_err();
    assert!(err.to_string().contains("palette of 28 bytes"), "{err}");
}

#[test]
fn a_picture_whose_header_claims_a_vast_size_is_refused_without_allocating_it() {
    // A PNG header of 2³⁰ × 2³⁰ pixels (its chunk checksum made right) with nothing after it.
    let mut png = picture(0)[..33].to_vec();
    png[16..24].copy_from_slice(&[0x40, 0, 0, 0, 0x40, 0, 0, 0]);
    let crc = crc32(&png[12..29]);
    png[29..33].copy_from_slice(&crc.to_be_bytes());
    let err = picture::decode(&png, Path::new("vast.png")).unwrap_err();
    assert!(
        err.to_string().starts_with("vast.png: cannot decode"),
        "{err}"
    );
}

/// CRC-32 (IEEE, as PNG chunks use), bit by bit: test code only.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}
