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

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::error::Problem;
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

/// The shaft angles (input, output), rad, at each sample.
pub struct ShaftAngles<'a> {
    /// Input shaft angle at each sample, rad.
    pub input: &'a [f64],
    /// Output shaft angle at each sample, rad.
    pub output: &'a [f64],
}

/// The sensor signal, g: the path applied to the wheel-centre accelerations (vertical,
/// horizontal, axial, in g, at `fs_hz`), plus the tones at the shaft angles and the broadband
/// noise (drawn from `seed`).
pub fn sensor_signal(
    p: &TransmissionParams,
    fs_hz: f64,
    accel: [&[f64]; 3],
    angles: &ShaftAngles<'_>,
    seed: u64,
) -> Vec<f64> {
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
    y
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
        );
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
}
