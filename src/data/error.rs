use std::path::PathBuf;

/// Problems with a battery-cell file, each naming the file and, where it applies, the step.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    #[error("{}: file not found; check the path (paths are relative to the current folder)", path.display())]
    Missing { path: PathBuf },
    #[error("{}: cannot read: {reason}", path.display())]
    Unreadable { path: PathBuf, reason: String },
    #[error(
        "{}: not a readable MAT file ({reason}); v2g reads MATLAB v5/v7 MAT files in NASA's Randomized Battery Usage layout",
        path.display()
    )]
    NotMat { path: PathBuf, reason: String },
    #[error(
        "{}: {what}; expected NASA's layout: a struct variable `data` whose field `step` is a struct array with fields comment, type, relativeTime, time, voltage, current, temperature",
        path.display()
    )]
    Layout { path: PathBuf, what: String },
    #[error("{}: step {step} (0-based): {problem}", path.display())]
    Step {
        path: PathBuf,
        step: usize,
        problem: String,
    },
    #[error(
        "{}: {found} reference discharge(s) (steps with comment \"reference discharge\"), at least 3 are needed to measure capacity fade",
        path.display()
    )]
    TooFewReferences { path: PathBuf, found: usize },
    #[error("{}: {problem}", path.display())]
    Table { path: PathBuf, problem: String },
}
