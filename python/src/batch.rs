//! `saltus.batch`: a manifest's missions, one result line each as `saltus batch` writes it,
//! made one at a time as Python asks for them.

use std::collections::{BTreeSet, VecDeque};
use std::path::PathBuf;
use std::sync::Arc;

use pyo3::prelude::*;
use saltus_batch::{Batch, BatchError, MissionSpec, Shard};
use saltus_format::scenario::Routing;

use crate::{Failure, Kind, detached};

/// Of a batch error: internal, an output or the input's, as `saltus batch` exits.
fn failure(e: &BatchError) -> Failure {
    let kind = if e.is_internal() {
        Kind::Internal
    } else if e.is_output() {
        Kind::Output
    } else {
        Kind::Input
    };
    Failure::of(kind, e)
}

/// The missions of a manifest still to run, and what each is run with.
#[pyclass(module = "saltus")]
pub struct BatchRun {
    batch: Arc<Batch>,
    todo: VecDeque<MissionSpec>,
    montecarlo: Option<usize>,
    total: usize,
}

#[pymethods]
impl BatchRun {
    /// Loads the manifest (its terrains and every mission's ends) as `saltus batch` does.
    #[new]
    #[pyo3(signature = (manifest, *, shard=None, montecarlo=None))]
    fn new(
        py: Python<'_>,
        manifest: PathBuf,
        shard: Option<(usize, usize)>,
        montecarlo: Option<usize>,
    ) -> PyResult<Self> {
        let shard = shard
            .map(|(index, count)| Shard::new(index, count))
            .transpose()
            .map_err(|e| failure(&e))?;
        detached(py, move |_| {
            let batch = Batch::load(&manifest).map_err(|e| failure(&e))?;
            if montecarlo.is_some() && batch.manifest.scenario.routing == Routing::Waypoints {
                return Err(Failure::input(
                    "montecarlo: the replay flies plans along the line; this manifest's \
                     scenario routes through waypoints",
                ));
            }
            let todo = batch
                .todo(shard, &BTreeSet::new())
                .collect::<Result<VecDeque<_>, _>>()
                .map_err(|e| Failure::of(Kind::Internal, &e))?;
            let total = todo.len();
            Ok(Self { batch: Arc::new(batch), todo, montecarlo, total })
        })
    }

    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    /// The next mission's result line (JSON text), None when every mission is done.
    fn __next__(&mut self, py: Python<'_>) -> PyResult<Option<String>> {
        let Some(spec) = self.todo.pop_front() else { return Ok(None) };
        let (batch, montecarlo) = (Arc::clone(&self.batch), self.montecarlo);
        detached(py, move |_| {
            let line = saltus_batch::run_one(&batch, &spec, montecarlo);
            serde_json::to_string(&line).map_err(|e| {
                Failure::internal(format!(
                    "internal error (please report): cannot encode a result: {e}"
                ))
            })
        })
        .map(Some)
    }

    /// Missions of the run (of its shard), done or not.
    fn __len__(&self) -> usize {
        self.total
    }
}
