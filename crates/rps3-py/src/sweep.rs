//! `rps3._rps3._sweep`: many runs, metrics only, on a rayon pool with the
//! GIL released. Each scenario is built (and refused) exactly as `simulate`
//! builds it; each run feeds the same `IaeAccumulator` `simulate` uses, so a
//! row's metrics equal `simulate(...).iae()` bit for bit. The calling thread
//! watches Python's signals while the pool works: Ctrl-C stops every run.

use crate::machine::PyMachine;
use crate::settings::PySettings;
use crate::simulate::{metrics_dict, scenario, Recorder, Tally};
use crate::trajectory::PyTrajectory;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rayon::prelude::*;
use rps3_sim::sim::{CycleRecord, Sink};
use rps3_sim::trajectory::OwnedTrajectory;
use rps3_sim::Scenario;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// One run's metrics, the fault's cycle, and whether it was cut short.
struct MetricsSink<'a> {
    tally: Tally,
    stop: &'a AtomicBool,
}

impl Sink for MetricsSink<'_> {
    fn record(&mut self, r: &CycleRecord) -> bool {
        self.tally.add(r);
        !self.stop.load(Ordering::Relaxed)
    }
}

/// What one row comes back as.
enum Outcome {
    Ran {
        summary: Box<rps3_sim::sim::IaeSummary>,
        path_metrics: bool,
        fault: Option<(&'static str, String, f64, u64)>,
    },
    Failed(String),
}

fn run_one(s: &Scenario<OwnedTrajectory>, stop: &AtomicBool) -> Outcome {
    let mut sink = MetricsSink {
        tally: Tally::new(),
        stop,
    };
    match s.run(&mut sink) {
        Err(e) => Outcome::Failed(format!("simulation start: {e}")),
        Ok(run) => Outcome::Ran {
            summary: Box::new(sink.tally.iae.summary()),
            path_metrics: s.path_metrics,
            fault: run.fault.map(|f| {
                // The cycle the fault arose in, as `simulate` reports it.
                let (t, i) = sink.tally.fault_cycle();
                (f.cause.name(), f.error.to_string(), t, i)
            }),
        },
    }
}

type Item<'py> = (
    PyRef<'py, PyMachine>,
    PyRef<'py, PyTrajectory>,
    PyRef<'py, PySettings>,
    Option<PyRef<'py, PyMachine>>,
);

/// Run `items` — (machine, trajectory, settings, true machine) as `rps3.Scenario` holds
/// them — on `workers` threads. Returns, in order, one
/// dict per item: `metrics` (dict or None), `metric_cycles`, `fault` (dict
/// or None), `error` (str or None).
#[pyfunction]
#[pyo3(signature = (items, workers, max_cycles=u64::MAX))]
pub fn _sweep<'py>(
    py: Python<'py>,
    items: Vec<Item<'py>>,
    workers: usize,
    max_cycles: u64,
) -> PyResult<Bound<'py, PyList>> {
    // Build every scenario with the GIL held; a refusal is that row's error.
    let built: Vec<Result<Scenario<OwnedTrajectory>, String>> = items
        .iter()
        .map(|(m, t, settings, true_machine)| {
            let s = scenario(m, t, settings, true_machine.as_deref())
                .map_err(|e| e.value(py).to_string())?;
            if s.cycles() > max_cycles {
                return Err(format!(
                    "the run has up to {} cycles, over rps3.limits.max_cycles = {max_cycles}",
                    s.cycles()
                ));
            }
            Ok(s)
        })
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(workers.max(1))
        .build()
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(format!("thread pool: {e}")))?;
    let stop = AtomicBool::new(false);
    let done = AtomicBool::new(false);
    let mut interrupted = None;
    let outcomes: Option<Vec<Outcome>> = py.detach(|| {
        std::thread::scope(|scope| {
            let work = scope.spawn(|| {
                let out: Vec<Outcome> = pool.install(|| {
                    built
                        .par_iter()
                        .with_max_len(1)
                        .map(|b| match b {
                            Ok(s) => run_one(s, &stop),
                            Err(e) => Outcome::Failed(e.clone()),
                        })
                        .collect()
                });
                done.store(true, Ordering::Release);
                out
            });
            // Signals are delivered to the main thread only: watch them here.
            while !done.load(Ordering::Acquire) {
                std::thread::sleep(Duration::from_millis(2));
                if interrupted.is_none() {
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        interrupted = Some(e);
                        stop.store(true, Ordering::Relaxed);
                    }
                }
            }
            work.join().ok()
        })
    });
    if let Some(e) = interrupted {
        return Err(e);
    }
    let outcomes = outcomes
        .ok_or_else(|| pyo3::exceptions::PyRuntimeError::new_err("a sweep worker thread failed"))?;
    let out = PyList::empty(py);
    for o in outcomes {
        let d = PyDict::new(py);
        match o {
            Outcome::Failed(e) => {
                d.set_item("metrics", py.None())?;
                d.set_item("metric_cycles", 0)?;
                d.set_item("fault", py.None())?;
                d.set_item("error", e)?;
            }
            Outcome::Ran {
                summary,
                path_metrics,
                fault,
            } => {
                d.set_item("metrics", metrics_dict(py, &summary, path_metrics)?)?;
                d.set_item("metric_cycles", summary.samples)?;
                if path_metrics {
                    d.set_item("path_metric_cycles", summary.path_samples)?;
                }
                match fault {
                    None => d.set_item("fault", py.None())?,
                    Some((cause, message, t, i)) => {
                        let f = PyDict::new(py);
                        f.set_item("cause", cause)?;
                        f.set_item("message", message)?;
                        f.set_item("time", t)?;
                        f.set_item("index", i)?;
                        d.set_item("fault", f)?;
                    }
                }
                d.set_item("error", py.None())?;
            }
        }
        out.append(d)?;
    }
    Ok(out)
}

/// Seconds one run of a `simulate`-style scenario takes in Rust alone,
/// metrics only (the work a sweep row does, without Python), median of
/// `repeats`: the baseline the sweep's throughput is measured against. With
/// `record`, every cycle is written into the run's columns instead (what
/// `simulate` runs before the arrays go to Python): the baseline of its overhead.
#[pyfunction]
#[pyo3(signature = (machine, trajectory, settings, repeats=5, record=false))]
pub fn _time_run(
    py: Python<'_>,
    machine: &PyMachine,
    trajectory: &PyTrajectory,
    settings: &PySettings,
    repeats: usize,
    record: bool,
) -> PyResult<f64> {
    let s = scenario(machine, trajectory, settings, None)?;
    let stop = AtomicBool::new(false);
    let mut times: Vec<f64> = py.detach(|| {
        (0..repeats.max(1))
            .map(|_| {
                let start = std::time::Instant::now();
                if record {
                    // What simulate's run does before the arrays go to
                    // Python: every cycle written into its columns.
                    let mut sink = Recorder::new(&s);
                    std::hint::black_box(s.run(&mut sink).ok());
                    std::hint::black_box(&sink);
                } else {
                    std::hint::black_box(run_one(&s, &stop));
                }
                start.elapsed().as_secs_f64()
            })
            .collect()
    });
    times.sort_by(|a, b| a.total_cmp(b));
    Ok(times[times.len() / 2])
}
