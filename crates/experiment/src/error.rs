//! The errors of gear-experiment: every variant names the file, key, case or state at fault.

use std::path::PathBuf;

/// One problem of a config or plan: the dotted key and what is wrong with it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    /// Dotted key (`campaign.speeds_rps[1]`, `sweep.simulation.snr_db`).
    pub key: String,
    /// What is wrong.
    pub message: String,
}

impl Problem {
    /// A problem of `key`.
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            message: message.into(),
        }
    }
}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.key, self.message)
    }
}

/// Everything that can go wrong in gear-experiment.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Reading, writing or creating a file or folder failed.
    #[error("{action} {}: {source}", path.display())]
    Io {
        /// What was being done (`reading`, `creating`, `renaming … to`).
        action: String,
        /// The path involved.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A TOML or JSON text could not be parsed.
    #[error("{origin}: {message}")]
    Parse {
        /// File name (or the embedded default's name).
        origin: String,
        /// The parser's message (with line, column and key).
        message: String,
    },
    /// A config or campaign plan has problems; every one is listed.
    #[error("{origin}: {} problem(s):\n{}", problems.len(), list(problems))]
    Config {
        /// File name (or the embedded default's name).
        origin: String,
        /// Every problem found.
        problems: Vec<Problem>,
    },
    /// A path derived from input would leave the output folder, or is not a usable name.
    #[error("refusing to write {}: {reason}", path.display())]
    UnsafePath {
        /// The offending path (or name).
        path: PathBuf,
        /// Why it is refused.
        reason: String,
    },
    /// A stored result or folder is damaged, foreign or inconsistent.
    #[error("{}: {message}", path.display())]
    Store {
        /// The file or folder.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// Something named (a state, a variant, a channel) does not exist.
    #[error("{what} {name:?} not found{hint}")]
    NotFound {
        /// What kind of thing (`fault state`, `variant`).
        what: String,
        /// The name asked for.
        name: String,
        /// A hint listing what exists (starts with `; ` or is empty).
        hint: String,
    },
    /// A bad argument or input value: the option, field or file at fault and what is wrong.
    #[error("{key}: {message}")]
    Input {
        /// The option, field or file (`--bandwidth-orders`, `--healthy`, `model … spread`).
        key: String,
        /// What is wrong.
        message: String,
    },
    /// An error of a lower crate, with what was being done.
    #[error("{context}: {source}")]
    Context {
        /// Where it happened (a file, a case key, a state).
        context: String,
        /// The underlying error.
        #[source]
        source: Box<Error>,
    },
    /// Geometry or fault catalogue (gear-geom).
    #[error(transparent)]
    Geom(#[from] gear_geom::GeomError),
    /// Mesh stiffness (mesh-stiffness).
    #[error(transparent)]
    Stiffness(#[from] mesh_stiffness::StiffnessError),
    /// Dynamic model and simulation (gear-dynamics).
    #[error(transparent)]
    Dynamics(#[from] gear_dynamics::DynError),
    /// Order tracking and file reading (order-tracking).
    #[error(transparent)]
    Tracking(#[from] order_tracking::Error),
    /// Features and health indicators (health-indicator).
    #[error(transparent)]
    Indicator(#[from] health_indicator::Error),
}

fn list(problems: &[Problem]) -> String {
    problems
        .iter()
        .map(|p| format!("  - {p}"))
        .collect::<Vec<_>>()
        .join("\n")
}

impl Error {
    /// This error with `context` in front (a file, a case key).
    pub fn context(self, context: impl Into<String>) -> Self {
        Error::Context {
            context: context.into(),
            source: Box::new(self),
        }
    }

    /// An I/O error while doing `action` on `path`.
    pub fn io(action: &str, path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            action: action.to_string(),
            path: path.into(),
            source,
        }
    }
}

/// Adds context to any result whose error converts into [`Error`].
pub trait ResultExt<T> {
    /// Prefixes the error with `context`.
    fn ctx(self, context: impl FnOnce() -> String) -> Result<T>;
}

impl<T, E: Into<Error>> ResultExt<T> for std::result::Result<T, E> {
    fn ctx(self, context: impl FnOnce() -> String) -> Result<T> {
        self.map_err(|e| e.into().context(context()))
    }
}

/// Result with [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
