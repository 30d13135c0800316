//! Assembly of the 13-DOF model: mass, constant stiffness, the mesh vectors `v_0` and `w`, the
//! cycle-averaged system, its modes and the modal damping matrix.
//!
//! Coordinates (docs/model.md, reference values): `u = [x_g, y_g, x_p, y_p, θ_g, θ_p, θ_brake, z_g, z_p, φ_g, φ_p,
//! ψ_g, ψ_p]`. x is horizontal, y vertical, z axial. Rotations θ are positive in each wheel's
//! direction of rotation (so the rigid kinematics is r_bp θ_p = r_bg θ_g). The tilts are about
//! the transverse axes of the line-of-action frame: φ about the in-plane axis perpendicular to
//! the transverse line of action, ψ about the transverse line of action.
//!
//! Mesh deflection of slice j (axial position z_j) along the normal line of action
//! n = (cos β_b · l, sin β_b), with l the transverse line-of-action direction at angle γ from the
//! vertical: δ_j = v_jᵀ u − e_j with v_j = v_0 + z_j w,
//! - translations: ± cos β_b (sin γ, cos γ) (pinion +, gear −),
//! - rotations: r_bp cos β_b (pinion), −r_bg cos β_b (gear),
//! - axial: ± sin β_b,
//! - tilts φ: lever z_j on the transverse component (w: ∓ cos β_b),
//! - tilts ψ: pitch radius as the lever of the axial component (−r sin β_b).
//!
//! (Cohen et al. 2024 and Dadon et al. 2018 as summarised in docs/model.md.)

use mesh_stiffness::{MeshModel, MeshMoments, SliceContact};
use serde::Serialize;

use crate::error::{DynError, Problem, Result};
use crate::geometry::PairGeometry;
use crate::linalg::{self, Mat13, N};
use crate::params::DynamicsParams;

/// Indices of the degrees of freedom in `u`.
pub mod dof {
    /// Gear horizontal translation.
    pub const XG: usize = 0;
    /// Gear vertical translation.
    pub const YG: usize = 1;
    /// Pinion horizontal translation.
    pub const XP: usize = 2;
    /// Pinion vertical translation.
    pub const YP: usize = 3;
    /// Gear rotation.
    pub const TG: usize = 4;
    /// Pinion rotation.
    pub const TP: usize = 5;
    /// Brake rotation.
    pub const TB: usize = 6;
    /// Gear axial translation.
    pub const ZG: usize = 7;
    /// Pinion axial translation.
    pub const ZP: usize = 8;
    /// Gear tilt φ.
    pub const PHG: usize = 9;
    /// Pinion tilt φ.
    pub const PHP: usize = 10;
    /// Gear tilt ψ.
    pub const PSG: usize = 11;
    /// Pinion tilt ψ.
    pub const PSP: usize = 12;
    /// Names of the DOFs in order.
    pub const NAMES: [&str; super::N] = [
        "x_g",
        "y_g",
        "x_p",
        "y_p",
        "theta_g",
        "theta_p",
        "theta_brake",
        "z_g",
        "z_p",
        "phi_g",
        "phi_p",
        "psi_g",
        "psi_p",
    ];
}

/// Cycle averages of the mesh over its period: the moments of the slice stiffness along the
/// face and of the stiffness-weighted profile errors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeshAverage {
    /// Mean of Σ k_j (the mean GMS), N/m.
    pub k0: f64,
    /// Mean of Σ k_j z_j, N.
    pub k1: f64,
    /// Mean of Σ k_j z_j², N·m.
    pub k2: f64,
    /// Mean of Σ k_j e_j, N.
    pub e0: f64,
    /// Mean of Σ k_j e_j z_j, N·m.
    pub e1: f64,
    /// Minimum of the GMS over the samples, N/m.
    pub k_min: f64,
    /// Maximum of the GMS over the samples, N/m.
    pub k_max: f64,
}

impl MeshAverage {
    /// Averages `mesh` over one period, with at least 64 samples per mesh cycle (capped at
    /// 2^17 samples in all).
    pub fn of(mesh: &dyn MeshModel) -> Result<Self> {
        let period = mesh.period_cycles();
        if !(period.is_finite() && period > 0.0) {
            return Err(DynError::Mesh {
                mesh: mesh.name().to_string(),
                s: 0.0,
                message: format!("period_cycles must be finite and > 0, got {period}"),
            });
        }
        let n = ((period * 64.0).ceil() as usize).clamp(256, 1 << 17);
        let mut buf: Vec<SliceContact> = Vec::new();
        let mut acc = [0.0; 5];
        let (mut kmin, mut kmax) = (f64::INFINITY, f64::NEG_INFINITY);
        for i in 0..n {
            let s = (i as f64 + 0.5) / n as f64 * period;
            // The one-pass moments where the mesh has them (the same sums), else the contacts.
            let m = match mesh.moments(s) {
                Some(m) => m,
                None => {
                    mesh.contacts(s, &mut buf);
                    for c in &buf {
                        check_contact(mesh, s, c)?;
                    }
                    MeshMoments::from_contacts(&buf)
                }
            };
            let v = [m.k, m.kz, m.kzz, m.ke, m.kze];
            if !v.iter().all(|x| x.is_finite()) {
                return Err(DynError::Mesh {
                    mesh: mesh.name().to_string(),
                    s,
                    message: format!("non-finite moments {m:?}"),
                });
            }
            for c in 1..5 {
                acc[c] += v[c];
            }
            let k = m.k;
            acc[0] += k;
            kmin = kmin.min(k);
            kmax = kmax.max(k);
        }
        let nf = n as f64;
        Ok(Self {
            k0: acc[0] / nf,
            k1: acc[1] / nf,
            k2: acc[2] / nf,
            e0: acc[3] / nf,
            e1: acc[4] / nf,
            k_min: kmin,
            k_max: kmax,
        })
    }

    /// A constant mesh of stiffness `k` at the face centre, without errors.
    pub fn constant(k: f64) -> Self {
        Self {
            k0: k,
            k1: 0.0,
            k2: 0.0,
            e0: 0.0,
            e1: 0.0,
            k_min: k,
            k_max: k,
        }
    }
}

pub(crate) fn check_contact(mesh: &dyn MeshModel, s: f64, c: &SliceContact) -> Result<()> {
    let ok = c.stiffness_n_per_m.is_finite()
        && c.stiffness_n_per_m >= 0.0
        && c.z_m.is_finite()
        && c.error_m.is_finite();
    if ok {
        Ok(())
    } else {
        Err(DynError::Mesh {
            mesh: mesh.name().to_string(),
            s,
            message: format!("{c:?}"),
        })
    }
}

/// Derived body properties (masses and inertias) actually used.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Bodies {
    /// Pinion mass, kg.
    pub pinion_mass_kg: f64,
    /// Gear mass, kg.
    pub gear_mass_kg: f64,
    /// Pinion polar inertia, kg·m².
    pub pinion_inertia_kg_m2: f64,
    /// Gear polar inertia, kg·m².
    pub gear_inertia_kg_m2: f64,
    /// Pinion tilt inertia, kg·m².
    pub pinion_tilt_inertia_kg_m2: f64,
    /// Gear tilt inertia, kg·m².
    pub gear_tilt_inertia_kg_m2: f64,
    /// Brake inertia, kg·m².
    pub brake_inertia_kg_m2: f64,
    /// Input shaft torsional stiffness, N·m/rad.
    pub input_shaft_stiffness_nm_per_rad: f64,
    /// Output shaft torsional stiffness, N·m/rad.
    pub output_shaft_stiffness_nm_per_rad: f64,
}

impl Bodies {
    /// Solid steel cylinders of the pitch radius R and face width b (bore ignored, docs/model.md, reference values):
    /// m = ρ π R² b, J = ½ m R², tilt inertia m (3R² + b²)/12; overrides from `params`.
    pub fn new(params: &DynamicsParams, geom: &PairGeometry) -> Self {
        let b = geom.face_width_m;
        let rho = params.density_kg_per_m3;
        let cyl = |r: f64| {
            let m = rho * std::f64::consts::PI * r * r * b;
            (m, 0.5 * m * r * r)
        };
        let (mp0, jp0) = cyl(geom.pitch_radius_pinion_m);
        let (mg0, jg0) = cyl(geom.pitch_radius_gear_m);
        let mp = params.pinion_mass_kg.unwrap_or(mp0);
        let mg = params.gear_mass_kg.unwrap_or(mg0);
        let tilt = |m: f64, r: f64| m * (3.0 * r * r + b * b) / 12.0;
        Self {
            pinion_mass_kg: mp,
            gear_mass_kg: mg,
            pinion_inertia_kg_m2: params.pinion_inertia_kg_m2.unwrap_or(jp0),
            gear_inertia_kg_m2: params.gear_inertia_kg_m2.unwrap_or(jg0),
            pinion_tilt_inertia_kg_m2: params
                .pinion_tilt_inertia_kg_m2
                .unwrap_or_else(|| tilt(mp, geom.pitch_radius_pinion_m)),
            gear_tilt_inertia_kg_m2: params
                .gear_tilt_inertia_kg_m2
                .unwrap_or_else(|| tilt(mg, geom.pitch_radius_gear_m)),
            brake_inertia_kg_m2: params.brake_inertia_kg_m2,
            input_shaft_stiffness_nm_per_rad: params.input_shaft_stiffness(),
            output_shaft_stiffness_nm_per_rad: params.output_shaft_stiffness(),
        }
    }
}

/// Natural frequencies and mass-normalised mode shapes of the cycle-averaged system.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Modes {
    /// Natural frequencies, Hz, ascending.
    pub frequencies_hz: Vec<f64>,
    /// Mass-normalised mode shapes (Φᵀ M Φ = I), one per frequency.
    pub shapes: Vec<[f64; N]>,
    /// Name of the DOF with the largest kinetic-energy share in each mode.
    pub dominant_dof: Vec<&'static str>,
}

/// The assembled model: everything but the time-varying mesh stiffness, which comes from the
/// [`MeshModel`] at run time.
#[derive(Debug, Clone)]
pub struct Model {
    /// The pair geometry used.
    pub geometry: PairGeometry,
    /// The bodies and shafts used.
    pub bodies: Bodies,
    /// Diagonal of the mass matrix (kg, kg·m²).
    pub mass: [f64; N],
    /// Stiffness without the mesh (bearings, tilt supports, shafts).
    pub k_const: Mat13,
    /// Mesh vector at the face centre, `v_0`.
    pub v0: [f64; N],
    /// Axial derivative of the mesh vector, `w` (v_j = v_0 + z_j w), 1/m per unit.
    pub w: [f64; N],
    /// Cycle averages of the mesh used for the averaged system.
    pub mesh_average: MeshAverage,
    /// The cycle-averaged stiffness K̄ = K_const + mean(Σ k_j v_j v_jᵀ).
    pub k_mean: Mat13,
    /// Modes of (K̄, M).
    pub modes: Modes,
    /// Modal damping matrix C = M Φ diag(2 ζ ω) Φᵀ M.
    pub damping: Mat13,
    /// Modal damping ratio used.
    pub damping_ratio: f64,
}

impl Model {
    /// Assembles the model for `geometry` with the mesh averages of `mesh` (or the override
    /// `dynamics.mean_mesh_stiffness_n_per_m`).
    pub fn new(
        params: &DynamicsParams,
        geometry: PairGeometry,
        mesh: &dyn MeshModel,
    ) -> Result<Self> {
        params.validate()?;
        geometry.validate()?;
        let mut avg = MeshAverage::of(mesh)?;
        if let Some(k) = params.mean_mesh_stiffness_n_per_m {
            // Scale the moments so that the load distribution along the face is kept.
            if avg.k0 > 0.0 {
                let f = k / avg.k0;
                avg.k0 *= f;
                avg.k1 *= f;
                avg.k2 *= f;
                avg.e0 *= f;
                avg.e1 *= f;
            } else {
                avg = MeshAverage::constant(k);
            }
        }
        Self::with_average(params, geometry, avg)
    }

    /// Assembles the model with given mesh averages.
    pub fn with_average(
        params: &DynamicsParams,
        geometry: PairGeometry,
        avg: MeshAverage,
    ) -> Result<Self> {
        params.validate()?;
        geometry.validate()?;
        use dof::*;
        let bodies = Bodies::new(params, &geometry);
        let mut mass = [0.0; N];
        mass[XG] = bodies.gear_mass_kg;
        mass[YG] = bodies.gear_mass_kg;
        mass[ZG] = bodies.gear_mass_kg;
        mass[XP] = bodies.pinion_mass_kg;
        mass[YP] = bodies.pinion_mass_kg;
        mass[ZP] = bodies.pinion_mass_kg;
        mass[TG] = bodies.gear_inertia_kg_m2;
        mass[TP] = bodies.pinion_inertia_kg_m2;
        mass[TB] = bodies.brake_inertia_kg_m2;
        mass[PHG] = bodies.gear_tilt_inertia_kg_m2;
        mass[PSG] = bodies.gear_tilt_inertia_kg_m2;
        mass[PHP] = bodies.pinion_tilt_inertia_kg_m2;
        mass[PSP] = bodies.pinion_tilt_inertia_kg_m2;

        let mut k = [[0.0; N]; N];
        let kb = params.bearing_radial_stiffness_n_per_m;
        let ka = params.bearing_axial_stiffness_n_per_m;
        let kt = params.tilt_stiffness_nm_per_rad;
        for i in [XG, YG, XP, YP] {
            k[i][i] = kb;
        }
        for i in [ZG, ZP] {
            k[i][i] = ka;
        }
        for i in [PHG, PHP, PSG, PSP] {
            k[i][i] = kt;
        }
        // Input shaft: the motor angle is prescribed, so the shaft grounds the pinion rotation
        // (the motor angle itself enters through the nominal kinematics).
        k[TP][TP] += bodies.input_shaft_stiffness_nm_per_rad;
        // Output shaft between the gear and the brake.
        let ko = bodies.output_shaft_stiffness_nm_per_rad;
        k[TG][TG] += ko;
        k[TB][TB] += ko;
        k[TG][TB] -= ko;
        k[TB][TG] -= ko;

        let (v0, w) = mesh_vectors(&geometry, params);
        let mut k_mean = k;
        for i in 0..N {
            for j in 0..N {
                k_mean[i][j] += avg.k0 * v0[i] * v0[j]
                    + avg.k1 * (v0[i] * w[j] + w[i] * v0[j])
                    + avg.k2 * w[i] * w[j];
            }
        }
        let modes = modes_of(&k_mean, &mass)?;
        let zeta = params.damping_ratio;
        let mut c = [[0.0; N]; N];
        for (f, phi) in modes.frequencies_hz.iter().zip(&modes.shapes) {
            let cw = 2.0 * zeta * 2.0 * std::f64::consts::PI * f;
            for i in 0..N {
                let a = mass[i] * phi[i] * cw;
                for j in 0..N {
                    c[i][j] += a * phi[j] * mass[j];
                }
            }
        }
        Ok(Self {
            geometry,
            bodies,
            mass,
            k_const: k,
            v0,
            w,
            mesh_average: avg,
            k_mean,
            modes,
            damping: c,
            damping_ratio: zeta,
        })
    }

    /// Static deflection of the cycle-averaged system under brake torque `load_nm` and the
    /// mean profile-error force: K̄ u = F.
    pub fn static_deflection(&self, load_nm: f64) -> Result<[f64; N]> {
        let f = self.static_force(load_nm);
        linalg::solve(&self.k_mean, &f).ok_or(DynError::Singular("solving for the static preload"))
    }

    /// The constant generalized force: brake torque on θ_brake plus the mean error force of the
    /// averaged mesh (Σ k_j e_j v_j averaged).
    pub fn static_force(&self, load_nm: f64) -> [f64; N] {
        let mut f = [0.0; N];
        f[dof::TB] = -load_nm;
        for (i, fi) in f.iter_mut().enumerate() {
            *fi += self.mesh_average.e0 * self.v0[i] + self.mesh_average.e1 * self.w[i];
        }
        f
    }

    /// Mesh deflection at the face centre, v_0ᵀ u, m.
    pub fn mesh_deflection(&self, u: &[f64]) -> f64 {
        self.v0.iter().zip(u).map(|(a, b)| a * b).sum()
    }

    /// Nominal torque ratio check: the mesh force along the normal line of action that carries
    /// `load_nm` on the gear, T / (r_bg cos β_b), N.
    pub fn nominal_mesh_force(&self, load_nm: f64) -> f64 {
        load_nm / (self.geometry.base_radius_gear_m * self.geometry.base_helix_angle_rad.cos())
    }
}

/// The mesh vectors v_0 and w of the module documentation.
pub fn mesh_vectors(g: &PairGeometry, params: &DynamicsParams) -> ([f64; N], [f64; N]) {
    use dof::*;
    let gamma = params
        .line_of_action_from_vertical_deg
        .map_or(g.working_pressure_angle_rad, f64::to_radians);
    let (cb, sb) = (g.base_helix_angle_rad.cos(), g.base_helix_angle_rad.sin());
    let mut v0 = [0.0; N];
    let mut w = [0.0; N];
    v0[XP] = cb * gamma.sin();
    v0[YP] = cb * gamma.cos();
    v0[XG] = -v0[XP];
    v0[YG] = -v0[YP];
    v0[TP] = g.base_radius_pinion_m * cb;
    v0[TG] = -g.base_radius_gear_m * cb;
    v0[ZP] = sb;
    v0[ZG] = -sb;
    v0[PSP] = -g.pitch_radius_pinion_m * sb;
    v0[PSG] = -g.pitch_radius_gear_m * sb;
    w[PHP] = -cb;
    w[PHG] = cb;
    (v0, w)
}

/// Modes of (K, M) with diagonal M: the symmetric problem M^{-1/2} K M^{-1/2} (faer).
pub fn modes_of(k: &Mat13, mass: &[f64; N]) -> Result<Modes> {
    let a = faer::Mat::<f64>::from_fn(N, N, |i, j| k[i][j] / (mass[i] * mass[j]).sqrt());
    let evd = a
        .self_adjoint_eigen(faer::Side::Lower)
        .map_err(|e| DynError::Eigen(format!("{e:?}")))?;
    let s = evd.S().column_vector();
    let u = evd.U();
    let mut order: Vec<usize> = (0..N).collect();
    order.sort_by(|&i, &j| s[i].total_cmp(&s[j]));
    let mut freqs = Vec::with_capacity(N);
    let mut shapes = Vec::with_capacity(N);
    let mut dom = Vec::with_capacity(N);
    for (mi, &i) in order.iter().enumerate() {
        let lam = s[i];
        let mut phi = [0.0; N];
        let mut best = (0, 0.0);
        for r in 0..N {
            let vr = u[(r, i)];
            phi[r] = vr / mass[r].sqrt();
            if vr * vr > best.1 {
                best = (r, vr * vr);
            }
        }
        let scale = k.iter().flatten().fold(0.0_f64, |m, x| m.max(x.abs()))
            / mass.iter().fold(f64::INFINITY, |m, x| m.min(*x));
        if !(lam.is_finite() && lam > 1e-12 * scale) {
            return Err(DynError::Unstable {
                mode: mi,
                eigenvalue: lam,
                hint: hint_for(best.0),
            });
        }
        freqs.push(lam.sqrt() / (2.0 * std::f64::consts::PI));
        shapes.push(phi);
        dom.push(dof::NAMES[best.0]);
    }
    Ok(Modes {
        frequencies_hz: freqs,
        shapes,
        dominant_dof: dom,
    })
}

fn hint_for(d: usize) -> String {
    use dof::*;
    let s = match d {
        TG | TB => {
            "the mesh stiffness (mesh model / dynamics.mean_mesh_stiffness_n_per_m) and dynamics.output_shaft_stiffness_nm_per_rad"
        }
        TP => "dynamics.input_shaft_stiffness_nm_per_rad and the mesh stiffness",
        XG | YG | XP | YP => "dynamics.bearing_radial_stiffness_n_per_m",
        ZG | ZP => "dynamics.bearing_axial_stiffness_n_per_m",
        _ => "dynamics.tilt_stiffness_nm_per_rad",
    };
    format!("{s} (dominant DOF {})", dof::NAMES[d])
}

/// Problems of a built model that the parameter checks cannot see (currently none beyond
/// stability, which [`Model::new`] reports as [`DynError::Unstable`]).
pub fn sanity(model: &Model) -> Vec<Problem> {
    let mut p = Vec::new();
    for (i, m) in model.mass.iter().enumerate() {
        if !(m.is_finite() && *m > 0.0) {
            p.push(Problem::new(
                format!("mass.{}", dof::NAMES[i]),
                format!("must be > 0, got {m}"),
            ));
        }
    }
    p
}
