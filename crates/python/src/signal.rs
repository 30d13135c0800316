//! Order tracking on in-memory arrays, with the same code the CLI's `analyze` runs: pulses
//! from a tachometer signal, the speed at every sample, synchronous averages (overall or per
//! block of revolutions), and the condition metrics of an SA.

use health_indicator::{EnsembleBaseline, FeatureParams, Features, GearRef};
use order_tracking::resample::{ResampleOptions, ShaftAngle, pchip_slopes, resample};
use order_tracking::tacho::{TachOptions, detect_pulses};
use order_tracking::{MeshFilter, Pulses, sa};

use crate::error::{Error, Result};

/// The first non-finite sample of `x` as an error naming `what`.
pub fn check_finite(what: &str, x: &[f64]) -> Result<()> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(Error::Invalid(format!(
            "{what}: sample {i} is {} (NaN and infinite values are not accepted)",
            x[i]
        ))),
        None => Ok(()),
    }
}

/// A sampling rate check: positive and finite.
pub fn check_rate(fs_hz: f64) -> Result<()> {
    if fs_hz.is_finite() && fs_hz > 0.0 {
        Ok(())
    } else {
        Err(Error::Invalid(format!(
            "fs_hz must be positive and finite, got {fs_hz}"
        )))
    }
}

/// Pulse times (s) of a raw tachometer signal (Schmitt trigger; see `order_tracking::tacho`).
pub fn tach_pulses(
    tach: &[f64],
    fs_hz: f64,
    threshold: Option<f64>,
    hysteresis: f64,
) -> Result<Vec<f64>> {
    check_rate(fs_hz)?;
    if !(hysteresis.is_finite() && (0.0..0.5).contains(&hysteresis)) {
        return Err(Error::Invalid(format!(
            "hysteresis must be in [0, 0.5) (a fraction of the low-to-high range), got {hysteresis}"
        )));
    }
    Ok(detect_pulses(
        tach,
        fs_hz,
        &TachOptions {
            threshold,
            hysteresis,
        },
    )?)
}

/// Speed of the tachometer shaft (rev/min) at each of `n` sample times `i / fs_hz`: the
/// derivative of the monotone PCHIP through the pulses (angle `k / pulses_per_rev` at pulse
/// `k`), the shaft angle `tsa` resamples with; before the first and after the last pulse, the
/// end slopes.
pub fn tachorpm(
    pulse_times_s: &[f64],
    pulses_per_rev: u32,
    n: usize,
    fs_hz: f64,
) -> Result<Vec<f64>> {
    check_rate(fs_hz)?;
    let p = Pulses::new(pulse_times_s.to_vec(), pulses_per_rev)?;
    let t = p.times_s();
    let rev: Vec<f64> = (0..t.len())
        .map(|k| k as f64 / f64::from(pulses_per_rev))
        .collect();
    let m = pchip_slopes(t, &rev);
    let last = t.len() - 1;
    let mut out = Vec::with_capacity(n);
    let mut k = 0usize;
    for i in 0..n {
        let tau = i as f64 / fs_hz;
        let v = if tau <= t[0] {
            m[0]
        } else if tau >= t[last] {
            m[last]
        } else {
            while k + 1 < last && t[k + 1] <= tau {
                k += 1;
            }
            let h = t[k + 1] - t[k];
            let s = (tau - t[k]) / h;
            let s2 = s * s;
            ((rev[k] - rev[k + 1]) * (6.0 * s2 - 6.0 * s)
                + h * m[k] * (3.0 * s2 - 4.0 * s + 1.0)
                + h * m[k + 1] * (3.0 * s2 - 2.0 * s))
                / h
        };
        out.push(60.0 * v);
    }
    Ok(out)
}

/// How `tsa` resamples and averages.
#[derive(Debug, Clone, PartialEq)]
pub struct TsaOptions {
    /// Pulses per revolution of the tachometer shaft.
    pub pulses_per_rev: u32,
    /// Speed of the averaged shaft over the tachometer shaft's.
    pub ratio_to_tach: f64,
    /// Samples per revolution (power of two); `None` = automatic.
    pub samples_per_rev: Option<usize>,
    /// One SA per block of this many revolutions; `None` = one SA of every whole revolution.
    pub revs_per_block: Option<usize>,
    /// Low-pass before resampling when the angular sampling cannot carry the band.
    pub anti_alias: bool,
}

/// Synchronous averages of one signal.
#[derive(Debug, Clone, PartialEq)]
pub struct Tsa {
    /// The averages (one, or one per block), `samples_per_rev` samples each.
    pub blocks: Vec<Vec<f64>>,
    /// Samples per revolution.
    pub samples_per_rev: usize,
    /// Whole revolutions resampled.
    pub revolutions: usize,
    /// Mean shaft speed, rev/s.
    pub speed_hz: f64,
    /// Anti-alias cut-off applied, Hz.
    pub anti_alias_cutoff_hz: Option<f64>,
}

/// Resamples `x` at uniform angle of the shaft given by the pulses and averages, exactly as
/// `gearlab analyze` does (at least 2 revolutions for the overall average).
pub fn tsa(x: &[f64], fs_hz: f64, pulse_times_s: &[f64], o: &TsaOptions) -> Result<Tsa> {
    check_rate(fs_hz)?;
    check_finite("x", x)?;
    let pulses = Pulses::new(pulse_times_s.to_vec(), o.pulses_per_rev)?;
    let angle = ShaftAngle::from_pulses(&pulses, o.ratio_to_tach)?;
    let ang = resample(
        x,
        fs_hz,
        &angle,
        &ResampleOptions {
            samples_per_rev: o.samples_per_rev,
            anti_alias: o.anti_alias,
        },
    )?;
    let blocks = match o.revs_per_block {
        None => vec![sa::average(&ang, order_tracking::pipeline::MIN_REVOLUTIONS)?.signal],
        Some(k) => sa::average_blocks(&ang, k)?
            .into_iter()
            .map(|s| s.signal)
            .collect(),
    };
    Ok(Tsa {
        blocks,
        samples_per_rev: ang.samples_per_rev,
        revolutions: ang.revolutions,
        speed_hz: ang.speed_mean_hz,
        anti_alias_cutoff_hz: ang.anti_alias_cutoff_hz,
    })
}

/// Which order-domain signal of an SA.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Derived {
    /// Shaft orders and gearmesh harmonics with their sidebands.
    Regular,
    /// The SA without its gearmesh harmonics.
    Residual,
    /// The SA without the regular signal.
    Difference,
}

/// The regular, residual or difference signal of `sa` for gears of `teeth` on the shaft.
pub fn derived(
    sa: &[f64],
    which: Derived,
    teeth: &[u32],
    sidebands: u32,
    shaft_orders: u32,
) -> Result<Vec<f64>> {
    check_finite("sa", sa)?;
    let f = MeshFilter {
        gear_teeth: teeth.to_vec(),
        sidebands,
        shaft_orders,
    };
    Ok(match which {
        Derived::Regular => order_tracking::signals::regular(sa, &f)?,
        Derived::Residual => order_tracking::signals::residual(sa, &f)?,
        Derived::Difference => order_tracking::signals::difference(sa, &f)?,
    })
}

/// Envelope `|x + i H(x)|` (FFT Hilbert transform) of a periodic signal.
pub fn envelope(x: &[f64]) -> Result<Vec<f64>> {
    check_finite("x", x)?;
    Ok(order_tracking::envelope(x)?)
}

/// Features of one SA as `gearlab score` computes them, with NA4 and NB4 against `baseline`
/// (or, without one, against the record itself: NA4 is then the residual's kurtosis and NB4
/// the band envelope's).
pub fn condition_metrics(
    sa: &[f64],
    gear: &GearRef,
    shaft_teeth: &[u32],
    params: &FeatureParams,
    baseline: Option<&EnsembleBaseline>,
) -> Result<(Features, f64, f64)> {
    check_finite("sa", sa)?;
    let f = Features::compute(sa, gear, shaft_teeth, params)?;
    let own;
    let base = match baseline {
        Some(b) => b,
        None => {
            own = EnsembleBaseline::fit(std::slice::from_ref(&f))?;
            &own
        }
    };
    let na4 = base.na4(&f)?;
    let nb4 = base.nb4(&f)?;
    Ok((f, na4, nb4))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tachorpm_of_a_linear_sweep_follows_the_speed() {
        // Reference: speed 8 → 12 rev/s linearly over 2 s, 4 pulses/rev; pulse k at the time
        // where ∫f dt = k/4 (closed form). The PCHIP derivative follows 60·f(t) closely.
        let (f0, f1, tt, ppr) = (8.0, 12.0, 2.0, 4u32);
        let a = (f1 - f0) / tt;
        let times: Vec<f64> = (0..)
            .map(|k| (-f0 + (f0 * f0 + 2.0 * a * f64::from(k) / f64::from(ppr)).sqrt()) / a)
            .take_while(|&t| t < tt)
            .collect();
        let fs = 1000.0;
        let rpm = tachorpm(&times, ppr, 2000, fs).unwrap();
        for i in (100..1900).step_by(37) {
            let t = i as f64 / fs;
            let want = 60.0 * (f0 + a * t);
            assert!((rpm[i] - want).abs() < 0.05, "t {t}: {} vs {want}", rpm[i]);
        }
    }

    #[test]
    fn tachorpm_of_a_constant_speed_is_exact() {
        // Reference: equal gaps of 0.01 s at 1 pulse/rev are 6000 rpm everywhere.
        let times: Vec<f64> = (0..50).map(|k| 0.005 + 0.01 * k as f64).collect();
        let rpm = tachorpm(&times, 1, 600, 1000.0).unwrap();
        assert!(
            rpm.iter().all(|r| (r - 6000.0).abs() < 1e-6),
            "{:?}",
            &rpm[..5]
        );
    }

    #[test]
    fn tsa_recovers_a_shaft_synchronous_tone() {
        // Reference: a cosine at shaft order 5 plus a non-synchronous tone at order 7.5; the
        // SA over 40 revolutions keeps the order-5 cosine (amplitude 1) and cancels the other.
        let (fs, f_shaft) = (4096.0, 16.0);
        let n = (fs * 2.6) as usize;
        let x: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 / fs;
                (std::f64::consts::TAU * 5.0 * f_shaft * t).cos()
                    + 0.5 * (std::f64::consts::TAU * 7.5 * f_shaft * t).sin()
            })
            .collect();
        let pulses: Vec<f64> = (0..41).map(|k| k as f64 / f_shaft).collect();
        let o = TsaOptions {
            pulses_per_rev: 1,
            ratio_to_tach: 1.0,
            samples_per_rev: Some(256),
            revs_per_block: None,
            anti_alias: true,
        };
        let r = tsa(&x, fs, &pulses, &o).unwrap();
        assert_eq!(r.blocks.len(), 1);
        assert_eq!(r.revolutions, 40);
        let s = &r.blocks[0];
        for (i, v) in s.iter().enumerate() {
            let want = (std::f64::consts::TAU * 5.0 * i as f64 / 256.0).cos();
            assert!((v - want).abs() < 0.02, "{i}: {v} vs {want}");
        }
        let blocks = tsa(
            &x,
            fs,
            &pulses,
            &TsaOptions {
                revs_per_block: Some(8),
                ..o.clone()
            },
        )
        .unwrap();
        assert_eq!(blocks.blocks.len(), 5);
        let mut bad = x.clone();
        bad[17] = f64::NAN;
        let e = tsa(&bad, fs, &pulses, &o).unwrap_err().to_string();
        assert!(e.contains("sample 17"), "{e}");
    }
}
