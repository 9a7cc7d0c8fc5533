//! Exception mapping: every core error becomes one of the package's
//! exceptions, with the core's message (which names the leg, limit,
//! coordinate or input at fault).

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyType;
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
    ArgumentError,
    Rps3Error,
    "A bad argument — wrong shape, unknown name, out of range, or beyond the \
     physical scale (rps3_core::bounds); the message names it."
);
create_exception!(
    _rps3,
    ResourceLimitError,
    Rps3Error,
    "A call would exceed rps3.limits (cycles, samples, grid points) or the \
     memory they imply; the message names the limit and how to raise it."
);

create_exception!(
    _rps3,
    GcodeError,
    Rps3Error,
    "A bad G-code program: .line and .column (1-based) say where."
);

/// The Python exception for a bad program, with `line` and `column` set.
pub fn gcode_err(py: pyo3::Python<'_>, error: rps3_sim::gcode::GcodeError) -> PyErr {
    use pyo3::types::PyAnyMethods;
    if let rps3_sim::gcode::GcodeErrorKind::Limit(Error::BufferTooSmall { .. }) = error.kind {
        return ResourceLimitError::new_err(format!(
            "{error} (raise rps3.limits.max_samples or the sample period)"
        ));
    }
    let err = GcodeError::new_err(error.to_string());
    let value = err.value(py);
    let _ = value.setattr("line", error.line);
    let _ = value.setattr("column", error.column);
    err
}

static UNKNOWN_OPTION: pyo3::sync::PyOnceLock<Py<PyType>> = pyo3::sync::PyOnceLock::new();

/// `UnknownOptionError(ArgumentError, TypeError)`: an option or gain name
/// that does not exist — a TypeError like any unexpected keyword argument,
/// and an rps3 error.
pub fn unknown_option_type(py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
    UNKNOWN_OPTION
        .get_or_try_init(py, || {
            let bases = (
                py.get_type::<ArgumentError>(),
                py.get_type::<pyo3::exceptions::PyTypeError>(),
            );
            let ns = pyo3::types::PyDict::new(py);
            ns.set_item(
                "__doc__",
                "An option or gain name that does not exist (also a TypeError).",
            )?;
            ns.set_item("__module__", "rps3._rps3")?;
            let t =
                py.import("builtins")?
                    .getattr("type")?
                    .call1(("UnknownOptionError", bases, ns))?;
            Ok::<_, PyErr>(t.cast_into::<PyType>()?.unbind())
        })
        .map(|t| t.bind(py))
}

/// An `UnknownOptionError` with `message`.
pub fn unknown_option(message: String) -> PyErr {
    Python::attach(|py| match unknown_option_type(py) {
        Ok(t) => PyErr::from_type(t.clone(), message),
        Err(e) => e,
    })
}

/// An `ArgumentError` with `message`.
pub fn argument(message: impl Into<String>) -> PyErr {
    ArgumentError::new_err(message.into())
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
        Error::NonFinite { .. }
        | Error::NonPositiveLength { .. }
        | Error::InvalidParameter { .. }
        | Error::TooFewSamples { .. }
        | Error::NonMonotonic { .. }
        | Error::UnknownName { .. }
        | Error::NotApplicable { .. }
        | Error::OutOfScale { .. } => ArgumentError::new_err(message),
        Error::WrongValue { .. } => pyo3::exceptions::PyTypeError::new_err(message),
        Error::BufferTooSmall { .. } => ResourceLimitError::new_err(message),
    }
}

/// `to_py` without context, for `map_err`.
pub fn py_err(error: Error) -> PyErr {
    to_py(error, None)
}
