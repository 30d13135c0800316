//! Potential-energy method (PEM) for the stiffness of one tooth pair per unit face width.
//!
//! Each tooth (transverse section) is a non-uniform cantilever on an elastic foundation:
//! - bending, shear and axial compression energies integrated along the tooth centreline from
//!   the root circle to the load point (Yang & Lin 1987; Tian 2004). Above the base circle the
//!   flank is the involute; where the root circle is smaller than the base circle the flank
//!   between them is taken as the radial line through the involute's base point (Chen & Shao
//!   2011, Mech. Mach. Theory 46, "Analytical mesh stiffness calculation of a spur gear pair
//!   with tooth profile modification").
//! - the fillet-foundation deflection of Sainsot, Velex & Duverger 2004 (J. Mech. Des. 126) with
//!   the polynomial coefficients of docs/model.md, reference values;
//! - the Hertzian contact stiffness k_h = π E L / (4 (1 − ν²)) (Yang & Sun 1985).
//!
//! Conventions (tooth-centred frame, x along the tooth centreline from the gear centre): the
//! flank point at radius r has half-angle ψ(r) = ψ_b − inv α_r (α_r = acos(r_b / r)) above the
//! base circle and ψ_b below it; x(r) = r cos ψ, h(r) = r sin ψ. A contact at radius r_c loads
//! the tooth along the line of action at the load angle α1 = α_c − ψ_c, measured from the
//! normal to the centreline.

use crate::error::{Result, StiffnessError};
use crate::quad::Composite;
use crate::slice::SliceStiffness;

/// Sainsot et al. 2004 fillet-foundation coefficients (A, B, C, D, E, F) for L*, M*, P*, Q*
/// (docs/model.md, reference values).
const SAINSOT: [[f64; 6]; 4] = [
    [-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045],
    [60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086],
    [-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236],
    [
        -6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904,
    ],
];

/// Involute function inv α = tan α − α.
pub fn involute(alpha: f64) -> f64 {
    alpha.tan() - alpha
}

/// Half-angle θ_f of a rack-cut tooth at its root circle, between the junctions of the root
/// fillets with the root circle, rad.
///
/// The rack's tip flat has the half-width q_n = π m_n / 4 − h_f* m_n tan α_n
/// − ρ_f* m_n tan(45° − α_n / 2) in the normal plane (the tip rounding ρ_f* m_n is tangent to the
/// flank and to the tip line); transversely q_t = q_n / cos β (at least 0). Rolling on the pitch
/// circle r = z m_t / 2 it cuts the root circle over the space half-angle q_t / r, so
/// θ_f = π / z − q_t / r.
pub fn rack_root_half_angle(
    teeth: u32,
    normal_module_m: f64,
    transverse_module_m: f64,
    normal_pressure_angle_rad: f64,
    dedendum_factor: f64,
    root_fillet_factor: f64,
) -> f64 {
    let z = f64::from(teeth);
    let r = z * transverse_module_m / 2.0;
    let cos_beta = normal_module_m / transverse_module_m;
    let q_n = std::f64::consts::FRAC_PI_4 * normal_module_m
        - dedendum_factor * normal_module_m * normal_pressure_angle_rad.tan()
        - root_fillet_factor
            * normal_module_m
            * (std::f64::consts::FRAC_PI_4 - normal_pressure_angle_rad / 2.0).tan();
    let q_t = q_n.max(0.0) / cos_beta;
    std::f64::consts::PI / z - q_t / r
}

/// Elastic constants of the wheel material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Young's modulus E, Pa.
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio ν.
    pub poisson_ratio: f64,
}

impl Material {
    /// Checks that both constants are finite and physical.
    pub fn check(&self) -> Result<()> {
        if !self.youngs_modulus_pa.is_finite() || self.youngs_modulus_pa <= 0.0 {
            return Err(StiffnessError::NonFinite {
                field: "youngs_modulus",
                value: self.youngs_modulus_pa,
            });
        }
        if !self.poisson_ratio.is_finite() || !(0.0..0.5).contains(&self.poisson_ratio) {
            return Err(StiffnessError::NonFinite {
                field: "poisson_ratio",
                value: self.poisson_ratio,
            });
        }
        Ok(())
    }

    /// Shear modulus G = E / (2 (1 + ν)).
    pub fn shear_modulus_pa(&self) -> f64 {
        self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// Hertzian contact stiffness per unit width, k_h = π E / (4 (1 − ν²)) (Yang & Sun 1985).
    pub fn hertz_per_width(&self) -> f64 {
        std::f64::consts::PI * self.youngs_modulus_pa
            / (4.0 * (1.0 - self.poisson_ratio * self.poisson_ratio))
    }
}

/// The transverse-section scalars of one wheel's tooth used by the potential-energy method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToothSection {
    /// Number of teeth.
    pub teeth: u32,
    /// Base radius r_b, m.
    pub base_radius_m: f64,
    /// Root radius r_f, m.
    pub root_radius_m: f64,
    /// Tip radius r_a, m.
    pub tip_radius_m: f64,
    /// Bore (rim inner) radius, m (Sainsot's r_int).
    pub bore_radius_m: f64,
    /// Half-angle ψ_b subtended by half the transverse tooth thickness at the base circle, rad.
    pub base_half_angle_rad: f64,
    /// Half-angle θ_f of the tooth at the root circle, between the junctions of the two root
    /// fillets with the root circle (Sainsot's S_f = 2 r_f θ_f), rad.
    pub root_half_angle_rad: f64,
}

/// Compliances (inverse stiffnesses) of one tooth per unit face width, m/N · m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToothCompliance {
    /// Bending, 1/k_b.
    pub bending: f64,
    /// Shear, 1/k_s.
    pub shear: f64,
    /// Axial compression, 1/k_a.
    pub axial: f64,
    /// Fillet foundation, 1/k_f.
    pub fillet: f64,
}

impl ToothCompliance {
    /// The sum of the four compliances.
    pub fn total(&self) -> f64 {
        self.bending + self.shear + self.axial + self.fillet
    }
}

impl ToothSection {
    /// The section of a standard involute tooth cut by a rack: z teeth, transverse module m_t,
    /// transverse pressure angle α_t, profile shift x, normal module m_n, rack tip radius
    /// ρ_f* m_n (ISO 21771: r = z m_t / 2, r_b = r cos α_t, r_a = r + m_n (h_a* + x),
    /// r_f = r − m_n (h_f* − x), ψ_b = π / (2z) + 2 x tan α_n / z + inv α_t).
    ///
    /// θ_f follows from the generating rack: its tip flat, of half-width
    /// q_n = π m_n / 4 − h_f* m_n tan α_n − ρ_f* m_n tan(45° − α_n / 2) in the normal plane
    /// (q_t = q_n / cos β transverse, at least 0), rolls on the pitch circle and cuts the root
    /// circle over the space half-angle q_t / r, so θ_f = π / z − q_t / r.
    #[allow(clippy::too_many_arguments)]
    pub fn standard(
        teeth: u32,
        normal_module_m: f64,
        transverse_module_m: f64,
        normal_pressure_angle_rad: f64,
        transverse_pressure_angle_rad: f64,
        profile_shift: f64,
        addendum_factor: f64,
        dedendum_factor: f64,
        root_fillet_factor: f64,
        bore_radius_m: f64,
    ) -> Result<Self> {
        let z = f64::from(teeth);
        let r = z * transverse_module_m / 2.0;

        let s = Self {
            teeth,
            base_radius_m: r * transverse_pressure_angle_rad.cos(),
            root_radius_m: r - normal_module_m * (dedendum_factor - profile_shift),
            tip_radius_m: r + normal_module_m * (addendum_factor + profile_shift),
            bore_radius_m,
            base_half_angle_rad: std::f64::consts::PI / (2.0 * z)
                + 2.0 * profile_shift * normal_pressure_angle_rad.tan() / z
                + involute(transverse_pressure_angle_rad),
            root_half_angle_rad: rack_root_half_angle(
                teeth,
                normal_module_m,
                transverse_module_m,
                normal_pressure_angle_rad,
                dedendum_factor,
                root_fillet_factor,
            ),
        };
        s.check()?;
        Ok(s)
    }

    /// Checks finiteness and the ordering bore < root < tip, base < tip.
    pub fn check(&self) -> Result<()> {
        for (field, value) in [
            ("base_radius", self.base_radius_m),
            ("root_radius", self.root_radius_m),
            ("tip_radius", self.tip_radius_m),
            ("bore_radius", self.bore_radius_m),
            ("base_half_angle", self.base_half_angle_rad),
            ("root_half_angle", self.root_half_angle_rad),
        ] {
            if !value.is_finite() {
                return Err(StiffnessError::NonFinite { field, value });
            }
        }
        if !(self.bore_radius_m > 0.0
            && self.bore_radius_m < self.root_radius_m
            && self.root_radius_m < self.tip_radius_m
            && self.base_radius_m > 0.0
            && self.base_radius_m < self.tip_radius_m
            && self.base_half_angle_rad > 0.0
            && self.root_half_angle_rad > 0.0)
        {
            return Err(StiffnessError::Geometry(format!(
                "tooth section needs 0 < bore {} < root {} < tip {}, 0 < base {} < tip and ψ_b {} > 0",
                self.bore_radius_m,
                self.root_radius_m,
                self.tip_radius_m,
                self.base_radius_m,
                self.base_half_angle_rad
            )));
        }
        Ok(())
    }

    /// Half-angle ψ(r) of the tooth at radius r (radial line below the base circle).
    pub fn half_angle(&self, r: f64) -> f64 {
        if r <= self.base_radius_m {
            self.base_half_angle_rad
        } else {
            self.base_half_angle_rad - involute((self.base_radius_m / r).acos())
        }
    }

    /// dx/dr of the centreline coordinate x(r) = r cos ψ(r).
    fn dx_dr(&self, r: f64) -> f64 {
        let psi = self.half_angle(r);
        if r <= self.base_radius_m {
            psi.cos()
        } else {
            let rb = self.base_radius_m;
            // dψ/dr = −√(r² − r_b²) / (r r_b)
            let dpsi = -(r * r - rb * rb).max(0.0).sqrt() / (r * rb);
            psi.cos() - r * psi.sin() * dpsi
        }
    }

    /// Compliances of this tooth per unit width for a contact on the involute at radius `r_c`.
    ///
    /// Errors: `r_c` off the involute flank (below max(r_b, r_f) or above r_a), non-finite input.
    pub fn compliance(&self, r_c: f64, material: &Material) -> Result<ToothCompliance> {
        let quad = Composite::new(12, 4);
        self.compliance_with(r_c, material, &quad)
    }

    pub(crate) fn compliance_with(
        &self,
        r_c: f64,
        material: &Material,
        quad: &Composite,
    ) -> Result<ToothCompliance> {
        if !r_c.is_finite() {
            return Err(StiffnessError::NonFinite {
                field: "contact_radius",
                value: r_c,
            });
        }
        let lo = self.base_radius_m.max(self.root_radius_m);
        let tol = 1e-9 * self.tip_radius_m;
        if r_c < lo - tol || r_c > self.tip_radius_m + tol {
            return Err(StiffnessError::OffTooth {
                position_m: r_c,
                min_m: lo,
                max_m: self.tip_radius_m,
            });
        }
        let r_c = r_c.clamp(lo, self.tip_radius_m);
        let e = material.youngs_modulus_pa;
        let g = material.shear_modulus_pa();
        let rb = self.base_radius_m;
        let rf = self.root_radius_m;
        let psi_c = self.half_angle(r_c);
        let alpha_c = (rb / r_c).min(1.0).acos();
        let alpha1 = alpha_c - psi_c;
        let (s1, c1) = alpha1.sin_cos();
        let d = r_c * psi_c.cos();
        let hc = r_c * psi_c.sin();

        // Integrand per unit width (L = 1): bending, shear, axial at radius r.
        let mut parts = [0.0f64; 3];
        let mut add = |a: f64, b: f64| {
            if b > a {
                let acc = quad.integrate3(a, b, |r| {
                    let psi = self.half_angle(r);
                    let (sp, cp) = psi.sin_cos();
                    let x = r * cp;
                    let h = r * sp;
                    let dx = self.dx_dr(r);
                    let area = 2.0 * h;
                    let inertia = area * area * area / 12.0;
                    let m = (d - x) * c1 - hc * s1;
                    [
                        m * m / (e * inertia) * dx,
                        1.2 * c1 * c1 / (g * area) * dx,
                        s1 * s1 / (e * area) * dx,
                    ]
                });
                for k in 0..3 {
                    parts[k] += acc[k];
                }
            }
        };
        // Below the base circle (radial flank, Chen & Shao 2011), then along the involute.
        let r_split = rb.clamp(rf, r_c);
        add(rf, r_split);
        add(r_split, r_c);

        // Sainsot et al. 2004: δ_f = F cos²α_m / (E L) [L* (u_f/S_f)² + M* (u_f/S_f)
        //                                               + P* (1 + Q* tan²α_m)].
        let theta_f = self.root_half_angle_rad;
        let hh = rf / self.bore_radius_m;
        let coef = |c: &[f64; 6]| {
            c[0] / (theta_f * theta_f)
                + c[1] * hh * hh
                + c[2] * hh / theta_f
                + c[3] / theta_f
                + c[4] * hh
                + c[5]
        };
        let (l_s, m_s, p_s, q_s) = (
            coef(&SAINSOT[0]),
            coef(&SAINSOT[1]),
            coef(&SAINSOT[2]),
            coef(&SAINSOT[3]),
        );
        // u_f: from the tooth root (centreline at the root circle) to where the load line
        // crosses the centreline (at r_b / cos α1 from the centre); S_f = 2 r_f θ_f.
        let u_f = rb / c1 - rf * theta_f.cos();
        let s_f = 2.0 * rf * theta_f;
        let ratio = u_f / s_f;
        let t1 = s1 / c1;
        let fillet =
            c1 * c1 / e * (l_s * ratio * ratio + m_s * ratio + p_s * (1.0 + q_s * t1 * t1));

        let out = ToothCompliance {
            bending: parts[0],
            shear: parts[1],
            axial: parts[2],
            fillet,
        };
        if !(out.total().is_finite() && out.bending > 0.0 && out.fillet > 0.0) {
            return Err(StiffnessError::Geometry(format!(
                "tooth compliance not positive and finite at r = {r_c} m: {out:?}"
            )));
        }
        Ok(out)
    }
}

/// The transverse line of action of a pair: where the contact is, measured from the pinion's
/// base-circle tangent point T1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineOfAction {
    /// Distance T1T2 between the two base-circle tangent points, a_w sin α_wt, m.
    pub tangent_length_m: f64,
    /// Start of contact A (engagement, gear tip), from T1, m.
    pub start_m: f64,
    /// End of contact E (separation, pinion tip), from T1, m.
    pub end_m: f64,
    /// Transverse base pitch p_bt, m.
    pub base_pitch_m: f64,
}

impl LineOfAction {
    /// Transverse contact ratio ε_α = g_α / p_bt.
    pub fn contact_ratio(&self) -> f64 {
        (self.end_m - self.start_m) / self.base_pitch_m
    }
}

/// The potential-energy stiffness of one tooth pair per unit face width along the path of
/// contact: 1/k = 1/k_h + Σ over both teeth (1/k_b + 1/k_s + 1/k_a + 1/k_f) (docs/model.md, reference values).
#[derive(Debug, Clone)]
pub struct PemPairStiffness {
    pinion: ToothSection,
    gear: ToothSection,
    line: LineOfAction,
    material: Material,
    quad: Composite,
}

impl PemPairStiffness {
    /// A pair from its two tooth sections, line of action and material; checks them all.
    pub fn new(
        pinion: ToothSection,
        gear: ToothSection,
        line: LineOfAction,
        material: Material,
    ) -> Result<Self> {
        pinion.check()?;
        gear.check()?;
        material.check()?;
        for (field, value) in [
            ("tangent_length", line.tangent_length_m),
            ("path_start", line.start_m),
            ("path_end", line.end_m),
            ("base_pitch", line.base_pitch_m),
        ] {
            if !value.is_finite() {
                return Err(StiffnessError::NonFinite { field, value });
            }
        }
        if !(line.start_m < line.end_m && line.base_pitch_m > 0.0) {
            return Err(StiffnessError::Geometry(format!(
                "path of contact {}..{} m with base pitch {} m",
                line.start_m, line.end_m, line.base_pitch_m
            )));
        }
        Ok(Self {
            pinion,
            gear,
            line,
            material,
            quad: Composite::new(12, 4),
        })
    }

    /// The line of action.
    pub fn line(&self) -> &LineOfAction {
        &self.line
    }

    /// Contact radii (pinion, gear) at `l_m` from T1.
    pub fn contact_radii(&self, l_m: f64) -> (f64, f64) {
        let r1 = self.pinion.base_radius_m.hypot(l_m);
        let r2 = self
            .gear
            .base_radius_m
            .hypot(self.line.tangent_length_m - l_m);
        (r1, r2)
    }

    /// The compliances of the pinion and gear tooth at `l_m` from T1.
    pub fn compliances(&self, l_m: f64) -> Result<(ToothCompliance, ToothCompliance)> {
        self.check_position(l_m)?;
        let (r1, r2) = self.contact_radii(l_m);
        Ok((
            self.pinion
                .compliance_with(r1, &self.material, &self.quad)?,
            self.gear.compliance_with(r2, &self.material, &self.quad)?,
        ))
    }

    fn check_position(&self, l_m: f64) -> Result<()> {
        if !l_m.is_finite() {
            return Err(StiffnessError::NonFinite {
                field: "contact_position",
                value: l_m,
            });
        }
        let tol = 1e-9 * self.line.base_pitch_m;
        if l_m < self.line.start_m - tol || l_m > self.line.end_m + tol {
            return Err(StiffnessError::OffTooth {
                position_m: l_m,
                min_m: self.line.start_m,
                max_m: self.line.end_m,
            });
        }
        Ok(())
    }
}

impl SliceStiffness for PemPairStiffness {
    fn name(&self) -> &str {
        "pem"
    }

    fn path_m(&self) -> (f64, f64) {
        (self.line.start_m, self.line.end_m)
    }

    fn stiffness_per_width(&self, l_m: f64) -> Result<f64> {
        let (p, g) = self.compliances(l_m)?;
        let c = 1.0 / self.material.hertz_per_width() + p.total() + g.total();
        Ok(1.0 / c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spur_pinion() -> ToothSection {
        let a = 20f64.to_radians();
        ToothSection::standard(18, 3e-3, 3e-3, a, a, 0.0, 1.0, 1.25, 0.38, 10e-3).unwrap()
    }

    #[test]
    fn radial_flank_integrals_match_brute_force_sums() {
        // Reference: the potential-energy integrals of docs/model.md summed by a brute-force midpoint rule for a tooth
        // that is all radial flank (r_b = r_a, the Chen & Shao part), loaded at its tip.
        let s = ToothSection {
            teeth: 18,
            base_radius_m: 0.030,
            root_radius_m: 0.020,
            tip_radius_m: 0.030,
            bore_radius_m: 0.010,
            base_half_angle_rad: 0.1,
            root_half_angle_rad: 0.15,
        };
        let mat = Material {
            youngs_modulus_pa: 2.1e11,
            poisson_ratio: 0.3,
        };
        let c = s.compliance(0.030, &mat).unwrap();
        // Closed form: α1 = acos(1) − ψ_b = −ψ_b; d = r_c cos ψ_b, h_c = r_c sin ψ_b;
        // x = r cos ψ_b, h(x) = x tan ψ_b, dx = cos ψ_b dr; I = (2h)³/12.
        // ∫ M²/(E I) dx with M = (d − x) cos α1 − h_c sin α1, by brute-force midpoint sums.
        let psi: f64 = 0.1;
        let a1 = -psi;
        let (d, hc) = (0.030 * psi.cos(), 0.030 * psi.sin());
        let n = 200_000;
        let (x0, x1) = (0.020 * psi.cos(), d);
        let dx = (x1 - x0) / n as f64;
        let mut bend = 0.0;
        let mut axial = 0.0;
        for i in 0..n {
            let x = x0 + (i as f64 + 0.5) * dx;
            let h = x * psi.tan();
            let m = (d - x) * a1.cos() - hc * a1.sin();
            bend += m * m / (2.1e11 * (2.0 * h).powi(3) / 12.0) * dx;
            axial += a1.sin().powi(2) / (2.1e11 * 2.0 * h) * dx;
        }
        assert!(
            (c.bending / bend - 1.0).abs() < 1e-6,
            "{} vs {bend}",
            c.bending
        );
        assert!((c.axial / axial - 1.0).abs() < 1e-6);
    }

    #[test]
    fn compliance_grows_toward_the_tip_and_rejects_off_tooth() {
        let s = spur_pinion();
        let mat = Material {
            youngs_modulus_pa: 2.1e11,
            poisson_ratio: 0.3,
        };
        let lo = s.base_radius_m.max(s.root_radius_m);
        let a = s.compliance(lo + 1e-4, &mat).unwrap().total();
        let b = s.compliance(s.tip_radius_m, &mat).unwrap().total();
        assert!(b > 2.0 * a, "tip load must be much more compliant: {a} {b}");
        assert!(matches!(
            s.compliance(s.tip_radius_m * 1.01, &mat),
            Err(StiffnessError::OffTooth { .. })
        ));
        assert!(matches!(
            s.compliance(f64::NAN, &mat),
            Err(StiffnessError::NonFinite { .. })
        ));
    }
}
