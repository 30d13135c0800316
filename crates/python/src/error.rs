//! The one error type of the bindings' core: the library crates' errors, unchanged, plus the
//! few checks the bindings make themselves. [`Error::is_io`] decides `OSError` vs `ValueError`
//! on the Python side.

/// Everything that can go wrong in a binding call.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Order tracking (reading files, pulses, resampling, averaging, signals).
    #[error(transparent)]
    Signal(#[from] order_tracking::Error),
    /// Features, health indicators, model files.
    #[error(transparent)]
    Health(#[from] health_indicator::Error),
    /// Gear geometry and the fault catalogue.
    #[error(transparent)]
    Geometry(#[from] gear_geom::GeomError),
    /// Mesh stiffness.
    #[error(transparent)]
    Stiffness(#[from] mesh_stiffness::StiffnessError),
    /// The dynamic model and its solver.
    #[error(transparent)]
    Dynamics(#[from] gear_dynamics::DynError),
    /// Configs, catalogues and the simulation chain (gear-experiment).
    #[error(transparent)]
    Experiment(#[from] gear_experiment::Error),
    /// Reading or writing a file.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// An argument or a config value the bindings check themselves.
    #[error("{0}")]
    Invalid(String),
    /// An error with what was being done when it happened.
    #[error("{context}: {source}")]
    Context {
        /// What was being done (e.g. the file and shaft).
        context: String,
        /// The error.
        source: Box<Error>,
    },
}

impl Error {
    /// True when an operating-system I/O error is anywhere in the chain (→ `OSError`).
    pub fn is_io(&self) -> bool {
        let mut cur: Option<&(dyn std::error::Error + 'static)> = Some(self);
        while let Some(e) = cur {
            if e.is::<std::io::Error>() {
                return true;
            }
            cur = e.source();
        }
        false
    }

    /// Wraps the error with what was being done.
    pub fn context(self, context: impl Into<String>) -> Self {
        Error::Context {
            context: context.into(),
            source: Box::new(self),
        }
    }
}

/// Result of the bindings' core.
pub type Result<T> = std::result::Result<T, Error>;

/// Adds context to a result's error.
pub trait Context<T> {
    /// Wraps the error (if any) with `f()`.
    fn context_with(self, f: impl FnOnce() -> String) -> Result<T>;
}

impl<T, E: Into<Error>> Context<T> for std::result::Result<T, E> {
    fn context_with(self, f: impl FnOnce() -> String) -> Result<T> {
        self.map_err(|e| e.into().context(f()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn io_errors_are_found_through_wrappers() {
        // Reference: a file that cannot exist gives an OS error inside order-tracking's error.
        let rig = order_tracking::Rig::from_toml_str(
            std::path::Path::new("inline.toml"),
            "name = \"r\"\nsample_rate_hz = 1000.0\n[channels]\nx = 0\ntach = 1\n\
             [tach]\nchannel = \"tach\"\npulses_per_rev = 1\nshaft = \"s\"\n\
             [shafts.s]\nratio_to_tach = 1.0\ngear_teeth = [10]\n",
        )
        .unwrap();
        let e: Error = order_tracking::read_measurement("/nonexistent/dir/x.txt", &rig)
            .unwrap_err()
            .into();
        assert!(e.is_io(), "{e}");
        assert!(e.to_string().contains("/nonexistent/dir/x.txt"), "{e}");
        let wrapped = e.context("reading the healthy files");
        assert!(wrapped.is_io());
        assert!(
            wrapped
                .to_string()
                .starts_with("reading the healthy files: ")
        );
        assert!(!Error::Invalid("bad".into()).is_io());
    }
}
