//! The candidate waypoints: a square lattice in the frame of the s-g line, over a corridor
//! around it.

use saltus_terrain::Terrain;

/// Which node a waypoint is, the same in every corridor: a wider corridor's lattice holds the
/// narrower one's points exactly, so a leg solved in one is known in the next.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum NodeKey {
    /// s.
    Start,
    /// g.
    Goal,
    /// The lattice point `i` spacings along s -> g and `j` across it (to the left), from s.
    Lattice(i64, i64),
}

/// The nodes of one corridor: s, g, then the lattice points on the terrain, in (i, j) order.
#[derive(Clone, Debug, PartialEq)]
pub struct Nodes {
    /// Each node's key.
    pub keys: Vec<NodeKey>,
    /// Each node's point, m, world: on the surface for the lattice's, as given for s and g.
    pub points: Vec<[f64; 3]>,
}

/// How many lattice indices reach `distance_m` at `spacing_m`, at least 0.
#[expect(clippy::cast_possible_truncation, reason = "the corridor and spacing are validated")]
fn steps(distance_m: f64, spacing_m: f64) -> i64 {
    (distance_m / spacing_m).floor().max(0.0) as i64
}

/// The number of lattice points (before any is dropped off the terrain) of the corridor of
/// half-width `half_width_m` around s-g of horizontal length `length_m`.
#[must_use]
pub fn lattice_size(length_m: f64, half_width_m: f64, spacing_m: f64) -> u128 {
    let along = steps(length_m + half_width_m, spacing_m) + steps(half_width_m, spacing_m) + 1;
    let across = 2 * steps(half_width_m, spacing_m) + 1;
    u128::from(along.unsigned_abs()) * u128::from(across.unsigned_abs())
}

/// The nodes of the corridor of half-width `half_width_m` around s-g, a lattice of
/// `spacing_m`: every lattice point the terrain has a height at, except those within a
/// quarter spacing of s or g (a leg to them would be a fraction of a hop).
#[must_use]
pub fn nodes(
    terrain: &Terrain,
    start: [f64; 3],
    goal: [f64; 3],
    half_width_m: f64,
    spacing_m: f64,
) -> Nodes {
    let (dx, dy) = (goal[0] - start[0], goal[1] - start[1]);
    let length_m = dx.hypot(dy);
    let (ux, uy) = (dx / length_m, dy / length_m);
    let mut keys = vec![NodeKey::Start, NodeKey::Goal];
    let mut points = vec![start, goal];
    let side = steps(half_width_m, spacing_m);
    let near = |p: [f64; 3], x: f64, y: f64| (p[0] - x).hypot(p[1] - y) < 0.25 * spacing_m;
    for i in -side..=steps(length_m + half_width_m, spacing_m) {
        for j in -side..=side {
            let (a, c) = (i as f64 * spacing_m, j as f64 * spacing_m);
            let (x, y) = (start[0] + a * ux - c * uy, start[1] + a * uy + c * ux);
            if near(start, x, y) || near(goal, x, y) {
                continue;
            }
            if let Some(z) = terrain.height_at(x, y) {
                keys.push(NodeKey::Lattice(i, j));
                points.push([x, y, z]);
            }
        }
    }
    Nodes { keys, points }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]

    use saltus_terrain::Grid;

    use super::*;

    fn flat(cols: usize, rows: usize) -> Terrain {
        let heights = std::iter::repeat_n(Some(2.0), cols * rows);
        Terrain::from_grid(
            Grid::new(cols, rows, (0.0, (rows - 1) as f64), (1.0, 1.0), heights).unwrap(),
        )
    }

    #[test]
    #[allow(clippy::float_cmp, reason = "the same point, to the bit")]
    fn a_wider_corridor_holds_the_narrower_ones_points_exactly() {
        let terrain = flat(101, 101);
        let (s, g) = ([20.0, 30.0, 2.0], [80.0, 70.0, 2.0]);
        let narrow = nodes(&terrain, s, g, 10.0, 7.0);
        let wide = nodes(&terrain, s, g, 20.0, 7.0);
        for (k, p) in narrow.keys.iter().zip(&narrow.points) {
            let at = wide.keys.iter().position(|w| w == k).unwrap();
            assert_eq!(wide.points[at], *p);
        }
        assert!(wide.keys.len() > narrow.keys.len());
    }

    #[test]
    fn points_off_the_terrain_or_on_the_ends_are_not_nodes() {
        let terrain = flat(41, 41);
        let (s, g) = ([5.0, 20.0, 2.0], [35.0, 20.0, 2.0]);
        let n = nodes(&terrain, s, g, 30.0, 5.0);
        assert_eq!(&n.keys[..2], &[NodeKey::Start, NodeKey::Goal]);
        assert!(!n.keys[2..].contains(&NodeKey::Lattice(0, 0)));
        assert!(!n.keys[2..].contains(&NodeKey::Lattice(6, 0)));
        for p in &n.points[2..] {
            assert!((0.0..=40.0).contains(&p[0]) && (0.0..=40.0).contains(&p[1]));
            assert!((p[2] - 2.0).abs() < 1e-12);
        }
        assert!(n.points.len() < usize::try_from(lattice_size(30.0, 30.0, 5.0)).unwrap());
    }
}
