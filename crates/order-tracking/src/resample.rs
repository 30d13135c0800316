//! Shaft angle from tachometer pulses, and angular (order-domain) resampling.
//!
//! The angle of the tachometer shaft is known at each pulse (`k / pulses_per_rev` revolutions);
//! between pulses it is the monotone piecewise-cubic Hermite interpolant (PCHIP) of those knots,
//! so the interpolated angle never runs backwards even across speed jumps. Slopes by
//! F. N. Fritsch and R. E. Carlson, "Monotone piecewise cubic interpolation", SIAM J. Numer.
//! Anal. 17(2), 238–246 (1980), in the three-point weighted-harmonic-mean form of
//! F. N. Fritsch and J. Butland, SIAM J. Sci. Stat. Comput. 5(2), 300–304 (1984), with the
//! shape-preserving one-sided end slopes of C. Moler, *Numerical Computing with MATLAB* (2004),
//! §3.4 (`pchiptx`). Any other shaft's angle is the tachometer shaft's times its ratio.
//!
//! Resampling: the signal is low-pass filtered when the angular sampling at the *lowest* speed
//! cannot carry its band (Kaiser-window FIR, zero phase), then evaluated at the times of uniform
//! angle steps (inverse of the PCHIP angle by Newton iteration from a quintic Hermite
//! interpolant of the inverse, safeguarded where that does not converge) with cubic-spline
//! interpolation (B-spline prefilter, exact at the samples). Only whole revolutions
//! from the first pulse on are kept.

use crate::error::{Error, Result, check_finite};
use crate::tacho::Pulses;

/// PCHIP slopes at the knots `(x, y)` (`x` strictly increasing, at least 2 knots).
pub fn pchip_slopes(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let del: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / h[k]).collect();
    if n == 2 {
        return vec![del[0]; 2];
    }
    let mut d = vec![0.0; n];
    for k in 1..n - 1 {
        if del[k - 1] * del[k] > 0.0 {
            let w1 = 2.0 * h[k] + h[k - 1];
            let w2 = h[k] + 2.0 * h[k - 1];
            d[k] = (w1 + w2) / (w1 / del[k - 1] + w2 / del[k]);
        }
    }
    // one-sided, shape-preserving three-point end formula (Moler 2004, pchipend)
    let end = |h0: f64, h1: f64, d0: f64, d1: f64| {
        let s = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
        if s.signum() != d0.signum() {
            0.0
        } else if d0.signum() != d1.signum() && s.abs() > (3.0 * d0).abs() {
            3.0 * d0
        } else {
            s
        }
    };
    d[0] = end(h[0], h[1], del[0], del[1]);
    d[n - 1] = end(h[n - 2], h[n - 3], del[n - 2], del[n - 3]);
    d
}

/// Cubic Hermite value and derivative (per unit `s`) on one interval, `s ∈ [0, 1]`.
fn hermite(s: f64, y0: f64, y1: f64, hm0: f64, hm1: f64) -> (f64, f64) {
    let s2 = s * s;
    let s3 = s2 * s;
    let v = y0 * (2.0 * s3 - 3.0 * s2 + 1.0)
        + hm0 * (s3 - 2.0 * s2 + s)
        + y1 * (-2.0 * s3 + 3.0 * s2)
        + hm1 * (s3 - s2);
    let dv = (y0 - y1) * (6.0 * s2 - 6.0 * s)
        + hm0 * (3.0 * s2 - 4.0 * s + 1.0)
        + hm1 * (3.0 * s2 - 2.0 * s);
    (v, dv)
}

/// The angle of one shaft, in revolutions since the first tachometer pulse, as a function of
/// time (monotone PCHIP through the pulses).
#[derive(Debug, Clone, PartialEq)]
pub struct ShaftAngle {
    t: Vec<f64>,
    rev: Vec<f64>,
    slope: Vec<f64>,
}

impl ShaftAngle {
    /// The angle of a shaft turning at `ratio_to_tach` times the tachometer shaft.
    pub fn from_pulses(pulses: &Pulses, ratio_to_tach: f64) -> Result<Self> {
        if !(ratio_to_tach.is_finite() && ratio_to_tach > 0.0) {
            return Err(Error::InvalidParameter {
                name: "ratio_to_tach",
                value: ratio_to_tach.to_string(),
                message: "must be positive and finite".into(),
            });
        }
        let t = pulses.times_s().to_vec();
        let step = ratio_to_tach / pulses.pulses_per_rev() as f64;
        let rev: Vec<f64> = (0..t.len()).map(|k| k as f64 * step).collect();
        let slope = pchip_slopes(&t, &rev);
        Ok(Self { t, rev, slope })
    }

    /// Revolutions covered between the first and the last pulse.
    pub fn total_revs(&self) -> f64 {
        self.rev[self.rev.len() - 1]
    }

    /// Time of the first and the last pulse (s).
    pub fn span_s(&self) -> (f64, f64) {
        (self.t[0], self.t[self.t.len() - 1])
    }

    /// Lowest, mean and highest speed of the shaft (rev/s) over the pulse gaps.
    pub fn speeds_hz(&self) -> (f64, f64, f64) {
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for k in 0..self.t.len() - 1 {
            let v = (self.rev[k + 1] - self.rev[k]) / (self.t[k + 1] - self.t[k]);
            lo = lo.min(v);
            hi = hi.max(v);
        }
        let (a, b) = self.span_s();
        (lo, self.total_revs() / (b - a), hi)
    }

    fn interval(&self, k: usize) -> (f64, f64, f64, f64, f64, f64) {
        let h = self.t[k + 1] - self.t[k];
        (
            self.t[k],
            h,
            self.rev[k],
            self.rev[k + 1],
            h * self.slope[k],
            h * self.slope[k + 1],
        )
    }

    /// Angle (revolutions) at time `t` (clamped to the pulsed span).
    pub fn revs_at(&self, t: f64) -> f64 {
        let n = self.t.len();
        let k = self.t.partition_point(|&x| x <= t).clamp(1, n - 1) - 1;
        let (t0, h, y0, y1, m0, m1) = self.interval(k);
        hermite(((t - t0) / h).clamp(0.0, 1.0), y0, y1, m0, m1).0
    }

    /// Time at which the shaft reaches each angle of the increasing sequence `revs`, passed to
    /// `f(index, time)` in order. Angles outside `[0, total_revs]` are clamped.
    ///
    /// Each interval's cubic `v(s)` is inverted by Newton iteration in coordinates local to
    /// the interval, so rounding cannot stall it, started from the quintic Hermite interpolant
    /// of the *inverse* function on the interval (its end values, end slopes `1/v'` and end
    /// curvatures `−v''/v'³` are known exactly), which does not depend on the previous angle;
    /// for a smooth speed one step suffices. An angle is accepted once a Newton step of at most
    /// 1e-9 has been applied (by quadratic convergence its error is then ~1e-18) with a
    /// positive derivative and the solution inside the interval; otherwise (flat or near-flat
    /// ends) it is solved by safeguarded Newton iteration (bracketed, bisection fallback).
    pub fn times_at(&self, revs: impl Iterator<Item = f64>, mut f: impl FnMut(usize, f64)) {
        let n = self.t.len();
        let mut k = usize::MAX;
        let mut cub = LocalCubic::default();
        for (i, r) in revs.enumerate() {
            let mut kk = if k == usize::MAX { 0 } else { k };
            while kk + 2 < n && self.rev[kk + 1] < r {
                kk += 1;
            }
            if kk != k {
                k = kk;
                cub = LocalCubic::new(self.interval(k));
            }
            let rl = (r - cub.y0).clamp(0.0, cub.dy);
            f(i, cub.t0 + cub.h * cub.solve(rl));
        }
    }

    /// `scale · t(j · step)` for `j = 0 … count − 1`: [`ShaftAngle::times_at`] for the uniform
    /// angles `0, step, 2 step, …` (the same interval for each angle, the same acceptance
    /// test), one interval at a time so the loop over its angles carries no search.
    pub fn times_uniform(&self, step: f64, scale: f64, count: usize) -> Vec<f64> {
        let n = self.t.len();
        let mut out = Vec::with_capacity(count);
        let mut j0 = 0usize;
        for k in 0..n - 1 {
            if j0 >= count {
                break;
            }
            // angles of interval k: r ≤ rev[k + 1] (the last interval takes the rest), exactly
            // as `times_at` assigns them
            let j1 = if k + 2 >= n {
                count
            } else {
                let y1 = self.rev[k + 1];
                let est = (y1 / step).floor();
                let mut j = if est.is_finite() && est >= 0.0 {
                    (est as usize).saturating_add(1).clamp(j0, count)
                } else {
                    j0
                };
                while j > j0 && (j - 1) as f64 * step > y1 {
                    j -= 1;
                }
                while j < count && j as f64 * step <= y1 {
                    j += 1;
                }
                j
            };
            if j1 == j0 {
                continue;
            }
            let c = LocalCubic::new(self.interval(k));
            if c.fast {
                let start = out.len();
                if uniform_fast(&c, j0, j1, step, scale, &mut out) {
                    j0 = j1;
                    continue;
                }
                out.truncate(start);
            }
            out.extend((j0..j1).map(|j| {
                let rl = (j as f64 * step - c.y0).clamp(0.0, c.dy);
                (c.t0 + c.h * c.solve(rl)) * scale
            }));
            j0 = j1;
        }
        out
    }
}

/// Appends `scale · t(j · step)` for `j = j0 … j1 − 1` of one interval to `out`, by one
/// Newton step each from the inverse's interpolant, without branches, so that consecutive
/// angles overlap in the pipeline; `false` (and the appended values to be recomputed) when any
/// angle did not meet the acceptance test of [`ShaftAngle::times_at`].
fn uniform_fast(
    c: &LocalCubic,
    j0: usize,
    j1: usize,
    step: f64,
    scale: f64,
    out: &mut Vec<f64>,
) -> bool {
    let mut bad = false;
    // an f64 counter: exact for integers, the same value as `j as f64`
    let mut jf = j0 as f64;
    out.extend((j0..j1).map(|_| {
        let d = jf * step - c.y0;
        jf += 1.0;
        // (r − y0).clamp(0, dy)
        let rl = if d > 0.0 {
            if d < c.dy { d } else { c.dy }
        } else {
            0.0
        };
        // one Newton step from the inverse's quintic interpolant (enough for a smooth speed)
        let g = c.guess(rl);
        let (v, dv) = c.eval(g);
        let st = (v - rl) / dv;
        let x = g - st;
        // the end of the interval exactly, as `LocalCubic::solve` gives it
        let end = rl >= c.dy;
        let ok = st.abs() <= 1e-9 && dv > 0.0 && (0.0..=1.0).contains(&x);
        bad |= !(ok || end);
        let x = if end { 1.0 } else { x };
        (c.t0 + c.h * x) * scale
    }));
    !bad
}

/// One interval's Hermite cubic in local coordinates, `v(s) = c1 s + c2 s² + c3 s³` for
/// `s ∈ [0, 1]` (`v` in revolutions since the interval's start), with the starting guess of
/// its inverse.
#[derive(Debug, Clone, Copy, Default)]
struct LocalCubic {
    t0: f64,
    h: f64,
    y0: f64,
    dy: f64,
    c1: f64,
    c2: f64,
    c3: f64,
    c2x2: f64,
    c3x3: f64,
    /// the plain iteration from the inverse's Hermite interpolant is usable
    fast: bool,
    inv_dy: f64,
    /// starting guess `s ≈ g(u) = q0 u + q1 u² + … + q4 u⁵`, `u = v / dy`
    q: [f64; 5],
}

impl LocalCubic {
    fn new((t0, h, ya, yb, m0, m1): (f64, f64, f64, f64, f64, f64)) -> Self {
        let dy = yb - ya;
        let c1 = m0;
        let c2 = 3.0 * dy - 2.0 * m0 - m1;
        let c3 = m0 + m1 - 2.0 * dy;
        // quintic Hermite data of the inverse g(u) = s, v(s) = u·dy, u ∈ [0, 1]: g(0) = 0,
        // g(1) = 1, g' = dy / v'(s), g'' = −dy² v''(s) / v'(s)³ at s = 0 and s = 1
        let fast = dy > 0.0 && m0 > 1e-3 * dy && m1 > 1e-3 * dy;
        let (mut q, mut inv_dy) = ([1.0, 0.0, 0.0, 0.0, 0.0], 1.0);
        if fast {
            inv_dy = 1.0 / dy;
            let (d0, d1) = (dy / m0, dy / m1);
            let e0 = -dy * dy * 2.0 * c2 / (m0 * m0 * m0);
            let e1 = -dy * dy * (2.0 * c2 + 6.0 * c3) / (m1 * m1 * m1);
            // power form of the quintic Hermite basis with g(0) = 0, g(1) = 1
            q = [
                d0,
                0.5 * e0,
                10.0 - 6.0 * d0 - 4.0 * d1 - 1.5 * e0 + 0.5 * e1,
                -15.0 + 8.0 * d0 + 7.0 * d1 + 1.5 * e0 - e1,
                6.0 - 3.0 * d0 - 3.0 * d1 - 0.5 * e0 + 0.5 * e1,
            ];
        }
        Self {
            t0,
            h,
            y0: ya,
            dy,
            c1,
            c2,
            c3,
            c2x2: 2.0 * c2,
            c3x3: 3.0 * c3,
            fast,
            inv_dy,
            q,
        }
    }

    /// Starting guess for `v(s) = rl`.
    #[inline]
    fn guess(&self, rl: f64) -> f64 {
        let u = rl * self.inv_dy;
        let q = &self.q;
        u * (q[0] + u * (q[1] + u * (q[2] + u * (q[3] + u * q[4]))))
    }

    /// `v(s)` and `v'(s)`.
    #[inline]
    fn eval(&self, s: f64) -> (f64, f64) {
        (
            ((self.c3 * s + self.c2) * s + self.c1) * s,
            (self.c3x3 * s + self.c2x2) * s + self.c1,
        )
    }

    /// Solves `v(s) = rl` for `rl ∈ [0, dy]` (the ends exactly).
    fn solve(&self, rl: f64) -> f64 {
        if rl <= 0.0 {
            return 0.0;
        }
        if rl >= self.dy {
            return 1.0;
        }
        if self.fast {
            let mut s = self.guess(rl);
            let mut dv_min = f64::INFINITY;
            for _ in 0..8 {
                let (v, dv) = self.eval(s);
                let step = (v - rl) / dv;
                s -= step;
                dv_min = dv_min.min(dv);
                // quadratic convergence: after a Newton step of 1e-9 the error is ~1e-18
                if step.abs() <= 1e-9 {
                    if dv_min > 0.0 && (0.0..=1.0).contains(&s) {
                        return s;
                    }
                    break;
                }
                if !step.is_finite() {
                    break;
                }
            }
        }
        self.solve_safeguarded(rl)
    }

    /// Safeguarded Newton iteration for `v(s) = rl`, `0 < rl < dy`: bracketed in `[0, 1]`,
    /// bisection whenever a Newton step would leave the bracket.
    fn solve_safeguarded(&self, rl: f64) -> f64 {
        let (mut a, mut b) = (0.0, 1.0);
        let mut s = rl / self.dy;
        if !(s >= a && s <= b) {
            s = 0.5;
        }
        for _ in 0..200 {
            let (v, dv) = self.eval(s);
            let e = v - rl;
            if e > 0.0 {
                b = s;
            } else {
                a = s;
            }
            let mut next = if dv > 0.0 { s - e / dv } else { f64::NAN };
            let newton = next >= a && next <= b;
            if !newton {
                next = 0.5 * (a + b);
            }
            let step = (next - s).abs();
            s = next;
            // quadratic convergence: after a Newton step of 1e-9 the error is ~1e-18
            if (newton && step <= 1e-9) || b - a <= 1e-15 {
                break;
            }
        }
        s
    }
}

/// Most samples of a resampled signal (2²⁸, 2 GiB of `f64`): `samples_per_rev × revolutions`
/// is checked against it before anything is allocated.
pub const MAX_ANGULAR_SAMPLES: usize = 1 << 28;

/// Most taps of the anti-alias low-pass (a transition band narrower than this allows is
/// refused rather than allocated).
pub const MAX_LOWPASS_TAPS: usize = 1 << 22;

/// How to resample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ResampleOptions {
    /// Samples per revolution (a power of two ≥ 4); `None` = the smallest power of two at or
    /// above the samples per revolution at the lowest speed.
    pub samples_per_rev: Option<usize>,
    /// Low-pass the signal first when the angular sampling cannot carry its band.
    pub anti_alias: bool,
}

impl Default for ResampleOptions {
    fn default() -> Self {
        Self {
            samples_per_rev: None,
            anti_alias: true,
        }
    }
}

/// A signal resampled at uniform shaft angle: `revolutions × samples_per_rev` samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Angular {
    /// Samples per revolution (power of two).
    pub samples_per_rev: usize,
    /// Whole revolutions held.
    pub revolutions: usize,
    /// The samples, revolution after revolution.
    pub data: Vec<f64>,
    /// Lowest shaft speed over a pulse gap (rev/s).
    pub speed_min_hz: f64,
    /// Mean shaft speed over the pulsed span (rev/s).
    pub speed_mean_hz: f64,
    /// Highest shaft speed over a pulse gap (rev/s).
    pub speed_max_hz: f64,
    /// Cut-off of the anti-alias low-pass, when one was applied (Hz).
    pub anti_alias_cutoff_hz: Option<f64>,
}

impl Angular {
    /// Revolution `r` (`r < revolutions`).
    pub fn revolution(&self, r: usize) -> &[f64] {
        &self.data[r * self.samples_per_rev..(r + 1) * self.samples_per_rev]
    }
}

/// Resamples `x` (sampled at `fs_hz`) at uniform angle steps of the shaft `angle`.
pub fn resample(
    x: &[f64],
    fs_hz: f64,
    angle: &ShaftAngle,
    opts: &ResampleOptions,
) -> Result<Angular> {
    check_finite(x)?;
    resample_finite(x, fs_hz, angle, opts)
}

/// [`resample`] for a signal already known to be finite.
pub(crate) fn resample_finite(
    x: &[f64],
    fs_hz: f64,
    angle: &ShaftAngle,
    opts: &ResampleOptions,
) -> Result<Angular> {
    if x.len() < 4 {
        return Err(Error::TooShort {
            len: x.len(),
            min: 4,
        });
    }
    let (t_first, t_last) = angle.span_s();
    let t_end = (x.len() - 1) as f64 / fs_hz;
    if t_first < 0.0 || t_last > t_end {
        return Err(Error::BadPulseTimes(format!(
            "pulses span {t_first}..{t_last} s, outside the signal's 0..{t_end} s"
        )));
    }
    let (f_min, f_mean, f_max) = angle.speeds_hz();
    let spr = match opts.samples_per_rev {
        Some(n) => {
            if n < 4 || !n.is_power_of_two() {
                return Err(Error::InvalidParameter {
                    name: "samples_per_rev",
                    value: n.to_string(),
                    message: "must be a power of two ≥ 4".into(),
                });
            }
            n
        }
        None => {
            let need = (fs_hz / f_min).ceil();
            if !(need.is_finite() && need <= MAX_ANGULAR_SAMPLES as f64) {
                return Err(Error::InvalidParameter {
                    name: "samples_per_rev",
                    value: crate::io::compact(need),
                    message: format!(
                        "the shaft turns {} times per second at its slowest: {} samples per \
                         revolution exceed {MAX_ANGULAR_SAMPLES} (check ratio_to_tach)",
                        crate::io::compact(f_min),
                        crate::io::compact(need)
                    ),
                });
            }
            (need as usize).max(4).next_power_of_two()
        }
    };
    let revolutions = (angle.total_revs() + 1e-9).floor() as usize;
    if revolutions == 0 {
        return Err(Error::TooFewRevolutions {
            revolutions: 0,
            min: 1,
        });
    }
    // angular Nyquist at the lowest speed, in Hz
    let nyq_ang = f_min * spr as f64 / 2.0;
    let mut cutoff = None;
    let filtered;
    let src: &[f64] = if opts.anti_alias && nyq_ang < 0.499 * fs_hz {
        let (fp, fsb) = (0.8 * nyq_ang, nyq_ang);
        cutoff = Some(0.5 * (fp + fsb));
        filtered = lowpass(x, fs_hz, fp, fsb)?;
        &filtered
    } else {
        x
    };
    let total = revolutions
        .checked_mul(spr)
        .filter(|&t| t <= MAX_ANGULAR_SAMPLES)
        .ok_or_else(|| Error::InvalidParameter {
            name: "samples_per_rev × revolutions",
            value: format!("{spr} × {revolutions}"),
            message: format!(
                "the resampled signal would exceed {MAX_ANGULAR_SAMPLES} samples; use fewer \
                 samples per revolution (or check the shaft's ratio_to_tach)"
            ),
        })?;
    let coef = spline_coefficients(src);
    let step = 1.0 / spr as f64;
    // two passes over the output: the sample positions (fractional input index), then the
    // spline at each; separate loops keep the inversion's and the evaluation's work independent
    let mut data = angle.times_uniform(step, fs_hz, total);
    for v in &mut data {
        *v = spline_eval(&coef, *v);
    }
    Ok(Angular {
        samples_per_rev: spr,
        revolutions,
        data,
        speed_min_hz: f_min,
        speed_mean_hz: f_mean,
        speed_max_hz: f_max,
        anti_alias_cutoff_hz: cutoff,
    })
}

/// Cubic B-spline coefficients (divided by 6) of uniformly sampled `x` for exact (interpolating) cubic-spline
/// evaluation with [`spline_eval`]: the recursive prefilter of M. Unser, A. Aldroubi and
/// M. Eden, "B-spline signal processing: Part II — efficient design and applications", IEEE
/// Trans. Signal Process. 41(2), 834–848 (1993), eqs. (2.5)–(2.6), pole `z₁ = √3 − 2`, with
/// mirror-symmetric boundaries (M. Unser, "Splines: a perfect fit for signal and image
/// processing", IEEE Signal Process. Mag. 16(6), 22–38 (1999), box 2).
pub fn spline_coefficients(x: &[f64]) -> Vec<f64> {
    let n = x.len();
    if n < 2 {
        return x.to_vec();
    }
    let z = 3f64.sqrt() - 2.0;
    // causal initialisation: Σ z^k x[k] over the horizon where |z|^k > 1e-17
    let horizon = ((1e-17f64).ln() / z.abs().ln()).ceil() as usize;
    let mut zk = 1.0;
    let mut s = 0.0;
    for v in x.iter().take(horizon.min(n)) {
        s += zk * v;
        zk *= z;
    }
    let mut c = x.to_vec();
    if n < SPLIT_MIN {
        c[0] = s;
        for k in 1..n {
            c[k] += z * c[k - 1];
        }
        // anti-causal initialisation (mirror boundary)
        c[n - 1] = z / (z * z - 1.0) * (c[n - 1] + z * c[n - 2]);
        for k in (0..n - 1).rev() {
            c[k] = z * (c[k + 1] - c[k]);
        }
    } else {
        prefilter_in_segments(&mut c, s, z);
    }
    // the prefilter's gain 6 is folded into `spline_eval` (its weights are not divided by 6),
    // which saves a pass over the record
    c
}

/// Records at least this long are prefiltered in [`spline_coefficients`] as four chains side
/// by side.
const SPLIT_MIN: usize = 1 << 14;

/// The two first-order recursions of [`spline_coefficients`] on `c` (holding the samples),
/// `c[0]` of the causal pass being `c0`. Each recursion is latency-bound as one chain, so the
/// record is cut into four segments run side by side, each started from zero; the exact
/// result then differs only by the previous segment's end value times `z^k` at distance `k`
/// (both recursions are linear with coefficient `z`), which is added back until it
/// underflows. The result equals the single chain's up to rounding.
fn prefilter_in_segments(c: &mut [f64], c0: f64, z: f64) {
    let n = c.len();
    let len = n / 4;
    // causal pass c[k] = x[k] + z c[k − 1]
    {
        let (a, r) = c.split_at_mut(len);
        let (b, r) = r.split_at_mut(len);
        let (d, e) = r.split_at_mut(len);
        a[0] = c0;
        let mut p = [a[0], b[0], d[0], e[0]];
        for j in 1..len {
            p[0] = a[j] + z * p[0];
            a[j] = p[0];
            p[1] = b[j] + z * p[1];
            b[j] = p[1];
            p[2] = d[j] + z * p[2];
            d[j] = p[2];
            p[3] = e[j] + z * p[3];
            e[j] = p[3];
        }
        for v in &mut e[len..] {
            p[3] = *v + z * p[3];
            *v = p[3];
        }
    }
    for s in 1..4 {
        let start = s * len;
        let mut corr = c[start - 1];
        for v in &mut c[start..] {
            corr *= z;
            if corr == 0.0 {
                break;
            }
            *v += corr;
        }
    }
    // anti-causal pass c[k] = z (c[k + 1] − c[k]), mirror initialisation at the end
    c[n - 1] = z / (z * z - 1.0) * (c[n - 1] + z * c[n - 2]);
    {
        let (a, r) = c.split_at_mut(len);
        let (b, r) = r.split_at_mut(len);
        let (d, e) = r.split_at_mut(len);
        // align the chains: every segment then has `top` steps left, k = top − 1 … 0
        let m = e.len();
        let (mut p, top) = if m > len {
            // the last segment's extra samples first, from its top (the initial value)
            let mut p3 = e[m - 1];
            for k in (len..m - 1).rev() {
                p3 = z * (p3 - e[k]);
                e[k] = p3;
            }
            // the other segments start from a zero beyond their top
            ([0.0, 0.0, 0.0, p3], len)
        } else {
            // m == len: the last segment's top is the initial value; the others take one step
            a[len - 1] = z * (0.0 - a[len - 1]);
            b[len - 1] = z * (0.0 - b[len - 1]);
            d[len - 1] = z * (0.0 - d[len - 1]);
            ([a[len - 1], b[len - 1], d[len - 1], e[len - 1]], len - 1)
        };
        for k in (0..top).rev() {
            p[0] = z * (p[0] - a[k]);
            a[k] = p[0];
            p[1] = z * (p[1] - b[k]);
            b[k] = p[1];
            p[2] = z * (p[2] - d[k]);
            d[k] = p[2];
            p[3] = z * (p[3] - e[k]);
            e[k] = p[3];
        }
    }
    for s in (0..3).rev() {
        let end = (s + 1) * len; // first sample of the next segment
        let mut corr = c[end];
        for v in c[..end].iter_mut().rev() {
            corr *= z;
            if corr == 0.0 {
                break;
            }
            *v += corr;
        }
    }
}

/// Value at fractional index `u` of the cubic spline with B-spline coefficients `c` (from
/// [`spline_coefficients`]); equals the samples at integer `u`. Mirror boundaries.
#[inline]
pub fn spline_eval(c: &[f64], u: f64) -> f64 {
    let n = c.len() as isize;
    // floor without a libm call (baseline x86-64 has no rounding instruction): exact for
    // |u| < 2^52, where every float above 2^52 is an integer anyway
    let i = if u.abs() < 4_503_599_627_370_496.0 {
        let t = u as i64 as f64;
        if t > u { t - 1.0 } else { t }
    } else {
        u.floor()
    };
    let f = u - i;
    let i = i as isize;
    let (cm, c0, c1, c2) = if i >= 1 && i + 2 < n {
        let w = &c[(i - 1) as usize..(i + 3) as usize];
        (w[0], w[1], w[2], w[3])
    } else {
        let at = |j: isize| {
            let j = if j < 0 { -j } else { j };
            let j = if j >= n { 2 * (n - 1) - j } else { j };
            c[j.clamp(0, n - 1) as usize]
        };
        (at(i - 1), at(i), at(i + 1), at(i + 2))
    };
    let g = 1.0 - f;
    let f2 = f * f;
    let f3 = f2 * f;
    g * g * g * cm + (4.0 - 6.0 * f2 + 3.0 * f3) * c0 + (1.0 + 3.0 * (f + f2 - f3)) * c1 + f3 * c2
}

/// Zeroth-order modified Bessel function of the first kind (power series).
fn bessel_i0(x: f64) -> f64 {
    let q = 0.25 * x * x;
    let (mut term, mut sum) = (1.0, 1.0);
    for k in 1..200 {
        term *= q / (k * k) as f64;
        sum += term;
        if term < 1e-17 * sum {
            break;
        }
    }
    sum
}

/// Zero-phase Kaiser-window FIR low-pass: passband to `pass_hz`, ≥ 80 dB down from `stop_hz`.
///
/// Design by J. F. Kaiser, "Nonrecursive digital filter design using the I0-sinh window
/// function", Proc. IEEE ISCAS (1974); formulas as in Oppenheim & Schafer, *Discrete-Time
/// Signal Processing*, 3rd ed., eqs. (7.62)–(7.63): `β = 0.1102 (A − 8.7)`,
/// `M = (A − 8) / (2.285 Δω)`. The ends are extended by reflection.
pub fn lowpass(x: &[f64], fs_hz: f64, pass_hz: f64, stop_hz: f64) -> Result<Vec<f64>> {
    if !(pass_hz > 0.0 && stop_hz > pass_hz && stop_hz <= 0.5 * fs_hz) {
        return Err(Error::InvalidParameter {
            name: "lowpass band",
            value: format!("{pass_hz}..{stop_hz} Hz"),
            message: format!("need 0 < pass < stop ≤ fs/2 = {}", 0.5 * fs_hz),
        });
    }
    // order M = (A − 8) / (2.285 Δω) with A = 80 dB (see kaiser_lowpass)
    let order = 72.0 / (2.285 * 2.0 * std::f64::consts::PI * (stop_hz - pass_hz) / fs_hz);
    if !(order.is_finite() && order < MAX_LOWPASS_TAPS as f64) {
        return Err(Error::InvalidParameter {
            name: "lowpass band",
            value: format!(
                "{}..{} Hz",
                crate::io::compact(pass_hz),
                crate::io::compact(stop_hz)
            ),
            message: format!(
                "a transition band this narrow at fs = {} Hz needs more than {MAX_LOWPASS_TAPS} taps",
                crate::io::compact(fs_hz)
            ),
        });
    }
    let taps = kaiser_lowpass(fs_hz, pass_hz, stop_hz, 80.0);
    Ok(convolve_centered(x, &taps))
}

/// Kaiser-window low-pass taps (odd length, unit DC gain).
pub fn kaiser_lowpass(fs_hz: f64, pass_hz: f64, stop_hz: f64, atten_db: f64) -> Vec<f64> {
    let beta = if atten_db > 50.0 {
        0.1102 * (atten_db - 8.7)
    } else if atten_db >= 21.0 {
        0.5842 * (atten_db - 21.0).powf(0.4) + 0.07886 * (atten_db - 21.0)
    } else {
        0.0
    };
    let dw = 2.0 * std::f64::consts::PI * (stop_hz - pass_hz) / fs_hz;
    let mut m = ((atten_db - 8.0) / (2.285 * dw)).ceil() as usize;
    m += m % 2; // even order: odd, symmetric, integer delay M/2
    let fc = 0.5 * (pass_hz + stop_hz) / fs_hz; // cycles per sample
    let i0b = bessel_i0(beta);
    let mut h: Vec<f64> = (0..=m)
        .map(|n| {
            let k = n as f64 - m as f64 / 2.0;
            let sinc = if k == 0.0 {
                2.0 * fc
            } else {
                (2.0 * std::f64::consts::PI * fc * k).sin() / (std::f64::consts::PI * k)
            };
            let r = 2.0 * n as f64 / m as f64 - 1.0;
            sinc * bessel_i0(beta * (1.0 - r * r).max(0.0).sqrt()) / i0b
        })
        .collect();
    let s: f64 = h.iter().sum();
    h.iter_mut().for_each(|v| *v /= s);
    h
}

/// `y[i] = Σ_j h[j] x[i + j − M/2]` with reflected ends.
fn convolve_centered(x: &[f64], h: &[f64]) -> Vec<f64> {
    let n = x.len() as isize;
    let half = (h.len() / 2) as isize;
    let reflect = |j: isize| -> usize {
        let mut j = j;
        if j < 0 {
            j = -j;
        }
        if j >= n {
            j = 2 * (n - 1) - j;
        }
        j.clamp(0, n - 1) as usize
    };
    (0..n)
        .map(|i| {
            if i >= half && i + half < n {
                let s = (i - half) as usize;
                x[s..s + h.len()].iter().zip(h).map(|(a, b)| a * b).sum()
            } else {
                h.iter()
                    .enumerate()
                    .map(|(j, c)| c * x[reflect(i + j as isize - half)])
                    .sum()
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn pchip_reproduces_lines_and_stays_monotone() {
        // a straight line is reproduced exactly (every slope equals the chord slope)
        let x = [0.0, 0.3, 1.0, 1.1, 2.5];
        let y: Vec<f64> = x.iter().map(|v| 2.0 * v + 1.0).collect();
        for d in pchip_slopes(&x, &y) {
            assert!((d - 2.0).abs() < 1e-12);
        }
        // a step-like monotone data set never overshoots (Fritsch–Carlson property)
        let x = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let y = [0.0, 0.0, 0.1, 5.0, 5.0, 5.1];
        let d = pchip_slopes(&x, &y);
        let mut prev = f64::NEG_INFINITY;
        for k in 0..5 {
            for j in 0..=100 {
                let s = j as f64 / 100.0;
                let (v, _) = hermite(s, y[k], y[k + 1], d[k], d[k + 1]);
                assert!(v >= prev - 1e-12 && v >= y[k] - 1e-12 && v <= y[k + 1] + 1e-12);
                prev = v;
            }
        }
    }

    #[test]
    fn inverse_angle_matches_forward() {
        let times: Vec<f64> = (0..40)
            .map(|k| k as f64 * 0.01 + 0.002 * (k as f64).sin())
            .collect();
        let p = Pulses::new(times, 2).unwrap();
        let a = ShaftAngle::from_pulses(&p, 0.5).unwrap();
        let revs: Vec<f64> = (0..97).map(|k| k as f64 * 0.1).collect();
        let mut ts = vec![0.0; revs.len()];
        a.times_at(revs.iter().copied(), |i, t| ts[i] = t);
        for (r, t) in revs.iter().zip(&ts) {
            assert!(
                (a.revs_at(*t) - r).abs() < 1e-12,
                "{r} {t} {}",
                a.revs_at(*t)
            );
        }
    }

    #[test]
    fn uniform_times_invert_the_angle_on_rough_and_flat_intervals() {
        // Jittered pulses (the Newton start is then a few 1e-7 off and the one-step path must
        // refuse), a 3× speed jump, and a long first gap that makes the PCHIP end slope zero
        // (Moler's end formula clamps it), which forces the safeguarded solver. Reference: the
        // forward PCHIP angle `revs_at` at the returned times, and `times_at` itself.
        let mut t = vec![0.0, 0.1];
        for k in 0..60 {
            let gap = if k < 30 { 0.01 } else { 0.0033 };
            let jitter = 2e-4 * ((k * 7919 % 13) as f64 / 13.0 - 0.5);
            t.push(t[t.len() - 1] + gap + jitter);
        }
        let p = Pulses::new(t, 3).unwrap();
        let a = ShaftAngle::from_pulses(&p, 1.5).unwrap();
        assert_eq!(a.slope[0], 0.0, "the first interval must have a flat end");
        let step = 1.0 / 64.0;
        let total = (a.total_revs() / step) as usize + 5; // a few beyond the end: clamped
        let scale = 1000.0;
        let out = a.times_uniform(step, scale, total);
        assert_eq!(out.len(), total);
        let mut by_times_at = vec![0.0; total];
        a.times_at((0..total).map(|k| k as f64 * step), |i, t| {
            by_times_at[i] = t
        });
        let (_, t_last) = a.span_s();
        for (j, (&u, &t)) in out.iter().zip(&by_times_at).enumerate() {
            let r = (j as f64 * step).min(a.total_revs());
            let tu = u / scale;
            assert!(
                (a.revs_at(tu) - r).abs() < 1e-12,
                "{j}: {} vs {r}",
                a.revs_at(tu)
            );
            assert!((tu - t).abs() <= 1e-15 * t_last, "{j}: {tu} vs {t}");
        }
        assert_eq!(out[total - 1] / scale, t_last);
    }

    #[test]
    fn spline_interpolates_samples_and_reproduces_cubics() {
        // exact at the samples (interpolation), for any data
        let x: Vec<f64> = (0..50).map(|i| ((i * 37) % 11) as f64 - 5.0).collect();
        let c = spline_coefficients(&x);
        for (i, v) in x.iter().enumerate() {
            assert!((spline_eval(&c, i as f64) - v).abs() < 1e-12);
        }
        // a cubic polynomial is reproduced away from the boundaries (B-spline order 4)
        let p = |u: f64| 0.01 * u * u * u - 0.3 * u * u + u + 2.0;
        let x: Vec<f64> = (0..200).map(|i| p(i as f64)).collect();
        let c = spline_coefficients(&x);
        for u in [40.25, 77.5, 100.9, 150.01] {
            assert!((spline_eval(&c, u) - p(u)).abs() < 1e-9, "{u}");
        }
    }

    #[test]
    fn segmented_prefilter_equals_the_single_chain() {
        // Reference: the two recursions of Unser et al. (1993) run as single chains, written
        // out here; the segmented version must agree to rounding on lengths that split evenly
        // and unevenly, and stay interpolating.
        let z = 3f64.sqrt() - 2.0;
        for n in [SPLIT_MIN, 4 * SPLIT_MIN, 50_001, 65_539] {
            let x: Vec<f64> = (0..n)
                .map(|i| (0.37 * i as f64).sin() + ((i * 7919) % 101) as f64 / 50.0 - 1.0)
                .collect();
            let mut r = x.clone();
            let horizon = ((1e-17f64).ln() / z.abs().ln()).ceil() as usize;
            r[0] = (0..horizon).map(|k| z.powi(k as i32) * x[k]).sum();
            for k in 1..n {
                r[k] += z * r[k - 1];
            }
            r[n - 1] = z / (z * z - 1.0) * (r[n - 1] + z * r[n - 2]);
            for k in (0..n - 1).rev() {
                r[k] = z * (r[k + 1] - r[k]);
            }
            let c = spline_coefficients(&x);
            let scale = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let worst = c
                .iter()
                .zip(&r)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(worst <= 1e-14 * scale, "n = {n}: {worst:e} vs {scale}");
            for i in [0, 1, n / 4 - 1, n / 4, n / 2 + 3, 3 * (n / 4), n - 2, n - 1] {
                assert!(
                    (spline_eval(&c, i as f64) - x[i]).abs() < 1e-12,
                    "n = {n}, i = {i}"
                );
            }
        }
    }

    #[test]
    fn spline_response_is_flat_far_above_the_lagrange_limit() {
        // A sinusoid at 0.2 fs read half-way between samples. Reference: the 4-point cubic
        // Lagrange interpolator's midpoint response, from its weights (−1, 9, 9, −1)/16:
        // 9/8 cos(πν) − 1/8 cos(3πν) = 0.949 at ν = 0.2, an error of 5 %; the cardinal cubic
        // spline must do at least four times better (its response rolls off only near
        // Nyquist; Unser 1999, fig. 5).
        let nu = 0.2;
        let x: Vec<f64> = (0..400).map(|i| (2.0 * PI * nu * i as f64).cos()).collect();
        let c = spline_coefficients(&x);
        let worst = (100..300)
            .map(|i| {
                let u = i as f64 + 0.5;
                (spline_eval(&c, u) - (2.0 * PI * nu * u).cos()).abs()
            })
            .fold(0.0, f64::max);
        let lagrange = 1.0 - (1.125 * (PI * nu).cos() - 0.125 * (3.0 * PI * nu).cos());
        assert!(worst < 0.25 * lagrange, "{worst} vs {lagrange}");
    }

    #[test]
    fn kaiser_lowpass_meets_its_specification() {
        // Reference: the filter's own frequency response, evaluated as a DTFT sum.
        let fs = 1000.0;
        let h = kaiser_lowpass(fs, 100.0, 150.0, 80.0);
        let resp = |f: f64| {
            let (mut re, mut im) = (0.0, 0.0);
            for (n, c) in h.iter().enumerate() {
                let w = 2.0 * PI * f / fs * n as f64;
                re += c * w.cos();
                im -= c * w.sin();
            }
            re.hypot(im)
        };
        for f in [0.0, 50.0, 100.0] {
            assert!((resp(f) - 1.0).abs() < 1e-3, "{f}: {}", resp(f));
        }
        for f in [150.0, 200.0, 350.0, 500.0] {
            assert!(20.0 * resp(f).log10() < -78.0, "{f}: {}", resp(f));
        }
    }

    #[test]
    fn lowpass_passes_low_and_removes_high_tones() {
        let fs = 1000.0;
        let x: Vec<f64> = (0..4000)
            .map(|i| {
                let t = i as f64 / fs;
                (2.0 * PI * 30.0 * t).sin() + (2.0 * PI * 300.0 * t).sin()
            })
            .collect();
        let y = lowpass(&x, fs, 100.0, 150.0).unwrap();
        for (i, v) in y.iter().enumerate().take(3500).skip(500) {
            let t = i as f64 / fs;
            assert!((v - (2.0 * PI * 30.0 * t).sin()).abs() < 2e-3);
        }
    }
}
