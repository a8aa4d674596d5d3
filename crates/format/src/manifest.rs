//! The batch manifest (TOML): terrains, scenario defaults, and missions, explicit or
//! generated.
//!
//! ```text
//! scenario = "../configs/mars.toml"    # defaults for every key of a scenario except terrain/start/goal
//! [[terrain]]
//! id = "jezero"
//! path = "tiles/jezero.png"            # relative to the manifest
//! raster = { cell_size = 1.0, z_scale = 0.000574, z_offset = -2583.9 }   # only for .png
//! [[mission]]
//! id = "m-001"
//! terrain = "jezero"
//! start = [100.0, 200.0, -2570.0]
//! goal = [180.0, 260.0, -2566.0]
//! [[generate]]                         # random pairs: ids "<terrain>-<seed>-<n>"
//! terrain = "jezero"
//! count = 1000
//! seed = 7
//! min_distance = 50.0                  # m, horizontal
//! max_distance = 150.0
//! ```
//!
//! Unknown keys are errors.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::scenario::{RasterFile, Scenario};
use crate::{FormatError, Problem};

/// The most missions one manifest makes (explicit and generated): a batch holds them all, about
/// 200 bytes each.
pub const MAX_MISSIONS: usize = 10_000_000;

/// `[[terrain]]`, as in the file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerrainEntry {
    /// Id missions name it by.
    pub id: String,
    /// Path, relative to the manifest.
    pub path: PathBuf,
    /// PNG heightmap scale.
    pub raster: Option<RasterFile>,
}

/// `[[mission]]`, as in the file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionEntry {
    /// Stable id.
    pub id: String,
    /// Terrain id.
    pub terrain: String,
    /// m, world.
    pub start: [f64; 3],
    /// m, world.
    pub goal: [f64; 3],
}

/// `[[generate]]`, as in the file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GenerateEntry {
    /// Terrain id.
    pub terrain: String,
    /// Missions to draw.
    pub count: usize,
    /// Seed of the draw.
    pub seed: u64,
    /// Least horizontal start-goal distance, m.
    pub min_distance: f64,
    /// Largest horizontal start-goal distance, m.
    pub max_distance: f64,
}

/// The manifest file, as in the file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ManifestFile {
    /// The scenario whose keys are every mission's defaults, relative to the manifest.
    pub scenario: PathBuf,
    /// Terrains.
    #[serde(default)]
    pub terrain: Vec<TerrainEntry>,
    /// Explicit missions.
    #[serde(default)]
    pub mission: Vec<MissionEntry>,
    /// Generated missions.
    #[serde(default)]
    pub generate: Vec<GenerateEntry>,
}

/// A valid manifest.
#[derive(Clone, Debug, PartialEq)]
pub struct Manifest {
    /// The defaults (its terrain, start and goal are replaced per mission).
    pub scenario: Scenario,
    /// Terrains, paths resolved against the manifest's folder.
    pub terrains: Vec<TerrainEntry>,
    /// Explicit missions.
    pub missions: Vec<MissionEntry>,
    /// Generated missions.
    pub generate: Vec<GenerateEntry>,
}

/// Reads and validates the manifest at `path`.
///
/// # Errors
/// [`FormatError`] naming the key at fault (or the line, for syntax).
pub fn read(path: &Path) -> Result<Manifest, FormatError> {
    let text = std::fs::read_to_string(path)
        .map_err(|error| FormatError::Read { field: String::new(), error })?;
    let file: ManifestFile = toml::from_str(&text).map_err(|e| FormatError::Toml(Box::new(e)))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let scenario_path = dir.join(&file.scenario);
    let scenario = crate::scenario::read(&scenario_path)
        .map_err(|e| FormatError::Scenario { path: scenario_path.clone(), error: Box::new(e) })?;
    let mut ids = std::collections::BTreeSet::new();
    let mut terrains = Vec::new();
    for (i, t) in file.terrain.iter().enumerate() {
        if !ids.insert(t.id.clone()) {
            return Err(FormatError::invalid(
                format!("terrain[{i}].id"),
                Problem::UsedTwice(t.id.clone()),
            ));
        }
        terrains.push(TerrainEntry { path: dir.join(&t.path), ..t.clone() });
    }
    let known = |key: String, id: &str| {
        if ids.contains(id) {
            Ok(())
        } else {
            Err(FormatError::invalid(key, Problem::NoSuchTerrain(id.to_owned())))
        }
    };
    let mut mission_ids = std::collections::BTreeSet::new();
    for (i, m) in file.mission.iter().enumerate() {
        known(format!("mission[{i}].terrain"), &m.terrain)?;
        if !mission_ids.insert(m.id.clone()) {
            return Err(FormatError::invalid(
                format!("mission[{i}].id"),
                Problem::UsedTwice(m.id.clone()),
            ));
        }
        for (key, p) in [("start", m.start), ("goal", m.goal)] {
            if !p.iter().all(|c| c.is_finite()) {
                return Err(FormatError::invalid(
                    format!("mission[{i}].{key}"),
                    Problem::NotFinitePoint,
                ));
            }
        }
    }
    let mut total = file.mission.len();
    for (i, g) in file.generate.iter().enumerate() {
        known(format!("generate[{i}].terrain"), &g.terrain)?;
        // Before any mission is drawn: a batch holds every mission of its manifest.
        total = total.saturating_add(g.count);
        if total > MAX_MISSIONS {
            return Err(FormatError::invalid(
                format!("generate[{i}].count"),
                Problem::TooManyMissions { count: g.count, total, max: MAX_MISSIONS },
            ));
        }
        if !(g.min_distance.is_finite()
            && g.min_distance > 0.0
            && g.max_distance.is_finite()
            && g.max_distance >= g.min_distance)
        {
            return Err(FormatError::invalid(
                format!("generate[{i}]"),
                Problem::Distances { min: g.min_distance, max: g.max_distance },
            ));
        }
    }
    Ok(Manifest { scenario, terrains, missions: file.mission, generate: file.generate })
}
