//! The frame reader on arbitrary files: the input is split at NUL bytes into frame.json,
//! particles.csv, contacts.csv and (when present) walls.csv; reading must return a frame or an
//! error, never panic, and a frame it accepts must give a network the analysis can sweep.
#![no_main]

use libfuzzer_sys::fuzz_target;
use photonet::analysis::network::{Network, SpanRule, DEFAULT_SIDE_TOL};
use photonet::analysis::sweep::{self, Levels};
use photonet_sim::frame::{files, Frame};

fuzz_target!(|data: &[u8]| {
    let dir = tempfile::tempdir_in("/dev/shm").expect("a temporary folder");
    let names = [files::META, files::PARTICLES, files::CONTACTS, files::WALLS];
    for (name, part) in names.iter().zip(data.split(|&b| b == 0)) {
        std::fs::write(dir.path().join(name), part).expect("a temporary file");
    }
    if let Ok(frame) = Frame::read(dir.path()) {
        if let Ok(net) = Network::from_frame(&frame, DEFAULT_SIDE_TOL) {
            let levels = Levels {
                max: 5.0,
                count: 51,
            };
            sweep::sweep(&net, &levels, SpanRule::Any);
        }
    }
});
