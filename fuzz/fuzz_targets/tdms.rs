//! Fuzz target: the NI TDMS parser (`order_tracking::io::tdms::parse`): lying segment offsets,
//! value counts and object lists. Any bytes must give channels or a message, never a panic, an
//! abort or an allocation the input's size does not justify.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = order_tracking::io::tdms::parse(data);
});
