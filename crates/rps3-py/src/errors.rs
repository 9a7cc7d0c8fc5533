//! Exception mapping: every core error becomes one of the package's
//! exceptions, with the core's message (which names the leg, limit,
//! coordinate or input at fault).

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::PyErr;
use rps3_core::Error;

create_exception!(
    _rps3,
    Rps3Error,
    PyValueError,
    "Base class of every rps3 error (a ValueError)."
);
create_exception!(
    _rps3,
    LimitError,
    Rps3Error,
    "A pose or leg length outside the stroke or workspace limits."
);
create_exception!(
    _rps3,
    SingularError,
    Rps3Error,
    "A singular (or too ill-conditioned) configuration."
);
create_exception!(
    _rps3,
    ConvergenceError,
    Rps3Error,
    "Forward kinematics diverged or did not converge."
);

/// The Python exception for a core error, with `context` (e.g. "pose 3") prefixed.
pub fn to_py(error: Error, context: Option<&str>) -> PyErr {
    let message = match context {
        Some(c) => format!("{c}: {error}"),
        None => error.to_string(),
    };
    match error {
        Error::StrokeLimit { .. } | Error::WorkspaceLimit { .. } => LimitError::new_err(message),
        Error::Singular { .. } => SingularError::new_err(message),
        Error::Diverged { .. } | Error::NotConverged { .. } => ConvergenceError::new_err(message),
        _ => Rps3Error::new_err(message),
    }
}

/// `to_py` without context, for `map_err`.
pub fn py_err(error: Error) -> PyErr {
    to_py(error, None)
}
