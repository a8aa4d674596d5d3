//! `saltus._saltus`, the native module of the `saltus` Python package: conversions between
//! Python (numpy arrays, paths, dicts) and the mission library, nothing of its own.
//!
//! Every long call (a DEM read, a plan, a replay, a batch's mission) runs on a thread of its
//! own while the calling thread waits without the GIL, looking for signals between short waits:
//! Ctrl-C raises `KeyboardInterrupt` at once (`detached`). A replay then stops at its next
//! run (`Stop`); a DEM read, a plan or a mission (seconds at most) finishes in the
//! background, its result dropped. Errors are `saltus.SaltusError` subclasses carrying the
//! message `saltus` prints after `saltus: error:` (`Failure`).

mod batch;
mod hops;
mod plan;
mod scenario;
mod terrain;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, mpsc};
use std::time::Duration;

use pyo3::prelude::*;

pyo3::create_exception!(
    saltus,
    SaltusError,
    pyo3::exceptions::PyException,
    "Every error saltus raises; its message is what the `saltus` command prints."
);
pyo3::create_exception!(
    saltus,
    InputError,
    SaltusError,
    "The input is invalid: a scenario, a terrain file, an array, an option (the CLI's exit 2)."
);
pyo3::create_exception!(
    saltus,
    InternalError,
    SaltusError,
    "saltus broke its own promise, a plan failed the independent check say: a bug to report \
     (the CLI's exit 3)."
);
pyo3::create_exception!(
    saltus,
    OutputError,
    SaltusError,
    "An output could not be written (the CLI's exit 4)."
);

/// Which `SaltusError` a failure raises.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Input,
    Internal,
    Output,
}

/// A failure of a call, made without the GIL and raised with it.
#[derive(Debug)]
struct Failure {
    kind: Kind,
    message: String,
}

impl Failure {
    fn input(message: impl Into<String>) -> Self {
        Self { kind: Kind::Input, message: message.into() }
    }

    fn internal(message: impl Into<String>) -> Self {
        Self { kind: Kind::Internal, message: message.into() }
    }

    /// Of `err`, its chain of causes as the CLI prints it, of `kind`.
    fn of(kind: Kind, err: &dyn std::error::Error) -> Self {
        Self { kind, message: saltus_mission::error_chain(err) }
    }

    /// Of a mission error: internal when saltus broke its promise, else the input's.
    fn mission(err: &saltus_mission::MissionError) -> Self {
        Self::of(if err.is_internal() { Kind::Internal } else { Kind::Input }, err)
    }
}

impl From<Failure> for PyErr {
    fn from(f: Failure) -> Self {
        match f.kind {
            Kind::Input => InputError::new_err(f.message),
            Kind::Internal => InternalError::new_err(f.message),
            Kind::Output => OutputError::new_err(f.message),
        }
    }
}

/// How long the calling thread waits without the GIL before it looks for signals.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Set when the Python call that started a piece of work was interrupted.
#[derive(Clone, Debug, Default)]
struct Stop(Arc<AtomicBool>);

/// What unwinds an interrupted replay's thread (no panic: `resume_unwind` skips the hook).
struct Interrupted;

/// A replay's progress: after each run, unwinds the replay when the call was interrupted.
impl saltus_mission::replay::Progress for Stop {
    fn run_done(&self) {
        if self.0.load(Ordering::Relaxed) {
            std::panic::resume_unwind(Box::new(Interrupted));
        }
    }
}

/// Runs `work` on a thread of its own while this one waits without the GIL, raising
/// `KeyboardInterrupt` (or what a signal handler raises) as soon as Python has a signal: `work`
/// is then told through its [`Stop`], and whatever it still makes is dropped. A panic of the
/// work is an `InternalError`, never an abort of the interpreter.
fn detached<T: Send + 'static>(
    py: Python<'_>,
    work: impl FnOnce(Stop) -> Result<T, Failure> + Send + 'static,
) -> PyResult<T> {
    let (tx, mut rx) = mpsc::channel();
    let stop = Stop::default();
    let told = stop.clone();
    std::thread::Builder::new()
        .name("saltus".to_owned())
        .spawn(move || {
            // The receiver is gone when the call was interrupted: nothing to tell.
            let _ = tx.send(work(told));
        })
        .map_err(|e| InternalError::new_err(format!("cannot start a thread: {e}")))?;
    loop {
        // The receiver goes into the wait and comes back with its outcome (it is not Sync).
        let (outcome, back) = py.detach(move || (rx.recv_timeout(SIGNAL_POLL), rx));
        rx = back;
        match outcome {
            Ok(result) => return result.map_err(PyErr::from),
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if let Err(signal) = py.check_signals() {
                    stop.0.store(true, Ordering::Relaxed);
                    return Err(signal);
                }
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(InternalError::new_err(
                    "internal error (please report): saltus's thread stopped without a result \
                     (a panic, printed above)",
                ));
            }
        }
    }
}

/// The native module.
#[pymodule]
fn _saltus(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("SaltusError", py.get_type::<SaltusError>())?;
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    m.add("OutputError", py.get_type::<OutputError>())?;
    m.add_class::<terrain::Terrain>()?;
    m.add_class::<scenario::Scenario>()?;
    m.add_class::<plan::Plan>()?;
    m.add_class::<batch::BatchRun>()?;
    m.add_function(wrap_pyfunction!(plan::plan, m)?)?;
    m.add_function(wrap_pyfunction!(plan::replay_json, m)?)?;
    Ok(())
}
