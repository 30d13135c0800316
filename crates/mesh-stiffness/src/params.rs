//! The `[stiffness]` section of a model config and its checks.

use serde::{Deserialize, Serialize};

use crate::error::{Problem, Result, StiffnessError};

/// Which per-slice tooth-pair stiffness model a mesh uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SliceModelKind {
    /// Potential-energy method along the real tooth shape ([`crate::PemPairStiffness`]).
    #[default]
    Pem,
    /// The constant ISO 6336-1 method B stiffness ([`crate::IsoConstantStiffness`]).
    Iso6336,
}

/// How the profile errors of the slices in contact enter the mesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorCoupling {
    /// One mesh displacement excitation: the stiffness-weighted mean error of all slices in
    /// contact, `ē = Σ k_j e_j / Σ k_j`, given to every slice (the source group's formulation,
    /// docs/model.md, issue 3). Errors then modulate the mesh as a whole, without concentrating the
    /// load on the slices with the smallest gap.
    #[default]
    Equivalent,
    /// Each slice keeps its own separation `e_j` (local unilateral contact per slice). At light
    /// load, DIN-grade errors of several µm exceed the static deflection and most slices lift
    /// off.
    PerSlice,
}

/// Parameters of the mesh-stiffness model (the `[stiffness]` config section).
///
/// | key | default | valid |
/// | --- | --- | --- |
/// | `youngs_modulus_gpa` | 210 | > 0, finite |
/// | `poisson_ratio` | 0.3 | 0 ≤ ν < 0.5 |
/// | `slices` | 60 | 1 ..= 10 000 |
/// | `path_points` | 256 | 8 ..= 100 000 (tabulation points along the path of contact) |
/// | `mask_height_cells` | 100 | 2 ..= 10 000 (tooth-height cells of the damage mask) |
/// | `profile_errors` | true | DIN 3962 profile errors on/off |
/// | `pitch_errors` | true | single and cumulative pitch deviations (ISO 1328-1 / DIN 3962) on/off |
/// | `pitch_grade` | — | grade 1..=12 of the pitch deviations (absent: the gear section's `din_quality`) |
/// | `seed` | 1 | seed of the profile and pitch errors |
/// | `model` | `"pem"` | `"pem"` or `"iso6336"` |
/// | `error_coupling` | `"equivalent"` | `"equivalent"` (stiffness-weighted mean) or `"per_slice"` |
/// | `off_path_contact` | false | tip-corner contact before A / after E / on shortened teeth ([`crate::offpath`]) |
/// | `off_path_max_separation_um` | 40 | 0.1 ..= 1000: candidates up to this no-load separation |
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StiffnessParams {
    /// Young's modulus of both wheels, GPa.
    pub youngs_modulus_gpa: f64,
    /// Poisson's ratio of both wheels.
    pub poisson_ratio: f64,
    /// Number of slices N_s across the face width.
    pub slices: usize,
    /// Tabulation points of the per-slice stiffness along the path of contact.
    pub path_points: usize,
    /// Tooth-height cells of the damage-mask grid.
    pub mask_height_cells: usize,
    /// Include DIN 3962 profile errors (grade from the gear section).
    pub profile_errors: bool,
    /// Include single and cumulative pitch deviations f_pt, F_p per wheel ([`crate::PitchErrors`]).
    pub pitch_errors: bool,
    /// Quality grade of the pitch deviations, 1..=12 (`None`: the gear section's `din_quality`).
    pub pitch_grade: Option<u8>,
    /// Seed of the profile and pitch errors (ChaCha8): one seed is one manufactured gear pair.
    pub seed: u64,
    /// The per-slice stiffness model.
    pub model: SliceModelKind,
    /// How profile errors enter the mesh.
    pub error_coupling: ErrorCoupling,
    /// Contact off the theoretical path: each slice may carry load at a tip corner before the
    /// start and after the end of the path (and before the start of a shortened tooth) wherever
    /// the deflection closes the no-load separation there ([`crate::offpath`]). Off by default:
    /// it costs more than the 30 % of simulation time the model allows a default (docs/model.md).
    pub off_path_contact: bool,
    /// Off-path candidates are listed up to this no-load separation, µm (a deflection larger
    /// than it would be needed to close a farther one).
    pub off_path_max_separation_um: f64,
}

impl Default for StiffnessParams {
    fn default() -> Self {
        Self {
            youngs_modulus_gpa: 210.0,
            poisson_ratio: 0.3,
            slices: 60,
            path_points: 256,
            mask_height_cells: 100,
            profile_errors: true,
            pitch_errors: true,
            pitch_grade: None,
            seed: 1,
            model: SliceModelKind::Pem,
            error_coupling: ErrorCoupling::Equivalent,
            off_path_contact: false,
            off_path_max_separation_um: 40.0,
        }
    }
}

impl StiffnessParams {
    /// Young's modulus in Pa.
    pub fn youngs_modulus_pa(&self) -> f64 {
        self.youngs_modulus_gpa * 1e9
    }

    /// Checks every field and returns all problems at once.
    pub fn validate(&self) -> Result<()> {
        let mut p = Vec::new();
        let e = self.youngs_modulus_gpa;
        if !(e.is_finite() && e > 0.0) {
            p.push(Problem::new(
                "youngs_modulus_gpa",
                format!("must be finite and > 0, got {e}"),
            ));
        }
        let nu = self.poisson_ratio;
        if !(nu.is_finite() && (0.0..0.5).contains(&nu)) {
            p.push(Problem::new(
                "poisson_ratio",
                format!("must be finite and in [0, 0.5), got {nu}"),
            ));
        }
        if !(1..=10_000).contains(&self.slices) {
            p.push(Problem::new(
                "slices",
                format!("must be in 1..=10000, got {}", self.slices),
            ));
        }
        if !(8..=100_000).contains(&self.path_points) {
            p.push(Problem::new(
                "path_points",
                format!("must be in 8..=100000, got {}", self.path_points),
            ));
        }
        if !(2..=10_000).contains(&self.mask_height_cells) {
            p.push(Problem::new(
                "mask_height_cells",
                format!("must be in 2..=10000, got {}", self.mask_height_cells),
            ));
        }
        let g = self.off_path_max_separation_um;
        if !(g.is_finite() && (0.1..=1000.0).contains(&g)) {
            p.push(Problem::new(
                "off_path_max_separation_um",
                format!("must be in 0.1..=1000, got {g}"),
            ));
        }
        if let Some(g) = self.pitch_grade {
            if !(1..=12).contains(&g) {
                p.push(Problem::new(
                    "pitch_grade",
                    format!("must be a grade 1..=12, got {g}"),
                ));
            }
        }
        if p.is_empty() {
            Ok(())
        } else {
            Err(StiffnessError::Invalid(p))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        StiffnessParams::default().validate().unwrap();
    }

    #[test]
    fn validate_lists_every_problem() {
        let p = StiffnessParams {
            youngs_modulus_gpa: f64::NAN,
            poisson_ratio: 0.7,
            slices: 0,
            path_points: 2,
            mask_height_cells: 1,
            pitch_grade: Some(0),
            off_path_max_separation_um: f64::NAN,
            ..StiffnessParams::default()
        };
        match p.validate() {
            Err(StiffnessError::Invalid(v)) => {
                let fields: Vec<_> = v.iter().map(|x| x.field.as_str()).collect();
                assert_eq!(
                    fields,
                    [
                        "youngs_modulus_gpa",
                        "poisson_ratio",
                        "slices",
                        "path_points",
                        "mask_height_cells",
                        "off_path_max_separation_um",
                        "pitch_grade"
                    ]
                );
            }
            other => panic!("expected Invalid, got {other:?}"),
        }
    }

    #[test]
    fn unknown_keys_are_rejected_and_missing_keys_default() {
        let ok: StiffnessParams = toml::from_str("slices = 30\nmodel = \"iso6336\"").unwrap();
        assert_eq!(ok.slices, 30);
        assert_eq!(ok.model, SliceModelKind::Iso6336);
        assert_eq!(ok.poisson_ratio, 0.3);
        assert!(toml::from_str::<StiffnessParams>("slice = 30").is_err());
    }
}
