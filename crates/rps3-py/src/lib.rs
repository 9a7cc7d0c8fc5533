//! Python bindings of `rps3-core` and `rps3-sim` (import name `rps3`, native module
//! `rps3._rps3`). Thin by design: conversion, GIL release, exceptions; the
//! user-facing API, shapes and docs live in the pure-Python layer
//! `python/rps3/`.

mod convert;
mod errors;
mod interrupt;
mod machine;
mod settings;
mod simulate;
mod sweep;
mod timing;
mod trajectory;

use pyo3::prelude::*;

/// The extension's Rust allocations (a run's arrays are megabytes, moved
/// into numpy) from mimalloc: a run reuses the pages the last run's freed
/// arrays held, where the system allocator gives them back to the kernel
/// and faults fresh ones in, page by page, on the next run.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[pymodule]
fn _rps3(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    // The one version: the workspace's (Cargo.toml), which the wheel carries too.
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("Rps3Error", py.get_type::<errors::Rps3Error>())?;
    m.add("LimitError", py.get_type::<errors::LimitError>())?;
    m.add("SingularError", py.get_type::<errors::SingularError>())?;
    m.add("GcodeError", py.get_type::<errors::GcodeError>())?;
    m.add("ArgumentError", py.get_type::<errors::ArgumentError>())?;
    m.add(
        "ResourceLimitError",
        py.get_type::<errors::ResourceLimitError>(),
    )?;
    m.add("UnknownOptionError", errors::unknown_option_type(py)?)?;
    m.add(
        "ConvergenceError",
        py.get_type::<errors::ConvergenceError>(),
    )?;
    m.add_class::<machine::PyMachine>()?;
    m.add_class::<trajectory::PyTrajectory>()?;
    m.add_class::<settings::PySettings>()?;
    m.add_function(wrap_pyfunction!(simulate::_simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::_time_run, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory::_polyline_distance, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::_preset, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::_law, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::_table_run, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::_thesis_tables, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::_check_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(timing::_time_dynamics, m)?)?;
    m.add_function(wrap_pyfunction!(timing::_leg_model_zoh, m)?)?;
    m.add("CONTROLLERS", simulate::controllers())?;
    m.add("RUN_ARRAYS", simulate::run_arrays())?;
    m.add(
        "TRAJECTORIES",
        rps3_sim::trajectory::ThesisTrajectory::ALL
            .iter()
            .map(|t| rps3_sim::settings::Named::name(*t))
            .collect::<Vec<_>>(),
    )?;
    Ok(())
}
