//! Fuzz target: the binary readers. The first byte picks the format (npy, WAV, zipped text,
//! MATLAB .mat, TDMS, UFF);
//! the rest is written to a scratch file and read back through `read_measurement` (which
//! dispatches on the extension, reads, maps the columns and validates). Any bytes must give a
//! measurement or a typed error naming the file, never a panic or an abort.
#![no_main]

use std::path::PathBuf;

use libfuzzer_sys::fuzz_target;

const RIG: &str = include_str!("../../configs/phm09-helical.toml");

fn scratch(ext: &str) -> PathBuf {
    let dir = std::env::var_os("FUZZ_SCRATCH")
        .map(PathBuf::from)
        .unwrap_or_else(std::env::temp_dir);
    dir.join(format!("gearlab-fuzz-{}.{ext}", std::process::id()))
}

fuzz_target!(|data: &[u8]| {
    let Some((&which, body)) = data.split_first() else {
        return;
    };
    let ext = match which % 6 {
        0 => "npy",
        1 => "wav",
        2 => "zip",
        3 => "mat",
        4 => "tdms",
        _ => "uff",
    };
    let path = scratch(ext);
    if std::fs::write(&path, body).is_err() {
        return;
    }
    let Ok(rig) = order_tracking::Rig::from_toml_str(std::path::Path::new("rig.toml"), RIG) else {
        return;
    };
    let _ = order_tracking::read_measurement(&path, &rig);
    if ext == "npy" {
        let _ = order_tracking::io::npy::read_f64(&path);
    }
});
