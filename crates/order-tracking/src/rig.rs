//! The rig description: which column is which sensor, the tachometer, the shafts and gears.
//!
//! ```toml
//! sample_rate_hz = 66666.67          # optional when the file carries it (WAV, records)
//! [channels]                          # name -> 0-based column index
//! input_side = 0
//! tach = 2
//! [tach]
//! channel = "tach"
//! pulses_per_rev = 10
//! shaft = "input"
//! [shafts.input]
//! ratio_to_tach = 1.0                 # speed of this shaft / speed of the tachometer shaft
//! gear_teeth = [16]
//! ```
//!
//! Formats that name their channels (`.mat` variables, TDMS `group/channel`, UFF58 record 1)
//! can be mapped by those names instead of column numbers:
//!
//! ```toml
//! [channel_names]                     # rig channel -> the file's channel name
//! input_side = "phm09/input_side"     # TDMS: group/channel, or just the channel if unique
//! tach = "tach"
//! ```
//!
//! When a file carries a sampling rate (WAV, TDMS, UFF58, a `.mat` `fs` variable) and the rig
//! gives another, reading fails unless `sample_rate_from = "file"` or `"rig"` says which wins.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, RigProblem};
use crate::io::compact;
use crate::signals::MeshFilter;

/// A measurement rig: sampling rate, channels, tachometer, shafts and gears.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rig {
    /// Free text name of the rig.
    #[serde(default)]
    pub name: String,
    /// Sampling rate (Hz); optional when every file carries its own (WAV, gearlab records).
    #[serde(default)]
    pub sample_rate_hz: Option<f64>,
    /// Channel name -> 0-based column index in text / `.npy` / WAV files.
    #[serde(default)]
    pub channels: BTreeMap<String, usize>,
    /// Channel name -> the file's own name of the channel (formats that name them).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub channel_names: BTreeMap<String, String>,
    /// Which sampling rate wins when the file's and `sample_rate_hz` differ (default: neither,
    /// reading fails).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample_rate_from: Option<RateSource>,
    /// The tachometer.
    pub tach: TachConfig,
    /// Shafts by name.
    pub shafts: BTreeMap<String, Shaft>,
    /// Shaft analysed when none is named (default: the tachometer shaft).
    #[serde(default)]
    pub default_shaft: Option<String>,
    /// Vibration channel analysed when none is named (default: the first non-tach channel).
    #[serde(default)]
    pub default_channel: Option<String>,
}

/// Which of two sampling rates wins.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RateSource {
    /// The rate the file states.
    File,
    /// The rig's `sample_rate_hz`.
    Rig,
}

/// Accepted sampling rates (Hz): from 1 Hz to 1 GHz.
pub const SAMPLE_RATE_RANGE_HZ: (f64, f64) = (1.0, 1e9);
/// Accepted shaft speed ratios to the tachometer shaft: 1e-4 to 1e4 (gear trains of four
/// 100:1 stages either way).
pub const RATIO_RANGE: (f64, f64) = (1e-4, 1e4);
/// Most tachometer pulses per revolution accepted (a 100 000-line encoder).
pub const MAX_PULSES_PER_REV: u32 = 100_000;

/// The tachometer: its channel, pulses per revolution and the shaft it sits on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TachConfig {
    /// Channel holding the raw tachometer signal.
    pub channel: String,
    /// Pulses per revolution of `shaft`.
    pub pulses_per_rev: u32,
    /// Shaft the tachometer sits on (its `ratio_to_tach` must be 1).
    pub shaft: String,
    /// Fixed trigger level (signal units); default: midway between the signal's low and high
    /// levels.
    #[serde(default)]
    pub threshold: Option<f64>,
    /// Hysteresis as a fraction of the low-to-high range (default 0.1).
    #[serde(default = "default_hysteresis")]
    pub hysteresis: f64,
}

fn default_hysteresis() -> f64 {
    0.1
}

/// One shaft: its speed ratio to the tachometer shaft and the gears it carries.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shaft {
    /// Speed of this shaft divided by the speed of the tachometer shaft.
    pub ratio_to_tach: f64,
    /// Teeth of each gear on this shaft.
    #[serde(default)]
    pub gear_teeth: Vec<u32>,
}

impl Rig {
    /// Parses a rig from TOML text (`origin` names it in errors) and validates it.
    pub fn from_toml_str(origin: &Path, text: &str) -> Result<Self> {
        let rig: Rig = toml::from_str(text).map_err(|e| Error::RigSyntax {
            path: origin.to_path_buf(),
            message: e.to_string(),
        })?;
        rig.validate().map_err(|e| e.in_file(origin))?;
        Ok(rig)
    }

    /// Reads and validates a rig TOML file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::from_toml_str(path, &text)
    }

    /// Every problem of the rig at once ([`Error::InvalidRig`]), or `Ok`.
    pub fn validate(&self) -> Result<()> {
        let mut p = Vec::new();
        let mut bad = |field: String, message: String| p.push(RigProblem { field, message });
        let (fs_lo, fs_hi) = SAMPLE_RATE_RANGE_HZ;
        if let Some(fs) = self.sample_rate_hz
            && !(fs.is_finite() && (fs_lo..=fs_hi).contains(&fs))
        {
            bad(
                "sample_rate_hz".into(),
                format!(
                    "must be between {} and {} Hz, got {}",
                    compact(fs_lo),
                    compact(fs_hi),
                    compact(fs)
                ),
            );
        }
        if self.channels.is_empty() && self.channel_names.is_empty() {
            bad("channels".into(), "at least one channel is needed".into());
        }
        for name in self.channel_names.keys() {
            if self.channels.contains_key(name) {
                bad(
                    format!("channel_names.{name}"),
                    "is also in [channels]: name it in one table only".into(),
                );
            }
        }
        let mut by_col: BTreeMap<usize, &str> = BTreeMap::new();
        for (name, &col) in &self.channels {
            if let Some(other) = by_col.insert(col, name) {
                bad(
                    format!("channels.{name}"),
                    format!("column {col} is also channel '{other}'"),
                );
            }
        }
        if !self.has_channel(&self.tach.channel) {
            bad(
                "tach.channel".into(),
                format!("'{}' is not one of [channels]", self.tach.channel),
            );
        }
        if self.tach.pulses_per_rev == 0 || self.tach.pulses_per_rev > MAX_PULSES_PER_REV {
            bad(
                "tach.pulses_per_rev".into(),
                format!(
                    "must be between 1 and {MAX_PULSES_PER_REV}, got {}",
                    self.tach.pulses_per_rev
                ),
            );
        }
        if let Some(t) = self.tach.threshold
            && !t.is_finite()
        {
            bad("tach.threshold".into(), format!("must be finite, got {t}"));
        }
        if !(self.tach.hysteresis.is_finite() && (0.0..0.5).contains(&self.tach.hysteresis)) {
            bad(
                "tach.hysteresis".into(),
                format!("must be in [0, 0.5), got {}", compact(self.tach.hysteresis)),
            );
        }
        if self.shafts.is_empty() {
            bad("shafts".into(), "at least one shaft is needed".into());
        }
        match self.shafts.get(&self.tach.shaft) {
            None => bad(
                "tach.shaft".into(),
                format!("'{}' is not one of [shafts]", self.tach.shaft),
            ),
            Some(s) if s.ratio_to_tach != 1.0 => bad(
                format!("shafts.{}.ratio_to_tach", self.tach.shaft),
                format!(
                    "the tachometer shaft must have ratio 1, got {}",
                    compact(s.ratio_to_tach)
                ),
            ),
            Some(_) => {}
        }
        let (r_lo, r_hi) = RATIO_RANGE;
        for (name, s) in &self.shafts {
            if !(s.ratio_to_tach.is_finite() && (r_lo..=r_hi).contains(&s.ratio_to_tach)) {
                bad(
                    format!("shafts.{name}.ratio_to_tach"),
                    format!(
                        "must be between {} and {}, got {}",
                        compact(r_lo),
                        compact(r_hi),
                        compact(s.ratio_to_tach)
                    ),
                );
            }
            if s.gear_teeth.contains(&0) {
                bad(
                    format!("shafts.{name}.gear_teeth"),
                    format!("teeth must be positive, got {:?}", s.gear_teeth),
                );
            }
        }
        if let Some(d) = &self.default_shaft
            && !self.shafts.contains_key(d)
        {
            bad(
                "default_shaft".into(),
                format!("'{d}' is not one of [shafts]"),
            );
        }
        if let Some(d) = &self.default_channel
            && !self.has_channel(d)
        {
            bad(
                "default_channel".into(),
                format!("'{d}' is not one of [channels]"),
            );
        }
        if p.is_empty() {
            Ok(())
        } else {
            Err(Error::InvalidRig(p))
        }
    }

    /// True when `name` is a channel of the rig (by column or by file name).
    pub fn has_channel(&self, name: &str) -> bool {
        self.channels.contains_key(name) || self.channel_names.contains_key(name)
    }

    /// Questionable but legal choices (each a field and a message), for a caller to print as
    /// warnings: a gear tooth count twice on one shaft, a shaft with no gear, a ratio that no
    /// mesh of the shaft's gears with another shaft's explains, the tachometer as the default
    /// vibration channel.
    pub fn warnings(&self) -> Vec<RigProblem> {
        let mut w = Vec::new();
        for (name, s) in &self.shafts {
            let mut seen = Vec::new();
            for &z in &s.gear_teeth {
                if seen.contains(&z) {
                    w.push(RigProblem {
                        field: format!("shafts.{name}.gear_teeth"),
                        message: format!(
                            "two gears of {z} teeth: their mesh orders coincide and cannot be told apart"
                        ),
                    });
                }
                seen.push(z);
            }
            if s.gear_teeth.is_empty() {
                w.push(RigProblem {
                    field: format!("shafts.{name}.gear_teeth"),
                    message: "the shaft carries no gear: it can be averaged, but has no mesh \
                              orders or difference signal"
                        .into(),
                });
            }
        }
        // a shaft's ratio should follow from a mesh of one of its gears with one of another
        // shaft's: ratio_b / ratio_a = z_a / z_b
        let geared: Vec<(&String, &Shaft)> = self
            .shafts
            .iter()
            .filter(|(_, s)| !s.gear_teeth.is_empty() && s.ratio_to_tach.is_finite())
            .collect();
        if geared.len() >= 2 {
            for (name, s) in &geared {
                let explained = geared.iter().any(|(other, o)| {
                    other != name
                        && s.gear_teeth.iter().any(|&za| {
                            o.gear_teeth.iter().any(|&zb| {
                                let want = o.ratio_to_tach * f64::from(zb) / f64::from(za);
                                (s.ratio_to_tach - want).abs() <= 1e-6 * want.abs()
                            })
                        })
                });
                if !explained {
                    w.push(RigProblem {
                        field: format!("shafts.{name}.ratio_to_tach"),
                        message: format!(
                            "{} is not explained by a mesh of its gears {:?} with another shaft's \
                             gears (speed ratio = inverse tooth ratio); check the teeth and ratios",
                            compact(s.ratio_to_tach),
                            s.gear_teeth
                        ),
                    });
                }
            }
        }
        if self.default_channel.as_deref() == Some(self.tach.channel.as_str()) {
            w.push(RigProblem {
                field: "default_channel".into(),
                message: format!(
                    "'{}' is the tachometer channel: its synchronous average is of the pulse \
                     train, not of a vibration",
                    self.tach.channel
                ),
            });
        }
        w
    }

    /// The shaft called `name`.
    pub fn shaft(&self, name: &str) -> Result<&Shaft> {
        self.shafts.get(name).ok_or_else(|| Error::UnknownShaft {
            name: name.to_string(),
            available: self.shafts.keys().cloned().collect(),
        })
    }

    /// The shaft analysed by default: `default_shaft`, else the tachometer shaft.
    pub fn default_shaft_name(&self) -> &str {
        self.default_shaft.as_deref().unwrap_or(&self.tach.shaft)
    }

    /// The vibration channel analysed by default: `default_channel`, else the non-tach channel
    /// with the lowest column index.
    pub fn default_channel_name(&self) -> Option<&str> {
        if let Some(c) = &self.default_channel {
            return Some(c);
        }
        self.channels
            .iter()
            .filter(|(n, _)| **n != self.tach.channel)
            .min_by_key(|(_, c)| **c)
            .map(|(n, _)| n.as_str())
            .or_else(|| {
                self.channel_names
                    .keys()
                    .find(|n| **n != self.tach.channel)
                    .map(String::as_str)
            })
    }

    /// The difference-signal filter of a shaft: its gears, ±2 sidebands, shaft orders 1…7.
    pub fn mesh_filter(&self, shaft: &str) -> Result<MeshFilter> {
        let s = self.shaft(shaft)?;
        if s.gear_teeth.is_empty() {
            return Err(Error::InvalidRig(vec![RigProblem {
                field: format!("shafts.{shaft}.gear_teeth"),
                message: "the analysed shaft carries no gear".into(),
            }]));
        }
        Ok(MeshFilter::new(&s.gear_teeth))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
        sample_rate_hz = 1000.0
        [channels]
        acc = 0
        tach = 1
        [tach]
        channel = "tach"
        pulses_per_rev = 2
        shaft = "in"
        [shafts.in]
        ratio_to_tach = 1.0
        gear_teeth = [20]
        [shafts.out]
        ratio_to_tach = 0.5
        gear_teeth = [40]
    "#;

    #[test]
    fn parses_and_defaults() {
        let r = Rig::from_toml_str(Path::new("good.toml"), GOOD).unwrap();
        assert_eq!(r.default_shaft_name(), "in");
        assert_eq!(r.default_channel_name(), Some("acc"));
        assert_eq!(r.mesh_filter("out").unwrap().gear_teeth, vec![40]);
        assert!(matches!(r.shaft("nope"), Err(Error::UnknownShaft { .. })));
    }

    #[test]
    fn unknown_keys_are_rejected_with_the_file_named() {
        let bad = GOOD.replace("pulses_per_rev = 2", "pulses_per_rev = 2\npulses = 3");
        let e = Rig::from_toml_str(Path::new("r.toml"), &bad).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("r.toml") && msg.contains("pulses"), "{msg}");
    }

    #[test]
    fn validate_reports_every_problem() {
        let bad = GOOD
            .replace("sample_rate_hz = 1000.0", "sample_rate_hz = -1.0")
            .replace("channel = \"tach\"", "channel = \"tacho\"")
            .replace("pulses_per_rev = 2", "pulses_per_rev = 0")
            .replace("ratio_to_tach = 0.5", "ratio_to_tach = -0.5")
            .replace("gear_teeth = [40]", "gear_teeth = [0]");
        let e = Rig::from_toml_str(Path::new("r.toml"), &bad).unwrap_err();
        let Error::InFile { source, .. } = e else {
            panic!("{e}")
        };
        let Error::InvalidRig(p) = *source else {
            panic!("{source}")
        };
        let fields: Vec<&str> = p.iter().map(|x| x.field.as_str()).collect();
        for f in [
            "sample_rate_hz",
            "tach.channel",
            "tach.pulses_per_rev",
            "shafts.out.ratio_to_tach",
            "shafts.out.gear_teeth",
        ] {
            assert!(fields.contains(&f), "{f} missing from {fields:?}");
        }
    }

    #[test]
    fn shipped_phm09_config_is_valid() {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/phm09-helical.toml");
        let r = Rig::load(&p).unwrap();
        assert_eq!(r.tach.pulses_per_rev, 10);
        assert_eq!(r.shaft("input").unwrap().gear_teeth, vec![16]);
        assert_eq!(r.shaft("idler").unwrap().gear_teeth, vec![48, 24]);
        assert_eq!(r.shaft("output").unwrap().gear_teeth, vec![40]);
        assert!((r.shaft("idler").unwrap().ratio_to_tach - 1.0 / 3.0).abs() < 1e-15);
        assert!((r.shaft("output").unwrap().ratio_to_tach - 0.2).abs() < 1e-15);
        assert_eq!(r.channels["input_side"], 0);
        assert_eq!(r.channels["output_side"], 1);
        assert_eq!(r.channels["tach"], 2);
    }
}
