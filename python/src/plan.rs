//! `saltus.plan` and `saltus.replay`: what `saltus plan --json` prints and what `saltus run`
//! writes into montecarlo.json, by the same calls.

use std::sync::Arc;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use saltus_format::plan::HopFile;
use saltus_format::scenario::{Routing, Scenario as ScenarioValue};
use saltus_mission::Mission;
use saltus_mission::replay;
use saltus_terrain::{Grid, Terrain};

use crate::scenario::Scenario;
use crate::{Failure, Kind, detached};

/// A plan (or a route, with `routing = "waypoints"`): its JSON as `saltus plan --json` prints
/// it, and its hops.
#[pyclass(module = "saltus", frozen)]
pub struct Plan {
    json: String,
    hops: Vec<HopFile>,
    feasible: bool,
    hop_count: usize,
    predicted_success: Option<f64>,
    reason: Option<String>,
    routing: Routing,
}

impl Plan {
    /// A plan of `json` (routed by `routing`) with its `hops` and its (feasible, hop count,
    /// predicted success, reason).
    fn new(
        json: String,
        routing: Routing,
        hops: Vec<HopFile>,
        (feasible, hop_count, predicted_success, reason): (
            bool,
            usize,
            Option<f64>,
            Option<String>,
        ),
    ) -> Self {
        Self { json, hops, feasible, hop_count, predicted_success, reason, routing }
    }
}

#[pymethods]
impl Plan {
    /// Whether a path exists (no path is not an error).
    #[getter]
    fn feasible(&self) -> bool {
        self.feasible
    }

    /// Hops of the plan, 0 when infeasible.
    #[getter]
    fn hop_count(&self) -> usize {
        self.hop_count
    }

    /// The plan's predicted mission success by the success model; None for a route.
    #[getter]
    fn predicted_success(&self) -> Option<f64> {
        self.predicted_success
    }

    /// Why no path exists, when none does.
    #[getter]
    fn reason(&self) -> Option<&str> {
        self.reason.as_deref()
    }

    /// "line" or "waypoints".
    #[getter]
    fn routing(&self) -> &'static str {
        self.routing.name()
    }

    /// The hops as numpy arrays by name, one row per hop (docs/guide/python.md lists them).
    #[getter]
    fn hops<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        crate::hops::arrays(py, &self.hops)
    }

    /// The plan file, exactly as `saltus plan --json` prints it.
    fn to_json(&self) -> &str {
        &self.json
    }

    fn __repr__(&self) -> String {
        format!(
            "Plan(feasible={}, hop_count={}, routing={:?})",
            if self.feasible { "True" } else { "False" },
            self.hop_count,
            self.routing.name()
        )
    }
}

/// The mission of `scenario`, on `grid` when the terrain was given as an array.
fn mission(scenario: ScenarioValue, grid: Option<&Grid>) -> Result<Mission, Failure> {
    match grid {
        Some(g) => Mission::on_terrain(scenario, Terrain::from_grid(g.clone())),
        None => Mission::prepare(scenario),
    }
    .map_err(|e| Failure::mission(&e))
}

/// `saltus plan --json` along the line.
fn plan_line(scenario: ScenarioValue, grid: Option<&Grid>) -> Result<Plan, Failure> {
    let m = mission(scenario, grid)?;
    let plan = m.plan(false).map_err(|e| Failure::mission(&e))?;
    let file = m.plan_file(&plan);
    let json = file.to_json().map_err(|e| {
        Failure::internal(format!("internal error (please report): cannot encode the plan: {e}"))
    })?;
    let summary = (file.feasible, file.hop_count, file.predicted_success, file.reason);
    Ok(Plan::new(json, Routing::Line, file.hops, summary))
}

/// A route that could not be planned: saltus's fault or the input's.
fn route_failure(e: saltus_route::RouteError) -> Failure {
    Failure::of(if e.is_internal() { Kind::Internal } else { Kind::Input }, &e)
}

/// What a route of `scenario` is planned on: `grid` when given (projected), else what
/// [`saltus_route::load`] reads.
fn loaded(scenario: &ScenarioValue, grid: Option<&Grid>) -> Result<saltus_route::Loaded, Failure> {
    match grid {
        Some(g) => Ok(saltus_route::Loaded {
            scenario: scenario.clone(),
            terrain: Terrain::from_grid(g.clone()),
            geographic: None,
        }),
        None => saltus_route::load(scenario).map_err(route_failure),
    }
}

/// `saltus plan --json` through waypoints.
fn plan_route(scenario: &ScenarioValue, grid: Option<&Grid>) -> Result<Plan, Failure> {
    let loaded = loaded(scenario, grid)?;
    let route = saltus_route::plan_on(&loaded.scenario, &loaded.terrain).map_err(route_failure)?;
    let geo = loaded.geographic.as_ref();
    let file = route.to_file(&scenario.terrain, geo);
    let json = route.to_json(&scenario.terrain, geo).map_err(|e| Failure::mission(&e))?;
    let summary = (file.feasible, file.hop_count, file.predicted_success, file.reason);
    Ok(Plan::new(json, Routing::Waypoints, file.hops, summary))
}

/// Plans `scenario` as `saltus plan --json` does, `routing` and `objective` replacing the
/// scenario's when given.
#[pyfunction]
#[pyo3(signature = (scenario, *, routing=None, objective=None))]
pub fn plan(
    py: Python<'_>,
    scenario: &Scenario,
    routing: Option<&str>,
    objective: Option<&Bound<'_, PyAny>>,
) -> PyResult<Plan> {
    let value = scenario.with(routing, objective)?;
    let grid = scenario.grid.clone();
    detached(py, move |_| {
        let grid = grid.as_deref();
        match value.routing {
            Routing::Line => plan_line(value, grid),
            Routing::Waypoints => plan_route(&value, grid),
        }
    })
}

/// A count or seed of `replay`: None, or a whole number >= `min`.
fn whole(name: &str, value: Option<i128>, min: i128) -> Result<Option<u64>, Failure> {
    value
        .map(|v| {
            u64::try_from(v).ok().filter(|&v| i128::from(v) >= min).ok_or_else(|| {
                Failure::input(format!("{name}: expected a whole number >= {min}, got {v}"))
            })
        })
        .transpose()
}

/// The replay of `saltus run`: the plan with its frontier, then the open loop and each closed
/// loop; montecarlo.json's text.
fn replay_mission(
    scenario: ScenarioValue,
    grid: Option<Arc<Grid>>,
    request: replay::Request,
    stop: &crate::Stop,
) -> Result<String, Failure> {
    if scenario.routing == Routing::Waypoints {
        return replay_route(scenario, grid.as_deref(), &request, stop);
    }
    let mission_failure = |e: saltus_mission::MissionError| Failure::mission(&e);
    replay::margins(&scenario).map_err(mission_failure)?;
    let m = mission(scenario, grid.as_deref())?;
    let plan = m.plan(true).map_err(mission_failure)?;
    if !plan.is_feasible() {
        return Err(Failure::input(
            "no path from start to goal: nothing to replay (saltus.plan says why)",
        ));
    }
    let done = replay::replay(&m, &plan, &request, stop).map_err(mission_failure)?;
    done.to_json().map_err(mission_failure)
}

/// The replay of a routed `saltus run`: the route, then its replay through the waypoints;
/// montecarlo.json's text.
fn replay_route(
    scenario: ScenarioValue,
    grid: Option<&Grid>,
    request: &replay::Request,
    stop: &crate::Stop,
) -> Result<String, Failure> {
    let loaded = loaded(&scenario, grid)?;
    let job = saltus_route::job::run_on(loaded, request, stop).map_err(route_failure)?;
    let Some((done, _)) = job.replay else {
        return Err(Failure::input(format!(
            "no route from start to goal: nothing to replay ({})",
            job.route.not_found_reason()
        )));
    };
    done.to_json().map_err(|e| Failure::mission(&e))
}

/// The replay of `saltus run SCENARIO` (`--runs`, `--seed`), montecarlo.json's text; runs and
/// seed default to the scenario's, else 100 and 1.
#[pyfunction]
#[pyo3(signature = (scenario, *, runs=None, seed=None))]
pub fn replay_json(
    py: Python<'_>,
    scenario: &Scenario,
    runs: Option<i128>,
    seed: Option<i128>,
) -> PyResult<String> {
    let runs = whole("runs", runs, 1)?
        .map(|r| usize::try_from(r).map_err(|_| Failure::input("runs: too many")))
        .transpose()?;
    let request = replay::Request { seed: whole("seed", seed, 0)?, runs };
    let value = scenario.inner.clone();
    let grid = scenario.grid.clone();
    detached(py, move |stop| replay_mission(value, grid, request, &stop))
}
