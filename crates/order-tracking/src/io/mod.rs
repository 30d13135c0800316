//! Signal input and output: text tables, zipped text, WAV, `.npy` and gearlab records.
//!
//! [`read_measurement`] is the one entry point: it dispatches on the file extension and maps
//! the file's columns onto the rig's named channels.
//!
//! | extension | reader |
//! | --- | --- |
//! | `txt`, `csv`, `tsv`, `dat`, `asc` | [`text::read_table`]: whitespace / comma / semicolon columns |
//! | `zip` | [`text::read_zip_table`]: the single text member of the archive |
//! | `wav` | [`read_wav`] (hound; integer or float samples, rate from the header) |
//! | `npy` | [`npy::read_columns`]: 1-D, or 2-D C order as columns |
//! | `json` | [`record::read`]: a gearlab record (sidecar JSON + `.npy` arrays) |

pub mod npy;
pub mod record;
pub mod text;

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::rig::Rig;

/// One named channel of samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// Channel name (from the rig or the record).
    pub name: String,
    /// Samples, in the file's units.
    pub data: Vec<f64>,
}

/// A measurement: a sampling rate and named, equally long channels.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    /// The file it was read from (used in error messages).
    pub source: PathBuf,
    /// Sampling rate (Hz).
    pub fs_hz: f64,
    /// The channels.
    pub channels: Vec<Channel>,
    /// Tachometer pulse times (s), when the file gives them directly (gearlab records).
    pub pulse_times_s: Option<Vec<f64>>,
}

impl Measurement {
    /// The channel called `name`.
    pub fn channel(&self, name: &str) -> Result<&[f64]> {
        self.channels
            .iter()
            .find(|c| c.name == name)
            .map(|c| c.data.as_slice())
            .ok_or_else(|| Error::UnknownChannel {
                name: name.to_string(),
                available: self.channels.iter().map(|c| c.name.clone()).collect(),
            })
    }

    /// Samples per channel.
    pub fn len(&self) -> usize {
        self.channels.first().map_or(0, |c| c.data.len())
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Duration (s).
    pub fn duration_s(&self) -> f64 {
        self.len() as f64 / self.fs_hz
    }

    /// Checks: a positive finite rate, at least one sample, equal lengths, finite samples.
    /// Errors name the file and, for bad samples, the channel and index.
    pub fn validate(&self) -> Result<()> {
        let f = &self.source;
        if !(self.fs_hz.is_finite() && self.fs_hz > 0.0) {
            return Err(Error::InvalidParameter {
                name: "fs_hz",
                value: self.fs_hz.to_string(),
                message: "the sampling rate must be positive and finite".into(),
            }
            .in_file(f));
        }
        if self.is_empty() {
            return Err(Error::Empty { path: f.clone() });
        }
        for c in &self.channels {
            if c.data.len() != self.len() {
                return Err(Error::Record {
                    path: f.clone(),
                    message: format!(
                        "channel '{}' has {} samples, '{}' has {}",
                        c.name,
                        c.data.len(),
                        self.channels[0].name,
                        self.len()
                    ),
                });
            }
            match crate::error::first_bad_sample(&c.data) {
                Some(crate::error::BadSample::NonFinite(index)) => {
                    return Err(Error::NonFiniteChannel {
                        channel: c.name.clone(),
                        index,
                        value: c.data[index],
                    }
                    .in_file(f));
                }
                Some(crate::error::BadSample::TooLarge(index)) => {
                    return Err(Error::SampleTooLarge {
                        channel: c.name.clone(),
                        index,
                        value: c.data[index],
                        limit: crate::error::MAX_SAMPLE_MAGNITUDE,
                    }
                    .in_file(f));
                }
                None => {}
            }
        }
        Ok(())
    }
}

/// Maps `columns` of `path` onto the rig's channels.
pub fn columns_to_measurement(
    path: &Path,
    mut columns: Vec<Vec<f64>>,
    fs_from_file: Option<f64>,
    rig: &Rig,
) -> Result<Measurement> {
    if columns.is_empty() || columns.iter().all(|c| c.is_empty()) {
        return Err(Error::Empty {
            path: path.to_path_buf(),
        });
    }
    let fs_hz = rig
        .sample_rate_hz
        .or(fs_from_file)
        .ok_or_else(|| Error::MissingSampleRate {
            path: path.to_path_buf(),
        })?;
    let ncol = columns.len();
    let mut channels = Vec::with_capacity(rig.channels.len());
    // ascending column order
    let mut wanted: Vec<(&String, usize)> = rig.channels.iter().map(|(n, c)| (n, *c)).collect();
    wanted.sort_by_key(|w| w.1);
    for (name, col) in wanted {
        if col >= ncol {
            return Err(Error::MissingColumn {
                path: path.to_path_buf(),
                channel: name.clone(),
                column: col,
                columns: ncol,
            });
        }
        channels.push(Channel {
            name: name.clone(),
            data: std::mem::take(&mut columns[col]),
        });
    }
    let m = Measurement {
        source: path.to_path_buf(),
        fs_hz,
        channels,
        pulse_times_s: None,
    };
    m.validate()?;
    Ok(m)
}

/// Reads a WAV file (integer PCM scaled to ±1, or 32-bit float) as columns, with its rate.
pub fn read_wav(path: &Path) -> Result<(Vec<Vec<f64>>, f64)> {
    let werr = |e: hound::Error| Error::Wav {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let mut r = hound::WavReader::open(path).map_err(werr)?;
    let spec = r.spec();
    let nch = spec.channels as usize;
    if nch == 0 {
        return Err(Error::Wav {
            path: path.to_path_buf(),
            message: "no channels".into(),
        });
    }
    // the header's sample count is not trusted for allocation: cap it by the file size
    let file_len = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
    let bytes_per_sample = u64::from(spec.bits_per_sample.div_ceil(8).max(1));
    let cap = u64::from(r.len()).min(file_len / bytes_per_sample) as usize / nch;
    let mut cols = vec![Vec::with_capacity(cap); nch];
    match spec.sample_format {
        hound::SampleFormat::Float => {
            for (i, s) in r.samples::<f32>().enumerate() {
                cols[i % nch].push(s.map_err(werr)? as f64);
            }
        }
        hound::SampleFormat::Int => {
            let scale = 1.0 / (1u64 << (spec.bits_per_sample.clamp(1, 32) - 1)) as f64;
            for (i, s) in r.samples::<i32>().enumerate() {
                cols[i % nch].push(s.map_err(werr)? as f64 * scale);
            }
        }
    }
    Ok((cols, spec.sample_rate as f64))
}

/// Writes channels as a WAV file of 32-bit floats (all channels equally long).
pub fn write_wav(path: &Path, fs_hz: u32, channels: &[&[f64]]) -> Result<()> {
    let werr = |e: hound::Error| Error::Wav {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let spec = hound::WavSpec {
        channels: channels.len() as u16,
        sample_rate: fs_hz,
        bits_per_sample: 32,
        sample_format: hound::SampleFormat::Float,
    };
    let mut w = hound::WavWriter::create(path, spec).map_err(werr)?;
    let n = channels.first().map_or(0, |c| c.len());
    for i in 0..n {
        for c in channels {
            w.write_sample(c.get(i).copied().unwrap_or(0.0) as f32)
                .map_err(werr)?;
        }
    }
    w.finalize().map_err(werr)
}

/// Reads any supported file (see the module docs) as a [`Measurement`] with the rig's channels.
///
/// For a gearlab record the channels keep the record's names and the pulse times it carries;
/// the rig's column map is not used. Every error names the file.
pub fn read_measurement(path: impl AsRef<Path>, rig: &Rig) -> Result<Measurement> {
    let path = path.as_ref();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    match ext.as_str() {
        "txt" | "csv" | "tsv" | "dat" | "asc" => {
            let cols = text::read_table(path)?;
            columns_to_measurement(path, cols, None, rig)
        }
        "zip" => {
            let cols = text::read_zip_table(path)?;
            columns_to_measurement(path, cols, None, rig)
        }
        "wav" => {
            let (cols, fs) = read_wav(path)?;
            columns_to_measurement(path, cols, Some(fs), rig)
        }
        "npy" => {
            let cols = npy::read_columns(path)?;
            columns_to_measurement(path, cols, None, rig)
        }
        "json" => {
            let rec = record::read(path)?;
            let m = rec.into_measurement();
            m.validate()?;
            Ok(m)
        }
        _ => Err(Error::UnsupportedFormat {
            path: path.to_path_buf(),
            ext,
        }),
    }
}
