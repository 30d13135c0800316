//! # mesh-stiffness
//!
//! Time-varying gear mesh stiffness (GMS) of a helical or spur pair by the multi-slice
//! potential-energy method, with the breakage fault layer and the profile-error excitation.
//!
//! This crate owns: the per-unit-width tooth-pair stiffness along the contact path (bending,
//! shear, axial compression, Hertzian contact, fillet foundation), the multi-slice summation over
//! the contact lines in the plane of action, the damage-mask fault layer, profile errors by DIN
//! 3962 grade, and the [`MeshModel`] seam that the dynamics calls on its hot path.
//!
//! ## The mesh position
//! Everything is a function of the *mesh position* `s`, measured in mesh cycles of the nominal
//! (rigid-body) kinematics: `s = z_pinion · θ_pinion / (2π)`. One mesh cycle is one base pitch of
//! travel along the line of action; one revolution of the gear is `z_gear` mesh cycles.

//!
//! ## Layers
//! - [`SliceStiffness`]: stiffness of one tooth pair per unit width along the path of contact
//!   ([`PemPairStiffness`] by the potential-energy method, [`IsoConstantStiffness`]);
//! - [`iso6336`]: the ISO 6336-1 method B estimate (the independent check);
//! - [`din3962`]: profile errors by quality grade from a seed;
//! - [`TabulatedMesh`]: the multi-slice mesh with the fault layer and profile errors, tabulated
//!   once, behind the [`MeshModel`] seam;
//! - [`StiffnessParams`]: the `[stiffness]` config section.
//!
//! ## Example
//! ```
//! use gear_geom::{FaultCatalogue, GearPairParams};
//! use mesh_stiffness::{MeshModel, StiffnessParams, TabulatedMesh};
//!
//! let pair = GearPairParams::paper_rig().check()?;
//! let catalogue = FaultCatalogue::embedded()?;
//! let bt3 = catalogue.get("BT3").ok_or("no BT3")?;
//! let mesh = TabulatedMesh::new(&pair, &StiffnessParams::default(), bt3)?;
//! let mut contacts = Vec::new();
//! mesh.contacts(1.25, &mut contacts); // s = 1.25 mesh cycles: the broken tooth is in mesh
//! let k: f64 = contacts.iter().map(|c| c.stiffness_n_per_m).sum();
//! assert!((k - mesh.stiffness(1.25)).abs() < 1e-6 * k);
//! assert!(k < TabulatedMesh::healthy(&pair, &StiffnessParams::default())?.stiffness(1.25));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## Modelling choices
//! - Slices are transverse sections (spur pairs) of width Δb = b / N_s; a slice's stiffness is
//!   Δb times the per-width potential-energy stiffness of the transverse tooth pair, E as given
//!   (no plane-strain correction).
//! - Sainsot's S_f = 2 r_f θ_f uses the root chord between the fillet–root-circle junctions of
//!   the rack-cut tooth ([`pem::rack_root_half_angle`]); the beam itself is the involute above
//!   the base circle and a radial line below it (Chen & Shao 2011).
//! - With these choices the spur 18/35 rig (m 3, b 30) has a mean GMS of 4.66e8 N/m (published
//!   PEM 4.4e8–4.8e8, ISO 6336 5.39e8) and the paper's helical rig 4.44e8 N/m (ISO 4.86e8).

pub mod din3962;
pub mod error;
pub mod iso6336;
pub mod mesh;
pub mod offpath;
pub mod params;
pub mod pem;
pub mod piecewise;
mod quad;
pub mod slice;

pub use din3962::{DinTolerances, PitchErrors, PitchTolerances, ProfileErrors};
pub use error::{Problem, Result, StiffnessError};
pub use iso6336::{IsoEstimate, IsoInput};
pub use mesh::{FaultSpec, MeshState, TabulatedMesh, iso_estimate};
pub use params::{ErrorCoupling, SliceModelKind, StiffnessParams};
pub use pem::{LineOfAction, Material, PemPairStiffness, ToothCompliance, ToothSection};
pub use slice::{IsoConstantStiffness, SliceStiffness};

/// One slice of one tooth pair that is in contact at a given mesh position.
///
/// The dynamics forms the slice's mesh deflection along the normal line of action at axial
/// position `z_m` and adds `stiffness_n_per_m · max(δ − error_m, 0)` to the mesh force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SliceContact {
    /// Stiffness of this slice (already multiplied by the damage mask), N/m.
    pub stiffness_n_per_m: f64,
    /// Axial position of the slice along the face width, measured from the face centre, m.
    pub z_m: f64,
    /// Profile-error (composite) separation of this slice's contact, along the line of action, m.
    /// For an off-path candidate: its whole no-load separation (tip-corner gap included).
    pub error_m: f64,
    /// A candidate contact off the path of contact (a tip corner, [`offpath`]): it carries load
    /// only while closed, and counts in the GMS only then; it is not part of
    /// [`MeshModel::moments`].
    pub off_path: bool,
}

/// Stiffness-weighted sums over the slices in contact at one mesh position: all a dynamic model
/// needs while every slice is closed (the mesh force is then linear in the deflections,
/// F₀ = k d₀ + kz d₁ − ke, F₁ = kz d₀ + kzz d₁ − kze), plus the bounds that tell whether every
/// slice is closed: slice j is closed when d₀ + z_j d₁ − e_j > 0, which holds for all j when
/// d₀ − e_max + min(z_min d₁, z_max d₁) > 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshMoments {
    /// Σ k_j, N/m (the GMS).
    pub k: f64,
    /// Σ k_j z_j, N.
    pub kz: f64,
    /// Σ k_j z_j², N·m.
    pub kzz: f64,
    /// Σ k_j e_j, N.
    pub ke: f64,
    /// Σ k_j z_j e_j, N·m.
    pub kze: f64,
    /// Smallest z_j in contact, m (+∞ with no contact).
    pub z_min: f64,
    /// Largest z_j in contact, m (−∞ with no contact).
    pub z_max: f64,
    /// Largest e_j in contact, m.
    pub e_max: f64,
}

impl Default for MeshMoments {
    fn default() -> Self {
        Self {
            k: 0.0,
            kz: 0.0,
            kzz: 0.0,
            ke: 0.0,
            kze: 0.0,
            z_min: f64::INFINITY,
            z_max: f64::NEG_INFINITY,
            e_max: f64::NEG_INFINITY,
        }
    }
}

impl MeshMoments {
    /// Adds one slice contact.
    #[inline]
    pub fn add(&mut self, k: f64, z: f64, e: f64) {
        let kz = k * z;
        self.k += k;
        self.kz += kz;
        self.kzz += kz * z;
        self.ke += k * e;
        self.kze += kz * e;
        self.e_max = self.e_max.max(e);
    }

    /// The moments of a list of contacts (the off-path candidates are not part of them).
    pub fn from_contacts(contacts: &[SliceContact]) -> Self {
        let mut m = Self::default();
        for c in contacts.iter().filter(|c| !c.off_path) {
            m.add(c.stiffness_n_per_m, c.z_m, c.error_m);
            m.z_min = m.z_min.min(c.z_m);
            m.z_max = m.z_max.max(c.z_m);
        }
        m
    }

    /// True when every slice is certainly closed at deflections (d₀, d₁) (see the type's
    /// documentation; always true with nothing in contact).
    #[inline]
    pub fn all_closed(&self, d0: f64, d1: f64) -> bool {
        self.z_min > self.z_max || d0 - self.e_max + (self.z_min * d1).min(self.z_max * d1) > 0.0
    }
}

/// The seam between the mesh model and the dynamics: what is in contact at mesh position `s`.
///
/// Implementations tabulate whatever is expensive once; `contacts` is called on the solver's
/// hot path (millions of times per simulated record) and must not allocate once `out` has grown.
pub trait MeshModel: Send + Sync {
    /// A short name for logs and metadata.
    fn name(&self) -> &str;

    /// Clears `out` and fills it with every slice in contact at mesh position `s` (mesh cycles).
    fn contacts(&self, s: f64, out: &mut Vec<SliceContact>);

    /// Total mesh stiffness at `s`, N/m (the sum of the slice stiffnesses in contact).
    fn stiffness(&self, s: f64) -> f64 {
        let mut buf = Vec::new();
        self.contacts(s, &mut buf);
        buf.iter().map(|c| c.stiffness_n_per_m).sum()
    }

    /// Number of mesh cycles after which the model repeats exactly (for example `z_gear` for a
    /// single faulty gear tooth and no profile errors, or lcm(z_pinion, z_gear) with errors).
    fn period_cycles(&self) -> f64;

    /// The moments of the contacts at `s` in one pass, when the model has such a fast path
    /// (`None`: the caller sums [`MeshModel::contacts`] itself). Must equal
    /// `MeshMoments::from_contacts` of `contacts(s)` up to rounding.
    fn moments(&self, s: f64) -> Option<MeshMoments> {
        let _ = s;
        None
    }

    /// [`MeshModel::moments`] at `s`, and in `out` the off-path candidate contacts at `s` (tip
    /// corners that may close under load, flagged [`SliceContact::off_path`], with their whole
    /// no-load separation in `error_m`, the error coupling applied); they are not part of the
    /// moments. Default: no candidates.
    fn moments_and_off_path(&self, s: f64, out: &mut Vec<SliceContact>) -> Option<MeshMoments> {
        out.clear();
        self.moments(s)
    }

    /// An upper bound on |z| of every contact and candidate the model lists, m (∞: unknown), so
    /// that d₀ + |d₁| · this bounds every slice's deflection d₀ + z d₁.
    fn max_abs_z_m(&self) -> f64 {
        f64::INFINITY
    }

    /// The off-path candidates at `s` of [`MeshModel::moments_and_off_path`] (`m`: the moments
    /// at `s`) whose whole no-load separation is below `reach_m`, in the same order: a candidate
    /// closes only where the deflection exceeds its separation, so while every deflection stays
    /// below the reach the short list closes exactly the candidates the whole list would.
    /// Clears `out` first; returns the reach up to which the list is complete (∞: it holds
    /// every candidate). Default: every candidate, ∞.
    fn off_path_below(
        &self,
        s: f64,
        m: &MeshMoments,
        reach_m: f64,
        out: &mut Vec<SliceContact>,
    ) -> f64 {
        let _ = (m, reach_m);
        self.moments_and_off_path(s, out);
        f64::INFINITY
    }

    /// Mesh positions in `[s0, s1)` where the stiffness jumps strongly (a fault entering or
    /// leaving contact), so that an adaptive solver can stop on them. Default: none.
    fn discontinuities(&self, s0: f64, s1: f64) -> Vec<f64> {
        let _ = (s0, s1);
        Vec::new()
    }
}

/// A mesh of constant stiffness concentrated at the face centre: the cycle-averaged mesh of
/// linear analyses (modes, static deflection checks).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstantMesh {
    /// Mesh stiffness, N/m.
    pub stiffness_n_per_m: f64,
}

impl MeshModel for ConstantMesh {
    fn name(&self) -> &str {
        "constant"
    }

    fn contacts(&self, _s: f64, out: &mut Vec<SliceContact>) {
        out.clear();
        out.push(SliceContact {
            stiffness_n_per_m: self.stiffness_n_per_m,
            z_m: 0.0,
            error_m: 0.0,
            off_path: false,
        });
    }

    fn stiffness(&self, _s: f64) -> f64 {
        self.stiffness_n_per_m
    }

    fn period_cycles(&self) -> f64 {
        1.0
    }
}

/// Version of this crate (recorded in run logs and fitted models).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_mesh_reports_one_contact_of_its_stiffness() {
        let m = ConstantMesh {
            stiffness_n_per_m: 3.0e8,
        };
        let mut out = vec![SliceContact {
            stiffness_n_per_m: 1.0,
            z_m: 1.0,
            error_m: 1.0,
            off_path: false,
        }];
        m.contacts(12.3, &mut out);
        assert_eq!(out.len(), 1);
        assert_eq!(out[0].stiffness_n_per_m, 3.0e8);
        assert_eq!(m.stiffness(0.7), 3.0e8);
    }
}
