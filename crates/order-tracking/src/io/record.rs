//! The gearlab record: a JSON sidecar `<stem>.json` and one `.npy` array per channel beside it
//! (format agreed in `notes/api-record.md`; `gear-dynamics` produces records, `gearlab simulate`
//! writes them, this module reads them).
//!
//! ```json
//! { "format": "gearlab-record", "version": 1, "fs_hz": 50000.0,
//!   "channels": { "vertical": "<stem>.vertical.npy", "tach": "<stem>.tach.npy" },
//!   "tach": { "channel": "tach", "shaft": "input", "pulses_per_rev": 1,
//!             "pulse_times_file": "<stem>.pulses.npy" },
//!   "shafts": { "input": 1.0, "output": 0.5142857 },
//!   "gears": { "input": [18], "output": [35] },
//!   "meta": { … } }
//! ```
//! Array paths are relative to the sidecar's folder. Unknown keys are ignored (forward
//! compatibility); `meta` is kept as free JSON.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::io::{Channel, Measurement, npy};
use crate::rig::{Rig, Shaft, TachConfig};

/// The `format` value of a record sidecar.
pub const FORMAT: &str = "gearlab-record";
/// The supported `version`.
pub const VERSION: u32 = 1;

/// The sidecar JSON, as stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sidecar {
    /// Always [`FORMAT`].
    pub format: String,
    /// Always [`VERSION`].
    pub version: u32,
    /// Sampling rate (Hz).
    pub fs_hz: f64,
    /// Channel name -> array file (relative to the sidecar's folder).
    pub channels: BTreeMap<String, String>,
    /// The tachometer, if the record has one.
    #[serde(default)]
    pub tach: Option<SidecarTach>,
    /// Shaft name -> speed ratio to the tachometer shaft.
    #[serde(default)]
    pub shafts: BTreeMap<String, f64>,
    /// Shaft name -> teeth of each gear on it.
    #[serde(default)]
    pub gears: BTreeMap<String, Vec<u32>>,
    /// Free metadata (state, speed, seed, config hash, …).
    #[serde(default)]
    pub meta: serde_json::Value,
}

/// The channel a record's rig analyses by default when the record has it (the direction a
/// simulated record measures, and a campaign's default `channel`); else the first non-tach
/// channel by name.
pub const RECORD_DEFAULT_CHANNEL: &str = "vertical";

/// The `tach` object of a sidecar.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SidecarTach {
    /// Channel holding the pulse train.
    pub channel: String,
    /// Shaft the tachometer sits on.
    pub shaft: String,
    /// Pulses per revolution of that shaft.
    pub pulses_per_rev: u32,
    /// Array file with the exact pulse times (s), if given.
    #[serde(default)]
    pub pulse_times_file: Option<String>,
}

/// A record read into memory.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// The sidecar path it was read from.
    pub sidecar_path: PathBuf,
    /// The sidecar.
    pub sidecar: Sidecar,
    /// The channels, in the sidecar's (sorted) order.
    pub channels: Vec<Channel>,
    /// The pulse times (s), if the record gives them.
    pub pulse_times_s: Option<Vec<f64>>,
}

/// Reads a record from its sidecar path.
pub fn read(sidecar_path: impl AsRef<Path>) -> Result<Record> {
    let path = sidecar_path.as_ref();
    let rerr = |m: String| Error::Record {
        path: path.to_path_buf(),
        message: m,
    };
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let sidecar: Sidecar = serde_json::from_str(&text).map_err(|e| rerr(e.to_string()))?;
    if sidecar.format != FORMAT {
        return Err(rerr(format!(
            "format is '{}', expected '{FORMAT}'",
            sidecar.format
        )));
    }
    if sidecar.version != VERSION {
        return Err(rerr(format!(
            "version {} is not supported (only {VERSION})",
            sidecar.version
        )));
    }
    if sidecar.channels.is_empty() {
        return Err(rerr("no channels".into()));
    }
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut channels = Vec::with_capacity(sidecar.channels.len());
    for (name, file) in &sidecar.channels {
        channels.push(Channel {
            name: name.clone(),
            data: npy::read_f64(dir.join(file))?,
        });
    }
    let pulse_times_s = match sidecar
        .tach
        .as_ref()
        .and_then(|t| t.pulse_times_file.as_ref())
    {
        Some(f) => Some(npy::read_f64(dir.join(f))?),
        None => None,
    };
    if let Some(t) = &sidecar.tach
        && !sidecar.channels.contains_key(&t.channel)
        && pulse_times_s.is_none()
    {
        return Err(rerr(format!(
            "tach channel '{}' is not among the channels and no pulse_times_file is given",
            t.channel
        )));
    }
    Ok(Record {
        sidecar_path: path.to_path_buf(),
        sidecar,
        channels,
        pulse_times_s,
    })
}

/// Writes a record: `<dir>/<stem>.json` and `<dir>/<stem>.<channel>.npy` (and
/// `<stem>.pulses.npy` when pulse times are given). `sidecar.channels` and
/// `tach.pulse_times_file` are filled in here. Returns the sidecar path.
pub fn write(
    dir: &Path,
    stem: &str,
    mut sidecar: Sidecar,
    channels: &[(&str, &[f64])],
    pulse_times_s: Option<&[f64]>,
) -> Result<PathBuf> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    sidecar.format = FORMAT.into();
    sidecar.version = VERSION;
    sidecar.channels.clear();
    for (name, data) in channels {
        let file = format!("{stem}.{name}.npy");
        npy::write_f64(dir.join(&file), data)?;
        sidecar.channels.insert((*name).to_string(), file);
    }
    if let (Some(p), Some(t)) = (pulse_times_s, sidecar.tach.as_mut()) {
        let file = format!("{stem}.pulses.npy");
        npy::write_f64(dir.join(&file), p)?;
        t.pulse_times_file = Some(file);
    }
    let path = dir.join(format!("{stem}.json"));
    let text = serde_json::to_string_pretty(&sidecar).map_err(|e| Error::Record {
        path: path.clone(),
        message: e.to_string(),
    })?;
    std::fs::write(&path, text).map_err(|e| Error::io(&path, e))?;
    Ok(path)
}

impl Record {
    /// The rig the record describes (channels numbered in the sidecar's order), if it has a
    /// tachometer; validated.
    pub fn rig(&self) -> Result<Rig> {
        let t = self.sidecar.tach.as_ref().ok_or_else(|| Error::Record {
            path: self.sidecar_path.clone(),
            message: "the record has no tachometer".into(),
        })?;
        let mut channels: BTreeMap<String, usize> = self
            .channels
            .iter()
            .enumerate()
            .map(|(i, c)| (c.name.clone(), i))
            .collect();
        // a record may give pulse times only: keep the tach channel name valid
        let next = channels.len();
        channels.entry(t.channel.clone()).or_insert(next);
        let mut shafts: BTreeMap<String, Shaft> = self
            .sidecar
            .shafts
            .iter()
            .map(|(n, r)| {
                (
                    n.clone(),
                    Shaft {
                        ratio_to_tach: *r,
                        gear_teeth: self.sidecar.gears.get(n).cloned().unwrap_or_default(),
                    },
                )
            })
            .collect();
        shafts.entry(t.shaft.clone()).or_insert(Shaft {
            ratio_to_tach: 1.0,
            gear_teeth: self
                .sidecar
                .gears
                .get(&t.shaft)
                .cloned()
                .unwrap_or_default(),
        });
        let rig = Rig {
            name: format!("record {}", self.sidecar_path.display()),
            sample_rate_hz: Some(self.sidecar.fs_hz),
            channels,
            channel_names: BTreeMap::new(),
            sample_rate_from: None,
            tach: TachConfig {
                channel: t.channel.clone(),
                pulses_per_rev: t.pulses_per_rev,
                shaft: t.shaft.clone(),
                threshold: None,
                hysteresis: 0.1,
            },
            shafts,
            default_shaft: None,
            // A simulated record's measured direction is `vertical` (the campaigns' channel);
            // without this the first channel by name, `axial`, was analysed by default.
            default_channel: self
                .channels
                .iter()
                .any(|c| c.name == RECORD_DEFAULT_CHANNEL)
                .then(|| RECORD_DEFAULT_CHANNEL.to_string()),
        };
        rig.validate().map_err(|e| e.in_file(&self.sidecar_path))?;
        Ok(rig)
    }

    /// The record as a measurement (channels by name, pulse times kept).
    pub fn into_measurement(self) -> Measurement {
        Measurement {
            source: self.sidecar_path,
            fs_hz: self.sidecar.fs_hz,
            channels: self.channels,
            pulse_times_s: self.pulse_times_s,
            notes: Vec::new(),
        }
    }
}
