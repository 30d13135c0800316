//! The one place where the physics model's output meets the signal-processing input: a
//! simulated [`gear_dynamics::Record`] as an order-tracking [`Measurement`] with its [`Rig`].
//! (The library crates stay independent of each other; only gear-experiment sees both.)

use std::collections::BTreeMap;
use std::path::PathBuf;

use gear_dynamics::{Record, Shaft as DynShaft};
use order_tracking::io::{Channel, Measurement};
use order_tracking::rig::{Rig, Shaft, TachConfig};

/// Channel names of a simulated record, in column order (the transmission path's sensor, when
/// the record has one, follows as a fifth column under its own name).
pub const CHANNELS: [&str; 4] = ["vertical", "horizontal", "axial", "tach"];

/// The rig of a simulated record: channels `vertical`, `horizontal`, `axial`, `tach` (and the
/// sensor's name after them when the record carries `Record::sensor`); shafts
/// `input` (pinion) and `output` (gear) with their speed ratios to the tachometer shaft.
pub fn rig_of(rec: &Record) -> Rig {
    let (zp, zg) = rec.meta.teeth;
    let ratio = f64::from(zp) / f64::from(zg);
    let (tach_shaft, input_ratio, output_ratio) = match rec.tach_shaft {
        DynShaft::Input => ("input", 1.0, ratio),
        DynShaft::Output => ("output", 1.0 / ratio, 1.0),
    };
    let channels: BTreeMap<String, usize> = CHANNELS
        .iter()
        .map(|n| (*n).to_string())
        .chain(rec.sensor.as_ref().map(|s| s.name.clone()))
        .enumerate()
        .map(|(i, n)| (n, i))
        .collect();
    let mut shafts = BTreeMap::new();
    shafts.insert(
        "input".to_string(),
        Shaft {
            ratio_to_tach: input_ratio,
            gear_teeth: vec![zp],
        },
    );
    shafts.insert(
        "output".to_string(),
        Shaft {
            ratio_to_tach: output_ratio,
            gear_teeth: vec![zg],
        },
    );
    Rig {
        name: "gearlab simulated single-stage rig".to_string(),
        sample_rate_hz: Some(rec.fs_hz),
        channels,
        channel_names: BTreeMap::new(),
        sample_rate_from: None,
        tach: TachConfig {
            channel: "tach".to_string(),
            pulses_per_rev: rec.tach_pulses_per_rev,
            shaft: tach_shaft.to_string(),
            threshold: None,
            hysteresis: 0.1,
        },
        shafts,
        default_shaft: Some("output".to_string()),
        default_channel: Some("vertical".to_string()),
    }
}

/// The record as a measurement. With `exact_pulses` the exact pulse times are attached (the
/// tachometer channel is then not searched for pulses); without, order tracking detects the
/// pulses in the simulated pulse train as it would on a rig.
pub fn measurement_of(rec: &Record, source: PathBuf, exact_pulses: bool) -> Measurement {
    let data = [&rec.vertical_g, &rec.horizontal_g, &rec.axial_g, &rec.tach];
    Measurement {
        source,
        fs_hz: rec.fs_hz,
        channels: CHANNELS
            .iter()
            .zip(data)
            .map(|(n, d)| Channel {
                name: (*n).to_string(),
                data: d.clone(),
            })
            .chain(rec.sensor.as_ref().map(|s| Channel {
                name: s.name.clone(),
                data: s.acceleration_g.clone(),
            }))
            .collect(),
        pulse_times_s: exact_pulses.then(|| rec.pulse_times_s.clone()),
        notes: Vec::new(),
    }
}
