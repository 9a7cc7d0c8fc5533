//! `rps3._rps3.Settings`: a run's [`RunSettings`], parsed once from Python
//! keywords (names checked with the closest known one, values by serde
//! through `pythonize`), written back as a dict or a scenario file.

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use rps3_sim::settings::{check_names, file, NameKind, RunSettings};

/// The Python keywords that are not run settings: the recording's.
pub const LOG_KEYWORDS: [&str; 2] = ["mcap", "metadata"];

/// The settings of one run (see `rps3.Scenario`).
#[pyclass(name = "Settings", module = "rps3._rps3", frozen, eq)]
#[derive(Clone, Debug, PartialEq)]
pub struct PySettings {
    pub inner: RunSettings,
}

/// An unknown name: a TypeError, as for an unexpected keyword argument.
fn unknown(e: rps3_sim::settings::UnknownSetting<'_>) -> PyErr {
    crate::errors::unknown_option(e.to_string())
}

/// A value error of the settings: the wrong kind is a TypeError, the rest
/// (unknown names of values, lengths) an ArgumentError.
fn value_error(e: file::SettingsError) -> PyErr {
    if e.0.contains("invalid type") || e.0.contains("TypeError") {
        PyTypeError::new_err(e.0)
    } else {
        crate::errors::argument(e.0)
    }
}

impl PySettings {
    /// Parse a dict of keywords (None values are left out).
    pub fn from_dict(d: &Bound<'_, PyDict>) -> PyResult<Self> {
        let py = d.py();
        let clean = PyDict::new(py);
        for (k, v) in d.iter() {
            if !v.is_none() {
                clean.set_item(k, v)?;
            }
        }
        let keys: Vec<String> = clean.keys().extract()?;
        check_names(
            NameKind::Setting,
            keys.iter().map(|k| k.as_str()),
            &LOG_KEYWORDS,
        )
        .map_err(unknown)?;
        if let Some(g) = clean.get_item("gains")? {
            if let Ok(g) = g.cast::<PyDict>() {
                let gk: Vec<String> = g.keys().extract()?;
                check_names(NameKind::Gain, gk.iter().map(|k| k.as_str()), &[]).map_err(unknown)?;
            }
        }
        let inner: RunSettings =
            file::deserialize(&mut pythonize::Depythonizer::from_object(clean.as_any()))
                .map_err(value_error)?;
        Ok(Self { inner })
    }
}

#[pymethods]
impl PySettings {
    /// Settings from a dict of `simulate` keywords.
    #[new]
    fn py_new(settings: &Bound<'_, PyDict>) -> PyResult<Self> {
        Self::from_dict(settings)
    }

    /// The settings given, as a dict (names as the keywords).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        pythonize::pythonize(py, &self.inner)
            .map_err(|e| crate::errors::argument(format!("settings: {e}")))
    }

    /// The settings as a scenario file (TOML, `format = 1`).
    fn to_toml(&self) -> PyResult<String> {
        file::to_toml(&self.inner).map_err(|e| crate::errors::argument(e.0))
    }

    /// Settings from a scenario file's text.
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        let inner = file::from_toml(text).map_err(value_error)?;
        Ok(Self {
            inner: RunSettings {
                format: None,
                ..inner
            },
        })
    }

    /// Settings from `--set name=value` assignments (values TOML or bare names).
    #[staticmethod]
    fn from_assignments(assignments: Vec<String>) -> PyResult<Self> {
        let inner =
            file::from_assignments(assignments.iter().map(|a| a.as_str())).map_err(value_error)?;
        Ok(Self { inner })
    }

    /// These settings with `over`'s replacing them (gains name by name).
    fn merged(&self, over: &PySettings) -> Self {
        Self {
            inner: self.inner.merged(&over.inner),
        }
    }

    /// Every setting name, as the settings define them.
    #[staticmethod]
    fn names() -> Vec<&'static str> {
        rps3_sim::settings::setting_names().to_vec()
    }

    /// Every gain name.
    #[staticmethod]
    fn gain_names() -> Vec<&'static str> {
        rps3_sim::settings::gain_names().to_vec()
    }

    fn __repr__(&self) -> String {
        format!("Settings({:?})", self.inner)
    }

    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let f = py.get_type::<PySettings>().getattr("from_toml")?;
        Ok((f, PyTuple::new(py, [self.to_toml()?])?))
    }
}
