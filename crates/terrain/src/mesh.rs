//! Triangle meshes, from Wavefront OBJ through tobj (in f64), with per-face materials.

use std::path::Path;

use crate::TerrainError;
use crate::bins::Bins;

/// Why [`Mesh::new`] refused its triangles.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// No triangle at all.
    #[error("the mesh has no triangles")]
    NoTriangles,
    /// A vertex has an infinite or NaN coordinate.
    #[error("vertex {number} is not finite: {position_m:?}")]
    VertexNotFinite {
        /// The vertex, counted from 1 as in OBJ files.
        number: usize,
        /// Its coordinates, m.
        position_m: [f64; 3],
    },
    /// The material ids do not number the triangles.
    #[error("one material entry per triangle is needed")]
    MaterialCount {
        /// Triangles given.
        triangles: usize,
        /// Material entries given.
        materials: usize,
    },
    /// A triangle names a vertex that does not exist.
    #[error("a triangle uses vertex {number}, past the {vertices} vertices")]
    VertexIndex {
        /// The vertex named, counted from 1 as in OBJ files.
        number: u64,
        /// How many vertices there are.
        vertices: usize,
    },
    /// Every triangle has no area.
    #[error("every triangle is degenerate (no area)")]
    AllDegenerate,
}

/// A triangle mesh in the world frame, metres.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    vertices: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
    materials: Vec<Option<u32>>,
    material_names: Vec<String>,
    /// The triangles by x-y bin, for [`Mesh::height_at`].
    bins: Bins,
}

/// Twice the area of triangle `t` projected on the x-y plane, signed (counter-clockwise
/// positive).
fn xy_area2(t: &[[f64; 3]; 3]) -> f64 {
    (t[1][0] - t[0][0]) * (t[2][1] - t[0][1]) - (t[2][0] - t[0][0]) * (t[1][1] - t[0][1])
}

impl Mesh {
    /// A mesh from vertices, triangles (vertex indices), a material id per triangle and the
    /// material names. Triangles with no area are dropped.
    ///
    /// # Errors
    /// [`MeshError`] when there are no triangles, a vertex is not finite, the material ids do
    /// not number the triangles, an index is out of range, or every triangle is degenerate.
    pub fn new(
        vertices: Vec<[f64; 3]>,
        triangles: Vec<[u32; 3]>,
        materials: Vec<Option<u32>>,
        material_names: Vec<String>,
    ) -> Result<Self, MeshError> {
        if triangles.is_empty() {
            return Err(MeshError::NoTriangles);
        }
        if let Some(i) = vertices.iter().position(|v| !v.iter().all(|c| c.is_finite())) {
            return Err(MeshError::VertexNotFinite { number: i + 1, position_m: vertices[i] });
        }
        if materials.len() != triangles.len() {
            return Err(MeshError::MaterialCount {
                triangles: triangles.len(),
                materials: materials.len(),
            });
        }
        let mut kept = Self {
            vertices,
            triangles: Vec::new(),
            materials: Vec::new(),
            material_names,
            bins: Bins::default(),
        };
        for (t, m) in triangles.into_iter().zip(materials) {
            if let Some(&bad) = t.iter().find(|&&i| i as usize >= kept.vertices.len()) {
                return Err(MeshError::VertexIndex {
                    number: u64::from(bad) + 1,
                    vertices: kept.vertices.len(),
                });
            }
            let p = t.map(|i| kept.vertices[i as usize]);
            let (u, v) = (
                [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]],
                [p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]],
            );
            let cross =
                [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
            let area2 = (cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]).sqrt();
            let scale = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
                .max(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            if area2 > 1e-12 * scale {
                kept.triangles.push(t);
                kept.materials.push(m);
            }
        }
        if kept.triangles.is_empty() {
            return Err(MeshError::AllDegenerate);
        }
        kept.bins = Bins::build(kept.triangles.len(), |i| kept.triangle(i));
        Ok(kept)
    }

    /// Reads every model of an OBJ file, triangulated, with the materials of its `mtllib`
    /// kept as names per face (`usemtl`).
    ///
    /// # Errors
    /// [`TerrainError`] naming the file and what is wrong.
    pub fn read_obj(path: &Path) -> Result<Self, TerrainError> {
        check_material_libraries(path)?;
        let options =
            tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
        let (models, materials) = tobj::load_obj(path, &options).map_err(|e| match e {
            tobj::LoadError::OpenFileFailed => TerrainError::Io {
                path: path.to_owned(),
                source: std::fs::File::open(path).err().unwrap_or_else(|| {
                    std::io::Error::new(std::io::ErrorKind::InvalidData, "tobj could not open it")
                }),
            },
            other => TerrainError::format(path, format!("not a valid OBJ file: {other}")),
        })?;
        // tobj drops a `usemtl` it cannot resolve without a word, so the names are checked
        // against the file's own lines.
        let text = std::fs::read_to_string(path)
            .map_err(|source| TerrainError::Io { path: path.to_owned(), source })?;
        let keyword = |line: &str, key: &str| {
            let rest = line.trim_start().strip_prefix(key)?;
            rest.starts_with(char::is_whitespace).then(|| rest.trim().to_owned())
        };
        let material_names: Vec<String> = match materials {
            Ok(m) => m.into_iter().map(|m| m.name).collect(),
            Err(e) if text.lines().any(|l| keyword(l, "mtllib").is_some()) => {
                return Err(TerrainError::format(
                    path,
                    format!("its materials (mtllib) could not be read: {e}"),
                ));
            }
            Err(_) => Vec::new(),
        };
        for (number, line) in text.lines().enumerate() {
            if let Some(name) = keyword(line, "usemtl")
                && !material_names.contains(&name)
            {
                return Err(TerrainError::format(
                    path,
                    format!("line {}: `usemtl {name}` names no material of its mtllib", number + 1),
                ));
            }
        }
        let mut vertices = Vec::new();
        let mut triangles = Vec::new();
        let mut face_materials = Vec::new();
        for model in &models {
            let base = u32::try_from(vertices.len())
                .map_err(|_| TerrainError::format(path, "more than 4 billion vertices"))?;
            vertices.extend(model.mesh.positions.chunks_exact(3).map(|p| [p[0], p[1], p[2]]));
            let material = model.mesh.material_id.and_then(|m| u32::try_from(m).ok());
            for t in model.mesh.indices.chunks_exact(3) {
                triangles.push([base + t[0], base + t[1], base + t[2]]);
                face_materials.push(material);
            }
        }
        Self::new(vertices, triangles, face_materials, material_names)
            .map_err(|e| TerrainError::format(path, e.to_string()))
    }

    /// The vertices, m.
    #[must_use]
    pub fn vertices(&self) -> &[[f64; 3]] {
        &self.vertices
    }

    /// The triangles, as vertex indices.
    #[must_use]
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Triangle `i` as world points.
    #[must_use]
    pub fn triangle(&self, i: usize) -> [[f64; 3]; 3] {
        self.triangles[i].map(|v| self.vertices[v as usize])
    }

    /// The material id of triangle `i` (an index into [`Mesh::material_names`]).
    #[must_use]
    pub fn material(&self, i: usize) -> Option<u32> {
        self.materials[i]
    }

    /// Material names, by id.
    #[must_use]
    pub fn material_names(&self) -> &[String] {
        &self.material_names
    }

    /// The highest point of the mesh above (x, y), `None` where no triangle covers it.
    #[must_use]
    pub fn height_at(&self, x: f64, y: f64) -> Option<f64> {
        self.height_among(x, y, self.bins.near(x, y).iter().map(|&i| i as usize))
    }

    /// The highest point above (x, y) of the triangles `candidates`.
    fn height_among(&self, x: f64, y: f64, candidates: impl Iterator<Item = usize>) -> Option<f64> {
        let mut best: Option<f64> = None;
        for i in candidates {
            let t = self.triangle(i);
            let area = xy_area2(&t);
            if area.abs() < 1e-300 {
                continue;
            }
            let p = [x, y, 0.0];
            let w0 = xy_area2(&[p, t[1], t[2]]) / area;
            let w1 = xy_area2(&[t[0], p, t[2]]) / area;
            let w2 = 1.0 - w0 - w1;
            let slack = -1e-12;
            if w0 >= slack && w1 >= slack && w2 >= slack {
                let z = w0 * t[0][2] + w1 * t[1][2] + w2 * t[2][2];
                best = Some(best.map_or(z, |b: f64| b.max(z)));
            }
        }
        best
    }
}

/// Refuses the lines of an OBJ's material libraries that tobj 4.0 panics on instead of
/// returning an error (found by `tools/fuzz mtl`): a colour (`Ka`, `Kd`, `Ks`, `Ke`) with fewer
/// than three numbers. A library that cannot be read is left to tobj, which says so.
fn check_material_libraries(obj: &Path) -> Result<(), TerrainError> {
    let Ok(text) = std::fs::read_to_string(obj) else { return Ok(()) };
    let dir = obj.parent().unwrap_or_else(|| Path::new(""));
    for line in text.lines() {
        if line.split_whitespace().next() != Some("mtllib") {
            continue;
        }
        // As tobj takes it: everything after the first space, trimmed.
        let name = line.split_once(' ').map_or("", |(_, rest)| rest.trim());
        let mtl = dir.join(name);
        let Ok(lib) = std::fs::read_to_string(&mtl) else { continue };
        for (n, l) in lib.lines().enumerate() {
            let mut words = l.split_whitespace();
            if let Some(key @ ("Ka" | "Kd" | "Ks" | "Ke")) = words.next()
                && words.count() < 3
            {
                return Err(TerrainError::format(
                    &mtl,
                    format!("line {}: `{key}` needs three numbers (r g b)", n + 1),
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]
    #![allow(clippy::float_cmp, reason = "the values compared are the ones given")]

    use super::*;

    const SQUARE: [[f64; 3]; 4] =
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];

    fn new(vertices: &[[f64; 3]], triangles: &[[u32; 3]]) -> Result<Mesh, MeshError> {
        Mesh::new(vertices.to_vec(), triangles.to_vec(), vec![None; triangles.len()], Vec::new())
    }

    #[test]
    fn bad_meshes_are_refused_by_variant() {
        assert_eq!(new(&SQUARE, &[]).unwrap_err(), MeshError::NoTriangles);
        let mut nan = SQUARE;
        nan[2][1] = f64::NAN;
        assert!(matches!(
            new(&nan, &[[0, 1, 2]]).unwrap_err(),
            MeshError::VertexNotFinite { number: 3, position_m } if position_m[1].is_nan()
        ));
        assert_eq!(
            Mesh::new(SQUARE.to_vec(), vec![[0, 1, 2]], vec![None; 2], Vec::new()).unwrap_err(),
            MeshError::MaterialCount { triangles: 1, materials: 2 }
        );
        let e = new(&SQUARE, &[[0, 1, 2], [0, 2, 4]]).unwrap_err();
        assert_eq!(e, MeshError::VertexIndex { number: 5, vertices: 4 });
        assert_eq!(e.to_string(), "a triangle uses vertex 5, past the 4 vertices");
        // Collinear and repeated vertices have no area.
        let line = [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [2.0, 2.0, 2.0]];
        assert_eq!(new(&line, &[[0, 1, 2], [0, 0, 1]]).unwrap_err(), MeshError::AllDegenerate);
        // A degenerate triangle among good ones is dropped, not refused.
        let mesh = new(&SQUARE, &[[0, 1, 2], [0, 0, 1], [0, 2, 3]]).unwrap();
        assert_eq!(mesh.triangles(), &[[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn heights_from_the_bins_are_those_of_every_triangle() {
        // A bumpy 30 x 20 height field, a huge tilted triangle under it, a vertical wall and a
        // sliver: every point's height by the bins is the one a scan of all triangles gives.
        let (nx, ny) = (30u32, 20u32);
        let mut v: Vec<[f64; 3]> = (0..=ny)
            .flat_map(|j| {
                (0..=nx).map(move |i| {
                    let (x, y) = (f64::from(i) * 0.7 + 3.0, f64::from(j) * 1.3 - 5.0);
                    [x, y, (x * 0.9).sin() + (y * 0.4).cos()]
                })
            })
            .collect();
        let id = |i: u32, j: u32| j * (nx + 1) + i;
        let mut t = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                t.extend([
                    [id(i, j), id(i + 1, j), id(i + 1, j + 1)],
                    [id(i, j), id(i + 1, j + 1), id(i, j + 1)],
                ]);
            }
        }
        let k = v.len() as u32;
        v.extend([[-50.0, -60.0, -9.0], [80.0, -40.0, -3.0], [0.0, 90.0, -1.0]]);
        v.extend([[10.0, 1.0, 0.0], [14.0, 1.0, 0.0], [10.0, 1.0, 5.0]]);
        v.extend([[5.0, 3.0, 2.0], [25.0, 3.000_001, 2.0], [5.0, 3.000_002, 2.5]]);
        t.extend([[k, k + 1, k + 2], [k + 3, k + 4, k + 5], [k + 6, k + 7, k + 8]]);
        let mesh = new(&v, &t).unwrap();
        let mut seed = 12_345u64;
        let mut unit = || {
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let all = 0..mesh.triangles().len();
        let mut covered = 0;
        for _ in 0..20_000 {
            let (x, y) = (-60.0 + 150.0 * unit(), -70.0 + 170.0 * unit());
            let want = mesh.height_among(x, y, all.clone());
            assert_eq!(mesh.height_at(x, y), want, "({x}, {y})");
            covered += usize::from(want.is_some());
        }
        // The grid's own vertices and edges, where the slack decides.
        for &p in &v {
            assert_eq!(mesh.height_at(p[0], p[1]), mesh.height_among(p[0], p[1], all.clone()));
        }
        assert!(covered > 5_000, "{covered}");
        assert_eq!(mesh.height_at(f64::NAN, 0.0), None);
        assert_eq!(mesh.height_at(1e9, 0.0), None);
        // Thousands of triangles across the whole extent and one tiny one: the bins stay
        // within their budget and still give every height.
        let mut v = vec![[0.0, 0.0, 0.0], [1000.0, 0.0, 0.0], [0.0, 1000.0, 0.0]];
        v.extend([[300.0, 300.0, 1.0], [300.001, 300.0, 1.0], [300.0, 300.001, 1.0]]);
        let mut t = vec![[3, 4, 5]];
        for k in 0..4000u32 {
            let z = f64::from(k) * 1e-3;
            v.extend([[0.0, 0.0, z], [1000.0, 0.0, z], [0.0, 1000.0, z]]);
            t.push([6 + 3 * k, 7 + 3 * k, 8 + 3 * k]);
        }
        let wide = new(&v, &t).unwrap();
        assert!(wide.bins.entries() <= 16 * t.len(), "{}", wide.bins.entries());
        let every = 0..wide.triangles().len();
        for (x, y) in [(300.0002, 300.0002), (100.0, 100.0), (999.0, 0.5), (600.0, 600.0)] {
            let z = wide.height_at(x, y);
            assert_eq!(z, wide.height_among(x, y, every.clone()), "({x}, {y})");
            assert_eq!(z.map(|z| (z - 3.999).abs() < 1e-9), (x + y < 1000.0).then_some(true));
        }
    }
}
