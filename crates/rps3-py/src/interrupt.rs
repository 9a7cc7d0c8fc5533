//! Long work off the GIL that Ctrl-C still stops: [`Interrupt`] looks at
//! the clock every few calls and, every [`CHECK_EVERY`] of work, takes the
//! GIL briefly to run Python's signal handlers; [`batch`] runs a per-row
//! function over a batch that way, naming the row of the first error.

use crate::errors::to_py;
use pyo3::prelude::*;
use rps3_core::Error;
use std::time::{Duration, Instant};

/// Most work between two looks at Python's signals.
pub const CHECK_EVERY: Duration = Duration::from_millis(2);

/// Polls for pending signals (Ctrl-C, a timer thread's `interrupt_main`).
pub struct Interrupt {
    stride: u32,
    calls: u32,
    last: Instant,
    /// The exception a signal handler raised, once one did.
    pub raised: Option<PyErr>,
}

impl Interrupt {
    /// Looks at the clock every `stride` calls of [`Interrupt::poll`] (1 for
    /// work of microseconds per call or more, ~16 for sub-microsecond rows).
    pub fn new(stride: u32) -> Self {
        Self {
            stride: stride.max(1),
            calls: 0,
            last: Instant::now(),
            raised: None,
        }
    }

    /// True once a signal handler has raised (call without the GIL held).
    pub fn poll(&mut self) -> bool {
        if self.raised.is_some() {
            return true;
        }
        self.calls += 1;
        if self.calls < self.stride {
            return false;
        }
        self.calls = 0;
        if self.last.elapsed() < CHECK_EVERY {
            return false;
        }
        self.last = Instant::now();
        if let Err(e) = Python::attach(|py| py.check_signals()) {
            self.raised = Some(e);
        }
        self.raised.is_some()
    }
}

/// Why a batch stopped early.
enum Stop {
    Failed(usize, Error),
    Interrupted(PyErr),
}

/// A batch's result as Python sees it: the first error naming its row.
fn finish<R>(out: Result<R, Stop>, row: &str) -> PyResult<R> {
    match out {
        Ok(v) => Ok(v),
        Err(Stop::Failed(i, e)) => Err(to_py(e, Some(&format!("{row} {i}")))),
        Err(Stop::Interrupted(e)) => Err(e),
    }
}

/// `f(i)` for `i` in `0..n` with the GIL released and signals polled; the
/// first error names its row as "`{row} {i}`" (e.g. "q 3: …").
pub fn batch<R: Send>(
    py: Python<'_>,
    n: usize,
    stride: u32,
    row: &str,
    mut f: impl FnMut(usize) -> Result<R, Error> + Send,
) -> PyResult<Vec<R>> {
    let out = py.detach(|| {
        let mut interrupt = Interrupt::new(stride);
        let mut v = Vec::with_capacity(n);
        for i in 0..n {
            if interrupt.poll() {
                if let Some(e) = interrupt.raised.take() {
                    return Err(Stop::Interrupted(e));
                }
            }
            v.push(f(i).map_err(|e| Stop::Failed(i, e))?);
        }
        Ok(v)
    });
    finish(out, row)
}

/// [`batch`] over the rows of a C-contiguous `(N, w_in)` array into a flat
/// `(N, w_out)` buffer, without per-row allocation or copies: `f(row, out)`.
/// For the cheap vectorized calls (inverse kinematics) where building
/// vectors of poses would cost as much as the work.
pub fn rows_into(
    py: Python<'_>,
    input: &[f64],
    w_in: usize,
    w_out: usize,
    row: &str,
    f: impl Fn(&[f64], &mut [f64]) -> Result<(), Error> + Sync,
) -> PyResult<Vec<f64>> {
    let n = input.len() / w_in.max(1);
    let out = py.detach(|| {
        let mut interrupt = Interrupt::new(1);
        let mut out = vec![0.0; n * w_out];
        // Signals between pieces of 1024 rows (tens of microseconds each).
        for (k, (src, dst)) in input
            .chunks(1024 * w_in)
            .zip(out.chunks_mut(1024 * w_out))
            .enumerate()
        {
            if interrupt.poll() {
                if let Some(e) = interrupt.raised.take() {
                    return Err(Stop::Interrupted(e));
                }
            }
            for (i, (r, o)) in src
                .chunks_exact(w_in)
                .zip(dst.chunks_exact_mut(w_out))
                .enumerate()
            {
                f(r, o).map_err(|e| Stop::Failed(k * 1024 + i, e))?;
            }
        }
        Ok(out)
    });
    finish(out, row)
}
