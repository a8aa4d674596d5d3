//! `saltus.Scenario`: a scenario file, read as `saltus` reads it, with keyword overrides.

use std::path::PathBuf;
use std::sync::Arc;

use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyString};
use saltus_chta::risk::Objective;
use saltus_terrain::Grid;

use crate::terrain::Terrain;
use crate::{Failure, Kind};

/// The terrain path of a scenario planned on a terrain given as an array.
const ARRAY_TERRAIN: &str = "<array>";

/// A valid scenario, and the height field it plans on when that was given as an array.
#[pyclass(module = "saltus", frozen)]
pub struct Scenario {
    pub(crate) inner: saltus_format::scenario::Scenario,
    /// The terrain given as an array (`Terrain.from_array`), instead of the terrain file.
    pub(crate) grid: Option<Arc<Grid>>,
}

/// `value` as a TOML value for the scenario key `key`: booleans, integers, floats, strings,
/// paths, sequences and numpy arrays (as lists), dicts (as tables).
fn to_toml(key: &str, value: &Bound<'_, PyAny>) -> Result<toml::Value, Failure> {
    let wrong = || {
        let ty = value.get_type().name().map_or_else(|_| "?".to_owned(), |n| n.to_string());
        Failure::input(format!("{key}: a {ty} cannot be a scenario value"))
    };
    if let Ok(b) = value.cast::<PyBool>() {
        return Ok(toml::Value::Boolean(b.is_true()));
    }
    if value.is_instance_of::<PyInt>() {
        return value.extract::<i64>().map(toml::Value::Integer).map_err(|_| wrong());
    }
    if value.is_instance_of::<PyFloat>() {
        return value.extract::<f64>().map(toml::Value::Float).map_err(|_| wrong());
    }
    if let Ok(s) = value.cast::<PyString>() {
        return Ok(toml::Value::String(s.to_string()));
    }
    if let Ok(d) = value.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, v) in d.iter() {
            let k: String = k.extract().map_err(|_| wrong())?;
            let inner = to_toml(&format!("{key}.{k}"), &v)?;
            table.insert(k, inner);
        }
        return Ok(toml::Value::Table(table));
    }
    if let Ok(p) = value.extract::<PathBuf>() {
        return Ok(toml::Value::String(p.display().to_string()));
    }
    // numpy arrays and scalars: as the Python values they hold.
    if let Ok(plain) = value.call_method0("tolist")
        && !plain.is(value)
        && !plain.hasattr("tolist").unwrap_or(true)
    {
        return to_toml(key, &plain);
    }
    if let Ok(items) = value.try_iter() {
        let mut out = Vec::new();
        for (i, item) in items.enumerate() {
            let item = item.map_err(|_| wrong())?;
            out.push(to_toml(&format!("{key}[{i}]"), &item)?);
        }
        return Ok(toml::Value::Array(out));
    }
    Err(wrong())
}

/// The scenario's terrain replaced by `terrain`: a path (relative to the working folder, as
/// Python opens files) or a `Terrain`.
fn replace_terrain(
    scenario: &mut saltus_format::scenario::Scenario,
    terrain: &Bound<'_, PyAny>,
) -> Result<Option<Arc<Grid>>, Failure> {
    if let Ok(t) = terrain.cast::<Terrain>() {
        let t = t.get();
        return Ok(match &t.path {
            Some(path) => {
                // Read again by the mission as `saltus plan` reads it (a GeoTIFF's corridor).
                scenario.terrain.clone_from(path);
                scenario.png = t.png.or(scenario.png);
                None
            }
            None => {
                scenario.terrain = PathBuf::from(ARRAY_TERRAIN);
                Some(Arc::clone(&t.grid))
            }
        });
    }
    let path: PathBuf = terrain
        .extract()
        .map_err(|_| Failure::input("terrain: expected a path or a saltus.Terrain"))?;
    scenario.terrain = path;
    Ok(None)
}

#[pymethods]
impl Scenario {
    /// Reads a scenario file as `saltus plan` does; each keyword replaces that key of the file
    /// (a table replaces the whole table), `terrain` by a path or a `Terrain`.
    #[staticmethod]
    #[pyo3(signature = (path, **overrides))]
    fn from_toml(path: PathBuf, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut table = toml::Table::new();
        let mut terrain = None;
        for (k, v) in overrides.map(|d| d.iter()).into_iter().flatten() {
            let k: String = k.extract()?;
            if k == "terrain" {
                terrain = Some(v);
            } else {
                let value = to_toml(&k, &v)?;
                table.insert(k, value);
            }
        }
        let invalid = |e: saltus_format::FormatError| {
            Failure::input(format!(
                "invalid scenario {}: {}",
                path.display(),
                saltus_mission::error_chain(&e)
            ))
        };
        let mut inner = if table.is_empty() {
            saltus_format::scenario::read(&path).map_err(invalid)?
        } else {
            saltus_format::scenario::read_with(&path, table).map_err(invalid)?
        };
        let grid = match terrain {
            Some(t) => replace_terrain(&mut inner, &t)?,
            None => None,
        };
        Ok(Self { inner, grid })
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// The terrain file (resolved against the scenario's folder), or "<array>".
    #[getter]
    fn terrain(&self) -> String {
        self.inner.terrain.display().to_string()
    }

    /// The start, in the terrain's coordinates.
    #[getter]
    fn start(&self) -> (f64, f64, f64) {
        let [x, y, z] = self.inner.start;
        (x, y, z)
    }

    /// The goal, in the terrain's coordinates.
    #[getter]
    fn goal(&self) -> (f64, f64, f64) {
        let [x, y, z] = self.inner.goal;
        (x, y, z)
    }

    /// "line" or "waypoints".
    #[getter]
    fn routing(&self) -> &'static str {
        self.inner.routing.name()
    }

    /// "fewest_hops", "safest" or "min_success".
    #[getter]
    fn objective(&self) -> &'static str {
        match self.inner.objective {
            Objective::FewestHops => "fewest_hops",
            Objective::Safest => "safest",
            Objective::MinSuccess(_) => "min_success",
        }
    }

    /// The success probability the plan must reach (objective "min_success"), else None.
    #[getter]
    fn min_success(&self) -> Option<f64> {
        match self.inner.objective {
            Objective::MinSuccess(p) => Some(p),
            _ => None,
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, terrain={:?}, routing={:?}, objective={:?})",
            self.inner.name,
            self.terrain(),
            self.routing(),
            self.objective()
        )
    }
}

impl Scenario {
    /// This scenario with `routing` and `objective` (a name, or the success probability of
    /// "min_success") when given.
    pub(crate) fn with(
        &self,
        routing: Option<&str>,
        objective: Option<&Bound<'_, PyAny>>,
    ) -> Result<saltus_format::scenario::Scenario, Failure> {
        let mut s = self.inner.clone();
        let input = |e: saltus_format::FormatError| Failure::of(Kind::Input, &e);
        if let Some(r) = routing {
            s.routing = saltus_format::scenario::Routing::from_name(r).map_err(input)?;
        }
        if let Some(o) = objective {
            s.objective = if let Ok(p) = o.extract::<f64>() {
                saltus_format::scenario::objective(None, Some(p))
            } else if let Ok(name) = o.extract::<String>() {
                saltus_format::scenario::objective(Some(&name), None)
            } else {
                return Err(Failure::input(
                    "objective: expected \"fewest_hops\", \"safest\" or a success probability",
                ));
            }
            .map_err(input)?;
        }
        Ok(s)
    }
}
