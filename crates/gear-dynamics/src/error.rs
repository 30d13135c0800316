//! Errors of the dynamic model.

/// One problem found while checking parameters (the field and what is wrong): the same type
/// as gear-geom's, so every physics crate reports problems alike.
pub use gear_geom::Problem;
use gear_geom::error::join_problems as join;

/// Everything that can go wrong in `gear-dynamics`.
#[derive(Debug, thiserror::Error)]
pub enum DynError {
    /// Invalid parameters; every problem found is listed.
    #[error("invalid dynamics parameters: {}", join(.0))]
    Invalid(Vec<Problem>),
    /// The assembled cycle-averaged system is not positive definite (unstable or unconstrained).
    #[error(
        "unstable system: eigenvalue {eigenvalue:.4e} (rad²/s²) of mode {mode} is not positive; check {hint}"
    )]
    Unstable {
        /// Index of the offending mode (ascending).
        mode: usize,
        /// The eigenvalue ω² found.
        eigenvalue: f64,
        /// The keys most likely responsible.
        hint: String,
    },
    /// The eigen-decomposition failed.
    #[error("eigen-decomposition of the cycle-averaged system failed: {0}")]
    Eigen(String),
    /// A linear system was singular.
    #[error("singular matrix while {0}")]
    Singular(&'static str),
    /// The ODE solver failed at `time_s`.
    #[error("solver {solver} failed at t = {time_s:.6} s: {message}")]
    Solver {
        /// Solver name.
        solver: String,
        /// Simulation time of the failure, s.
        time_s: f64,
        /// The solver's message.
        message: String,
    },
    /// The state became non-finite.
    #[error("non-finite {what} at t = {time_s:.6} s")]
    NonFinite {
        /// What became non-finite.
        what: &'static str,
        /// Simulation time, s.
        time_s: f64,
    },
    /// A measured FRF file of the transmission path is malformed or does not fit the record.
    #[error("{origin}{}: {message}", line.map(|l| format!(", line {l}")).unwrap_or_default())]
    Frf {
        /// The file (as named in the config).
        origin: String,
        /// 1-based line of the problem, if it is on one line.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },
    /// The mesh model reported a non-finite or negative slice contact.
    #[error("mesh model {mesh}: invalid slice contact at s = {s} cycles: {message}")]
    Mesh {
        /// Mesh model name.
        mesh: String,
        /// Mesh position, cycles.
        s: f64,
        /// What is wrong.
        message: String,
    },
}

/// Result type of this crate.
pub type Result<T> = std::result::Result<T, DynError>;
