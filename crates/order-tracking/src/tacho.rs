//! Tachometer: pulse times from a raw signal, pulse checks, speed profile.
//!
//! Pulse detection is a Schmitt trigger: a pulse is counted when the signal rises above
//! `threshold + h` after having been below `threshold − h`; its time is where the signal crosses
//! `threshold` itself, by linear interpolation between the two samples around the crossing
//! (sub-sample accuracy). By default the threshold is midway between the signal's low and high
//! levels (its 0.1 % and 99.9 % quantiles, from a histogram) and `h` is 10 % of that range.

use serde::Serialize;

use crate::error::{Error, Result};
use crate::rig::TachConfig;

/// What kind of tachometer anomaly was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PulseProblemKind {
    /// A gap much longer than the local median: one or more pulses missing.
    Missing,
    /// A gap much shorter than the local median: an extra or glitched pulse.
    Extra,
}

/// One tachometer anomaly, with the time it occurs at.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PulseProblem {
    /// Missing or extra.
    pub kind: PulseProblemKind,
    /// For `Missing`, the pulse before the long gap; for `Extra`, the extra pulse itself (s).
    pub time_s: f64,
    /// The offending gap divided by the local median gap.
    pub gap_ratio: f64,
}

impl std::fmt::Display for PulseProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let k = match self.kind {
            PulseProblemKind::Missing => "missing pulse",
            PulseProblemKind::Extra => "extra pulse",
        };
        write!(
            f,
            "{k} at {:.6} s (gap {:.2}× median)",
            self.time_s, self.gap_ratio
        )
    }
}

/// How pulses are found in a raw tachometer signal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TachOptions {
    /// Fixed trigger level; `None` = midway between the low and high levels.
    pub threshold: Option<f64>,
    /// Hysteresis half-width as a fraction of the low-to-high range (default 0.1).
    pub hysteresis: f64,
}

impl Default for TachOptions {
    fn default() -> Self {
        Self {
            threshold: None,
            hysteresis: 0.1,
        }
    }
}

impl From<&TachConfig> for TachOptions {
    fn from(t: &TachConfig) -> Self {
        Self {
            threshold: t.threshold,
            hysteresis: t.hysteresis,
        }
    }
}

/// Gaps below this fraction of the local median are extra pulses.
pub const EXTRA_BELOW: f64 = 0.7;
/// Gaps above this multiple of the local median are missing pulses.
pub const MISSING_ABOVE: f64 = 1.4;
/// Half-width (in gaps) of the window of the local median gap.
const MEDIAN_HALF_WINDOW: usize = 10;

/// Low and high levels of a signal: its 0.1 % and 99.9 % quantiles, from a 4096-bin histogram
/// (of a regular subsample of at least 250 000 samples for long records).
pub fn levels(x: &[f64]) -> (f64, f64) {
    // eight independent running extremes (the comparisons vectorise; `v < lo` is false for
    // NaN, so NaN is ignored as by `f64::min`), combined at the end
    let mut lo8 = [f64::INFINITY; 8];
    let mut hi8 = [f64::NEG_INFINITY; 8];
    let chunks = x.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        for j in 0..8 {
            let v = c[j];
            lo8[j] = if v < lo8[j] { v } else { lo8[j] };
            hi8[j] = if v > hi8[j] { v } else { hi8[j] };
        }
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &v in lo8.iter().chain(rest) {
        lo = lo.min(v);
    }
    for &v in hi8.iter().chain(rest) {
        hi = hi.max(v);
    }
    if x.is_empty() || hi <= lo {
        return (lo, hi);
    }
    const BINS: usize = 4096;
    // a long record is histogrammed on every `stride`-th sample (≥ 250 000 of them: the
    // 0.1 % tails still hold ≥ 250 samples)
    let stride = (x.len() / 250_000).max(1);
    let mut hist = vec![0usize; BINS];
    let scale = BINS as f64 / (hi - lo);
    let mut used = 0usize;
    for &v in x.iter().step_by(stride) {
        let b = (((v - lo) * scale) as usize).min(BINS - 1);
        hist[b] += 1;
        used += 1;
    }
    let quantile = |q: f64| {
        let target = (q * used as f64).ceil().max(1.0) as usize;
        let mut acc = 0;
        for (b, &c) in hist.iter().enumerate() {
            acc += c;
            if acc >= target {
                return lo + (b as f64 + 0.5) / scale;
            }
        }
        hi
    };
    (quantile(0.001), quantile(0.999))
}

/// Pulse times (s) of a raw tachometer signal sampled at `fs_hz`.
pub fn detect_pulses(x: &[f64], fs_hz: f64, opts: &TachOptions) -> Result<Vec<f64>> {
    crate::error::check_finite(x)?;
    detect_pulses_finite(x, fs_hz, opts)
}

/// [`detect_pulses`] for a signal already known to be finite.
pub(crate) fn detect_pulses_finite(x: &[f64], fs_hz: f64, opts: &TachOptions) -> Result<Vec<f64>> {
    let (mut lo, mut hi) = levels(x);
    let (x_min, x_max) = extremes(x);
    if ((hi - lo).is_nan() || hi - lo <= 0.0) && x_max > x_min {
        // fewer pulse samples than the 0.1 % tail (a few short pulses in a long record): the
        // quantile levels coincide, the extremes still show the pulses
        (lo, hi) = (x_min, x_max);
    }
    let range = hi - lo;
    if x.len() < 2 || range.is_nan() || range <= 0.0 {
        return Err(Error::NoPulses {
            found: 0,
            min: 2,
            min_level: x_min,
            max_level: x_max,
        });
    }
    let mid = opts.threshold.unwrap_or(0.5 * (lo + hi));
    let h = opts.hysteresis * range;
    let (lower, upper) = (mid - h, mid + h);
    let mut out = Vec::new();
    let mut armed = false;
    let mut last_below = 0usize; // last index with x < mid while armed
    for (i, &v) in x.iter().enumerate() {
        if !armed {
            if v < lower {
                armed = true;
                last_below = i;
            }
            continue;
        }
        if v < mid {
            last_below = i;
        } else if v >= upper {
            // the crossing of `mid` lies between last_below and last_below + 1
            let j = last_below;
            let (a, b) = (x[j], x[j + 1]);
            let frac = if b > a { (mid - a) / (b - a) } else { 0.0 };
            out.push((j as f64 + frac.clamp(0.0, 1.0)) / fs_hz);
            armed = false;
        }
    }
    if out.len() < 2 {
        return Err(Error::NoPulses {
            found: out.len(),
            min: 2,
            min_level: x_min,
            max_level: x_max,
        });
    }
    Ok(out)
}

/// The smallest and largest sample (NaN ignored).
fn extremes(x: &[f64]) -> (f64, f64) {
    x.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        })
}

/// Speed of the tachometer shaft over time: one value per pulse gap, at the gap's middle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpeedProfile {
    /// Times (s), the middle of each gap.
    pub time_s: Vec<f64>,
    /// Shaft speed (rev/s) over each gap.
    pub speed_hz: Vec<f64>,
}

/// Checked-in-order pulse times of a tachometer with `pulses_per_rev` pulses per revolution.
#[derive(Debug, Clone, PartialEq)]
pub struct Pulses {
    times_s: Vec<f64>,
    pulses_per_rev: u32,
}

impl Pulses {
    /// Pulse times given directly: at least 2, finite and strictly increasing.
    pub fn new(times_s: Vec<f64>, pulses_per_rev: u32) -> Result<Self> {
        if pulses_per_rev == 0 {
            return Err(Error::InvalidParameter {
                name: "pulses_per_rev",
                value: "0".into(),
                message: "must be at least 1".into(),
            });
        }
        if times_s.len() < 2 {
            return Err(Error::NoPulses {
                found: times_s.len(),
                min: 2,
                min_level: f64::NAN,
                max_level: f64::NAN,
            });
        }
        if let Some(i) = times_s.iter().position(|t| !t.is_finite()) {
            return Err(Error::BadPulseTimes(format!(
                "pulse {i} is {}, not finite",
                times_s[i]
            )));
        }
        if let Some(i) = times_s.windows(2).position(|w| w[1] <= w[0]) {
            return Err(Error::BadPulseTimes(format!(
                "pulse {} at {} s is not after pulse {i} at {} s",
                i + 1,
                times_s[i + 1],
                times_s[i]
            )));
        }
        Ok(Self {
            times_s,
            pulses_per_rev,
        })
    }

    /// Pulses detected in a raw tachometer signal.
    pub fn from_signal(
        x: &[f64],
        fs_hz: f64,
        pulses_per_rev: u32,
        opts: &TachOptions,
    ) -> Result<Self> {
        Self::new(detect_pulses(x, fs_hz, opts)?, pulses_per_rev)
    }

    /// The pulse times (s).
    pub fn times_s(&self) -> &[f64] {
        &self.times_s
    }

    /// Pulses per revolution of the tachometer shaft.
    pub fn pulses_per_rev(&self) -> u32 {
        self.pulses_per_rev
    }

    /// Mean speed of the tachometer shaft over the pulsed span (rev/s).
    pub fn mean_speed_hz(&self) -> f64 {
        let n = self.times_s.len();
        let span = self.times_s[n - 1] - self.times_s[0];
        (n - 1) as f64 / self.pulses_per_rev as f64 / span
    }

    /// Speed per pulse gap.
    pub fn speed_profile(&self) -> SpeedProfile {
        let ppr = self.pulses_per_rev as f64;
        let (time_s, speed_hz) = self
            .times_s
            .windows(2)
            .map(|w| (0.5 * (w[0] + w[1]), 1.0 / (ppr * (w[1] - w[0]))))
            .unzip();
        SpeedProfile { time_s, speed_hz }
    }

    /// Missing and extra pulses: gaps far from the local median gap (the median of the 21 gaps
    /// around it). A pulse inserted inside a gap is reported once, as extra.
    pub fn problems(&self) -> Vec<PulseProblem> {
        let t = &self.times_s;
        let gaps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        let n = gaps.len();
        let mut out = Vec::new();
        let mut window = Vec::with_capacity(2 * MEDIAN_HALF_WINDOW + 1);
        let local_median = |i: usize, window: &mut Vec<f64>| {
            let a = i.saturating_sub(MEDIAN_HALF_WINDOW);
            let b = (i + MEDIAN_HALF_WINDOW + 1).min(n);
            window.clear();
            window.extend_from_slice(&gaps[a..b]);
            window.sort_by(f64::total_cmp);
            window[window.len() / 2]
        };
        let mut i = 0;
        while i < n {
            let med = local_median(i, &mut window);
            let r = gaps[i] / med;
            if r > MISSING_ABOVE {
                out.push(PulseProblem {
                    kind: PulseProblemKind::Missing,
                    time_s: t[i],
                    gap_ratio: r,
                });
            } else if r < EXTRA_BELOW {
                out.push(PulseProblem {
                    kind: PulseProblemKind::Extra,
                    time_s: t[i + 1],
                    gap_ratio: r,
                });
                // pulse i+1 is extra: if removing it restores a normal gap, skip the next gap
                if i + 1 < n && ((gaps[i] + gaps[i + 1]) / med - 1.0).abs() < 0.3 {
                    i += 1;
                }
            }
            i += 1;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 0/5 V square pulse train with rising edges at `edges` (s).
    fn pulse_train(edges: &[f64], fs: f64, n: usize, width_s: f64) -> Vec<f64> {
        (0..n)
            .map(|i| {
                let t = i as f64 / fs;
                if edges.iter().any(|&e| t >= e && t < e + width_s) {
                    5.0
                } else {
                    0.0
                }
            })
            .collect()
    }

    #[test]
    fn sub_sample_crossing_of_a_ramp_edge() {
        // Linear ramp through the threshold: the crossing time is exact under linear
        // interpolation (reference: the ramp's own equation).
        let fs = 1000.0;
        let t0 = [0.01234, 0.05678, 0.0912];
        let x: Vec<f64> = (0..120)
            .map(|i| {
                let t = i as f64 / fs;
                t0.iter()
                    .map(|&e| ((t - e) * 1000.0 + 2.5).clamp(0.0, 5.0) * f64::from(t < e + 0.01))
                    .fold(0.0, f64::max)
            })
            .collect();
        let opts = TachOptions {
            threshold: Some(2.5),
            ..TachOptions::default()
        };
        let p = detect_pulses(&x, fs, &opts).unwrap();
        assert_eq!(p.len(), 3);
        for (a, b) in p.iter().zip(t0) {
            assert!((a - b).abs() < 1e-9, "{a} vs {b}");
        }
    }

    #[test]
    fn hysteresis_ignores_noise_around_the_threshold() {
        let fs = 10_000.0;
        let edges: Vec<f64> = (0..20).map(|k| 0.001 + k as f64 * 0.01).collect();
        let mut x = pulse_train(&edges, fs, 2100, 0.004);
        // chatter of ±0.3 V on every sample: crosses nothing with 10 % (0.5 V) hysteresis
        for (i, v) in x.iter_mut().enumerate() {
            *v += if i % 2 == 0 { 0.3 } else { -0.3 };
        }
        let p = Pulses::from_signal(&x, fs, 1, &TachOptions::default()).unwrap();
        assert_eq!(p.times_s().len(), 20);
        assert!(p.problems().is_empty());
        assert!((p.mean_speed_hz() - 100.0).abs() < 0.1);
    }

    #[test]
    fn missing_doubled_and_glitched_pulses_are_reported_with_times() {
        let mut t: Vec<f64> = (0..60).map(|k| k as f64 * 0.01).collect();
        t.remove(20); // missing: the gap 0.19 → 0.21
        t.insert(40, 0.405); // doubled: an extra pulse mid-gap at 0.405
        t.insert(50, 0.4901); // glitch right after the pulse at 0.49
        let p = Pulses::new(t, 1).unwrap();
        let pr = p.problems();
        assert_eq!(pr.len(), 3, "{pr:?}");
        assert_eq!(pr[0].kind, PulseProblemKind::Missing);
        assert!((pr[0].time_s - 0.19).abs() < 1e-12);
        assert!((pr[0].gap_ratio - 2.0).abs() < 1e-9);
        assert_eq!(pr[1].kind, PulseProblemKind::Extra);
        assert!((pr[1].time_s - 0.405).abs() < 1e-12);
        assert_eq!(pr[2].kind, PulseProblemKind::Extra);
        assert!((pr[2].time_s - 0.4901).abs() < 1e-12);
    }

    #[test]
    fn a_smooth_speed_sweep_has_no_problems_and_a_profile() {
        // speed 8 → 12 rev/s linearly over 2 s, 4 pulses/rev; pulse k at phi(t) = k/4
        let (f0, f1, tt) = (8.0, 12.0, 2.0);
        let a = (f1 - f0) / tt;
        let times: Vec<f64> = (0..)
            .map(|k| {
                let phi = k as f64 / 4.0;
                (-f0 + (f0 * f0 + 2.0 * a * phi).sqrt()) / a
            })
            .take_while(|&t| t < tt)
            .collect();
        let p = Pulses::new(times, 4).unwrap();
        assert!(p.problems().is_empty());
        let s = p.speed_profile();
        for (t, v) in s.time_s.iter().zip(&s.speed_hz) {
            assert!((v - (f0 + a * t)).abs() < 1e-3, "{t} {v}");
        }
    }

    #[test]
    fn bad_tach_inputs_are_typed_errors() {
        assert!(matches!(
            detect_pulses(&[1.0; 100], 1e3, &TachOptions::default()),
            Err(Error::NoPulses { found: 0, .. })
        ));
        assert!(matches!(
            detect_pulses(&[0.0, 1.0, 0.0], 1e3, &TachOptions::default()),
            Err(Error::NoPulses { found: 1, .. })
        ));
        assert!(matches!(
            Pulses::new(vec![0.0, 0.2, 0.1], 1),
            Err(Error::BadPulseTimes(_))
        ));
        assert!(matches!(
            detect_pulses(&[0.0, f64::NAN], 1e3, &TachOptions::default()),
            Err(Error::NonFinite { index: 1, .. })
        ));
    }
}
