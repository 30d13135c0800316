//! Errors of the order-tracking crate.

use std::path::{Path, PathBuf};

use crate::tacho::PulseProblem;

/// One problem found in a rig description (field path and message).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct RigProblem {
    /// The offending key, e.g. `shafts.idler.ratio_to_tach`.
    pub field: String,
    /// What is wrong with it.
    pub message: String,
}

impl std::fmt::Display for RigProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.field, self.message)
    }
}

fn join<T: std::fmt::Display>(items: &[T]) -> String {
    items
        .iter()
        .map(|p| p.to_string())
        .collect::<Vec<_>>()
        .join("; ")
}

/// The first `n` items joined by `; `, then how many more there are (the full list stays in
/// the error value, e.g. [`Error::PulseProblems`]).
fn join_first<T: std::fmt::Display>(items: &[T], n: usize) -> String {
    let mut s = join(&items[..items.len().min(n)]);
    if items.len() > n {
        s.push_str(&format!("; … and {} more", items.len() - n));
    }
    s
}

/// Everything that can go wrong between a raw signal and a synchronous average.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A signal is shorter than the operation needs.
    #[error("signal too short: {len} samples, need at least {min}")]
    TooShort {
        /// Samples given.
        len: usize,
        /// Samples needed.
        min: usize,
    },
    /// A sample is NaN or infinite.
    #[error("non-finite sample {value} at index {index}")]
    NonFinite {
        /// Index of the first bad sample.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// An order band or filter argument is invalid.
    #[error("invalid order band: {0}")]
    InvalidBand(String),
    /// The FFT backend refused a buffer (sizes are reported by realfft).
    #[error("FFT failed: {0}")]
    Fft(String),

    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// A `.npy` file is malformed or of an unsupported kind.
    #[error("{}: .npy: {message}", path.display())]
    Npy {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A text table has a line that is not a row of numbers.
    #[error("{}:{line}: {message}", path.display())]
    Parse {
        /// The file (or `archive.zip!member`).
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A WAV file could not be read.
    #[error("{}: WAV: {message}", path.display())]
    Wav {
        /// The file.
        path: PathBuf,
        /// hound's message.
        message: String,
    },
    /// A zip archive could not be read, or does not hold exactly one text table.
    #[error("{}: zip: {message}", path.display())]
    Zip {
        /// The archive.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A gearlab record sidecar is malformed or inconsistent.
    #[error("{}: record: {message}", path.display())]
    Record {
        /// The sidecar (or array) file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A MATLAB `.mat` file is malformed or of an unsupported kind.
    #[error("{}: .mat: {message}", path.display())]
    Mat {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// An NI TDMS file is malformed or of an unsupported kind.
    #[error("{}: TDMS: {message}", path.display())]
    Tdms {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A universal file (dataset 58) is malformed or of an unsupported kind.
    #[error("{}: UFF: {message}", path.display())]
    Uff {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The path is not a readable data file (a directory, no extension).
    #[error("{}: {message}", path.display())]
    NotAFile {
        /// The path.
        path: PathBuf,
        /// What it is instead.
        message: String,
    },
    /// A file holds more than a reader's cap (bytes of text, rows).
    #[error("{}: more than {limit} {what} (the limit; raise it with {knob} if the file is meant to be this large)", path.display())]
    TooLarge {
        /// The file (or `archive.zip!member`).
        path: PathBuf,
        /// What was counted ("bytes of text", "rows").
        what: String,
        /// How many were found (at least).
        found: u64,
        /// The cap.
        limit: u64,
        /// How to raise the cap (an environment variable or option name).
        knob: &'static str,
    },
    /// The file and the rig give different sampling rates.
    #[error(
        "{}: the file says {} Hz, the rig's sample_rate_hz says {} Hz (set sample_rate_from = \"file\" or \"rig\" in the rig to say which wins)",
        path.display(), crate::io::compact(*file_hz), crate::io::compact(*rig_hz)
    )]
    RateConflict {
        /// The file.
        path: PathBuf,
        /// The file's rate (Hz).
        file_hz: f64,
        /// The rig's rate (Hz).
        rig_hz: f64,
    },
    /// The rig names a channel by a file channel name the file does not have.
    #[error("{}: channel '{channel}' is the file's channel '{file_channel}', but the file has {}", path.display(), if available.is_empty() { "no channel names (a text file names its columns in one header line, one name per column; else map the channel by column index in [channels])".to_string() } else { available.join(", ") })]
    UnknownFileChannel {
        /// The file.
        path: PathBuf,
        /// The rig's channel name.
        channel: String,
        /// The file channel name it asks for.
        file_channel: String,
        /// The file's channel names (escaped).
        available: Vec<String>,
    },
    /// The file extension is not one this crate reads.
    #[error("{}: unsupported file type '{ext}' ({})", path.display(), crate::io::EXTENSIONS)]
    UnsupportedFormat {
        /// The file.
        path: PathBuf,
        /// Its extension.
        ext: String,
    },
    /// The measurement holds no samples.
    #[error("{}: no samples", path.display())]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// Neither the file nor the rig gives the sampling rate.
    #[error("{}: no sampling rate (set sample_rate_hz in the rig)", path.display())]
    MissingSampleRate {
        /// The file.
        path: PathBuf,
    },
    /// The rig maps a channel to a column the file does not have.
    #[error("{}: channel '{channel}' is column {column}, but the file has {columns} column(s)", path.display())]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// The channel name in the rig.
        channel: String,
        /// Its 0-based column index.
        column: usize,
        /// Columns in the file.
        columns: usize,
    },
    /// A channel holds a NaN or infinity.
    #[error("channel '{channel}': non-finite sample {value} at index {index}")]
    NonFiniteChannel {
        /// Channel name.
        channel: String,
        /// Index of the first bad sample.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A channel holds a sample so large that its powers (RMS, kurtosis, spectra) overflow.
    #[error(
        "channel '{channel}': sample {value:e} at index {index} exceeds the magnitude limit {limit:e} (its powers would overflow the RMS, kurtosis and spectra; check the file's units and scaling)"
    )]
    SampleTooLarge {
        /// Channel name.
        channel: String,
        /// Index of the first bad sample.
        index: usize,
        /// Its value.
        value: f64,
        /// The limit, [`MAX_SAMPLE_MAGNITUDE`].
        limit: f64,
    },
    /// A named channel is not in the measurement.
    #[error("no channel '{name}' (have: {})", available.join(", "))]
    UnknownChannel {
        /// The requested name.
        name: String,
        /// The channels present.
        available: Vec<String>,
    },
    /// A named shaft is not in the rig.
    #[error("no shaft '{name}' (have: {})", available.join(", "))]
    UnknownShaft {
        /// The requested name.
        name: String,
        /// The shafts in the rig.
        available: Vec<String>,
    },
    /// The rig TOML does not parse.
    #[error("{}: rig: {message}", path.display())]
    RigSyntax {
        /// The rig file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// The rig description is invalid (every problem listed).
    #[error("invalid rig: {}", join(.0))]
    InvalidRig(Vec<RigProblem>),
    /// A processing parameter is out of range.
    #[error("invalid parameter {name} = {value}: {message}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Its value, as text.
        value: String,
        /// What is expected.
        message: String,
    },
    /// The tachometer signal has too few threshold crossings to give any pulse.
    #[error(
        "tachometer: found {found} pulse(s), need at least {min} ({})",
        if min_level.is_nan() || max_level.is_nan() {
            "pulse times given with the record, no signal searched".to_string()
        } else {
            format!(
                "signal range {}..{}",
                crate::io::compact(*min_level),
                crate::io::compact(*max_level)
            )
        }
    )]
    NoPulses {
        /// Pulses found.
        found: usize,
        /// Pulses needed.
        min: usize,
        /// Lowest tachometer sample (NaN when the pulse times were given, not detected).
        min_level: f64,
        /// Highest tachometer sample.
        max_level: f64,
    },
    /// Pulse times are not strictly increasing or not finite.
    #[error("pulse times: {0}")]
    BadPulseTimes(String),
    /// The tachometer shows missing, extra or glitched pulses: the record is not averaged.
    #[error("{} pulse problem(s): {}", .0.len(), join_first(.0, 5))]
    PulseProblems(Vec<PulseProblem>),
    /// The record holds fewer whole revolutions of the shaft than needed.
    #[error("only {revolutions} whole revolution(s) of the shaft, need at least {min}")]
    TooFewRevolutions {
        /// Whole revolutions available.
        revolutions: usize,
        /// Revolutions needed.
        min: usize,
    },
    /// An error while processing one file: the file named, the cause inside.
    #[error("{}: {source}", path.display())]
    InFile {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        source: Box<Error>,
    },
}

impl Error {
    /// An I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Error::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// Wraps `self` so that the message names `path` (no double wrapping of errors that
    /// already carry a path).
    pub fn in_file(self, path: &Path) -> Self {
        match self {
            e @ (Error::Io { .. }
            | Error::Npy { .. }
            | Error::Parse { .. }
            | Error::Wav { .. }
            | Error::Zip { .. }
            | Error::Record { .. }
            | Error::UnsupportedFormat { .. }
            | Error::Mat { .. }
            | Error::Tdms { .. }
            | Error::Uff { .. }
            | Error::NotAFile { .. }
            | Error::TooLarge { .. }
            | Error::RateConflict { .. }
            | Error::UnknownFileChannel { .. }
            | Error::Empty { .. }
            | Error::MissingSampleRate { .. }
            | Error::MissingColumn { .. }
            | Error::RigSyntax { .. }
            | Error::InFile { .. }) => e,
            e => Error::InFile {
                path: path.to_path_buf(),
                source: Box::new(e),
            },
        }
    }

    /// The innermost error (through [`Error::InFile`]).
    pub fn root(&self) -> &Error {
        match self {
            Error::InFile { source, .. } => source.root(),
            e => e,
        }
    }

    /// The pulse problems if this error is (or wraps) [`Error::PulseProblems`].
    pub fn pulse_problems(&self) -> Option<&[PulseProblem]> {
        match self.root() {
            Error::PulseProblems(p) => Some(p),
            _ => None,
        }
    }
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, Error>;

/// Largest accepted |sample|: sums of fourth powers (kurtosis) of ten million samples stay
/// finite (10⁷ · (1e75)⁴ = 1e307 < f64::MAX). Real signals in any unit are far below it.
pub const MAX_SAMPLE_MAGNITUDE: f64 = 1e75;

/// What [`first_bad_sample`] found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BadSample {
    /// A NaN or infinity at this index.
    NonFinite(usize),
    /// A sample with |x| > [`MAX_SAMPLE_MAGNITUDE`] at this index.
    TooLarge(usize),
}

/// The first non-finite or too large sample of `x`, in one vectorised pass (the common clean
/// case reads the data once).
pub fn first_bad_sample(x: &[f64]) -> Option<BadSample> {
    let mut nan = [0.0f64; 8];
    let mut m = [0.0f64; 8];
    let chunks = x.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        for ((n, a), v) in nan.iter_mut().zip(m.iter_mut()).zip(c) {
            *n += v * 0.0;
            *a = a.max(v.abs());
        }
    }
    let clean = nan.iter().all(|a| *a == 0.0)
        && m.iter().all(|a| *a <= MAX_SAMPLE_MAGNITUDE)
        && rest
            .iter()
            .all(|v| v.is_finite() && v.abs() <= MAX_SAMPLE_MAGNITUDE);
    if clean {
        return None;
    }
    x.iter().enumerate().find_map(|(i, v)| {
        if !v.is_finite() {
            Some(BadSample::NonFinite(i))
        } else if v.abs() > MAX_SAMPLE_MAGNITUDE {
            Some(BadSample::TooLarge(i))
        } else {
            None
        }
    })
}

/// Returns an error naming the first non-finite sample of `x`, if any.
pub fn check_finite(x: &[f64]) -> Result<()> {
    // fast path: `v * 0` is NaN exactly for non-finite `v`; eight lanes vectorise
    let mut acc = [0.0f64; 8];
    let chunks = x.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        for (a, v) in acc.iter_mut().zip(c) {
            *a += v * 0.0;
        }
    }
    if acc.iter().all(|a| *a == 0.0) && rest.iter().all(|v| v.is_finite()) {
        return Ok(());
    }
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(Error::NonFinite {
            index,
            value: x[index],
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tacho::{PulseProblem, PulseProblemKind};

    #[test]
    fn first_bad_sample_finds_the_first_in_body_and_remainder() {
        let clean: Vec<f64> = (0..21).map(|i| (i as f64).sin() * 1e3).collect();
        assert_eq!(first_bad_sample(&clean), None);
        for (at, v, want) in [
            (3, f64::NAN, BadSample::NonFinite(3)),
            (19, f64::INFINITY, BadSample::NonFinite(19)),
            (9, -2e75, BadSample::TooLarge(9)),
            (20, 1e300, BadSample::TooLarge(20)),
        ] {
            let mut x = clean.clone();
            x[at] = v;
            assert_eq!(first_bad_sample(&x), Some(want));
        }
        // The limit itself is accepted.
        let mut x = clean.clone();
        x[5] = MAX_SAMPLE_MAGNITUDE;
        assert_eq!(first_bad_sample(&x), None);
    }

    #[test]
    fn many_pulse_problems_are_summarised_but_all_kept() {
        let list: Vec<PulseProblem> = (0..40)
            .map(|i| PulseProblem {
                kind: PulseProblemKind::Extra,
                time_s: i as f64 * 0.01,
                gap_ratio: 0.5,
            })
            .collect();
        let e = Error::PulseProblems(list);
        let msg = e.to_string();
        assert!(msg.starts_with("40 pulse problem(s): "), "{msg}");
        assert!(msg.ends_with("; … and 35 more"), "{msg}");
        assert_eq!(msg.matches("extra pulse").count(), 5, "{msg}");
        match e {
            Error::PulseProblems(v) => assert_eq!(v.len(), 40),
            _ => unreachable!(),
        }
    }
}
