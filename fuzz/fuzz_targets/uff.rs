//! Fuzz target: the universal file dataset 58 / 58b parser (`order_tracking::io::uff::parse`).
//! Any bytes must give channels or a message, never a panic, an abort or an allocation the
//! input's size does not justify.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = order_tracking::io::uff::parse(data);
});
