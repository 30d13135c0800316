//! The transmission path from the wheel centres to a named casing sensor, and the non-gear
//! content of a measured record (`[simulation.transmission]`, off by default).
//!
//! A casing accelerometer does not see the wheel-centre accelerations: it sees them through the
//! bearings and the housing, whose own resonances shape the spectrum, and next to them content
//! that has nothing to do with the meshing (shaft-order tones from unbalance and misalignment,
//! bearing tones, broadband noise). The path here is a small modal model:
//!
//!   y(t) = Σ_d c_d a_d(t) + Σ_m x_m(t),   ẍ_m + 2ζ_m ω_m ẋ_m + ω_m² x_m = ω_m² Σ_d g_{m,d} a_d(t),
//!
//! with a_d the vertical, horizontal and axial wheel-centre accelerations (g), c_d a direct
//! (rigid) part and g_{m,d} the gain of mode m from direction d: H_m(iΩ) = ω_m² / (ω_m² − Ω² +
//! 2iζ_m ω_m Ω), unit gain well below the mode, 1/(2ζ) at it, falling as (ω_m/Ω)² above.
//!
//! Each resonator is integrated exactly for an input linear between samples (first-order hold):
//! s_{n+1} = Φ s_n + Γ₀ a_n + Γ₁ (a_{n+1} − a_n), Φ = e^{Ah}, Γ₀ = A⁻¹(Φ − I)B,
//! Γ₁ = A⁻¹(Γ₀/h − B), A = [[0, 1], [−ω², −2ζω]], B = [0, ω²]ᵀ (integration by parts of
//! ∫₀ʰ e^{A(h−τ)} B (τ/h) dτ). The discrete frequency response is then exactly
//! G(f) = Σ_k H(f + k f_s) sinc²((f + k f_s)/f_s), which the tests check.

use std::path::PathBuf;
use std::sync::Arc;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::error::{DynError, Problem, Result};
use crate::params::{Shaft, positive};

/// One mode of the transmission path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathMode {
    /// Natural frequency, Hz.
    pub frequency_hz: f64,
    /// Damping ratio ζ, in (0, 1).
    pub damping_ratio: f64,
    /// Gain from the vertical wheel-centre acceleration.
    #[serde(default)]
    pub gain_vertical: f64,
    /// Gain from the horizontal wheel-centre acceleration.
    #[serde(default)]
    pub gain_horizontal: f64,
    /// Gain from the axial wheel-centre acceleration.
    #[serde(default)]
    pub gain_axial: f64,
}

/// A tone locked to a shaft's rotation: amplitude · sin(order · θ_shaft + phase).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShaftTone {
    /// The shaft whose angle the tone follows.
    pub shaft: Shaft,
    /// Order (cycles per revolution of that shaft; integer for shaft orders, the bearing's
    /// defect frequency over the shaft frequency for a bearing tone).
    pub order: f64,
    /// Amplitude, g.
    pub amplitude_g: f64,
    /// Phase, degrees.
    #[serde(default)]
    pub phase_deg: f64,
}

/// The `[simulation.transmission]` section.
///
/// | key | default | meaning |
/// | --- | --- | --- |
/// | `enabled` | false | compute the sensor channel |
/// | `sensor` | `"casing"` | the channel's name |
/// | `direct_vertical`, `direct_horizontal`, `direct_axial` | 0 | rigid part c_d |
/// | `modes` | [] | [`PathMode`] list |
/// | `shaft_tones` | [] | [`ShaftTone`] list (shaft orders) |
/// | `bearing_tones` | [] | [`ShaftTone`] list (a bearing defect frequency as an order) |
/// | `noise_rms_g` | 0 | broadband white noise on the sensor, g RMS |
/// | `frf_file` | none | a measured FRF file ([`MeasuredFrf`], CSV), relative to the config |
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TransmissionParams {
    /// Compute the sensor channel.
    pub enabled: bool,
    /// The sensor's channel name.
    pub sensor: String,
    /// Direct (rigid) gain from the vertical acceleration.
    pub direct_vertical: f64,
    /// Direct (rigid) gain from the horizontal acceleration.
    pub direct_horizontal: f64,
    /// Direct (rigid) gain from the axial acceleration.
    pub direct_axial: f64,
    /// The path's modes.
    pub modes: Vec<PathMode>,
    /// Shaft-order tones.
    pub shaft_tones: Vec<ShaftTone>,
    /// Bearing tones (defect frequency as an order of the shaft).
    pub bearing_tones: Vec<ShaftTone>,
    /// Broadband white noise on the sensor, g RMS.
    pub noise_rms_g: f64,
    /// A measured FRF file of the path (CSV, see [`MeasuredFrf::parse`]), relative to the
    /// model config; applied next to the modes and the direct part.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frf_file: Option<PathBuf>,
    /// The FRF read from `frf_file` (attached by the config loader; not a config key).
    #[serde(skip)]
    pub frf: Option<Arc<MeasuredFrf>>,
}

impl Default for TransmissionParams {
    fn default() -> Self {
        Self {
            enabled: false,
            sensor: "casing".into(),
            direct_vertical: 0.0,
            direct_horizontal: 0.0,
            direct_axial: 0.0,
            modes: Vec::new(),
            shaft_tones: Vec::new(),
            bearing_tones: Vec::new(),
            noise_rms_g: 0.0,
            frf_file: None,
            frf: None,
        }
    }
}

fn finite(p: &mut Vec<Problem>, field: &str, v: f64) {
    if !v.is_finite() {
        p.push(Problem::new(field, format!("must be finite, got {v}")));
    }
}

impl TransmissionParams {
    /// True when the section is at its defaults (not written into resolved configs).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Lists every problem (keys prefixed `simulation.transmission.`); `fs_hz` is the sample
    /// rate the path will run at (modes must lie below Nyquist).
    pub(crate) fn collect_problems(&self, fs_hz: f64, p: &mut Vec<Problem>) {
        let f = |k: &str| format!("simulation.transmission.{k}");
        if self.sensor.trim().is_empty() {
            p.push(Problem::new(f("sensor"), "must not be empty"));
        } else if RESERVED_NAMES.contains(&self.sensor.as_str()) {
            p.push(Problem::new(
                f("sensor"),
                format!(
                    "{:?} names an array every record already has (one of {}): name the sensor otherwise (e.g. \"casing\")",
                    self.sensor,
                    RESERVED_NAMES.join(", ")
                ),
            ));
        } else if !self
            .sensor
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            p.push(Problem::new(
                f("sensor"),
                format!(
                    "{:?}: letters, digits, '_' and '-' only (it names the record's file <stem>.<sensor>.npy)",
                    self.sensor
                ),
            ));
        }
        for (k, v) in [
            ("direct_vertical", self.direct_vertical),
            ("direct_horizontal", self.direct_horizontal),
            ("direct_axial", self.direct_axial),
        ] {
            finite(p, &f(k), v);
        }
        for (i, m) in self.modes.iter().enumerate() {
            let k = |s: &str| f(&format!("modes[{i}].{s}"));
            positive(p, &k("frequency_hz"), m.frequency_hz);
            if m.frequency_hz.is_finite() && fs_hz.is_finite() && m.frequency_hz >= 0.5 * fs_hz {
                p.push(Problem::new(
                    k("frequency_hz"),
                    format!(
                        "must lie below Nyquist ({} Hz), got {}",
                        0.5 * fs_hz,
                        m.frequency_hz
                    ),
                ));
            }
            if !(m.damping_ratio.is_finite() && m.damping_ratio > 0.0 && m.damping_ratio < 1.0) {
                p.push(Problem::new(
                    k("damping_ratio"),
                    format!("must be in (0, 1), got {}", m.damping_ratio),
                ));
            }
            for (s, v) in [
                ("gain_vertical", m.gain_vertical),
                ("gain_horizontal", m.gain_horizontal),
                ("gain_axial", m.gain_axial),
            ] {
                finite(p, &k(s), v);
            }
        }
        for (list, name) in [
            (&self.shaft_tones, "shaft_tones"),
            (&self.bearing_tones, "bearing_tones"),
        ] {
            for (i, t) in list.iter().enumerate() {
                let k = |s: &str| f(&format!("{name}[{i}].{s}"));
                finite(p, &k("order"), t.order);
                finite(p, &k("amplitude_g"), t.amplitude_g);
                finite(p, &k("phase_deg"), t.phase_deg);
                if t.order.is_finite() && t.order < 0.0 {
                    p.push(Problem::new(
                        k("order"),
                        format!("must be ≥ 0, got {}", t.order),
                    ));
                }
            }
        }
        if let Some(path) = &self.frf_file
            && path.as_os_str().is_empty()
        {
            p.push(Problem::new(f("frf_file"), "must not be empty"));
        }
        if !(self.noise_rms_g.is_finite() && self.noise_rms_g >= 0.0) {
            p.push(Problem::new(
                f("noise_rms_g"),
                format!("must be finite and ≥ 0, got {}", self.noise_rms_g),
            ));
        }
    }
}

/// One resonator's exact first-order-hold recursion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resonator {
    phi: [[f64; 2]; 2],
    g0: [f64; 2],
    g1: [f64; 2],
}

impl Resonator {
    /// The resonator ẍ + 2ζωẋ + ω²x = ω² a at sample interval `h_s`, ζ in (0, 1), ω > 0.
    pub fn new(frequency_hz: f64, damping_ratio: f64, h_s: f64) -> Self {
        let w = std::f64::consts::TAU * frequency_hz;
        let z = damping_ratio;
        let sigma = z * w;
        let wd = w * (1.0 - z * z).sqrt();
        let (s, c) = (wd * h_s).sin_cos();
        let e = (-sigma * h_s).exp();
        let phi = [
            [e * (c + sigma / wd * s), e * s / wd],
            [-e * w * w / wd * s, e * (c - sigma / wd * s)],
        ];
        // A⁻¹ = (1/ω²) [[−2ζω, −1], [ω², 0]]; B = [0, ω²].
        let ainv = |v: [f64; 2]| -> [f64; 2] { [(-2.0 * z * w * v[0] - v[1]) / (w * w), v[0]] };
        let b = [0.0, w * w];
        // (Φ − I) B
        let pb = [phi[0][1] * b[1], (phi[1][1] - 1.0) * b[1]];
        let g0 = ainv(pb);
        let g1 = ainv([g0[0] / h_s - b[0], g0[1] / h_s - b[1]]);
        Self { phi, g0, g1 }
    }

    /// Runs the resonator over `input` from rest at the first sample's static response
    /// (x = a₀, ẋ = 0); returns x at every sample.
    pub fn run(&self, input: &[f64]) -> Vec<f64> {
        let mut out = Vec::with_capacity(input.len());
        let Some(&a0) = input.first() else {
            return out;
        };
        let (mut x, mut v) = (a0, 0.0);
        out.push(x);
        for w in input.windows(2) {
            let (a, da) = (w[0], w[1] - w[0]);
            let nx = self.phi[0][0] * x + self.phi[0][1] * v + self.g0[0] * a + self.g1[0] * da;
            let nv = self.phi[1][0] * x + self.phi[1][1] * v + self.g0[1] * a + self.g1[1] * da;
            x = nx;
            v = nv;
            out.push(x);
        }
        out
    }
}

/// The analytic frequency response of [`Resonator`]'s ODE, H(iΩ) = ω²/(ω² − Ω² + 2iζωΩ), as
/// (re, im).
pub fn resonator_frf(frequency_hz: f64, damping_ratio: f64, f_hz: f64) -> (f64, f64) {
    let w = std::f64::consts::TAU * frequency_hz;
    let o = std::f64::consts::TAU * f_hz;
    let (re, im) = (w * w - o * o, 2.0 * damping_ratio * w * o);
    let d = re * re + im * im;
    (w * w * re / d, -w * w * im / d)
}

/// The wheel-centre directions, in the order of the `accel` arguments and of the FRF columns.
pub const DIRECTIONS: [&str; 3] = ["vertical", "horizontal", "axial"];

/// Fewest frequency rows of an FRF file (linear interpolation needs two).
pub const FRF_MIN_ROWS: usize = 2;

/// Fraction of the sample rate an FRF file must reach: the anti-alias pass band of the
/// simulated sensor, which is also the band every feature on simulated data uses.
pub const FRF_BAND_FRACTION: f64 = 0.45;

/// A measured frequency response from the wheel-centre accelerations to the sensor (g per g),
/// per direction, read from a CSV file (`docs/formats.md`):
///
/// ```text
/// # comment lines start with '#'
/// frequency_hz,re_vertical,im_vertical,mag_axial,phase_deg_axial
/// 0,1,0,0.5,0
/// 100,1.02,-0.01,0.5,-3
/// ```
///
/// The first column is `frequency_hz` (≥ 0, strictly increasing). Each direction
/// (`vertical`, `horizontal`, `axial`) appears as `re_<d>,im_<d>` or as `mag_<d>,phase_deg_<d>`
/// or not at all (no path from it). Between rows H is interpolated linearly in real and
/// imaginary part; outside the rows it is held at the first / last row. The sign convention
/// is that of [`resonator_frf`]: y(t) = Re(H A e^{iΩt}) for an input Re(A e^{iΩt}).
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredFrf {
    /// The file, as named in the config.
    pub origin: String,
    /// Frequencies, Hz, strictly increasing.
    pub frequency_hz: Vec<f64>,
    /// H (re, im) per direction at each frequency; `None`: the direction has no path.
    pub h: [Option<Vec<(f64, f64)>>; 3],
    /// 1-based file lines of the first and the last row (for coverage errors).
    pub lines: (usize, usize),
}

fn frf_err(origin: &str, line: Option<usize>, message: impl Into<String>) -> DynError {
    DynError::Frf {
        origin: origin.to_string(),
        line,
        message: message.into(),
    }
}

impl MeasuredFrf {
    /// Parses the CSV text of an FRF file; `origin` names it in errors. Refused, naming the
    /// line: a missing or unknown column, a direction with one of its two columns, a row of
    /// the wrong length, a value that is not a finite number, a negative magnitude or
    /// frequency, a frequency not above the previous row's, fewer than [`FRF_MIN_ROWS`] rows.
    pub fn parse(origin: &str, text: &str) -> Result<Self> {
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let Some((hline, header)) = lines.next() else {
            return Err(frf_err(origin, None, "empty file: no header line"));
        };
        let cols: Vec<&str> = header.split(',').map(str::trim).collect();
        if cols.first() != Some(&"frequency_hz") {
            return Err(frf_err(
                origin,
                Some(hline),
                format!(
                    "the first column must be frequency_hz, got {:?}",
                    cols.first().copied().unwrap_or("")
                ),
            ));
        }
        // Per direction: (first column, second column, polar?).
        let mut layout: [Option<(usize, usize, bool)>; 3] = [None; 3];
        let find = |name: &str| cols.iter().position(|c| *c == name);
        for (j, c) in cols.iter().enumerate().skip(1) {
            let known = DIRECTIONS.iter().any(|d| {
                [
                    format!("re_{d}"),
                    format!("im_{d}"),
                    format!("mag_{d}"),
                    format!("phase_deg_{d}"),
                ]
                .iter()
                .any(|k| k.as_str() == *c)
            });
            if !known {
                return Err(frf_err(
                    origin,
                    Some(hline),
                    format!(
                        "unknown column {c:?} (column {}): expected re_<d>,im_<d> or mag_<d>,phase_deg_<d> with <d> one of {}",
                        j + 1,
                        DIRECTIONS.join(", ")
                    ),
                ));
            }
            if cols[..j].contains(c) {
                return Err(frf_err(
                    origin,
                    Some(hline),
                    format!("column {c:?} appears twice"),
                ));
            }
        }
        for (k, d) in DIRECTIONS.iter().enumerate() {
            let cart = (
                find(format!("re_{d}").as_str()),
                find(format!("im_{d}").as_str()),
            );
            let polar = (
                find(format!("mag_{d}").as_str()),
                find(format!("phase_deg_{d}").as_str()),
            );
            layout[k] = match (cart, polar) {
                ((Some(a), Some(b)), (None, None)) => Some((a, b, false)),
                ((None, None), (Some(a), Some(b))) => Some((a, b, true)),
                ((None, None), (None, None)) => None,
                _ => {
                    return Err(frf_err(
                        origin,
                        Some(hline),
                        format!(
                            "direction {d}: give exactly re_{d},im_{d} or mag_{d},phase_deg_{d}"
                        ),
                    ));
                }
            };
        }
        if layout.iter().all(Option::is_none) {
            return Err(frf_err(
                origin,
                Some(hline),
                "no direction: give at least one of re_<d>,im_<d> or mag_<d>,phase_deg_<d>",
            ));
        }
        let mut f = Vec::new();
        let mut h: [Option<Vec<(f64, f64)>>; 3] =
            std::array::from_fn(|k| layout[k].map(|_| Vec::new()));
        let mut first_line = 0;
        let mut last_line = 0;
        for (ln, line) in lines {
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            if fields.len() != cols.len() {
                return Err(frf_err(
                    origin,
                    Some(ln),
                    format!("{} fields, the header has {}", fields.len(), cols.len()),
                ));
            }
            let mut vals = Vec::with_capacity(fields.len());
            for (j, v) in fields.iter().enumerate() {
                match v.parse::<f64>() {
                    Ok(x) if x.is_finite() => vals.push(x),
                    _ => {
                        return Err(frf_err(
                            origin,
                            Some(ln),
                            format!("{}: {v:?} is not a finite number", cols[j]),
                        ));
                    }
                }
            }
            let fr = vals[0];
            if fr < 0.0 {
                return Err(frf_err(
                    origin,
                    Some(ln),
                    format!("frequency_hz {fr} is negative"),
                ));
            }
            if let Some(&prev) = f.last()
                && fr <= prev
            {
                return Err(frf_err(
                    origin,
                    Some(ln),
                    format!(
                        "frequency_hz {fr} is not above the previous row's {prev}: frequencies must increase strictly"
                    ),
                ));
            }
            for (k, l) in layout.iter().enumerate() {
                if let (Some((a, b, polar)), Some(col)) = (l, h[k].as_mut()) {
                    let (x, y) = (vals[*a], vals[*b]);
                    col.push(if *polar {
                        if x < 0.0 {
                            return Err(frf_err(
                                origin,
                                Some(ln),
                                format!("{}: magnitude {x} is negative", cols[*a]),
                            ));
                        }
                        let (s, c) = y.to_radians().sin_cos();
                        (x * c, x * s)
                    } else {
                        (x, y)
                    });
                }
            }
            if f.is_empty() {
                first_line = ln;
            }
            last_line = ln;
            f.push(fr);
        }
        if f.len() < FRF_MIN_ROWS {
            return Err(frf_err(
                origin,
                None,
                format!(
                    "{} frequency row(s): at least {FRF_MIN_ROWS} are needed",
                    f.len()
                ),
            ));
        }
        Ok(Self {
            origin: origin.to_string(),
            frequency_hz: f,
            h,
            lines: (first_line, last_line),
        })
    }

    /// H of direction `d` (index into [`DIRECTIONS`]) at `f_hz`, (re, im): linear between rows,
    /// held outside them, zero for a direction the file does not give.
    pub fn at(&self, d: usize, f_hz: f64) -> (f64, f64) {
        let Some(h) = self.h.get(d).and_then(Option::as_ref) else {
            return (0.0, 0.0);
        };
        let fr = &self.frequency_hz;
        let n = fr.len();
        if n == 0 {
            return (0.0, 0.0);
        }
        if f_hz <= fr[0] {
            return h[0];
        }
        if f_hz >= fr[n - 1] {
            return h[n - 1];
        }
        let j = fr.partition_point(|&x| x <= f_hz).clamp(1, n - 1);
        let t = (f_hz - fr[j - 1]) / (fr[j] - fr[j - 1]);
        let (a, b) = (h[j - 1], h[j]);
        (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
    }

    /// Checks that the rows cover `lo_hz` … `hi_hz` (the file's first row at or below `lo_hz`,
    /// its last at or above `hi_hz`); the error names the file and the line of the short end.
    pub fn check_covers(&self, lo_hz: f64, hi_hz: f64) -> Result<()> {
        let (Some(&first), Some(&last)) = (self.frequency_hz.first(), self.frequency_hz.last())
        else {
            return Err(frf_err(&self.origin, None, "no frequency rows"));
        };
        if first > lo_hz {
            return Err(frf_err(
                &self.origin,
                Some(self.lines.0),
                format!(
                    "the first row is at {first} Hz: the file must start at or below {lo_hz} Hz (the slowest shaft's frequency) to cover the record's band"
                ),
            ));
        }
        if last < hi_hz {
            return Err(frf_err(
                &self.origin,
                Some(self.lines.1),
                format!(
                    "the last row is at {last} Hz: the file must reach {hi_hz} Hz ({FRF_BAND_FRACTION} × the sample rate, the band the features use)"
                ),
            ));
        }
        Ok(())
    }

    /// The sensor part through this FRF: Y(f) = Σ_d H_d(f) A_d(f), applied by a zero-padded
    /// real FFT (a linear convolution: the input is taken as zero before and after the record,
    /// so the first few decay times of the path's modes differ from a path running since long
    /// before). `accel` are the three wheel-centre accelerations at `fs_hz`.
    pub fn apply(&self, fs_hz: f64, accel: [&[f64]; 3]) -> Result<Vec<f64>> {
        use realfft::RealFftPlanner;
        use realfft::num_complex::Complex64;
        let n = accel[0].len();
        if n == 0 {
            return Ok(Vec::new());
        }
        let len = (2 * n).next_power_of_two();
        let mut planner = RealFftPlanner::<f64>::new();
        let fwd = planner.plan_fft_forward(len);
        let inv = planner.plan_fft_inverse(len);
        let bins = len / 2 + 1;
        let mut acc = vec![Complex64::new(0.0, 0.0); bins];
        let fft_err = |e: realfft::FftError| frf_err(&self.origin, None, format!("FFT: {e}"));
        for (d, a) in accel.iter().enumerate() {
            if self.h[d].is_none() {
                continue;
            }
            let mut buf = fwd.make_input_vec();
            for (b, x) in buf.iter_mut().zip(a.iter()) {
                *b = *x;
            }
            let mut spec = fwd.make_output_vec();
            fwd.process(&mut buf, &mut spec).map_err(fft_err)?;
            for (k, (s, o)) in spec.iter().zip(acc.iter_mut()).enumerate() {
                let (re, im) = self.at(d, k as f64 * fs_hz / len as f64);
                *o += *s * Complex64::new(re, im);
            }
        }
        // A real signal's DC and Nyquist bins are real.
        acc[0].im = 0.0;
        acc[bins - 1].im = 0.0;
        let mut out = inv.make_output_vec();
        inv.process(&mut acc, &mut out).map_err(fft_err)?;
        let scale = 1.0 / len as f64;
        out.truncate(n);
        out.iter_mut().for_each(|v| *v *= scale);
        Ok(out)
    }
}

/// The shaft angles (input, output), rad, at each sample.
pub struct ShaftAngles<'a> {
    /// Input shaft angle at each sample, rad.
    pub input: &'a [f64],
    /// Output shaft angle at each sample, rad.
    pub output: &'a [f64],
}

/// Names a sensor cannot take: the arrays written next to it for every record
/// (`<stem>.<name>.npy` by `simulate`, `records/<key>.<name>.npy` by a campaign's
/// `keep_records`), which it would overwrite.
pub const RESERVED_NAMES: [&str; 6] = ["vertical", "horizontal", "axial", "tach", "pulses", "gms"];

/// The sensor signal, g: the path applied to the wheel-centre accelerations (vertical,
/// horizontal, axial, in g, at `fs_hz`), plus the tones at the shaft angles and the broadband
/// noise (drawn from `seed`). A measured FRF ([`TransmissionParams::frf`]) is added to the
/// modes; its coverage is checked by [`crate::simulate`] before the run.
pub fn sensor_signal(
    p: &TransmissionParams,
    fs_hz: f64,
    accel: [&[f64]; 3],
    angles: &ShaftAngles<'_>,
    seed: u64,
) -> Result<Vec<f64>> {
    let n = accel[0].len();
    let mut y: Vec<f64> = (0..n)
        .map(|i| {
            p.direct_vertical * accel[0][i]
                + p.direct_horizontal * accel[1][i]
                + p.direct_axial * accel[2][i]
        })
        .collect();
    let h = 1.0 / fs_hz;
    for m in &p.modes {
        let input: Vec<f64> = (0..n)
            .map(|i| {
                m.gain_vertical * accel[0][i]
                    + m.gain_horizontal * accel[1][i]
                    + m.gain_axial * accel[2][i]
            })
            .collect();
        let x = Resonator::new(m.frequency_hz, m.damping_ratio, h).run(&input);
        for (a, b) in y.iter_mut().zip(x) {
            *a += b;
        }
    }
    if let Some(frf) = &p.frf {
        for (a, b) in y.iter_mut().zip(frf.apply(fs_hz, accel)?) {
            *a += b;
        }
    }
    for t in p.shaft_tones.iter().chain(&p.bearing_tones) {
        let th = match t.shaft {
            Shaft::Input => angles.input,
            Shaft::Output => angles.output,
        };
        let ph = t.phase_deg.to_radians();
        for (a, &theta) in y.iter_mut().zip(th) {
            *a += t.amplitude_g * (t.order * theta + ph).sin();
        }
    }
    if p.noise_rms_g > 0.0 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(2);
        if let Ok(d) = Normal::new(0.0, p.noise_rms_g) {
            for a in y.iter_mut() {
                *a += d.sample(&mut rng);
            }
        }
    }
    Ok(y)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Steady-state complex amplitude of x at frequency f (least squares on the last part).
    fn response(f: f64, fs: f64, fn_hz: f64, zeta: f64) -> (f64, f64) {
        let n = (fs * 0.5) as usize;
        let input: Vec<f64> = (0..n)
            .map(|i| (std::f64::consts::TAU * f * i as f64 / fs).sin())
            .collect();
        let x = Resonator::new(fn_hz, zeta, 1.0 / fs).run(&input);
        // Project the second half on sin and cos (whole periods not needed: long window).
        let (mut ss, mut sc) = (0.0, 0.0);
        let m = n / 2;
        for (i, v) in x.iter().enumerate().skip(m) {
            let a = std::f64::consts::TAU * f * i as f64 / fs;
            ss += v * a.sin();
            sc += v * a.cos();
        }
        let k = 2.0 / (n - m) as f64;
        // x ≈ Re·sin + Im·cos for an input sin: H = Re + i Im.
        (ss * k, sc * k)
    }

    #[test]
    fn the_recursion_has_the_analytic_frequency_response() {
        // Independent truth: H(iΩ) = ω²/(ω² − Ω² + 2iζωΩ) (the ODE's FRF). With the input
        // linear between samples the sampled response is exactly
        // G(f) = Σ_k H(f + k fs) sinc²((f + k fs)/fs); close to H well below Nyquist.
        let (fs, fn_hz, zeta) = (50_000.0, 3_000.0, 0.05);
        for f in [500.0, 2_000.0, 2_900.0, 3_000.0, 3_300.0, 8_000.0] {
            let (re, im) = response(f, fs, fn_hz, zeta);
            let (mut gr, mut gi) = (0.0, 0.0);
            for k in -200i32..=200 {
                let fk = f + f64::from(k) * fs;
                let x = std::f64::consts::PI * fk / fs;
                let s2 = (x.sin() / x).powi(2);
                let (hr, hi) = resonator_frf(fn_hz, zeta, fk);
                gr += hr * s2;
                gi += hi * s2;
            }
            let g = gr.hypot(gi);
            assert!(
                (re - gr).hypot(im - gi) < 2e-3 * g,
                "f {f}: response ({re:.5}, {im:.5}) vs G ({gr:.5}, {gi:.5})"
            );
            let (hr, hi) = resonator_frf(fn_hz, zeta, f);
            let h = hr.hypot(hi);
            let mag = re.hypot(im);
            // Within 2 % of the analytic magnitude below fs/16 (the hold's sinc² ≥ 0.987 there).
            if f < fs / 16.0 {
                assert!((mag - h).abs() < 0.02 * h, "f {f}: |x| {mag} vs |H| {h}");
            }
        }
        // At resonance the gain is 1/(2ζ) = 10.
        let (re, im) = response(fn_hz, fs, fn_hz, zeta);
        assert!((re.hypot(im) - 10.0).abs() < 0.3);
    }

    #[test]
    fn a_constant_input_is_passed_at_unit_gain_and_tones_follow_the_shaft() {
        let r = Resonator::new(1_000.0, 0.1, 1.0 / 20_000.0);
        let x = r.run(&[2.0; 100]);
        assert!(x.iter().all(|v| (v - 2.0).abs() < 1e-12));
        let n = 1000;
        let zero = vec![0.0; n];
        let th: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
        let p = TransmissionParams {
            enabled: true,
            shaft_tones: vec![ShaftTone {
                shaft: Shaft::Input,
                order: 2.0,
                amplitude_g: 0.5,
                phase_deg: 90.0,
            }],
            ..TransmissionParams::default()
        };
        let y = sensor_signal(
            &p,
            1e4,
            [&zero, &zero, &zero],
            &ShaftAngles {
                input: &th,
                output: &th,
            },
            1,
        )
        .expect("no FRF: cannot fail");
        for (i, v) in y.iter().enumerate() {
            assert!((v - 0.5 * (2.0 * th[i]).cos()).abs() < 1e-12);
        }
    }

    #[test]
    fn bad_sections_list_every_problem() {
        let p = TransmissionParams {
            enabled: true,
            sensor: " ".into(),
            modes: vec![PathMode {
                frequency_hz: 40_000.0,
                damping_ratio: 1.5,
                gain_vertical: f64::NAN,
                gain_horizontal: 0.0,
                gain_axial: 0.0,
            }],
            noise_rms_g: -1.0,
            ..TransmissionParams::default()
        };
        // Reference: the arrays `simulate` writes per record (`<stem>.<name>.npy`); a sensor
        // of one of those names would overwrite it.
        for name in ["tach", "pulses", "gms"] {
            let q = TransmissionParams {
                enabled: true,
                sensor: name.into(),
                ..TransmissionParams::default()
            };
            let mut w = Vec::new();
            q.collect_problems(50_000.0, &mut w);
            assert!(
                w.iter()
                    .any(|x| x.field == "simulation.transmission.sensor"),
                "{name}: {w:?}"
            );
        }
        let mut v = Vec::new();
        p.collect_problems(50_000.0, &mut v);
        let keys: Vec<_> = v.iter().map(|x| x.field.as_str()).collect();
        assert_eq!(
            keys,
            [
                "simulation.transmission.sensor",
                "simulation.transmission.modes[0].frequency_hz",
                "simulation.transmission.modes[0].damping_ratio",
                "simulation.transmission.modes[0].gain_vertical",
                "simulation.transmission.noise_rms_g"
            ]
        );
    }
    /// A broadband test input: a deterministic pseudo-random sequence plus a gearmesh-like
    /// tone and a few impulses (g).
    fn rich_input(n: usize, fs: f64, salt: u64) -> Vec<f64> {
        let mut state = 0x9E37_79B9_7F4A_7C15u64 ^ salt;
        (0..n)
            .map(|i| {
                state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                let r = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                let t = i as f64 / fs;
                let imp = if i % 3_001 == 17 { 5.0 } else { 0.0 };
                r + 2.0 * (std::f64::consts::TAU * 1_234.5 * t).sin() + imp
            })
            .collect()
    }

    /// The FRF file text of one configured mode from each direction: the recursion's exact
    /// discrete response G(f) = Σ_k H(f + k fs) sinc²((f + k fs)/fs) times the gain, at
    /// `df` steps from 0 to fs/2.
    fn mode_frf_csv(m: &PathMode, fs: f64, df: f64) -> String {
        let mut s = String::from(
            "# sampled from one configured mode\nfrequency_hz,re_vertical,im_vertical,mag_horizontal,phase_deg_horizontal,re_axial,im_axial\n",
        );
        let rows = (0.5 * fs / df).round() as usize;
        for r in 0..=rows {
            let f = r as f64 * df;
            let (mut gr, mut gi) = (0.0, 0.0);
            for k in -300i32..=300 {
                let fk = f + f64::from(k) * fs;
                let x = std::f64::consts::PI * fk / fs;
                let s2 = if x == 0.0 { 1.0 } else { (x.sin() / x).powi(2) };
                let (hr, hi) = resonator_frf(m.frequency_hz, m.damping_ratio, fk);
                gr += hr * s2;
                gi += hi * s2;
            }
            let gh = m.gain_horizontal;
            s.push_str(&format!(
                "{f},{},{},{},{},{},{}\n",
                m.gain_vertical * gr,
                m.gain_vertical * gi,
                (gh * gr).hypot(gh * gi),
                (gh * gi).atan2(gh * gr).to_degrees(),
                m.gain_axial * gr,
                m.gain_axial * gi
            ));
        }
        s
    }

    fn signal_of(p: &TransmissionParams, fs: f64, a: [&[f64]; 3]) -> Vec<f64> {
        let th = vec![0.0; a[0].len()];
        sensor_signal(
            p,
            fs,
            a,
            &ShaftAngles {
                input: &th,
                output: &th,
            },
            3,
        )
        .expect("valid path")
    }

    #[test]
    fn an_frf_file_sampled_from_a_configured_mode_gives_the_same_record() {
        // Independent truth: the configured mode's exact recursion (itself checked against the
        // analytic FRF above). The file holds that mode's discrete response at 5 Hz steps; the
        // FRF path, applied by FFT, must give the same sensor signal once the different start
        // (the recursion starts at the static response, the FFT from zero history) has decayed
        // (20 decay times 1/(ζω)), to the error of linear interpolation between rows.
        let fs = 50_000.0;
        let n = 20_000;
        let v = rich_input(n, fs, 1);
        let h = rich_input(n, fs, 2);
        let ax = rich_input(n, fs, 3);
        let mode = PathMode {
            frequency_hz: 3_000.0,
            damping_ratio: 0.05,
            gain_vertical: 1.0,
            gain_horizontal: -0.4,
            gain_axial: 0.5,
        };
        let by_mode = TransmissionParams {
            enabled: true,
            modes: vec![mode.clone()],
            ..TransmissionParams::default()
        };
        let frf = MeasuredFrf::parse("mode.csv", &mode_frf_csv(&mode, fs, 5.0)).expect("valid");
        let by_file = TransmissionParams {
            enabled: true,
            frf: Some(Arc::new(frf)),
            ..TransmissionParams::default()
        };
        let a = signal_of(&by_mode, fs, [&v, &h, &ax]);
        let b = signal_of(&by_file, fs, [&v, &h, &ax]);
        let skip = (20.0 / (0.05 * std::f64::consts::TAU * 3_000.0) * fs) as usize;
        let peak = a[skip..].iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let err = a[skip..]
            .iter()
            .zip(&b[skip..])
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(
            err < 2e-3 * peak,
            "max |mode − file| = {err:.3e} g against a peak of {peak:.3} g"
        );
        // Not trivially equal: the path changes the signal by far more than that.
        let change = a[skip..]
            .iter()
            .zip(&v[skip..])
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(change > 100.0 * err, "path change {change} vs error {err}");
    }

    #[test]
    fn a_flat_unit_frf_is_the_identity() {
        // Independent truth: H ≡ 1 on the vertical direction (two rows, held outside) passes
        // the vertical acceleration unchanged, from the first sample to the last; the other
        // directions have no path.
        let fs = 20_000.0;
        let v = rich_input(5_001, fs, 7);
        let other = rich_input(5_001, fs, 8);
        let frf = MeasuredFrf::parse(
            "flat.csv",
            "frequency_hz,re_vertical,im_vertical\n0,1,0\n10000,1,0\n",
        )
        .expect("valid");
        let p = TransmissionParams {
            enabled: true,
            frf: Some(Arc::new(frf)),
            ..TransmissionParams::default()
        };
        let y = signal_of(&p, fs, [&v, &other, &other]);
        assert_eq!(y.len(), v.len());
        for (i, (a, b)) in y.iter().zip(&v).enumerate() {
            assert!((a - b).abs() < 1e-12, "sample {i}: {a} vs {b}");
        }
    }

    #[test]
    fn frf_rows_interpolate_linearly_and_polar_columns_equal_cartesian_ones() {
        // Independent truth: 1∠90° = (0, 1); halfway between rows (0,0)→(2,4) is (1,2).
        let f = MeasuredFrf::parse(
            "p.csv",
            "frequency_hz,mag_axial,phase_deg_axial,re_vertical,im_vertical\n0,1,90,0,0\n100,1,90,2,4\n",
        )
        .expect("valid");
        let (re, im) = f.at(2, 50.0);
        assert!(re.abs() < 1e-12 && (im - 1.0).abs() < 1e-12);
        assert_eq!(f.at(0, 50.0), (1.0, 2.0));
        assert_eq!(f.at(0, 1e6), (2.0, 4.0));
        assert_eq!(f.at(1, 50.0), (0.0, 0.0));
    }

    #[test]
    fn bad_frf_files_are_refused_naming_file_and_line() {
        let head = "# c\nfrequency_hz,re_vertical,im_vertical\n";
        for (text, line, what) in [
            (
                format!("{head}0,1,0\n100,1,0\n100,1,0\n"),
                5,
                "increase strictly",
            ),
            (
                format!("{head}0,1,0\n200,1,0\n100,1,0\n"),
                5,
                "increase strictly",
            ),
            (
                format!("{head}0,1,0\n100,NaN,0\n"),
                4,
                "not a finite number",
            ),
            (format!("{head}0,1,0\n100,1\n"), 4, "fields"),
            (format!("{head}-1,1,0\n100,1,0\n"), 3, "negative"),
            (
                "frequency_hz,re_vertical\n0,1\n1,1\n".to_string(),
                1,
                "direction vertical",
            ),
            (
                "frequency_hz,re_sideways,im_sideways\n".to_string(),
                1,
                "unknown column",
            ),
            (
                "freq,re_vertical,im_vertical\n".to_string(),
                1,
                "frequency_hz",
            ),
            (
                "frequency_hz,mag_axial,phase_deg_axial\n0,-1,0\n1,1,0\n".to_string(),
                2,
                "negative",
            ),
        ] {
            let e = MeasuredFrf::parse("bad.csv", &text)
                .expect_err(&text)
                .to_string();
            assert!(
                e.starts_with(&format!("bad.csv, line {line}: ")) && e.contains(what),
                "{text:?}: {e}"
            );
        }
        let e = MeasuredFrf::parse("one.csv", &format!("{head}0,1,0\n"))
            .expect_err("one row")
            .to_string();
        assert!(e.starts_with("one.csv: 1 frequency row(s)"), "{e}");
        // Coverage: rows 10 … 1000 Hz (lines 3 and 4) for a band 5 … 9000 Hz.
        let f =
            MeasuredFrf::parse("band.csv", &format!("{head}10,1,0\n1000,1,0\n")).expect("valid");
        let lo = f.check_covers(5.0, 500.0).expect_err("low end").to_string();
        assert!(
            lo.starts_with("band.csv, line 3: the first row is at 10 Hz"),
            "{lo}"
        );
        let hi = f
            .check_covers(20.0, 9_000.0)
            .expect_err("high end")
            .to_string();
        assert!(
            hi.starts_with("band.csv, line 4: the last row is at 1000 Hz"),
            "{hi}"
        );
        assert!(f.check_covers(10.0, 1_000.0).is_ok());
    }
}
