//! Signal input and output: text tables, zipped text, WAV, `.npy`, MATLAB `.mat` (v5), NI TDMS,
//! universal file format 58 (ASCII and binary 58b) and gearlab records.
//!
//! [`read_measurement`] is the one entry point: it dispatches on the file extension and maps
//! the file's columns onto the rig's named channels (by column index, `[channels]`, or, for the
//! formats that name their channels, by the file's own names, `[channel_names]`).
//!
//! | extension | reader |
//! | --- | --- |
//! | `txt`, `csv`, `tsv`, `dat`, `asc` | [`text::read_table`]: whitespace / comma / semicolon columns |
//! | `zip` | [`text::read_zip_table`]: the single text member of the archive |
//! | `wav` | [`read_wav`] (hound; integer or float samples, rate from the header) |
//! | `npy` | [`npy::read_columns`]: N-D (at most two non-unit axes), C or Fortran order |
//! | `mat` | [`mat::read`]: MATLAB v5 / v7 numeric arrays (v7.3 = HDF5 is refused) |
//! | `tdms` | [`tdms::read`]: NI TDMS numeric channels, rate from `wf_increment` |
//! | `uff`, `unv` | [`uff::read`]: dataset 58 functions, ASCII or binary 58b |
//! | `json` | [`record::read`]: a gearlab record (sidecar JSON + `.npy` arrays) |

pub mod mat;
pub mod npy;
pub mod record;
pub mod tdms;
pub mod text;
pub mod uff;

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::rig::{RateSource, Rig};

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
    /// How the file was read, when a reader had to decide (e.g. a `(3, N)` array taken as
    /// three channels); empty for the usual layouts.
    pub notes: Vec<String>,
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
                value: compact(self.fs_hz),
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

/// Limits on what a reader takes in, checked before the work or the memory is spent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadOptions {
    /// Most bytes of text read from a text file or a zip member (default
    /// [`DEFAULT_MAX_INPUT_BYTES`], or `GEARLAB_MAX_INPUT_BYTES` from the environment).
    pub max_input_bytes: u64,
    /// Most rows (samples per channel) taken from any file (default [`DEFAULT_MAX_ROWS`], or
    /// `GEARLAB_MAX_ROWS` from the environment).
    pub max_rows: usize,
}

/// Default cap on the text read from one file or zip member: 2 GiB.
pub const DEFAULT_MAX_INPUT_BYTES: u64 = 2 << 30;
/// Default cap on the samples per channel: 2²⁸ (268 million; 2 GiB of `f64` per channel).
pub const DEFAULT_MAX_ROWS: usize = 1 << 28;

impl Default for ReadOptions {
    fn default() -> Self {
        let env = |k: &str| {
            std::env::var(k)
                .ok()
                .and_then(|v| v.trim().parse::<u64>().ok())
        };
        Self {
            max_input_bytes: env("GEARLAB_MAX_INPUT_BYTES").unwrap_or(DEFAULT_MAX_INPUT_BYTES),
            max_rows: env("GEARLAB_MAX_ROWS")
                .and_then(|v| usize::try_from(v).ok())
                .unwrap_or(DEFAULT_MAX_ROWS),
        }
    }
}

/// What a format reader gives: columns of samples, their names when the file carries them, the
/// sampling rate when the file carries it, and notes on how the file was read.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// The columns (channels), all equally long once validated.
    pub columns: Vec<Vec<f64>>,
    /// The file's own name of each column (empty when the format has none).
    pub names: Vec<String>,
    /// Sampling rate from the file (Hz), if it gives one.
    pub fs_hz: Option<f64>,
    /// How the file was read, when that is not obvious (e.g. a channel-major array).
    pub notes: Vec<String>,
}

impl Table {
    /// A table of unnamed columns.
    pub fn of_columns(columns: Vec<Vec<f64>>) -> Self {
        Self {
            columns,
            ..Self::default()
        }
    }
}

/// Relative difference under which the file's and the rig's sampling rates agree (66666.67 Hz
/// in a rig and 1/1.5e-5 Hz in a file agree).
pub const RATE_AGREEMENT: f64 = 1e-6;

/// Maps `columns` of `path` onto the rig's channels.
pub fn columns_to_measurement(
    path: &Path,
    columns: Vec<Vec<f64>>,
    fs_from_file: Option<f64>,
    rig: &Rig,
) -> Result<Measurement> {
    table_to_measurement(
        path,
        Table {
            columns,
            fs_hz: fs_from_file,
            ..Table::default()
        },
        rig,
    )
}

/// The sampling rate of a file: the rig's or the file's; when both give one and they differ,
/// an error unless the rig's `sample_rate_from` says which wins.
fn sampling_rate(path: &Path, file: Option<f64>, rig: &Rig) -> Result<f64> {
    match (rig.sample_rate_hz, file) {
        (Some(r), Some(f)) => {
            let agree = (r - f).abs() <= RATE_AGREEMENT * r.abs().max(f.abs());
            match rig.sample_rate_from {
                _ if agree => Ok(r),
                Some(RateSource::Rig) => Ok(r),
                Some(RateSource::File) => Ok(f),
                None => Err(Error::RateConflict {
                    path: path.to_path_buf(),
                    file_hz: f,
                    rig_hz: r,
                }),
            }
        }
        (Some(r), None) => Ok(r),
        (None, Some(f)) => Ok(f),
        (None, None) => Err(Error::MissingSampleRate {
            path: path.to_path_buf(),
        }),
    }
}

/// Maps a [`Table`] onto the rig's channels: by column index (`[channels]`) or by the file's
/// own channel names (`[channel_names]`).
pub fn table_to_measurement(path: &Path, table: Table, rig: &Rig) -> Result<Measurement> {
    let Table {
        mut columns,
        names,
        fs_hz: fs_file,
        notes,
    } = table;
    if columns.is_empty() || columns.iter().all(|c| c.is_empty()) {
        return Err(Error::Empty {
            path: path.to_path_buf(),
        });
    }
    let fs_hz = sampling_rate(path, fs_file, rig)?;
    let ncol = columns.len();
    let mut wanted: Vec<(&String, usize)> = Vec::with_capacity(rig.channels.len());
    for (name, &col) in &rig.channels {
        if col >= ncol {
            return Err(Error::MissingColumn {
                path: path.to_path_buf(),
                channel: name.clone(),
                column: col,
                columns: ncol,
            });
        }
        wanted.push((name, col));
    }
    for (name, file_name) in &rig.channel_names {
        let col = find_named(&names, file_name).ok_or_else(|| Error::UnknownFileChannel {
            path: path.to_path_buf(),
            channel: name.clone(),
            file_channel: file_name.clone(),
            available: names.iter().map(|n| escape(n.as_bytes(), 80)).collect(),
        })?;
        wanted.push((name, col));
    }
    // ascending column order; a column read by two rig channels is copied
    wanted.sort_by_key(|w| w.1);
    let mut channels: Vec<Channel> = Vec::with_capacity(wanted.len());
    for (i, (name, col)) in wanted.iter().enumerate() {
        let data = if wanted.get(i + 1).is_some_and(|n| n.1 == *col) {
            columns[*col].clone()
        } else {
            std::mem::take(&mut columns[*col])
        };
        channels.push(Channel {
            name: (*name).clone(),
            data,
        });
    }
    let mut m = Measurement {
        source: path.to_path_buf(),
        fs_hz,
        channels,
        pulse_times_s: None,
        notes,
    };
    m.validate()?;
    // A constant vibration channel (a disconnected or muted sensor) analyses to an SA and a
    // spectrum of zeros without any error: say so where the file is reported.
    let constant: Vec<String> = m
        .channels
        .iter()
        .filter(|c| c.name != rig.tach.channel && c.data.len() > 1)
        .filter(|c| c.data.iter().all(|&v| v == c.data[0]))
        .map(|c| {
            format!(
                "channel '{}' is constant (all {} samples are {}): a disconnected or muted \
                 sensor? its synchronous average and spectrum are zero",
                c.name,
                c.data.len(),
                c.data[0]
            )
        })
        .collect();
    m.notes.extend(constant);
    Ok(m)
}

/// The column whose file name is `want`: an exact match, else the unique one whose last
/// `/`-separated part matches (TDMS `group/channel` named by `channel`).
fn find_named(names: &[String], want: &str) -> Option<usize> {
    if let Some(i) = names.iter().position(|n| n == want) {
        return Some(i);
    }
    let mut hits = names
        .iter()
        .enumerate()
        .filter(|(_, n)| n.rsplit('/').next() == Some(want));
    match (hits.next(), hits.next()) {
        (Some((i, _)), None) => Some(i),
        _ => None,
    }
}

/// `bytes` as printable text for a message: control and non-UTF-8 bytes escaped (`\x07`), at
/// most `max` characters (then `…`).
pub fn escape(bytes: &[u8], max: usize) -> String {
    let text = String::from_utf8_lossy(bytes);
    let mut out = String::new();
    for (n, c) in text.chars().enumerate() {
        if n >= max {
            out.push('…');
            break;
        }
        match c {
            '\u{FFFD}' => out.push_str("\\?"),
            c if c.is_control() => out.push_str(&format!("\\x{:02x}", c as u32 & 0xff)),
            c => out.push(c),
        }
    }
    out
}

/// A number in a message: plain when short, ten significant digits between 1e-4 and 1e9
/// (`66666.66667`), else in `e` notation (`1e300`, not 301 digits).
pub fn compact(x: f64) -> String {
    let plain = x.to_string();
    if plain.len() <= 12 {
        return plain;
    }
    let a = x.abs();
    if (1e-4..1e9).contains(&a) {
        let decimals = (9 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{x:.decimals$}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        format!("{x:e}")
    }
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
    read_measurement_with(path, rig, &ReadOptions::default())
}

/// [`read_measurement`] with explicit [`ReadOptions`] (input caps).
pub fn read_measurement_with(
    path: impl AsRef<Path>,
    rig: &Rig,
    opts: &ReadOptions,
) -> Result<Measurement> {
    let path = path.as_ref();
    let table = read_table_of(path, opts)?;
    match table {
        None => {
            let rec = record::read(path)?;
            let m = rec.into_measurement();
            m.validate()?;
            Ok(m)
        }
        Some(t) => {
            if let Some(c) = t.columns.iter().find(|c| c.len() > opts.max_rows) {
                return Err(Error::TooLarge {
                    path: path.to_path_buf(),
                    what: "rows".into(),
                    found: c.len() as u64,
                    limit: opts.max_rows as u64,
                    knob: "GEARLAB_MAX_ROWS",
                });
            }
            table_to_measurement(path, t, rig)
        }
    }
}

/// The supported extensions, for messages.
pub const EXTENSIONS: &str =
    "txt, csv, tsv, dat, asc, zip, wav, npy, mat, tdms, uff, unv, json (gearlab record)";

/// Reads the file as a [`Table`] by its extension; `None` for a gearlab record (`.json`).
pub fn read_table_of(path: &Path, opts: &ReadOptions) -> Result<Option<Table>> {
    match std::fs::metadata(path) {
        Ok(md) if md.is_dir() => {
            return Err(Error::NotAFile {
                path: path.to_path_buf(),
                message: "is a directory, not a data file".into(),
            });
        }
        Ok(_) => {}
        Err(e) => return Err(Error::io(path, e)),
    }
    let Some(raw_ext) = path.extension() else {
        return Err(Error::NotAFile {
            path: path.to_path_buf(),
            message: format!(
                "has no file extension, so its format is unknown (name it with one of: {EXTENSIONS})"
            ),
        });
    };
    let ext = raw_ext.to_string_lossy().to_ascii_lowercase();
    let t = match ext.as_str() {
        "txt" | "csv" | "tsv" | "dat" | "asc" => {
            let (names, columns) = text::read_table_named_limited(path, opts.max_input_bytes)?;
            Table {
                columns,
                names,
                ..Table::default()
            }
        }
        "zip" => {
            let (names, columns) = text::read_zip_table_named_limited(path, opts.max_input_bytes)?;
            Table {
                columns,
                names,
                ..Table::default()
            }
        }
        "wav" => {
            let (cols, fs) = read_wav(path)?;
            Table {
                columns: cols,
                fs_hz: Some(fs),
                ..Table::default()
            }
        }
        "npy" => {
            let (columns, notes) = npy::read_columns_noted(path)?;
            Table {
                columns,
                notes,
                ..Table::default()
            }
        }
        "mat" => mat::read(path, opts.max_input_bytes)?,
        "tdms" => tdms::read(path)?,
        "uff" | "unv" => uff::read(path)?,
        "json" => return Ok(None),
        _ => {
            return Err(Error::UnsupportedFormat {
                path: path.to_path_buf(),
                ext: escape(ext.as_bytes(), 16),
            });
        }
    };
    Ok(Some(t))
}
