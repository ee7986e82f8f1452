//! The picture reader on arbitrary bytes: decoding must return a picture or an error, never
//! panic or exhaust the memory, and a picture it accepts must give its channels.
#![no_main]

use libfuzzer_sys::fuzz_target;
use photonet::picture::{self, Channel};

fuzz_target!(|data: &[u8]| {
    if let Ok(image) = picture::decode(data, std::path::Path::new("fuzzed")) {
        for channel in [Channel::Gray, Channel::Green] {
            picture::channel(&image, channel);
        }
    }
});
