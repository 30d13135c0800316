//! Fuzz target: the MATLAB `.mat` level-5 parser (`order_tracking::io::mat::parse`, compressed
//! elements capped at 16 MiB inflated) and the variables-to-table mapping. Any bytes must give
//! channels or a message, never a panic, an abort or an allocation the input's size does not
//! justify.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok((vars, notes)) = order_tracking::io::mat::parse(data, 1 << 24) {
        let _ = order_tracking::io::mat::to_table(vars, notes);
    }
});
