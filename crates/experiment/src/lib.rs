//! # gear-experiment
//!
//! The glue of gearlab as a library, between the physics and detector crates and the
//! `gearlab` binary (or a Python binding, or a user's own Rust program). It owns:
//!
//! - **model configs** ([`config`]): the TOML file with one section per crate, loaded with
//!   its fault catalogue (`catalogue = "faults.toml"`, relative to the config) into a
//!   [`LoadedModel`]; every problem is listed with its key;
//! - the **scenario** ([`Scenario`]): one resolved model, and the one place where the chain
//!   health state → mesh → 13-DOF model → record is written;
//! - the **signal path** from a simulated record to features ([`signal`]), with the one
//!   bandwidth rule, and the bridge from a record to an order-tracking measurement
//!   ([`bridge`]);
//! - **campaigns** ([`campaign`]): plan (arithmetic, any size), run (parallel, resumable,
//!   sharded, locked, checksummed), and the streamed evaluation;
//! - the **bounds** of one simulated record ([`bounds`]: samples, integrator steps, gearmesh
//!   and tachometer against the Nyquist frequency), checked before any work starts;
//! - **health models on measured files** ([`health`]): the analysis, fit, score and
//!   per-recording diagnosis of `gearlab fit`/`score` and of the Python `HealthModel`, one
//!   implementation;
//! - the **file-level evaluation of a labelled manifest** ([`file_eval`]): `gearlab evaluate
//!   --manifest` and the Python `evaluate_manifest`, checked before any file is read;
//! - the one module every write goes through ([`write`](mod@write)): confined below the
//!   output folder, exclusive temporary file then rename, cleaned up on error.
//!
//! Errors are typed ([`Error`]); nothing here prints.
//!
//! ```no_run
//! use gear_experiment::{Scenario, scenario::RunSpec};
//! # fn main() -> gear_experiment::Result<()> {
//! let sc = Scenario::load(None, None)?; // the paper's helical rig, shipped catalogue
//! let sim = sc.simulation(&RunSpec { speed_rps: Some(30.0), duration_s: Some(0.5), ..RunSpec::default() })?;
//! let rec = sc.simulate("BT3", &sim, "example")?;
//! println!("{} samples at {} Hz", rec.len(), rec.fs_hz);
//! # Ok(()) }
//! ```

pub mod bounds;
pub mod bridge;
pub mod campaign;
pub mod config;
pub mod error;
pub mod file_eval;
pub mod hash;
pub mod health;
pub mod scenario;
pub mod signal;
pub mod write;

pub use config::{CatalogueSource, LoadedModel, ModelConfig};
pub use error::{Error, Problem, Result};
pub use scenario::{RunSpec, Scenario};
pub use write::OutDir;

/// Version of this crate.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
