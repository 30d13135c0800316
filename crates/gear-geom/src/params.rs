//! The gear-pair parameters (the `[gear]` section of a model config) and their checking.

use serde::{Deserialize, Serialize};

use crate::error::{GeomError, Problem, Result};
use crate::modification::ToothModification;
use crate::pair::GearPair;

/// One wheel of the pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Member {
    /// The driving pinion (wheel 1).
    Pinion,
    /// The driven gear (wheel 2).
    Gear,
}

impl Member {
    /// `"pinion"` or `"gear"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Member::Pinion => "pinion",
            Member::Gear => "gear",
        }
    }
}

impl std::fmt::Display for Member {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

fn d_pressure() -> f64 {
    20.0
}
fn d_addendum() -> f64 {
    1.0
}
fn d_dedendum() -> f64 {
    1.25
}
fn d_fillet() -> f64 {
    0.38
}
fn d_din() -> u8 {
    7
}

/// Gear-pair parameters, normal-plane quantities after ISO 21771. Units are in the key names
/// (mm, degrees); [`GearPair`] holds SI values (m, rad).
///
/// | key | meaning | default | valid |
/// | --- | --- | --- | --- |
/// | `normal_module_mm` | m_n | — | > 0 |
/// | `teeth_pinion`, `teeth_gear` | z1, z2 | — | ≥ 5, no undercut |
/// | `normal_pressure_angle_deg` | α_n | 20 | [10, 35] |
/// | `helix_angle_deg` | β | 0 | [0, 45) |
/// | `face_width_mm` | b | — | > 0 |
/// | `addendum_factor` | h_a* | 1.0 | > 0 |
/// | `dedendum_factor` | h_f* | 1.25 | > h_a* |
/// | `root_fillet_factor` | ρ_f* | 0.38 | ≥ 0, fits the rack tip |
/// | `profile_shift_pinion`, `profile_shift_gear` | x1, x2 | 0 | no undercut, no pointed tip |
/// | `bore_radius_pinion_mm`, `bore_radius_gear_mm` | bore radii | — | > 0, < root radius |
/// | `din_quality` | DIN 3962 grade | 7 | 1..=12 |
/// | `pinion_modification`, `gear_modification` | tip relief, crowning ([`ToothModification`]) | none | |
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GearPairParams {
    /// Normal module m_n, mm.
    pub normal_module_mm: f64,
    /// Number of teeth of the pinion z1.
    pub teeth_pinion: u32,
    /// Number of teeth of the gear z2.
    pub teeth_gear: u32,
    /// Normal pressure angle α_n, degrees (default 20).
    #[serde(default = "d_pressure")]
    pub normal_pressure_angle_deg: f64,
    /// Helix angle β at the reference cylinder, degrees (default 0: spur).
    #[serde(default)]
    pub helix_angle_deg: f64,
    /// Face width b, mm.
    pub face_width_mm: f64,
    /// Addendum factor h_a* (default 1).
    #[serde(default = "d_addendum")]
    pub addendum_factor: f64,
    /// Dedendum factor h_f* (default 1.25).
    #[serde(default = "d_dedendum")]
    pub dedendum_factor: f64,
    /// Root fillet radius factor ρ_f* of the generating rack (default 0.38).
    #[serde(default = "d_fillet")]
    pub root_fillet_factor: f64,
    /// Profile shift coefficient of the pinion x1 (default 0).
    #[serde(default)]
    pub profile_shift_pinion: f64,
    /// Profile shift coefficient of the gear x2 (default 0).
    #[serde(default)]
    pub profile_shift_gear: f64,
    /// Bore (shaft hole) radius of the pinion, mm.
    pub bore_radius_pinion_mm: f64,
    /// Bore (shaft hole) radius of the gear, mm.
    pub bore_radius_gear_mm: f64,
    /// DIN 3962 quality grade of both wheels, 1..=12 (default 7).
    #[serde(default = "d_din")]
    pub din_quality: u8,
    /// Tooth modifications of the pinion (default none).
    #[serde(default, skip_serializing_if = "ToothModification::is_none")]
    pub pinion_modification: ToothModification,
    /// Tooth modifications of the gear (default none).
    #[serde(default, skip_serializing_if = "ToothModification::is_none")]
    pub gear_modification: ToothModification,
}

impl GearPairParams {
    /// The paper's helical rig (18/35 teeth, m_n 3 mm, β 21.5°, b 30 mm, α_n 20°, DIN 7),
    /// the same values as `configs/paper-helical.toml`.
    pub fn paper_rig() -> Self {
        Self {
            normal_module_mm: 3.0,
            teeth_pinion: 18,
            teeth_gear: 35,
            normal_pressure_angle_deg: 20.0,
            helix_angle_deg: 21.5,
            face_width_mm: 30.0,
            addendum_factor: 1.0,
            dedendum_factor: 1.25,
            root_fillet_factor: 0.38,
            profile_shift_pinion: 0.0,
            profile_shift_gear: 0.0,
            bore_radius_pinion_mm: 10.0,
            bore_radius_gear_mm: 10.0,
            din_quality: 7,
            pinion_modification: ToothModification::default(),
            gear_modification: ToothModification::default(),
        }
    }

    /// Checks every field and the derived geometry, and builds the [`GearPair`]. On failure
    /// returns [`GeomError::Invalid`] listing every problem found (not just the first).
    ///
    /// The field checks (finite, positive, ranges, DIN grade, rack fillet fits) all run first;
    /// the checks of the derived geometry (undercut, pointed tip, bore inside the root circle,
    /// tip clearance, interference, transverse contact ratio ≥ 1) need a computable geometry
    /// and run when every field is individually valid. Undercut uses the rack-generation limit
    /// z_min = 2 (h_a* − x) cos β / sin² α_t (for β = 0 the textbook 2 (h_a* − x) / sin² α).
    /// Derived problems name the key to change (`teeth_*`, `profile_shift_*`, `bore_*`), or
    /// `contact_ratio` for ε_α < 1.
    pub fn check(&self) -> Result<GearPair> {
        let mut p = Vec::new();
        self.check_fields(&mut p);
        if !p.is_empty() {
            return Err(GeomError::Invalid(p));
        }
        let pair = GearPair::from_params_unchecked(self.clone());
        pair.check_derived(&mut p);
        self.pinion_modification
            .check_wheel("pinion_modification", pair.pinion(), &mut p);
        self.gear_modification
            .check_wheel("gear_modification", pair.gear(), &mut p);
        if p.is_empty() {
            Ok(pair)
        } else {
            Err(GeomError::Invalid(p))
        }
    }

    /// Field-by-field checks that need no derived geometry.
    fn check_fields(&self, p: &mut Vec<Problem>) {
        let floats: [(&str, f64); 11] = [
            ("normal_module_mm", self.normal_module_mm),
            ("normal_pressure_angle_deg", self.normal_pressure_angle_deg),
            ("helix_angle_deg", self.helix_angle_deg),
            ("face_width_mm", self.face_width_mm),
            ("addendum_factor", self.addendum_factor),
            ("dedendum_factor", self.dedendum_factor),
            ("root_fillet_factor", self.root_fillet_factor),
            ("profile_shift_pinion", self.profile_shift_pinion),
            ("profile_shift_gear", self.profile_shift_gear),
            ("bore_radius_pinion_mm", self.bore_radius_pinion_mm),
            ("bore_radius_gear_mm", self.bore_radius_gear_mm),
        ];
        for (k, v) in floats {
            if !v.is_finite() {
                p.push(Problem::new(k, format!("must be finite, got {v}")));
            }
        }
        let positive = |p: &mut Vec<Problem>, k: &str, v: f64| {
            if v.is_finite() && v <= 0.0 {
                p.push(Problem::new(k, format!("must be positive, got {v}")));
            }
        };
        positive(p, "normal_module_mm", self.normal_module_mm);
        positive(p, "face_width_mm", self.face_width_mm);
        positive(p, "addendum_factor", self.addendum_factor);
        positive(p, "dedendum_factor", self.dedendum_factor);
        positive(p, "bore_radius_pinion_mm", self.bore_radius_pinion_mm);
        positive(p, "bore_radius_gear_mm", self.bore_radius_gear_mm);
        for (k, z) in [
            ("teeth_pinion", self.teeth_pinion),
            ("teeth_gear", self.teeth_gear),
        ] {
            if z < 5 {
                p.push(Problem::new(k, format!("must be at least 5, got {z}")));
            }
            if z > 10_000 {
                p.push(Problem::new(k, format!("must be at most 10000, got {z}")));
            }
        }
        // Plausibility bounds, so that a typo (an exponent too many) is an error rather than
        // a geometry of astronomical size: modules of real gears lie well inside
        // [0.05, 100] mm, and face widths inside 200 normal modules.
        let m = self.normal_module_mm;
        if m.is_finite() && m > 0.0 && !(0.05..=100.0).contains(&m) {
            p.push(Problem::new(
                "normal_module_mm",
                format!("must be in [0.05, 100] mm, got {m}"),
            ));
        }
        let b = self.face_width_mm;
        if b.is_finite() && m.is_finite() && m > 0.0 && b > 200.0 * m {
            p.push(Problem::new(
                "face_width_mm",
                format!(
                    "must be at most 200 normal modules ({} mm), got {b}",
                    200.0 * m
                ),
            ));
        }
        let a = self.normal_pressure_angle_deg;
        if a.is_finite() && !(10.0..=35.0).contains(&a) {
            p.push(Problem::new(
                "normal_pressure_angle_deg",
                format!("must be in [10, 35] degrees, got {a}"),
            ));
        }
        let b = self.helix_angle_deg;
        if b.is_finite() && !(0.0..45.0).contains(&b) {
            p.push(Problem::new(
                "helix_angle_deg",
                format!("must be in [0, 45) degrees, got {b}"),
            ));
        }
        let (ha, hf) = (self.addendum_factor, self.dedendum_factor);
        if ha.is_finite() && hf.is_finite() && ha > 0.0 && hf <= ha {
            p.push(Problem::new(
                "dedendum_factor",
                format!("must exceed addendum_factor ({ha}) to leave tip clearance, got {hf}"),
            ));
        }
        let rho = self.root_fillet_factor;
        if rho.is_finite() && rho < 0.0 {
            p.push(Problem::new(
                "root_fillet_factor",
                format!("must not be negative, got {rho}"),
            ));
        }
        // The rack-tip fillet must fit on the tip of the generating rack tooth: the tangent
        // point on the tip line lies ρ (1 − sin α_n) / cos α_n from the corner, and the rack tip
        // half-width is π m_n / 4 − h_f* m_n tan α_n (ISO 53 basic rack geometry).
        if rho.is_finite() && a.is_finite() && hf.is_finite() && (10.0..=35.0).contains(&a) {
            let an = a.to_radians();
            let half_tip = std::f64::consts::FRAC_PI_4 - hf * an.tan();
            let need = rho * (1.0 - an.sin()) / an.cos();
            if half_tip <= 0.0 {
                p.push(Problem::new(
                    "dedendum_factor",
                    format!("the generating rack tooth is pointed (h_f* = {hf} too large)"),
                ));
            } else if need > half_tip {
                let max = half_tip * an.cos() / (1.0 - an.sin());
                p.push(Problem::new(
                    "root_fillet_factor",
                    format!("{rho} does not fit on the rack tip; at most {max:.4}"),
                ));
            }
        }
        self.pinion_modification
            .check_fields("pinion_modification", p);
        self.gear_modification.check_fields("gear_modification", p);
        if !(1..=12).contains(&self.din_quality) {
            p.push(Problem::new(
                "din_quality",
                format!("must be a DIN 3962 grade 1..=12, got {}", self.din_quality),
            ));
        }
    }
}
