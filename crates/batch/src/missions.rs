//! The missions of a manifest: explicit ones, then each `[[generate]]` drawn from its seed, in a
//! stable order, made one at a time as they are needed.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use saltus_format::manifest::{self, Manifest};

use crate::shard::Shard;
use crate::terrain::{BatchTerrain, LoadRule};
use crate::{BatchError, DrawError};

/// One mission of a manifest to run: its id, terrain and ends (`saltus_mission::Mission` is
/// one prepared).
#[derive(Clone, Debug, PartialEq)]
pub struct MissionSpec {
    /// Its id: the manifest's, or `<terrain>-<seed>-<n>` for the n-th of a `[[generate]]`.
    pub id: String,
    /// Its terrain's index in the manifest.
    pub terrain: usize,
    /// m, world.
    pub start: [f64; 3],
    /// m, world.
    pub goal: [f64; 3],
}

/// A batch: a valid manifest, read from its path, with its terrains loaded (or, for a GeoTIFF
/// over the [`LoadRule`], its header).
#[derive(Debug)]
pub struct Batch {
    /// Where the manifest was read from, as given.
    pub path: PathBuf,
    /// The manifest.
    pub manifest: Manifest,
    /// Its terrains, in its order.
    pub terrains: Vec<BatchTerrain>,
}

impl Batch {
    /// The manifest at `path`, its terrains by the default [`LoadRule`] and every mission it
    /// makes, each id once: every mission is drawn once here, so a bad `[[generate]]` stops
    /// the batch before any runs.
    ///
    /// # Errors
    /// [`BatchError::Manifest`], [`BatchError::Terrain`], [`BatchError::DuplicateId`],
    /// [`BatchError::Draw`].
    pub fn load(path: &Path) -> Result<Self, BatchError> {
        Self::load_with(path, &LoadRule::default())
    }

    /// [`Batch::load`] with the terrains loaded by `rule`.
    ///
    /// # Errors
    /// As [`Batch::load`].
    pub fn load_with(path: &Path, rule: &LoadRule) -> Result<Self, BatchError> {
        let manifest = manifest::read(path)
            .map_err(|source| BatchError::Manifest { path: path.to_owned(), source })?;
        let terrains = manifest
            .terrains
            .iter()
            .map(|t| {
                BatchTerrain::load(t, rule)
                    .map_err(|source| BatchError::Terrain { id: t.id.clone(), source })
            })
            .collect::<Result<_, _>>()?;
        let batch = Self { path: path.to_owned(), manifest, terrains };
        let missions = batch.missions();
        if let Some(id) = missions.duplicate() {
            return Err(BatchError::DuplicateId { path: path.to_owned(), id });
        }
        for mission in missions.iter() {
            mission.map_err(|e| batch.draw_error(e))?;
        }
        Ok(batch)
    }

    /// Its missions.
    #[must_use]
    pub fn missions(&self) -> Missions<'_> {
        Missions::new(&self.manifest, &self.terrains)
    }

    pub(crate) fn draw_error(&self, source: DrawError) -> BatchError {
        BatchError::Draw { path: self.path.clone(), source: Box::new(source) }
    }

    /// The missions of `shard` (all without one) whose ids are not in `done`, in order, made
    /// as they are taken.
    pub fn todo<'a>(
        &'a self,
        shard: Option<Shard>,
        done: &'a BTreeSet<String>,
    ) -> impl Iterator<Item = Result<MissionSpec, DrawError>> + Send + 'a {
        self.missions()
            .all()
            .enumerate()
            .filter(move |(i, _)| shard.is_none_or(|s| s.holds(*i)))
            .map(|(_, x)| x)
            .filter(|x| x.as_ref().map_or(true, |x| !done.contains(&x.id)))
    }
}

/// The missions of a manifest in a stable order (explicit ones, then each `[[generate]]`),
/// made one at a time as they are needed: a batch never holds them all.
#[derive(Clone, Debug)]
pub struct Missions<'a> {
    manifest: &'a Manifest,
    terrains: &'a [BatchTerrain],
    index: BTreeMap<&'a str, usize>,
}

impl<'a> Missions<'a> {
    /// The missions of `manifest` on its `terrains` (loaded, in its order).
    #[must_use]
    pub fn new(manifest: &'a Manifest, terrains: &'a [BatchTerrain]) -> Self {
        let index = manifest.terrains.iter().enumerate().map(|(i, t)| (t.id.as_str(), i)).collect();
        Self { manifest, terrains, index }
    }

    /// How many.
    #[must_use]
    pub fn len(&self) -> usize {
        self.manifest.missions.len() + self.manifest.generate.iter().map(|g| g.count).sum::<usize>()
    }

    /// Whether there are none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Every mission, in order.
    ///
    /// # Errors
    /// (Per item) when a `[[generate]]` entry cannot draw a start and goal both on its terrain.
    pub fn iter(&self) -> impl Iterator<Item = Result<MissionSpec, DrawError>> + Send + '_ {
        self.clone().all()
    }

    /// Every mission, in order, owning its borrows of the manifest.
    fn all(self) -> impl Iterator<Item = Result<MissionSpec, DrawError>> + Send + 'a {
        let Self { manifest, terrains, index } = self;
        let explicit = manifest.missions.iter().map({
            let index = index.clone();
            move |e| {
                Ok(MissionSpec {
                    id: e.id.clone(),
                    terrain: index[e.terrain.as_str()],
                    start: e.start,
                    goal: e.goal,
                })
            }
        });
        let generated = manifest.generate.iter().enumerate().flat_map(move |(gi, g)| {
            let t = index[g.terrain.as_str()];
            let mut rng = ChaCha12Rng::seed_from_u64(g.seed);
            (0..g.count).map(move |n| draw(gi, g, (t, &terrains[t]), n, &mut rng))
        });
        explicit.chain(generated)
    }

    /// The first id that two missions share. Generated ids are `<terrain>-<seed>-<n>`, read
    /// from the right (seed and n have no dashes): two `[[generate]]` entries share ids only
    /// when they share terrain and seed, and an explicit id is generated when it reads as one
    /// of theirs with n under the count.
    #[must_use]
    pub fn duplicate(&self) -> Option<String> {
        let mut explicit = BTreeSet::new();
        if let Some(e) = self.manifest.missions.iter().find(|e| !explicit.insert(e.id.as_str())) {
            return Some(e.id.clone());
        }
        let live: Vec<_> = self.manifest.generate.iter().filter(|g| g.count > 0).collect();
        for (i, g) in live.iter().enumerate() {
            if live[..i].iter().any(|h| h.terrain == g.terrain && h.seed == g.seed) {
                return Some(format!("{}-{}-0", g.terrain, g.seed));
            }
        }
        explicit
            .into_iter()
            .find(|id| {
                let mut parts = id.rsplitn(3, '-');
                let (Some(n), Some(seed), Some(terrain)) =
                    (parts.next(), parts.next(), parts.next())
                else {
                    return false;
                };
                live.iter().any(|g| {
                    g.terrain == terrain
                        && g.seed.to_string() == seed
                        && n.parse::<usize>().is_ok_and(|k| k < g.count && k.to_string() == n)
                })
            })
            .map(str::to_owned)
    }
}

/// The point `angle_rad` along the great circle from (longitude, latitude) `from_deg` that
/// leaves it at `heading_rad` counter-clockwise from east, (longitude, latitude) deg; the
/// longitude continues `from_deg`'s across +-180 deg (179.9 and 0.2 deg east: 180.1).
#[must_use]
pub fn along_great_circle_deg(
    from_deg: (f64, f64),
    angle_rad: f64,
    heading_rad: f64,
) -> (f64, f64) {
    let (lon, lat) = (from_deg.0.to_radians(), from_deg.1.to_radians());
    let ((sd, cd), (sl, cl), (sh, ch)) =
        (angle_rad.sin_cos(), lat.sin_cos(), heading_rad.sin_cos());
    let lat_to = (sl * cd + cl * sd * sh).clamp(-1.0, 1.0).asin();
    let lon_to = lon + (ch * sd * cl).atan2(cd - sl * lat_to.sin());
    (lon_to.to_degrees(), lat_to.to_degrees())
}

/// Mission `n` of `[[generate]]` entry `gi`: draws until both ends lie on the surface; a
/// terrain too small for the distances (or too full of holes) is an error of the manifest, and
/// so is a corridor DEM whose heights cannot be read at a drawn point.
///
/// The start is uniform over the terrain's extent (on a geographic DEM uniform in longitude
/// and latitude degrees), the distance uniform between the entry's, the heading uniform; on a
/// geographic DEM the goal is that distance along the great circle of the body's sphere
/// (height 0) from the start. The same draws from the seed on either kind of DEM.
fn draw(
    gi: usize,
    g: &manifest::GenerateEntry,
    (t, terrain): (usize, &BatchTerrain),
    n: usize,
    rng: &mut ChaCha12Rng,
) -> Result<MissionSpec, DrawError> {
    let (x0, x1, y0, y1) = terrain.extent();
    let radius_m = terrain.radius_m();
    let error = |read| DrawError {
        entry: gi,
        terrain: g.terrain.clone(),
        n,
        min_distance: g.min_distance,
        max_distance: g.max_distance,
        extent: (x0, x1, y0, y1),
        geographic: radius_m.is_some(),
        read,
    };
    let height = |x, y| terrain.height_at(x, y).map_err(|e| error(Some(Arc::new(e))));
    for _ in 0..1000 {
        let (sx, sy) = (rng.random_range(x0..=x1), rng.random_range(y0..=y1));
        let d = rng.random_range(g.min_distance..=g.max_distance);
        let a = rng.random_range(0.0..std::f64::consts::TAU);
        let (gx, gy) = match radius_m {
            None => (sx + d * a.cos(), sy + d * a.sin()),
            Some(r) => along_great_circle_deg((sx, sy), d / r, a),
        };
        // The goal is looked up only for a start on the surface: the draws are the same.
        let Some(sz) = height(sx, sy)? else { continue };
        if let Some(gz) = height(gx, gy)? {
            let id = format!("{}-{}-{n}", g.terrain, g.seed);
            return Ok(MissionSpec { id, terrain: t, start: [sx, sy, sz], goal: [gx, gy, gz] });
        }
    }
    Err(error(None))
}

#[cfg(test)]
mod tests {
    use super::*;
    use saltus_terrain::great_circle_m;

    #[test]
    fn a_goal_along_a_great_circle_is_its_distance_away_and_continues_across_180_deg() {
        let r = 3_396_190.0;
        let mut rng = ChaCha12Rng::seed_from_u64(4);
        for _ in 0..2000 {
            let from = (rng.random_range(-180.0..180.0), rng.random_range(-89.9..89.9));
            let d = rng.random_range(1.0..500.0);
            let a = rng.random_range(0.0..std::f64::consts::TAU);
            let to = along_great_circle_deg(from, d / r, a);
            let got = great_circle_m([from.0, from.1, 0.0], [to.0, to.1, 0.0], r);
            assert!((got - d).abs() < 1e-6, "{from:?} {d} {a}: {got}");
            assert!((to.0 - from.0).abs() < 180.0, "{from:?} -> {to:?}: no wrap");
        }
        // East along the equator, across the antimeridian: 180.1, not -179.9.
        let to = along_great_circle_deg((179.9, 0.0), 0.2_f64.to_radians(), 0.0);
        assert!((to.0 - 180.1).abs() < 1e-9 && to.1.abs() < 1e-9, "{to:?}");
        // North is a quarter turn from east.
        let to = along_great_circle_deg((10.0, 20.0), 1e-3, std::f64::consts::FRAC_PI_2);
        assert!((to.0 - 10.0).abs() < 1e-12 && to.1 > 20.0, "{to:?}");
    }
}
