//! Shared scaffolding of the integration tests.

pub mod synthetic;
