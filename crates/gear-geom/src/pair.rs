//! The checked gear pair and its derived geometry (ISO 21771, ISO 6336-1).

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use crate::error::{GeomError, Problem, Result};
use crate::params::{GearPairParams, Member};
use crate::slices::{Slices, ToothGrid};
use crate::wheel::{Wheel, WheelSpec, involute};

/// Contact ratios of the pair.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactRatio {
    /// Transverse contact ratio ε_α = g_α / p_bt.
    pub transverse: f64,
    /// Overlap (face) contact ratio ε_β = b sin β / (π m_n).
    pub overlap: f64,
    /// Total contact ratio ε_γ = ε_α + ε_β.
    pub total: f64,
}

/// A checked gear pair (built by [`GearPairParams::check`]). Lengths in metres, angles in
/// radians.
#[derive(Debug, Clone, PartialEq)]
pub struct GearPair {
    params: GearPairParams,
    pinion: Wheel,
    gear: Wheel,
    m_n: f64,
    m_t: f64,
    alpha_n: f64,
    alpha_t: f64,
    beta: f64,
    beta_b: f64,
    alpha_wt: f64,
    a_w: f64,
    b: f64,
    p_bt: f64,
    g_alpha: f64,
    /// Whether inv α_wt could be solved (false only for absurd negative shifts).
    alpha_wt_ok: bool,
}

/// Solves inv α = `target` for α in (0, π/2) by safeguarded Newton iteration.
/// Returns `None` when `target` ≤ 0 or the iteration does not converge.
pub fn inverse_involute(target: f64) -> Option<f64> {
    if !(target.is_finite() && target > 0.0) {
        return None;
    }
    // Start from the series inversion α ≈ (3 inv)^(1/3) (good for small angles).
    let mut a = (3.0 * target).cbrt().min(1.4);
    for _ in 0..100 {
        let f = involute(a) - target;
        let t = a.tan();
        let df = t * t;
        if df <= 0.0 {
            return None;
        }
        let mut next = a - f / df;
        if next <= 0.0 {
            next = a / 2.0;
        }
        if next >= PI / 2.0 {
            next = (a + PI / 2.0) / 2.0;
        }
        if (next - a).abs() < 1e-15 {
            return Some(next);
        }
        a = next;
    }
    let ok = (involute(a) - target).abs() < 1e-12 * target.max(1e-12);
    ok.then_some(a)
}

impl GearPair {
    /// Derives the geometry without checking (used by `check`).
    pub(crate) fn from_params_unchecked(params: GearPairParams) -> Self {
        let m_n = params.normal_module_mm * 1e-3;
        let alpha_n = params.normal_pressure_angle_deg.to_radians();
        let beta = params.helix_angle_deg.to_radians();
        // ISO 21771: m_t = m_n / cos β, tan α_t = tan α_n / cos β,
        // tan β_b = tan β cos α_t.
        let m_t = m_n / beta.cos();
        let alpha_t = (alpha_n.tan() / beta.cos()).atan();
        let beta_b = (beta.tan() * alpha_t.cos()).atan();
        let spec = |z: u32, x: f64, bore_mm: f64| WheelSpec {
            teeth: z,
            profile_shift: x,
            m_n,
            m_t,
            alpha_t,
            helix_angle: beta,
            addendum_factor: params.addendum_factor,
            dedendum_factor: params.dedendum_factor,
            fillet_factor: params.root_fillet_factor,
            bore_radius_m: bore_mm * 1e-3,
        };
        let pinion = Wheel::new(&spec(
            params.teeth_pinion,
            params.profile_shift_pinion,
            params.bore_radius_pinion_mm,
        ));
        let gear = Wheel::new(&spec(
            params.teeth_gear,
            params.profile_shift_gear,
            params.bore_radius_gear_mm,
        ));
        let (z1, z2) = (f64::from(params.teeth_pinion), f64::from(params.teeth_gear));
        let (x1, x2) = (params.profile_shift_pinion, params.profile_shift_gear);
        // ISO 21771: inv α_wt = inv α_t + 2 tan α_n (x1 + x2) / (z1 + z2),
        // a_w = a cos α_t / cos α_wt with a = (r1 + r2).
        let target = involute(alpha_t) + 2.0 * alpha_n.tan() * (x1 + x2) / (z1 + z2);
        let (alpha_wt, alpha_wt_ok) = if (x1 + x2) == 0.0 {
            (alpha_t, true)
        } else {
            match inverse_involute(target) {
                Some(a) => (a, true),
                None => (alpha_t, false),
            }
        };
        let a = pinion.pitch_radius_m + gear.pitch_radius_m;
        let a_w = a * alpha_t.cos() / alpha_wt.cos();
        let p_bt = PI * m_t * alpha_t.cos();
        let g_alpha = (pinion.tip_radius_m.powi(2) - pinion.base_radius_m.powi(2))
            .max(0.0)
            .sqrt()
            + (gear.tip_radius_m.powi(2) - gear.base_radius_m.powi(2))
                .max(0.0)
                .sqrt()
            - a_w * alpha_wt.sin();
        Self {
            b: params.face_width_mm * 1e-3,
            params,
            pinion,
            gear,
            m_n,
            m_t,
            alpha_n,
            alpha_t,
            beta,
            beta_b,
            alpha_wt,
            a_w,
            p_bt,
            g_alpha,
            alpha_wt_ok,
        }
    }

    /// Checks of the derived geometry, appending to `p`.
    pub(crate) fn check_derived(&self, p: &mut Vec<Problem>) {
        if !self.alpha_wt_ok {
            p.push(Problem::new(
                "profile_shift_pinion",
                format!(
                    "profile shift sum x1 + x2 = {} gives no working pressure angle",
                    self.params.profile_shift_pinion + self.params.profile_shift_gear
                ),
            ));
            return;
        }
        let ha = self.params.addendum_factor;
        let hf = self.params.dedendum_factor;
        let rho = self.params.root_fillet_factor;
        let s2 = self.alpha_t.sin().powi(2);
        for (m, teeth_key, shift_key, bore_key) in [
            (
                Member::Pinion,
                "teeth_pinion",
                "profile_shift_pinion",
                "bore_radius_pinion_mm",
            ),
            (
                Member::Gear,
                "teeth_gear",
                "profile_shift_gear",
                "bore_radius_gear_mm",
            ),
        ] {
            let w = self.wheel(m);
            let x = w.profile_shift;
            let z = f64::from(w.teeth);
            // Undercut limit of a rack-generated helical wheel (Niemann & Winter,
            // Maschinenelemente II, eq. 21.xx; for β = 0 the textbook 2 (h_a* − x) / sin² α):
            // z_min = 2 (h_a* − x) cos β / sin² α_t.
            let z_min = 2.0 * (ha - x) * self.beta.cos() / s2;
            if z < z_min - 1e-9 {
                p.push(Problem::new(
                    teeth_key,
                    format!(
                        "undercut: {} teeth is below the minimum {z_min:.2} for profile shift {x}",
                        w.teeth
                    ),
                ));
            }
            if w.fillet_centre_height() >= 0.0 {
                p.push(Problem::new(
                    shift_key,
                    format!(
                        "{x} is too large: the rack tip fillet would lie outside the pitch \
                         circle (need x < h_f* − ρ_f* = {:.3})",
                        hf - rho
                    ),
                ));
            }
            // Pointed teeth: normal tip thickness s_an = s_at cos β_a, tan β_a = tan β r_a / r.
            let beta_a = (self.beta.tan() * w.tip_radius_m / w.pitch_radius_m).atan();
            let s_an = w.tip_thickness_m() * beta_a.cos();
            let limit = 0.2 * self.m_n;
            if s_an.is_nan() || s_an <= limit {
                p.push(Problem::new(
                    shift_key,
                    format!(
                        "pointed tooth: normal tip thickness {:.3} mm is not above 0.2 m_n = \
                         {:.3} mm",
                        s_an * 1e3,
                        limit * 1e3
                    ),
                ));
            }
            if w.bore_radius_m >= w.root_radius_m {
                p.push(Problem::new(
                    bore_key,
                    format!(
                        "{} mm must be below the root radius {:.3} mm",
                        w.bore_radius_m * 1e3,
                        w.root_radius_m * 1e3
                    ),
                ));
            }
        }
        // Tip clearance at the working centre distance.
        for (tip, root, key) in [
            (&self.pinion, &self.gear, "profile_shift_pinion"),
            (&self.gear, &self.pinion, "profile_shift_gear"),
        ] {
            let c = self.a_w - tip.tip_radius_m - root.root_radius_m;
            if c < 0.0 {
                p.push(Problem::new(
                    key,
                    format!(
                        "no tip clearance: the tip reaches {:.3} mm into the mating root",
                        -c * 1e3
                    ),
                ));
            }
        }
        // Interference: contact must stay on the involutes, between T1 and T2 and above each
        // wheel's involute start radius.
        let (la, le) = self.path_of_contact_m();
        let t1t2 = self.a_w * self.alpha_wt.sin();
        let r1_start = self.contact_radius(Member::Pinion, la);
        let r2_start = self.contact_radius(Member::Gear, le);
        if la < 0.0 || r1_start < self.pinion.involute_start_radius_m() * (1.0 - 1e-9) {
            p.push(Problem::new(
                "teeth_pinion",
                format!(
                    "interference: the gear tip meets the pinion below its involute (at r = \
                     {:.3} mm, involute starts at {:.3} mm)",
                    r1_start * 1e3,
                    self.pinion.involute_start_radius_m() * 1e3
                ),
            ));
        }
        if le > t1t2 || r2_start < self.gear.involute_start_radius_m() * (1.0 - 1e-9) {
            p.push(Problem::new(
                "teeth_gear",
                format!(
                    "interference: the pinion tip meets the gear below its involute (at r = \
                     {:.3} mm, involute starts at {:.3} mm)",
                    r2_start * 1e3,
                    self.gear.involute_start_radius_m() * 1e3
                ),
            ));
        }
        let eps = self.contact_ratio().transverse;
        if eps.is_nan() || eps < 1.0 {
            p.push(Problem::new(
                "contact_ratio",
                format!(
                    "transverse contact ratio {eps:.4} is below 1 (the mesh is not continuous)"
                ),
            ));
        }
    }

    /// The parameters the pair was built from.
    pub fn params(&self) -> &GearPairParams {
        &self.params
    }
    /// The pinion (wheel 1).
    pub fn pinion(&self) -> &Wheel {
        &self.pinion
    }
    /// The gear (wheel 2).
    pub fn gear(&self) -> &Wheel {
        &self.gear
    }
    /// The wheel `m`.
    pub fn wheel(&self, m: Member) -> &Wheel {
        match m {
            Member::Pinion => &self.pinion,
            Member::Gear => &self.gear,
        }
    }
    /// Normal module m_n, m.
    pub fn normal_module_m(&self) -> f64 {
        self.m_n
    }
    /// Transverse module m_t = m_n / cos β, m.
    pub fn transverse_module_m(&self) -> f64 {
        self.m_t
    }
    /// Normal pressure angle α_n, rad.
    pub fn normal_pressure_angle_rad(&self) -> f64 {
        self.alpha_n
    }
    /// Transverse pressure angle α_t = atan(tan α_n / cos β), rad.
    pub fn transverse_pressure_angle_rad(&self) -> f64 {
        self.alpha_t
    }
    /// Helix angle β at the reference cylinder, rad.
    pub fn helix_angle_rad(&self) -> f64 {
        self.beta
    }
    /// Base helix angle β_b = atan(tan β cos α_t), rad.
    pub fn base_helix_angle_rad(&self) -> f64 {
        self.beta_b
    }
    /// Working transverse pressure angle α_wt, rad (= α_t without profile shift).
    pub fn working_pressure_angle_rad(&self) -> f64 {
        self.alpha_wt
    }
    /// Reference centre distance a = r1 + r2, m.
    pub fn reference_centre_distance_m(&self) -> f64 {
        self.pinion.pitch_radius_m + self.gear.pitch_radius_m
    }
    /// Working centre distance a_w = a cos α_t / cos α_wt, m.
    pub fn centre_distance_m(&self) -> f64 {
        self.a_w
    }
    /// Transverse base pitch p_bt = π m_t cos α_t, m.
    pub fn transverse_base_pitch_m(&self) -> f64 {
        self.p_bt
    }
    /// Face width b, m.
    pub fn face_width_m(&self) -> f64 {
        self.b
    }
    /// Gear ratio z2 / z1.
    pub fn ratio(&self) -> f64 {
        f64::from(self.gear.teeth) / f64::from(self.pinion.teeth)
    }
    /// Length of the transverse line of action between the base-circle tangent points,
    /// T1T2 = a_w sin α_wt, m.
    pub fn line_of_action_m(&self) -> f64 {
        self.a_w * self.alpha_wt.sin()
    }
    /// Length of the path of contact g_α = √(r_a1² − r_b1²) + √(r_a2² − r_b2²) − a_w sin α_wt, m.
    pub fn length_of_action_m(&self) -> f64 {
        self.g_alpha
    }
    /// Contact ratios ε_α = g_α / p_bt, ε_β = b sin β / (π m_n), ε_γ = ε_α + ε_β
    /// (ISO 6336-1 / ISO 21771).
    pub fn contact_ratio(&self) -> ContactRatio {
        let transverse = self.g_alpha / self.p_bt;
        let overlap = self.b * self.beta.sin() / (PI * self.m_n);
        ContactRatio {
            transverse,
            overlap,
            total: transverse + overlap,
        }
    }
    /// Position along the transverse line of action, measured from the pinion's base-circle
    /// tangent point T1, of the start (A, engagement at the gear tip) and the end (E, the pinion
    /// tip) of contact, m. E − A = g_α.
    pub fn path_of_contact_m(&self) -> (f64, f64) {
        let g = &self.gear;
        let p = &self.pinion;
        let a = self.line_of_action_m()
            - (g.tip_radius_m.powi(2) - g.base_radius_m.powi(2))
                .max(0.0)
                .sqrt();
        let e = (p.tip_radius_m.powi(2) - p.base_radius_m.powi(2))
            .max(0.0)
            .sqrt();
        (a, e)
    }
    /// Radius on wheel `m` of the contact point at distance `l` from T1 along the line of
    /// action: √(r_b1² + l²) on the pinion, √(r_b2² + (T1T2 − l)²) on the gear, m.
    pub fn contact_radius(&self, m: Member, l: f64) -> f64 {
        match m {
            Member::Pinion => self.pinion.base_radius_m.hypot(l),
            Member::Gear => self.gear.base_radius_m.hypot(self.line_of_action_m() - l),
        }
    }
    /// The face width cut into `n` slices (the multi-slice method, docs/model.md).
    pub fn slices(&self, n: usize) -> Result<Slices> {
        if n == 0 {
            return Err(GeomError::EmptyGrid {
                what: "number of slices",
                value: n,
            });
        }
        Ok(Slices::new(self.b, self.beta_b.tan() / self.p_bt, n))
    }
    /// The `n_slices` × `n_heights` grid over one tooth of wheel `m` (root radius → tip radius).
    pub fn tooth_grid(&self, m: Member, n_slices: usize, n_heights: usize) -> Result<ToothGrid> {
        let w = self.wheel(m);
        ToothGrid::new(
            m,
            self.b,
            w.root_radius_m,
            w.tip_radius_m,
            n_slices,
            n_heights,
        )
    }
}
