//! Errors of the health-indicator crate.

/// One problem found by a parameter check: the field and what is wrong with it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParamProblem {
    /// Name of the offending field.
    pub field: &'static str,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for ParamProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.field, self.message)
    }
}

fn join(problems: &[ParamProblem]) -> String {
    problems
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("; ")
}

/// Everything that can go wrong between a synchronous average and a health indicator.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A spectrum or signal operation of order-tracking failed.
    #[error(transparent)]
    Signal(#[from] order_tracking::Error),
    /// Parameters failed their check; every problem is listed.
    #[error("invalid parameters: {}", join(.0))]
    InvalidParams(Vec<ParamProblem>),
    /// A signal is unusable (too short, constant, wrong length, …).
    #[error("invalid signal: {0}")]
    InvalidSignal(String),
    /// A feature value is NaN or infinite.
    #[error("non-finite feature `{feature}` = {value} in record {record}")]
    NonFiniteFeature {
        /// Feature name.
        feature: String,
        /// Its value.
        value: f64,
        /// Index of the record (0 when scoring a single record).
        record: usize,
    },
    /// Too few records to estimate a mean and a spread.
    #[error("{what}: {n} records, need at least {min}")]
    TooFewRecords {
        /// What was being estimated.
        what: &'static str,
        /// Records given.
        n: usize,
        /// Records needed.
        min: usize,
    },
    /// A feature (or the calibration HI) has no spread on the training set.
    #[error("zero variance of `{feature}` on the training set (every value {value})")]
    ZeroVariance {
        /// Feature name (or `calibration HI`).
        feature: String,
        /// The constant value.
        value: f64,
    },
    /// A record's features do not match the model's (other names or order).
    #[error("feature mismatch: model expects `{expected}`, record has `{found}`")]
    FeatureMismatch {
        /// Name the model expects.
        expected: String,
        /// Name found in the record (or `<missing>`).
        found: String,
    },
    /// The records or the model belong to another gear.
    #[error("wrong gear: model fitted for {expected}, record is {found}")]
    WrongGear {
        /// The model's gear.
        expected: Box<crate::features::GearRef>,
        /// The record's gear.
        found: Box<crate::features::GearRef>,
    },
    /// Records computed with other feature parameters than the model.
    #[error("feature parameters differ: model {expected}, record {found}")]
    ParamsMismatch {
        /// The model's parameters (JSON).
        expected: String,
        /// The record's parameters (JSON).
        found: String,
    },
    /// A model file is not valid JSON or not a consistent model.
    #[error("corrupt model{}: {reason}", origin.as_ref().map(|o| format!(" {o}")).unwrap_or_default())]
    CorruptModel {
        /// Where it came from (file name), when known.
        origin: Option<String>,
        /// What is wrong.
        reason: String,
    },
    /// A model file of another format version.
    #[error(
        "model format version {found}, this build reads versions 1..={expected}; refit the model \
         with this build's `gearlab fit`"
    )]
    ModelVersion {
        /// Version in the file.
        found: u64,
        /// Version this build writes and reads.
        expected: u64,
    },
    /// A manifest (CSV of files and their operating conditions) is malformed.
    #[error("manifest row {row}, column `{column}`: {message}")]
    Manifest {
        /// 1-based line of the manifest (the header is line 1).
        row: usize,
        /// Column name (or `header`).
        column: String,
        /// What is wrong.
        message: String,
    },
    /// A file's operating-condition label has no healthy reference in the model.
    #[error("condition `{label}` has no healthy reference in the model (known: {known})")]
    UnknownCondition {
        /// The label asked for.
        label: String,
        /// The labels the model knows, comma separated.
        known: String,
    },
    /// Fitting one model of a set failed: which shaft, gear, HI and references, then why.
    #[error("{context}: {source}")]
    Fitting {
        /// Shaft, gear, HI and each reference with its files and block counts.
        context: String,
        /// The failure.
        source: Box<Error>,
    },
    /// No model in a set matches the requested gear or HI.
    #[error("no model for {0}")]
    NoModel(String),
    /// Reading or writing a model file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, Error>;
