//! # gearlab-python
//!
//! The compiled half of the `gearlab` Python package (`gearlab._gearlab`): NumPy arrays in and
//! out, float64, SI units, over the library crates (not the binary). The pure-Rust core —
//! [`chain`] (config → simulated record, mesh stiffness), [`signal`] (pulses, speed, synchronous
//! averages, condition metrics on arrays) and [`health`] (model files as `gearlab fit` and
//! `gearlab score` use them) — builds and tests without Python; the PyO3 module on top of it is
//! behind the `extension-module` feature, which maturin turns on (see `pyproject.toml`).

pub mod chain;
pub mod error;
pub mod health;
pub mod signal;

#[cfg(feature = "extension-module")]
mod py;

pub use error::{Error, Result};
