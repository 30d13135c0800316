//! Tooth modifications of one wheel: tip relief (linear or parabolic) and lead crowning.
//!
//! Both are material removed from the ideal flank, so they add to the no-load separation of a
//! contact (positive = gap, the sign of the profile errors). Conventions (ISO 21771 / the usual
//! design practice, e.g. Niemann & Winter, *Maschinenelemente* II):
//! - tip relief C_a: along the roll distance d = √(r² − r_b²) of the contact point on this
//!   wheel's flank (d is the roll angle times r_b), zero up to the start d_s and
//!   C_a · x (linear) or C_a · x² (parabolic) beyond it, x = (d − d_s) / (d_a − d_s), so that the
//!   full amount is removed at the tip circle (d_a = √(r_a² − r_b²));
//! - lead crowning C_β: a parabola across the face width, C_β (2 z / b)², zero at the face
//!   centre (z = 0) and C_β at both end faces (z = ± b/2).

use serde::{Deserialize, Serialize};

use crate::error::Problem;
use crate::wheel::Wheel;

/// Shape of the tip relief along the roll distance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ReliefShape {
    /// Straight in the roll angle (C_a x).
    #[default]
    Linear,
    /// Parabolic in the roll angle (C_a x²), tangent to the involute at the start.
    Parabolic,
}

/// The modifications of one wheel (`[gear.pinion_modification]`, `[gear.gear_modification]`).
/// Everything defaults to none.
///
/// | key | meaning | default | valid |
/// | --- | --- | --- | --- |
/// | `tip_relief_um` | C_a at the tip circle | 0 | [0, 1000] |
/// | `tip_relief_shape` | `"linear"` or `"parabolic"` | linear | |
/// | `tip_relief_start_diameter_mm` | where the relief starts | — | base < d < tip diameter |
/// | `tip_relief_start_roll_deg` | the same as a roll angle ξ = tan α(r) | — | below the tip's |
/// | `crowning_um` | C_β at the end faces | 0 | [0, 1000] |
///
/// With `tip_relief_um > 0` exactly one of the two start keys must be given.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ToothModification {
    /// Tip relief amount C_a at the tip circle, µm.
    pub tip_relief_um: f64,
    /// Shape of the relief.
    pub tip_relief_shape: ReliefShape,
    /// Start of the relief as a diameter, mm.
    pub tip_relief_start_diameter_mm: Option<f64>,
    /// Start of the relief as a roll angle ξ = √(r² − r_b²) / r_b, degrees.
    pub tip_relief_start_roll_deg: Option<f64>,
    /// Lead crowning amount C_β at the end faces, µm.
    pub crowning_um: f64,
}

impl ToothModification {
    /// True when nothing is modified.
    pub fn is_none(&self) -> bool {
        self.tip_relief_um == 0.0 && self.crowning_um == 0.0
    }

    /// Roll distance d_s = √(r_s² − r_b²) where the relief starts on `wheel`, m (None without
    /// relief or without a start).
    pub fn relief_start_roll_m(&self, wheel: &Wheel) -> Option<f64> {
        if self.tip_relief_um <= 0.0 {
            return None;
        }
        let rb = wheel.base_radius_m;
        if let Some(d) = self.tip_relief_start_diameter_mm {
            let r = 0.5 * d * 1e-3;
            return Some((r * r - rb * rb).max(0.0).sqrt());
        }
        self.tip_relief_start_roll_deg
            .map(|xi| xi.to_radians() * rb)
    }

    /// The relief (material removed, m) at roll distance `d_m` = √(r² − r_b²) on `wheel`.
    pub fn relief_at(&self, wheel: &Wheel, d_m: f64) -> f64 {
        let Some(ds) = self.relief_start_roll_m(wheel) else {
            return 0.0;
        };
        let rb = wheel.base_radius_m;
        let ra = wheel.tip_radius_m;
        let da = (ra * ra - rb * rb).max(0.0).sqrt();
        if d_m <= ds || da <= ds {
            return 0.0;
        }
        let x = (d_m - ds) / (da - ds);
        let c = self.tip_relief_um * 1e-6;
        match self.tip_relief_shape {
            ReliefShape::Linear => c * x,
            ReliefShape::Parabolic => c * x * x,
        }
    }

    /// The crowning (material removed, m) at axial position `z_m` from the face centre of a face
    /// of width `face_width_m`.
    pub fn crowning_at(&self, z_m: f64, face_width_m: f64) -> f64 {
        if self.crowning_um == 0.0 || face_width_m <= 0.0 {
            return 0.0;
        }
        let x = 2.0 * z_m / face_width_m;
        self.crowning_um * 1e-6 * x * x
    }

    /// Field checks (keys prefixed with `prefix`).
    pub(crate) fn check_fields(&self, prefix: &str, p: &mut Vec<Problem>) {
        let k = |s: &str| format!("{prefix}.{s}");
        for (key, v) in [
            ("tip_relief_um", self.tip_relief_um),
            ("crowning_um", self.crowning_um),
        ] {
            if !(v.is_finite() && (0.0..=1000.0).contains(&v)) {
                p.push(Problem::new(
                    k(key),
                    format!("must be in [0, 1000] µm, got {v}"),
                ));
            }
        }
        match (
            self.tip_relief_start_diameter_mm,
            self.tip_relief_start_roll_deg,
        ) {
            (Some(_), Some(_)) => p.push(Problem::new(
                k("tip_relief_start_diameter_mm"),
                "give either the start diameter or the start roll angle, not both",
            )),
            (None, None) if self.tip_relief_um > 0.0 => p.push(Problem::new(
                k("tip_relief_start_diameter_mm"),
                "a tip relief needs tip_relief_start_diameter_mm or tip_relief_start_roll_deg",
            )),
            _ => {}
        }
        for (key, v) in [
            (
                "tip_relief_start_diameter_mm",
                self.tip_relief_start_diameter_mm,
            ),
            ("tip_relief_start_roll_deg", self.tip_relief_start_roll_deg),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && v >= 0.0) {
                    p.push(Problem::new(
                        k(key),
                        format!("must be finite and ≥ 0, got {v}"),
                    ));
                }
            }
        }
    }

    /// Checks against the wheel: the start lies between the base and the tip circle.
    pub(crate) fn check_wheel(&self, prefix: &str, wheel: &Wheel, p: &mut Vec<Problem>) {
        let k = |s: &str| format!("{prefix}.{s}");
        let (rb, ra) = (wheel.base_radius_m, wheel.tip_radius_m);
        if let Some(d) = self.tip_relief_start_diameter_mm {
            let r = 0.5 * d * 1e-3;
            if d.is_finite() && !(r > rb && r < ra) {
                p.push(Problem::new(
                    k("tip_relief_start_diameter_mm"),
                    format!(
                        "must lie between the base and tip diameters ({:.3} … {:.3} mm), got {d}",
                        2e3 * rb,
                        2e3 * ra
                    ),
                ));
            }
        }
        if let Some(xi) = self.tip_relief_start_roll_deg {
            let xi_a = ((ra * ra - rb * rb).max(0.0).sqrt() / rb).to_degrees();
            if xi.is_finite() && xi >= xi_a {
                p.push(Problem::new(
                    k("tip_relief_start_roll_deg"),
                    format!("must be below the tip's roll angle {xi_a:.3}°, got {xi}"),
                ));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::GearPairParams;

    #[test]
    fn relief_removes_its_amount_at_the_tip_and_nothing_before_the_start() {
        // Closed form: C_a x or C_a x² with x = (d − d_s)/(d_a − d_s).
        let pair = GearPairParams::paper_rig().check().unwrap();
        let w = pair.pinion();
        let rb = w.base_radius_m;
        let ra = w.tip_radius_m;
        let da = (ra * ra - rb * rb).sqrt();
        let rs = ra - 1.0e-3;
        for shape in [ReliefShape::Linear, ReliefShape::Parabolic] {
            let m = ToothModification {
                tip_relief_um: 12.0,
                tip_relief_shape: shape,
                tip_relief_start_diameter_mm: Some(2e3 * rs),
                ..Default::default()
            };
            let ds = m.relief_start_roll_m(w).unwrap();
            assert!((ds - (rs * rs - rb * rb).sqrt()).abs() < 1e-15);
            assert!((m.relief_at(w, da) - 12e-6).abs() < 1e-15);
            assert_eq!(m.relief_at(w, ds), 0.0);
            assert_eq!(m.relief_at(w, 0.5 * ds), 0.0);
            let mid = m.relief_at(w, 0.5 * (ds + da));
            let want = match shape {
                ReliefShape::Linear => 6e-6,
                ReliefShape::Parabolic => 3e-6,
            };
            assert!((mid - want).abs() < 1e-15, "{shape:?} {mid}");
        }
        // The same start as a roll angle ξ_s = d_s / r_b gives the same relief.
        let by_d = ToothModification {
            tip_relief_um: 10.0,
            tip_relief_start_diameter_mm: Some(2e3 * rs),
            ..Default::default()
        };
        let xi = ((rs * rs - rb * rb).sqrt() / rb).to_degrees();
        let by_xi = ToothModification {
            tip_relief_um: 10.0,
            tip_relief_start_roll_deg: Some(xi),
            ..Default::default()
        };
        let d = 0.5 * (by_d.relief_start_roll_m(w).unwrap() + da);
        assert!((by_d.relief_at(w, d) - by_xi.relief_at(w, d)).abs() < 1e-15);
    }

    #[test]
    fn crowning_is_its_amount_at_the_faces_and_zero_at_the_centre() {
        let m = ToothModification {
            crowning_um: 8.0,
            ..Default::default()
        };
        assert_eq!(m.crowning_at(0.0, 0.03), 0.0);
        assert!((m.crowning_at(0.015, 0.03) - 8e-6).abs() < 1e-18);
        assert!((m.crowning_at(-0.015, 0.03) - 8e-6).abs() < 1e-18);
        assert!((m.crowning_at(0.0075, 0.03) - 2e-6).abs() < 1e-18);
    }

    #[test]
    fn bad_modifications_are_listed() {
        let mut p = GearPairParams::paper_rig();
        p.pinion_modification = ToothModification {
            tip_relief_um: 5.0,
            ..Default::default()
        };
        p.gear_modification = ToothModification {
            tip_relief_um: 5.0,
            tip_relief_start_diameter_mm: Some(1.0),
            crowning_um: -1.0,
            ..Default::default()
        };
        let Err(crate::GeomError::Invalid(v)) = p.check() else {
            panic!("expected Invalid");
        };
        let keys: Vec<_> = v.iter().map(|x| x.field.as_str()).collect();
        assert!(keys.contains(&"pinion_modification.tip_relief_start_diameter_mm"));
        assert!(keys.contains(&"gear_modification.crowning_um"));
    }
}
