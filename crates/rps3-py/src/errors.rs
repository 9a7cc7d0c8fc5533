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

create_exception!(
    _rps3,
    GcodeError,
    Rps3Error,
    "A bad G-code program: .line and .column (1-based) say where."
);

/// The Python exception for a bad program, with `line` and `column` set.
pub fn gcode_err(py: pyo3::Python<'_>, error: rps3_core::gcode::GcodeError) -> PyErr {
    use pyo3::types::PyAnyMethods;
    let err = GcodeError::new_err(error.to_string());
    let value = err.value(py);
    let _ = value.setattr("line", error.line);
    let _ = value.setattr("column", error.column);
    err
}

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
