//! The exact slice of a height field: the line from s to g in fractional grid coordinates
//! crosses column lines, row lines and cell diagonals; between two crossings it stays inside
//! one triangle, where the surface is planar, so the crossings are the slice's vertices.

use saltus_geom::Point2;
use saltus_terrain::Grid;

use crate::SliceError;

/// Parameters t in (0, 1) where `a + t (b - a)` crosses an integer.
fn integer_crossings(a: f64, b: f64, out: &mut Vec<f64>) {
    let d = b - a;
    if d == 0.0 {
        return;
    }
    let (lo, hi) = if d > 0.0 { (a, b) } else { (b, a) };
    let mut k = lo.floor() + 1.0;
    while k < hi {
        out.push((k - a) / d);
        k += 1.0;
    }
}

pub(crate) fn walk(
    grid: &Grid,
    start: [f64; 3],
    goal: [f64; 3],
    length_m: f64,
) -> Result<(Vec<Point2>, Vec<Option<u32>>), SliceError> {
    let (i0, j0) = grid.to_index(start[0], start[1]);
    let (i1, j1) = grid.to_index(goal[0], goal[1]);
    let mut ts = vec![0.0];
    integer_crossings(i0, i1, &mut ts);
    integer_crossings(j0, j1, &mut ts);
    // The diagonals run from north-west to south-east corners: i - j is an integer on them.
    integer_crossings(i0 - j0, i1 - j1, &mut ts);
    ts.push(1.0);
    ts.sort_by(f64::total_cmp);
    let at = |t: f64| (i0 + t * (i1 - i0), j0 + t * (j1 - j0));
    let mut points = Vec::with_capacity(ts.len());
    let mut last_good: Option<f64> = None;
    for t in ts {
        let (i, j) = at(t);
        let Some(z) = grid.height_at_index(i, j) else {
            // Where exactly the surface ends: bisect between the last good point and this one.
            let (mut good, mut bad) = (last_good.unwrap_or(t), t);
            if last_good.is_some() {
                for _ in 0..60 {
                    let mid = 0.5 * (good + bad);
                    let (mi, mj) = at(mid);
                    if grid.height_at_index(mi, mj).is_some() { good = mid } else { bad = mid }
                }
            }
            let u_m = good * length_m;
            return Err(if grid.cell_of(i, j).is_none() {
                SliceError::OffTerrain { u_m }
            } else {
                SliceError::Hole { u_m }
            });
        };
        points.push(Point2::new(t * length_m, z));
        last_good = Some(t);
    }
    let materials = vec![None; points.len().saturating_sub(1)];
    Ok((points, materials))
}
