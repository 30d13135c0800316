//! The prescribed motor angle: constant speed, optionally with a slow random fluctuation.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const TAU: f64 = std::f64::consts::TAU;

/// Motor angle φ_m(t) = Ω₀ (t + Σ a_k (cos p_k − cos(2π f_k t + p_k)) / (2π f_k)), i.e. the
/// speed Ω₀ (1 + Σ a_k sin(2π f_k t + p_k)): a band-limited random fluctuation made of a few
/// sinusoids below the configured bandwidth, with the configured RMS.
#[derive(Debug, Clone, PartialEq)]
pub struct MotorProfile {
    /// Mean speed, rad/s.
    pub omega0: f64,
    /// Fluctuation components (relative amplitude, frequency Hz, phase rad).
    pub components: Vec<(f64, f64, f64)>,
    /// Optional table of (sin, cos) of every component's phase on a uniform time grid
    /// ([`MotorProfile::tabulated`]).
    table: Option<PhaseTable>,
}

/// The three sums of the profile, S₁ = Σ a_k sin θ_k, S₂ = Σ (a_k / ω_k) cos θ_k and
/// S₃ = Σ a_k ω_k cos θ_k (θ_k(t) = ω_k t + p_k), as Taylor polynomials about knots t_j = j·h:
/// per knot and sum the coefficients S⁽ᵐ⁾(t_j) / m! for m ≤ M, from the derivatives
/// dᵐ/dtᵐ sin θ = ωᵐ sin(θ + m π/2) (and the same for cos) evaluated with libm once per knot.
/// Between knots one polynomial per sum replaces a rotation per component. The knots are
/// [`FINE_PHASE`] apart in every component's phase (M = 5: the first term left out,
/// (ω δ)⁶ / 6!, is below 1e-19 of a component's amplitude) while the table holds at most
/// [`FINE_VALUES`] coefficients, else [`COARSE_PHASE`] (M = 9, left out
/// (ω δ)¹⁰ / 10! < 3e-24).
#[derive(Debug, Clone, PartialEq)]
struct PhaseTable {
    h: f64,
    /// 1 / h.
    inv_h: f64,
    n_knots: usize,
    /// Knots [`FINE_PHASE`] apart (M = 5) rather than [`COARSE_PHASE`] (M = 9).
    fine: bool,
    /// Σ_k a_k cos p_k / ω_k (the angle's constant).
    c0: f64,
    /// Knot-major: `taylor[(j * 3 + s) * (M + 1) + m]`, sum s ∈ {S₁, S₂, S₃}.
    taylor: Vec<f64>,
}

/// Largest phase step 2π f_max h between the knots of a fine table, rad.
const FINE_PHASE: f64 = 2e-3;
/// Largest phase step of a coarse table, rad.
const COARSE_PHASE: f64 = 2e-2;
/// Taylor coefficients per sum in a fine (M = 5) and a coarse (M = 9) table.
const FINE_TERMS: usize = 6;
const COARSE_TERMS: usize = 10;
/// Most coefficients of a fine table (16 MiB); a larger one is coarse.
const FINE_VALUES: usize = 1 << 21;
/// Most coefficients of a coarse table (128 MiB); beyond it the profile is evaluated directly.
const COARSE_VALUES: usize = 1 << 24;

impl PhaseTable {
    /// Taylor coefficients per sum: M + 1.
    #[inline(always)]
    fn terms(&self) -> usize {
        if self.fine { FINE_TERMS } else { COARSE_TERMS }
    }

    /// The coefficient rows of the knot below `t` and the offset δ = t − t_j (None outside
    /// the table). t · (1/h) may round to the next knot at a boundary: δ is then a rounding
    /// below zero, well inside the series' range.
    #[inline(always)]
    fn locate(&self, t: f64) -> Option<(&[f64], f64)> {
        let x = t * self.inv_h;
        if !(x >= 0.0 && x < (self.n_knots - 1) as f64) {
            return None;
        }
        let j = x as usize;
        let w = 3 * self.terms();
        Some((&self.taylor[j * w..(j + 1) * w], t - j as f64 * self.h))
    }

    /// Σ_m c_m δ^m of one sum's row.
    #[inline(always)]
    fn eval(c: &[f64], delta: f64) -> f64 {
        let mut v = 0.0;
        for &cm in c.iter().rev() {
            v = v * delta + cm;
        }
        v
    }
}

impl MotorProfile {
    /// Constant speed `speed_rps`.
    pub fn constant(speed_rps: f64) -> Self {
        Self {
            omega0: TAU * speed_rps,
            components: Vec::new(),
            table: None,
        }
    }

    /// The same profile with a phase table over `[0, t_end]` (beyond it the direct
    /// evaluation is used): a run evaluates the profile at every step, and the table replaces
    /// six libm calls per evaluation by a lookup and three short polynomials.
    pub fn tabulated(mut self, t_end: f64) -> Self {
        let f_max = self.components.iter().fold(0.0_f64, |m, c| m.max(c.1));
        if self.components.is_empty() || !(t_end.is_finite() && t_end > 0.0) || f_max <= 0.0 {
            return self;
        }
        let knots = |phase: f64| {
            // |ω δ| ≤ 2π f_max h ≤ phase.
            let h = phase / (TAU * f_max);
            (h, (t_end / h).ceil() as usize + 2)
        };
        let (mut h, mut n_knots) = knots(FINE_PHASE);
        let fine = n_knots.saturating_mul(3 * FINE_TERMS) <= FINE_VALUES;
        if !fine {
            (h, n_knots) = knots(COARSE_PHASE);
        }
        if n_knots.saturating_mul(3 * COARSE_TERMS) > COARSE_VALUES {
            return self;
        }
        let terms = if fine { FINE_TERMS } else { COARSE_TERMS };
        let mut taylor = Vec::with_capacity(n_knots * 3 * terms);
        let mut fact = vec![1.0_f64; terms];
        for m in 1..terms {
            fact[m] = fact[m - 1] * m as f64;
        }
        for j in 0..n_knots {
            let t = j as f64 * h;
            let mut rows = vec![0.0; 3 * terms];
            for &(a, f, p) in &self.components {
                let w = TAU * f;
                let th = w * t + p;
                let mut wm = 1.0; // ω^m
                for m in 0..terms {
                    // dᵐ/dtᵐ of sin θ and cos θ: ωᵐ sin(θ + m π/2), ωᵐ cos(θ + m π/2).
                    let (sn, cs) = (th + m as f64 * std::f64::consts::FRAC_PI_2).sin_cos();
                    let scale = wm / fact[m];
                    rows[m] += a * sn * scale;
                    rows[terms + m] += a / w * cs * scale;
                    rows[2 * terms + m] += a * w * cs * scale;
                    wm *= w;
                }
            }
            taylor.extend_from_slice(&rows);
        }
        let c0 = self.angle_constant();
        self.table = Some(PhaseTable {
            h,
            inv_h: 1.0 / h,
            n_knots,
            fine,
            c0,
            taylor,
        });
        self
    }

    /// Σ_k a_k sin θ_k(t) (with `sin`) or Σ_k a_k w_k^m cos θ_k(t) terms: returns
    /// (Σ a_k sin θ_k, Σ a_k cos θ_k / w_k, Σ a_k w_k cos θ_k) at `t`.
    #[inline]
    fn sums(&self, t: f64) -> (f64, f64, f64) {
        if let Some(tab) = &self.table
            && let Some((rows, delta)) = tab.locate(t)
        {
            let n = tab.terms();
            return (
                PhaseTable::eval(&rows[..n], delta),
                PhaseTable::eval(&rows[n..2 * n], delta),
                PhaseTable::eval(&rows[2 * n..], delta),
            );
        }
        let (mut s_sin, mut s_cos_over_w, mut s_w_cos) = (0.0, 0.0, 0.0);
        for &(a, f, p) in &self.components {
            let w = TAU * f;
            let (sin_t, cos_t) = (w * t + p).sin_cos();
            s_sin += a * sin_t;
            s_cos_over_w += a * cos_t / w;
            s_w_cos += a * w * cos_t;
        }
        (s_sin, s_cos_over_w, s_w_cos)
    }

    /// The second and third of [`Self::sums`] (the cosine terms of the angle and the
    /// acceleration), the same operations in the same order, so bit for bit the same values,
    /// without the sine terms.
    #[inline]
    fn cos_sums(&self, t: f64) -> (f64, f64) {
        if let Some(tab) = &self.table
            && let Some((rows, delta)) = tab.locate(t)
        {
            let n = tab.terms();
            return (
                PhaseTable::eval(&rows[n..2 * n], delta),
                PhaseTable::eval(&rows[2 * n..], delta),
            );
        }
        let (_, c, w) = self.sums(t);
        (c, w)
    }

    /// Speed `speed_rps` with a random fluctuation of RMS `percent` % below `bandwidth_hz`.
    pub fn fluctuating(speed_rps: f64, percent: f64, bandwidth_hz: f64, seed: u64) -> Self {
        if percent <= 0.0 {
            return Self::constant(speed_rps);
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_f1c7);
        let k = 6;
        // Equal amplitudes a with RMS of the sum sqrt(k/2)·a = percent/100.
        let a = percent / 100.0 * (2.0 / k as f64).sqrt();
        let components = (0..k)
            .map(|_| {
                let f = bandwidth_hz * rng.random_range(0.05..1.0);
                (a, f, rng.random_range(0.0..TAU))
            })
            .collect();
        Self {
            omega0: TAU * speed_rps,
            components,
            table: None,
        }
    }

    /// Motor angle at `t`, rad.
    pub fn angle(&self, t: f64) -> f64 {
        if self.components.is_empty() {
            return self.omega0 * t;
        }
        let (_, cos_over_w, _) = self.sums(t);
        let c0 = match &self.table {
            Some(tab) => tab.c0,
            None => self.angle_constant(),
        };
        self.omega0 * (t + c0 - cos_over_w)
    }

    fn angle_constant(&self) -> f64 {
        self.components
            .iter()
            .map(|&(a, f, p)| a * p.cos() / (TAU * f))
            .sum()
    }

    /// Motor angle (rad) and angular acceleration (rad/s²) at `t` from one evaluation of the
    /// profile: the values of [`Self::angle`] and [`Self::acceleration`], bit for bit.
    pub fn angle_and_acceleration(&self, t: f64) -> (f64, f64) {
        if self.components.is_empty() {
            return (self.omega0 * t, 0.0);
        }
        let (cos_over_w, w_cos) = self.cos_sums(t);
        let c0 = match &self.table {
            Some(tab) => tab.c0,
            None => self.angle_constant(),
        };
        (self.omega0 * (t + c0 - cos_over_w), self.omega0 * w_cos)
    }

    /// Motor speed at `t`, rad/s.
    pub fn speed(&self, t: f64) -> f64 {
        if self.components.is_empty() {
            return self.omega0;
        }
        self.omega0 * (1.0 + self.sums(t).0)
    }

    /// Motor angular acceleration at `t`, rad/s².
    pub fn acceleration(&self, t: f64) -> f64 {
        if self.components.is_empty() {
            return 0.0;
        }
        self.omega0 * self.sums(t).2
    }

    /// The time at which the motor angle reaches `angle` (Newton iterations from the
    /// constant-speed guess; the angle is strictly increasing).
    pub fn time_of_angle(&self, angle: f64) -> f64 {
        let mut t = angle / self.omega0;
        for _ in 0..50 {
            let dt = (self.angle(t) - angle) / self.speed(t);
            t -= dt;
            if dt.abs() < 1e-15 * t.abs().max(1e-9) {
                break;
            }
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angle_speed_acceleration_are_consistent() {
        // Reference: central finite differences of the closed-form angle.
        let m = MotorProfile::fluctuating(45.0, 0.3, 2.0, 7);
        let h = 1e-5;
        for &t in &[0.1, 0.77, 3.2] {
            let v = (m.angle(t + h) - m.angle(t - h)) / (2.0 * h);
            assert!((v - m.speed(t)).abs() < 1e-6 * m.omega0);
            let a = (m.speed(t + h) - m.speed(t - h)) / (2.0 * h);
            assert!((a - m.acceleration(t)).abs() < 1e-5 * m.omega0);
            let back = m.time_of_angle(m.angle(t));
            assert!((back - t).abs() < 1e-12);
        }
        // The tabulated profile equals the direct evaluation to rounding (angle-addition
        // identities; reference: the closed form above, evaluated with libm).
        let tab = m.clone().tabulated(4.0);
        for i in 0..4000 {
            let t = i as f64 * 1.0007e-3;
            assert!((tab.angle(t) - m.angle(t)).abs() <= 1e-12 * m.angle(t).abs().max(1.0));
            assert!((tab.speed(t) - m.speed(t)).abs() <= 1e-13 * m.omega0);
            assert!((tab.acceleration(t) - m.acceleration(t)).abs() <= 1e-12 * m.omega0);
        }
        // The combined evaluation the integrator uses is the pair of single ones, bit for bit
        // (the same operations in the same order), inside and past the table.
        for i in 0..4000 {
            let t = i as f64 * 1.3e-3;
            assert_eq!(
                tab.angle_and_acceleration(t),
                (tab.angle(t), tab.acceleration(t))
            );
        }
        // A fast fluctuation makes a coarse table (a fine one would exceed FINE_VALUES): still
        // the direct evaluation to rounding.
        let fast = MotorProfile::fluctuating(45.0, 0.3, 400.0, 3);
        let fast_tab = fast.clone().tabulated(1.0);
        assert!(fast_tab.table.as_ref().is_some_and(|t| !t.fine));
        assert!(tab.table.as_ref().is_some_and(|t| t.fine));
        for i in 0..4000 {
            let t = i as f64 * 2.3e-4;
            assert!(
                (fast_tab.angle(t) - fast.angle(t)).abs() <= 1e-12 * fast.angle(t).abs().max(1.0)
            );
            assert!(
                (fast_tab.acceleration(t) - fast.acceleration(t)).abs()
                    <= 1e-12 * fast.omega0 * 400.0
            );
        }
        // Past the table: the direct evaluation.
        assert_eq!(tab.speed(5.0), m.speed(5.0));
        // RMS of the relative fluctuation over a long window ≈ 0.3 % (sum of sinusoids).
        let n = 200_000;
        let rms = ((0..n)
            .map(|i| (m.speed(i as f64 * 1e-3) / m.omega0 - 1.0).powi(2))
            .sum::<f64>()
            / n as f64)
            .sqrt();
        assert!((rms - 0.003).abs() < 0.0006, "rms {rms}");
    }
}
