//! Profile errors by DIN 3962 quality grade, one realisation per tooth from a seed.
//!
//! Along the normalised roll path ŝ ∈ [0, 1] (root of the active flank → tip) of each tooth
//! (docs/model.md, reference values, after the source group's model):
//! e(ŝ) = f_Hα ŝ + ½ f_fα sin(2π n ŝ + φ) + U(0, c),
//! n = 2.5 waves (+1 when z ≥ 20), φ uniform in [0, 2π), and a tooth-to-tooth scatter of about
//! 10 % (standard deviation) on f_Hα and f_fα. A positive error is a gap (material missing).

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::error::{Result, StiffnessError};

/// DIN 3962 profile slope deviation f_Hα by grade 1..=12, µm (docs/model.md reference values).
pub const F_H_ALPHA_UM: [f64; 12] = [
    1.0, 1.5, 2.0, 3.0, 4.5, 6.0, 9.0, 12.0, 18.0, 28.0, 45.0, 71.0,
];
/// DIN 3962 profile form deviation f_fα by grade 1..=12, µm (docs/model.md reference values).
pub const F_F_ALPHA_UM: [f64; 12] = [
    1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 11.0, 16.0, 22.0, 36.0, 56.0, 90.0,
];
/// Roughness-like random part c by grade 1..=12, µm (docs/model.md reference values: [2 … 230] / 100).
pub const C_UM: [f64; 12] = [
    0.02, 0.04, 0.06, 0.08, 0.10, 0.20, 0.30, 0.40, 0.60, 1.00, 1.50, 2.30,
];
/// Relative tooth-to-tooth scatter (standard deviation) of f_Hα and f_fα.
pub const SCATTER: f64 = 0.10;

/// The profile tolerances of one DIN 3962 grade, in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DinTolerances {
    /// Grade 1..=12.
    pub grade: u8,
    /// Profile slope deviation f_Hα, m.
    pub f_h_alpha_m: f64,
    /// Profile form deviation f_fα, m.
    pub f_f_alpha_m: f64,
    /// Bound c of the uniform random part, m.
    pub c_m: f64,
}

impl DinTolerances {
    /// The tolerances of `grade` (1..=12).
    pub fn for_grade(grade: u8) -> Result<Self> {
        if !(1..=12).contains(&grade) {
            return Err(StiffnessError::DinGrade(grade));
        }
        let i = usize::from(grade - 1);
        Ok(Self {
            grade,
            f_h_alpha_m: F_H_ALPHA_UM[i] * 1e-6,
            f_f_alpha_m: F_F_ALPHA_UM[i] * 1e-6,
            c_m: C_UM[i] * 1e-6,
        })
    }
}

/// The drawn parameters of one tooth's profile error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToothErrorParams {
    /// This tooth's slope deviation, m.
    pub slope_m: f64,
    /// This tooth's form deviation (peak to peak of the waviness), m.
    pub form_m: f64,
    /// Phase φ of the waviness, rad.
    pub phase_rad: f64,
}

/// The profile errors of every tooth of one wheel, tabulated along ŝ.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileErrors {
    points: usize,
    waves: f64,
    params: Vec<ToothErrorParams>,
    table: Vec<f64>,
}

/// Knots of the random (roughness-like) part of the profile error along ŝ ∈ [0, 1]: 16
/// intervals, a correlation length of 1/16 of the roll path.
pub const ROUGHNESS_KNOTS: usize = 17;

/// The uniform Catmull–Rom cubic (C¹, through every knot) through `knots` at equally spaced
/// x ∈ [0, 1], with the end tangents one-sided.
fn catmull_rom(knots: &[f64], x: f64) -> f64 {
    let n = knots.len();
    if n < 2 {
        return knots.first().copied().unwrap_or(0.0);
    }
    let u = x.clamp(0.0, 1.0) * (n - 1) as f64;
    let i = (u as usize).min(n - 2);
    let t = u - i as f64;
    let p = |k: isize| knots[k.clamp(0, n as isize - 1) as usize];
    let (p0, p1, p2, p3) = (
        p(i as isize - 1),
        p(i as isize),
        p(i as isize + 1),
        p(i as isize + 2),
    );
    let m1 = if i == 0 { p2 - p1 } else { 0.5 * (p2 - p0) };
    let m2 = if i + 2 >= n { p2 - p1 } else { 0.5 * (p3 - p1) };
    let (t2, t3) = (t * t, t * t * t);
    (2.0 * t3 - 3.0 * t2 + 1.0) * p1
        + (t3 - 2.0 * t2 + t) * m1
        + (-2.0 * t3 + 3.0 * t2) * p2
        + (t3 - t2) * m2
}

/// A multiplicative scatter factor with mean 1 and standard deviation [`SCATTER`] (uniform on
/// 1 ± √3 · SCATTER, which stays positive).
fn scatter(rng: &mut ChaCha8Rng) -> f64 {
    1.0 + SCATTER * 3f64.sqrt() * rng.random_range(-1.0..=1.0)
}

impl ProfileErrors {
    /// Draws the errors of the `teeth` teeth of a wheel of grade `grade`, tabulated at `points`
    /// equally spaced ŝ (≥ 2). Teeth are drawn in index order from `rng`.
    pub fn generate(grade: u8, teeth: u32, points: usize, rng: &mut ChaCha8Rng) -> Result<Self> {
        let tol = DinTolerances::for_grade(grade)?;
        if points < 2 || teeth == 0 {
            return Err(StiffnessError::Geometry(format!(
                "profile errors need ≥ 2 points and ≥ 1 tooth, got {points} and {teeth}"
            )));
        }
        let waves = if teeth >= 20 { 3.5 } else { 2.5 };
        let mut params = Vec::with_capacity(teeth as usize);
        let mut table = Vec::with_capacity(teeth as usize * points);
        for _ in 0..teeth {
            let p = ToothErrorParams {
                slope_m: tol.f_h_alpha_m * scatter(rng),
                form_m: tol.f_f_alpha_m * scatter(rng),
                phase_rad: rng.random_range(0.0..std::f64::consts::TAU),
            };
            // The random part U(0, c) (docs/model.md, reference values) is drawn at ROUGHNESS_KNOTS equally spaced ŝ
            // and joined by a C¹ cubic, so that it has a fixed correlation length: drawn per
            // tabulation point it would be white noise whose spectrum grows with `points`
            // (a numerical knob) and reaches far above any gearmesh harmonic of interest.
            let knots: Vec<f64> = (0..ROUGHNESS_KNOTS)
                .map(|_| {
                    if tol.c_m > 0.0 {
                        rng.random_range(0.0..tol.c_m)
                    } else {
                        0.0
                    }
                })
                .collect();
            for i in 0..points {
                let s = i as f64 / (points - 1) as f64;
                table.push(
                    p.slope_m * s
                        + 0.5 * p.form_m * (std::f64::consts::TAU * waves * s + p.phase_rad).sin()
                        + catmull_rom(&knots, s),
                );
            }
            params.push(p);
        }
        Ok(Self {
            points,
            waves,
            params,
            table,
        })
    }

    /// Errors of nothing: all zero (profile errors switched off).
    pub fn zero(teeth: u32, points: usize) -> Self {
        let points = points.max(2);
        Self {
            points,
            waves: 0.0,
            params: vec![
                ToothErrorParams {
                    slope_m: 0.0,
                    form_m: 0.0,
                    phase_rad: 0.0
                };
                teeth as usize
            ],
            table: vec![0.0; teeth as usize * points],
        }
    }

    /// Number of teeth.
    pub fn teeth(&self) -> usize {
        self.params.len()
    }

    /// Tabulation points per tooth.
    pub fn points(&self) -> usize {
        self.points
    }

    /// Waves n of the form error along the flank.
    pub fn waves(&self) -> f64 {
        self.waves
    }

    /// The drawn parameters of tooth `t` (None beyond the tooth count).
    pub fn params(&self, t: usize) -> Option<&ToothErrorParams> {
        self.params.get(t)
    }

    /// The tabulated error of tooth `t` at ŝ_i = i / (points − 1), m (empty beyond the count).
    pub fn tooth(&self, t: usize) -> &[f64] {
        self.table
            .get(t * self.points..(t + 1) * self.points)
            .unwrap_or(&[])
    }

    /// The error of tooth `t` at ŝ ∈ [0, 1] (clamped), linearly interpolated; 0 beyond the count.
    pub fn at(&self, t: usize, s_hat: f64) -> f64 {
        let tab = self.tooth(t);
        if tab.is_empty() {
            return 0.0;
        }
        let x = s_hat.clamp(0.0, 1.0) * (self.points - 1) as f64;
        let i = (x as usize).min(self.points - 2);
        let f = x - i as f64;
        tab[i] + f * (tab[i + 1] - tab[i])
    }
}

/// Pitch tolerances of one wheel by quality grade, in metres: the single pitch deviation f_pt
/// and the total cumulative pitch deviation F_p.
///
/// The values are the formulas of ISO 1328-1:1995 (clause 6.2, the ISO counterpart of the DIN
/// 3962 pitch tables, whose grades 1..=12 are taken here as ISO classes 1..=12): for class 5,
/// f_pt = 0.3 (m + 0.4 √d) + 4 and F_p = 0.3 m + 1.25 √d + 7 (m the normal module, d the
/// reference diameter, both mm; µm), each class a factor √2 from the next,
/// value(Q) = value(5) · 2^((Q − 5)/2), rounded as the standard rounds (to 0.1 µm below 5 µm,
/// 0.5 µm from 5 to 10 µm, 1 µm above).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PitchTolerances {
    /// Grade 1..=12.
    pub grade: u8,
    /// Single pitch deviation tolerance f_pt, m.
    pub f_pt_m: f64,
    /// Total cumulative pitch deviation tolerance F_p, m.
    pub f_p_total_m: f64,
}

/// ISO 1328-1:1995 rounding of a tolerance in µm.
fn iso1328_round(v: f64) -> f64 {
    if v > 10.0 {
        v.round()
    } else if v >= 5.0 {
        (v * 2.0).round() / 2.0
    } else {
        (v * 10.0).round() / 10.0
    }
}

impl PitchTolerances {
    /// The tolerances of `grade` (1..=12) for a wheel of normal module `module_m` and reference
    /// diameter `diameter_m`.
    pub fn for_grade(grade: u8, module_m: f64, diameter_m: f64) -> Result<Self> {
        if !(1..=12).contains(&grade) {
            return Err(StiffnessError::DinGrade(grade));
        }
        let (m, d) = (module_m * 1e3, diameter_m * 1e3);
        if !(m.is_finite() && d.is_finite() && m > 0.0 && d > 0.0) {
            return Err(StiffnessError::Geometry(format!(
                "pitch tolerances need a positive module and diameter, got {m} mm and {d} mm"
            )));
        }
        let step = 2f64.powf(0.5 * (f64::from(grade) - 5.0));
        let f_pt5 = 0.3 * (m + 0.4 * d.sqrt()) + 4.0;
        let f_p5 = 0.3 * m + 1.25 * d.sqrt() + 7.0;
        Ok(Self {
            grade,
            f_pt_m: iso1328_round(f_pt5 * step) * 1e-6,
            f_p_total_m: iso1328_round(f_p5 * step) * 1e-6,
        })
    }
}

/// The pitch deviations of one wheel: the position deviation of every tooth's flank along the
/// reference circle, m (positive: the flank lags its nominal position, a gap on the driving
/// flank).
///
/// Tooth i of z: P_i = A sin(2π i / z + φ) + r_i, a once-per-revolution cumulative part (the
/// shape an eccentric cut gives) plus an independent per-tooth part r_i uniform in [−c, c].
/// Per wheel A = ½ (F_p − f_pt) · U(0.5, 1), φ uniform, and c = ½ max(f_pt − 2π A / z, 0) ·
/// U(0.5, 1), so that the realised single pitch deviations |P_i − P_{i−1}| stay within f_pt and
/// the realised cumulative deviation max P − min P within F_p: a wheel of the grade, not at its
/// tolerance limit.
#[derive(Debug, Clone, PartialEq)]
pub struct PitchErrors {
    tolerances: PitchTolerances,
    amplitude_m: f64,
    phase_rad: f64,
    random_bound_m: f64,
    position_m: Vec<f64>,
}

impl PitchErrors {
    /// Draws the pitch deviations of a wheel of `teeth` teeth from `rng`.
    pub fn generate(tolerances: PitchTolerances, teeth: u32, rng: &mut ChaCha8Rng) -> Result<Self> {
        if teeth == 0 {
            return Err(StiffnessError::Geometry(
                "pitch errors need at least one tooth".into(),
            ));
        }
        let z = f64::from(teeth);
        let amplitude_m = 0.5
            * (tolerances.f_p_total_m - tolerances.f_pt_m).max(0.0)
            * rng.random_range(0.5..=1.0);
        let phase_rad = rng.random_range(0.0..std::f64::consts::TAU);
        let random_bound_m = 0.5
            * (tolerances.f_pt_m - std::f64::consts::TAU * amplitude_m / z).max(0.0)
            * rng.random_range(0.5..=1.0);
        let position_m = (0..teeth)
            .map(|i| {
                let r = if random_bound_m > 0.0 {
                    rng.random_range(-random_bound_m..=random_bound_m)
                } else {
                    0.0
                };
                amplitude_m * (std::f64::consts::TAU * f64::from(i) / z + phase_rad).sin() + r
            })
            .collect();
        Ok(Self {
            tolerances,
            amplitude_m,
            phase_rad,
            random_bound_m,
            position_m,
        })
    }

    /// Pitch deviations given tooth by tooth (tests, measured wheels), m.
    pub fn from_positions(tolerances: PitchTolerances, position_m: Vec<f64>) -> Self {
        Self {
            tolerances,
            amplitude_m: 0.0,
            phase_rad: 0.0,
            random_bound_m: 0.0,
            position_m,
        }
    }

    /// The tolerances drawn against.
    pub fn tolerances(&self) -> &PitchTolerances {
        &self.tolerances
    }

    /// Amplitude A of the once-per-revolution part, m.
    pub fn amplitude_m(&self) -> f64 {
        self.amplitude_m
    }

    /// Phase φ of the once-per-revolution part, rad.
    pub fn phase_rad(&self) -> f64 {
        self.phase_rad
    }

    /// Bound c of the per-tooth random part, m.
    pub fn random_bound_m(&self) -> f64 {
        self.random_bound_m
    }

    /// Position deviation of every tooth, m.
    pub fn positions(&self) -> &[f64] {
        &self.position_m
    }

    /// Position deviation of tooth `t`, m (0 beyond the tooth count).
    pub fn at(&self, t: usize) -> f64 {
        self.position_m.get(t).copied().unwrap_or(0.0)
    }

    /// Largest single pitch deviation |P_i − P_{i−1}| (cyclic), m.
    pub fn single_pitch_max_m(&self) -> f64 {
        let n = self.position_m.len();
        (0..n)
            .map(|i| (self.position_m[i] - self.position_m[(i + n - 1) % n]).abs())
            .fold(0.0, f64::max)
    }

    /// Total cumulative pitch deviation max P − min P, m.
    pub fn cumulative_m(&self) -> f64 {
        let hi = self.position_m.iter().copied().fold(f64::MIN, f64::max);
        let lo = self.position_m.iter().copied().fold(f64::MAX, f64::min);
        if hi >= lo { hi - lo } else { 0.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn catmull_rom_passes_through_its_knots_and_is_smooth() {
        let k = [0.1, 0.5, 0.2, 0.9, 0.4];
        for (i, &v) in k.iter().enumerate() {
            assert!((catmull_rom(&k, i as f64 / 4.0) - v).abs() < 1e-15);
        }
        // C¹: one-sided difference quotients agree at an inner knot.
        let h = 1e-7;
        let x = 0.5;
        let left = (catmull_rom(&k, x) - catmull_rom(&k, x - h)) / h;
        let right = (catmull_rom(&k, x + h) - catmull_rom(&k, x)) / h;
        assert!(
            (left - right).abs() < 1e-4 * left.abs().max(1.0),
            "{left} {right}"
        );
    }

    #[test]
    fn the_errors_do_not_depend_on_the_tabulation() {
        // Same seed, 256 vs 1024 points: the same smooth errors up to the linear-interpolation
        // error (≈ h²/8 · max|e″| ≈ 3 nm for the waviness of grade 7).
        let a = ProfileErrors::generate(7, 18, 256, &mut ChaCha8Rng::seed_from_u64(3)).unwrap();
        let b = ProfileErrors::generate(7, 18, 1024, &mut ChaCha8Rng::seed_from_u64(3)).unwrap();
        for t in 0..18 {
            for i in 0..=200 {
                let s = i as f64 / 200.0;
                assert!((a.at(t, s) - b.at(t, s)).abs() < 0.01e-6, "tooth {t} ŝ {s}");
            }
        }
    }

    #[test]
    fn bad_grade_is_a_typed_error() {
        assert!(matches!(
            DinTolerances::for_grade(0),
            Err(StiffnessError::DinGrade(0))
        ));
        assert!(matches!(
            DinTolerances::for_grade(13),
            Err(StiffnessError::DinGrade(13))
        ));
    }

    #[test]
    fn pitch_tolerances_follow_the_iso_1328_formulas() {
        // Class 5, m 3 mm, d 58 mm (hand calculation of the ISO 1328-1:1995 formulas):
        // f_pt = 0.3 (3 + 0.4 √58) + 4 = 5.81 → 6.0 µm; F_p = 0.9 + 1.25 √58 + 7 = 17.42 → 17 µm.
        let t = PitchTolerances::for_grade(5, 3e-3, 58e-3).unwrap();
        assert!((t.f_pt_m - 6.0e-6).abs() < 1e-12, "{}", t.f_pt_m);
        assert!((t.f_p_total_m - 17.0e-6).abs() < 1e-12, "{}", t.f_p_total_m);
        // Class 7 = class 5 × 2: f_pt 11.62 → 12 µm, F_p 34.84 → 35 µm.
        let t = PitchTolerances::for_grade(7, 3e-3, 58e-3).unwrap();
        assert!((t.f_pt_m - 12.0e-6).abs() < 1e-12);
        assert!((t.f_p_total_m - 35.0e-6).abs() < 1e-12);
        assert!(PitchTolerances::for_grade(13, 3e-3, 58e-3).is_err());
        assert!(PitchTolerances::for_grade(7, 0.0, 58e-3).is_err());
    }

    #[test]
    fn drawn_pitch_errors_stay_within_their_tolerances() {
        let tol = PitchTolerances::for_grade(7, 3e-3, 58e-3).unwrap();
        for seed in 0..50 {
            let p = PitchErrors::generate(tol, 18, &mut ChaCha8Rng::seed_from_u64(seed)).unwrap();
            assert!(p.single_pitch_max_m() <= tol.f_pt_m * (1.0 + 1e-12));
            assert!(p.cumulative_m() <= tol.f_p_total_m * (1.0 + 1e-12));
            // Not trivially small either: the once-per-rev part is at least a quarter of F_p − f_pt.
            assert!(p.amplitude_m() >= 0.25 * (tol.f_p_total_m - tol.f_pt_m));
        }
    }
}
