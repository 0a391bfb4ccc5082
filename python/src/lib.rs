//! `grasplab._native`: the documents of the command line run in-process, for the Python package
//! `grasplab` (python/grasplab), which wraps these functions in typed results.
//!
//! Each function takes a document as JSON text, validates it with the same `parse_*` function the
//! command line calls, runs it with the same use case (`run_simulation`, `evaluate_region_spec`,
//! `solve_search`, `calibrate`, the design loop) and returns the result document as the JSON text
//! `grasplab <command>` prints, plus numpy arrays where a result has a grid or a time series.
//!
//! The computation runs on a worker thread with the GIL released; the calling thread waits in short
//! slices, between which it reports progress to an optional Python callable and checks for signals,
//! so that Ctrl-C (a `KeyboardInterrupt`) sets the computation's cancel flag and the call returns as
//! soon as the current batch ends. No Python object is touched off the calling thread.
//!
//! What it does not do: parse dicts (the Python side sends JSON text, so that a document reads the
//! same from Python as from a file), draw plots, or talk to the service (`grasplab.Client` does).

use grasplab_search::Axis;
use grasplab_search::Control;
use grasplab_search::calibration::CalibrationError;
use grasplab_search::region::Region;
use grasplab_spec::{
    CalibrationResultDoc, DesignResultDoc, Invalid, Sampling, json, parse_calibration_spec, parse_design_spec,
    parse_outcomes_csv, parse_region_spec, parse_scenario, parse_search_spec, solve_search,
};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Condvar, Mutex, PoisonError};
use std::time::{Duration, Instant};

create_exception!(
    grasplab,
    InvalidDocument,
    PyValueError,
    "A document that failed validation. `errors` holds every problem as (pointer, message), the \
     pointer an RFC 6901 JSON pointer (\"\" for the whole document), in the order the command line \
     reports them; str() is the command line's one-line message."
);
create_exception!(
    grasplab,
    ComputationError,
    PyRuntimeError,
    "A valid document whose computation could not give a result (a calibration with no comparable \
     trial): the command line's exit status 1."
);

/// How long the calling thread waits for the computation between two checks for signals and two
/// progress reports: short enough that Ctrl-C feels immediate, long enough to cost nothing.
const POLL: Duration = Duration::from_millis(50);

/// What a running computation shares with the thread that waits for it.
#[derive(Debug, Default)]
struct Hooks {
    /// Set by the waiting thread on a signal or a failing progress callback.
    cancel: AtomicBool,
    /// Units done and units in all, as the computation last reported them.
    done: AtomicU64,
    total: AtomicU64,
}

impl Hooks {
    fn report(&self, done: u64, total: u64) {
        self.total.store(total, Ordering::Relaxed);
        self.done.store(done, Ordering::Relaxed);
    }
}

/// Marks the computation finished when dropped, also when it panics, so the waiting thread never
/// waits for a result that will not come.
struct Finished<'a> {
    flag: &'a AtomicBool,
    lock: &'a Mutex<()>,
    wake: &'a Condvar,
}

impl Drop for Finished<'_> {
    fn drop(&mut self) {
        let _held = self.lock.lock().unwrap_or_else(PoisonError::into_inner);
        self.flag.store(true, Ordering::Release);
        self.wake.notify_all();
    }
}

/// Runs `work` on a worker thread with the GIL released, reporting its progress to `progress`
/// (called as `progress(done, total)` on this thread whenever it changes) and cancelling it on a
/// signal (Ctrl-C) or an exception raised by `progress`, which is then raised here.
fn run_interruptible<T: Send>(
    py: Python<'_>,
    progress: Option<&Bound<'_, PyAny>>,
    work: impl FnOnce(&Hooks) -> T + Send,
) -> PyResult<T> {
    let hooks = Hooks::default();
    let (flag, lock, wake) = (AtomicBool::new(false), Mutex::new(()), Condvar::new());
    std::thread::scope(|scope| {
        let worker = scope.spawn(|| {
            let _finished = Finished { flag: &flag, lock: &lock, wake: &wake };
            work(&hooks)
        });
        let mut reported = None;
        let mut failure = None;
        loop {
            let over = py.detach(|| {
                let held = lock.lock().unwrap_or_else(PoisonError::into_inner);
                let _held = wake
                    .wait_timeout_while(held, POLL, |_| !flag.load(Ordering::Acquire))
                    .unwrap_or_else(PoisonError::into_inner);
                flag.load(Ordering::Acquire)
            });
            if failure.is_none() {
                let now = (hooks.done.load(Ordering::Relaxed), hooks.total.load(Ordering::Relaxed));
                let callback = match progress {
                    Some(f) if reported != Some(now) && now.1 > 0 => {
                        reported = Some(now);
                        f.call1(now).map(drop)
                    }
                    _ => Ok(()),
                };
                if let Err(e) = callback.and_then(|()| py.check_signals()) {
                    hooks.cancel.store(true, Ordering::Relaxed);
                    failure = Some(e);
                }
            }
            if over {
                break;
            }
        }
        let value = worker.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        match failure {
            Some(e) => Err(e),
            None => Ok(value),
        }
    })
}

/// The document's problems as `InvalidDocument`.
fn invalid(py: Python<'_>, e: &Invalid) -> PyErr {
    let err = InvalidDocument::new_err(e.to_string());
    let errors: Vec<(String, String)> = e.0.iter().map(|f| (f.pointer.clone(), f.message.clone())).collect();
    match PyList::new(py, errors).and_then(|list| err.value(py).setattr("errors", list)) {
        Ok(()) => err,
        Err(e) => e,
    }
}

/// The exception of a computation cancelled without a signal seen (a signal that arrived as it ended).
fn cancelled() -> PyErr {
    pyo3::exceptions::PyKeyboardInterrupt::new_err("cancelled")
}

/// Simulates one grasp: a Scenario in, `(SimulationResult JSON, trajectory arrays or None)` out.
///
/// With `trajectory`, every sample is kept, spaced `sample_interval` seconds apart (steps and
/// contact events always included), as `grasplab simulate --trajectory` does; the arrays are
/// `t` (n,), `pose` (n, 3) as x, y, theta and `fingers` (n, fingers, 2).
#[pyfunction]
#[pyo3(signature = (doc, trajectory = false, sample_interval = grasplab_spec::DEFAULT_SAMPLE_INTERVAL))]
fn simulate<'py>(
    py: Python<'py>,
    doc: &[u8],
    trajectory: bool,
    sample_interval: f64,
) -> PyResult<(String, Option<Bound<'py, PyDict>>)> {
    if !(sample_interval.is_finite() && sample_interval > 0.0) {
        return Err(PyValueError::new_err("sample_interval must be a finite number > 0"));
    }
    let setup = parse_scenario(doc).map_err(|e| invalid(py, &e))?;
    let sampling = trajectory.then_some(Sampling { interval: sample_interval, max_samples: None });
    let result = run_interruptible(py, None, |hooks| grasplab_spec::run_simulation(&setup, sampling, &hooks.cancel))?;
    let arrays = match &result.trajectory {
        Some(points) => {
            let fingers = points.first().map_or(0, |p| p.fingers.len());
            let t = Array1::from_iter(points.iter().map(|p| p.t));
            let pose = Array2::from_shape_fn((points.len(), 3), |(n, j)| {
                let p = &points[n].pose;
                [p.x, p.y, p.theta][j]
            });
            let centres = Array3::from_shape_fn((points.len(), fingers, 2), |(n, f, j)| points[n].fingers[f][j]);
            let d = PyDict::new(py);
            d.set_item("t", t.into_pyarray(py))?;
            d.set_item("pose", pose.into_pyarray(py))?;
            d.set_item("fingers", centres.into_pyarray(py))?;
            Some(d)
        }
        None => None,
    };
    Ok((json::to_string(&result), arrays))
}

/// The outcome codes of a region's cells, `(layers, ny, nx)`: 0 grasped, 1 escaped, 2 interference,
/// 3 jammed, 4 timeout (the order of `grasplab.OUTCOMES`; the letters of `rows` are `"GEIJT"`).
fn outcome_codes(region: &Region) -> Array3<i8> {
    use grasplab_sim::Outcome;
    let l = &region.lattice;
    Array3::from_shape_fn((l.layers(), l.y.count, l.x.count), |(m, k, i)| match region.cells[l.index(i, k, m)] {
        Outcome::Grasped => 0,
        Outcome::Escaped => 1,
        Outcome::Interference => 2,
        Outcome::Jammed => 3,
        Outcome::Timeout => 4,
    })
}

/// The arrays of a region: `(codes, x, y, theta)` with codes `(ny, nx)` for a planar lattice and
/// `(ntheta, ny, nx)` for one over orientations.
type RegionArrays<'py> =
    (Bound<'py, PyAny>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Option<Bound<'py, PyArray1<f64>>>);

fn region_arrays<'py>(py: Python<'py>, region: &Region) -> RegionArrays<'py> {
    let codes = outcome_codes(region);
    let codes: Bound<'py, PyAny> = if region.lattice.theta.is_some() {
        PyArray3::from_owned_array(py, codes).into_any()
    } else {
        let shape = (codes.shape()[1], codes.shape()[2]);
        let planar = codes.into_shape_with_order(shape).expect("one layer");
        PyArray2::from_owned_array(py, planar).into_any()
    };
    let l = &region.lattice;
    let values = |a: &Axis| PyArray1::from_vec(py, (0..a.count).map(|i| a.value(i)).collect());
    (codes, values(&l.x), values(&l.y), l.theta.as_ref().map(values))
}

/// Maps R_g: a RegionSpec in, `(RegionResult JSON, codes, x, y, theta)` out (see `region_arrays`).
/// `progress(done, total)` is called with lattice points evaluated.
#[pyfunction]
#[pyo3(signature = (doc, progress = None))]
fn region<'py>(
    py: Python<'py>,
    doc: &[u8],
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<(String, RegionArrays<'py>)> {
    let spec = parse_region_spec(doc).map_err(|e| invalid(py, &e))?;
    let (region, doc) = run_interruptible(py, progress, |hooks| {
        let control = Control { cancel: &hooks.cancel, progress: &|done, total| hooks.report(done, total) };
        grasplab_spec::evaluate_region_spec(&spec, &control)
    })?
    .map_err(|_| cancelled())?;
    Ok((json::to_string(&doc), region_arrays(py, &region)))
}

/// Finds the fastest strategy whose R_g contains R_a: a SearchSpec in, the SearchResult JSON out.
/// `progress(done, total)` is called with trials made of the spec's `max_trials`.
#[pyfunction]
#[pyo3(signature = (doc, progress = None))]
fn search(py: Python<'_>, doc: &[u8], progress: Option<&Bound<'_, PyAny>>) -> PyResult<String> {
    let spec = parse_search_spec(doc).map_err(|e| invalid(py, &e))?;
    let solved = run_interruptible(py, progress, |hooks| {
        let started = Instant::now();
        let control = Control { cancel: &hooks.cancel, progress: &|_, _| {} };
        let total = spec.max_trials as u64;
        solve_search(&spec, spec.search(), &control, &|| started.elapsed().as_secs_f64(), &mut |s| {
            hooks.report(s.trials().len() as u64, total)
        })
    })?
    .map_err(|_| cancelled())?;
    Ok(json::to_string(&solved.doc))
}

/// Fits a model parameter to bench trials: a CalibrationSpec in, the CalibrationResult JSON out.
/// `bench_csv`, when given, holds the trials as CSV (columns x, y, success and optionally theta,
/// fingertip, notes) instead of the document's `bench`, as `grasplab calibrate --bench FILE.csv`.
/// `progress(done, total)` is called with the profile's grid points.
#[pyfunction]
#[pyo3(signature = (doc, bench_csv = None, progress = None))]
fn calibrate(
    py: Python<'_>,
    doc: &[u8],
    bench_csv: Option<&[u8]>,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<String> {
    let csv = bench_csv.map(parse_outcomes_csv).transpose().map_err(|e| invalid(py, &e))?;
    let spec = parse_calibration_spec(doc, csv.as_deref()).map_err(|e| invalid(py, &e))?;
    let trials: usize = spec.groups.iter().map(|g| g.observations.len()).sum();
    let calibration = run_interruptible(py, progress, |hooks| {
        let control = Control { cancel: &hooks.cancel, progress: &|done, total| hooks.report(done, total) };
        grasplab_search::calibration::calibrate(&spec.groups, &spec.settings, &control)
    })?;
    match calibration {
        Ok(c) => Ok(json::to_string(&CalibrationResultDoc::new(&c, spec.settings.parameter, trials))),
        Err(CalibrationError::Cancelled) => Err(cancelled()),
        Err(e) => Err(ComputationError::new_err(e.to_string())),
    }
}

/// Chooses one hand for a family of parts: a DesignSpec in, the DesignResult JSON out.
/// `progress(done, total)` is called with (hand, part) pairs settled.
#[pyfunction]
#[pyo3(signature = (doc, progress = None))]
fn design(py: Python<'_>, doc: &[u8], progress: Option<&Bound<'_, PyAny>>) -> PyResult<String> {
    let spec = parse_design_spec(doc).map_err(|e| invalid(py, &e))?;
    let doc = run_interruptible(py, progress, |hooks| {
        let started = Instant::now();
        let control = Control { cancel: &hooks.cancel, progress: &|_, _| {} };
        let mut searches = spec.searches();
        let mut design = spec.design(&searches);
        let pairs = (design.hands() * design.parts()) as u64;
        let clock = || started.elapsed().as_secs_f64();
        grasplab_search::design::run(&mut design, &mut searches, &control, &clock, &mut |d| {
            hooks.report(d.settled() as u64, pairs)
        })
        .map(|()| DesignResultDoc::new(&spec, &design, &searches))
    })?
    .map_err(|_| cancelled())?;
    Ok(json::to_string(&doc))
}

/// The native half of the `grasplab` package.
#[pymodule]
#[pyo3(name = "_native")]
fn native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("InvalidDocument", py.get_type::<InvalidDocument>())?;
    m.add("ComputationError", py.get_type::<ComputationError>())?;
    m.add("DEFAULT_SAMPLE_INTERVAL", grasplab_spec::DEFAULT_SAMPLE_INTERVAL)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(region, m)?)?;
    m.add_function(wrap_pyfunction!(search, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(design, m)?)?;
    Ok(())
}
