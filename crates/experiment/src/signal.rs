//! The signal path from a simulated record to features: order tracking on the gear shaft and
//! the one bandwidth rule of every feature computation on simulated data.

use std::path::PathBuf;

use gear_dynamics::Record;
use health_indicator::FeatureParams;
use order_tracking::{Analysis, AnalysisOptions};

use crate::bridge::{measurement_of, rig_of};
use crate::error::Result;

/// Feature bandwidth for simulated records: the orders below 45 % of the sample rate at the
/// gear's speed (the anti-alias filter's pass band), at most the SA's Nyquist order. The
/// nominal speed is used so that every record of one speed has the same features.
pub fn bandwidth_orders(fs_hz: f64, gear_speed_hz: f64, samples_per_rev: usize) -> u32 {
    let bw = (0.45 * fs_hz / gear_speed_hz).floor();
    let bw = if bw.is_finite() && bw > 0.0 {
        bw as usize
    } else {
        0
    };
    bw.min(samples_per_rev / 2) as u32
}

/// Feature settings with [`bandwidth_orders`].
pub fn feature_params(fs_hz: f64, gear_speed_hz: f64, samples_per_rev: usize) -> FeatureParams {
    FeatureParams {
        bandwidth_orders: Some(bandwidth_orders(fs_hz, gear_speed_hz, samples_per_rev)),
        ..FeatureParams::default()
    }
}

/// Order tracking of a simulated record on the output (gear) shaft: the pulses are detected
/// in the simulated pulse train as on a rig.
pub fn analyze_record(
    rec: &Record,
    source: PathBuf,
    channel: &str,
    revs_per_block: Option<usize>,
) -> Result<Analysis> {
    let rig = rig_of(rec);
    let m = measurement_of(rec, source, false);
    Ok(order_tracking::analyze(
        &m,
        &rig,
        &AnalysisOptions {
            shaft: Some("output".into()),
            channel: Some(channel.to_string()),
            revs_per_block,
            ..AnalysisOptions::default()
        },
    )?)
}
