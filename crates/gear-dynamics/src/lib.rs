//! # gear-dynamics
//!
//! The lumped-parameter nonlinear dynamic model of a helical gear pair (13 degrees of freedom),
//! driven by the time-varying mesh stiffness of `mesh-stiffness`.
//!
//! This crate owns: mass, stiffness and damping assembly ([`model`]), modal analysis of the
//! cycle-averaged system (faer), numerical integration ([`solve`]: by default the modal
//! exponential integrator of [`modal`], exact for the averaged linear system and implicit in
//! the time-varying unilateral mesh, > 10× faster than real time on the paper's rig; diffsol's
//! tsit45 and bdf and a fixed-step RK4 as independent references), the prescribed motor drive
//! ([`drive`]), and the simulated sensor record (accelerations, tachometer, metadata;
//! [`record`]).
//!
//! The model (docs/model.md, reference values; Dadon et al. 2018, Cohen et al. 2024): M ü + C u̇ + K(θ) u = F_ex with
//! u = [x_g, y_g, x_p, y_p, θ_g, θ_p, θ_brake, z_g, z_p, φ_g, φ_p, ψ_g, ψ_p]. The mesh enters slice
//! by slice through the [`mesh_stiffness::MeshModel`] seam: slice j at axial position z_j has
//! the mesh vector v_j = v_0 + z_j w and adds the unilateral force k_j max(v_jᵀ u − e_j, 0) along
//! v_j, so the work per right-hand side is two dot products and a loop over the slices.
//!
//! ```
//! use gear_dynamics::{DynamicsParams, Model, PairGeometry};
//! use mesh_stiffness::ConstantMesh;
//! let g = PairGeometry::standard(18, 35, 3e-3, 20f64.to_radians(), 0.0, 0.03).unwrap();
//! let m = Model::new(&DynamicsParams::default(), g, &ConstantMesh { stiffness_n_per_m: 4.6e8 }).unwrap();
//! assert_eq!(m.modes.frequencies_hz.len(), 13);
//! ```

// Index loops over the 13 DOFs read like the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod drive;
pub mod error;
pub mod geometry;
pub mod linalg;
pub mod meshes;
pub mod modal;
pub mod model;
pub mod params;
pub mod record;
pub mod sensor;
pub mod solve;

pub use error::{DynError, Problem, Result};
pub use geometry::PairGeometry;
pub use model::{Bodies, MeshAverage, Model, Modes};
pub use params::{DynamicsParams, Shaft, SimulationParams, SolverKind};
pub use record::{Record, RecordMeta, RunInfo, SensorChannel, simulate};
pub use sensor::{PathMode, ShaftTone, TransmissionParams};

/// Version of this crate (recorded in run logs and fitted models).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
