//! What a recording shows, in the mission frame, computed once for both file formats.

use std::collections::BTreeMap;

use nalgebra::{Point3, Unit, Vector3};
use saltus_geom::Cone;
use saltus_lift::{Hop3d, slice_heading};

use saltus_slice::Slice;

use crate::mesh::{DisplayMesh, MeshOptions, display_mesh};
use crate::{RecordOptions, RecordedMission, Replay};

/// One planned hop as drawn.
pub(crate) struct SceneHop {
    /// Planned take-off time on the replay's clock, s.
    pub takeoff_time_s: f64,
    /// The hop, shifted into the mission frame.
    pub hop: Hop3d,
    /// The arc, sampled evenly in time, m.
    pub arc: Vec<Point3<f64>>,
    /// The take-off cone: rays out of the take-off point along its allowed directions.
    pub takeoff_fan: Vec<[Point3<f64>; 2]>,
    /// The landing cone: rays out of the landing point against its allowed directions of
    /// arrival (where the robot may come from).
    pub landing_fan: Vec<[Point3<f64>; 2]>,
}

/// The Monte-Carlo replay as drawn.
pub(crate) struct SceneReplay {
    /// For each hop, the followed trajectory of every run that got that far, m.
    pub trajectories: Vec<Vec<Vec<Point3<f64>>>>,
    /// For each hop, every contact point, m, and whether it failed.
    pub contacts: Vec<Vec<(Point3<f64>, bool)>>,
    /// The position of every run along the replay's clock: (time, positions).
    pub robots: Vec<(f64, Vec<Point3<f64>>)>,
    /// For each closed loop, where each of its runs stood, start then after each hop, m.
    pub closed_paths: Vec<Vec<Vec<Point3<f64>>>>,
    /// For each hop, its failed open-loop trajectories by kind.
    pub failures: Vec<BTreeMap<String, u64>>,
}

/// Everything drawn, in the mission frame: metres from `origin`.
pub(crate) struct Scene {
    /// World position of the mission frame's origin: s's (x, y), z = 0.
    pub origin: Point3<f64>,
    pub mesh: DisplayMesh,
    pub chain: Vec<Point3<f64>>,
    /// s and g, snapped onto the surface.
    pub ends: [Point3<f64>; 2],
    pub hops: Vec<SceneHop>,
    /// The planned replay: (time, position) every `pose_step_s`.
    pub poses: Vec<(f64, Point3<f64>)>,
    pub replay: Option<SceneReplay>,
    /// The mission's length: the horizontal s-g distance, at least 1 m. Sizes of points,
    /// lines and cones are fractions of it, so that they read the same on any mission.
    pub length_m: f64,
}

/// The display mesh's options for `m`: a route's corridor widened to hold its legs.
fn mesh_options(m: &RecordedMission<'_>, options: &RecordOptions) -> MeshOptions {
    let (Some(first), Some(last)) = (m.legs.first(), m.legs.last()) else {
        return options.mesh;
    };
    if m.legs.len() == 1 {
        return options.mesh;
    }
    let ends: Vec<[f64; 3]> = m.legs.iter().map(|l| l.slice.goal).collect();
    let off_m = saltus_slice::farthest_off_line_m(first.slice.start, last.slice.goal, &ends);
    MeshOptions { corridor_m: options.mesh.corridor_m + off_m, ..options.mesh }
}

pub(crate) fn shift(p: Point3<f64>, origin: Point3<f64>) -> Point3<f64> {
    p - origin.coords
}

/// Rays of length `length_m` from `apex` along `rays` directions spread evenly over `cone`, in
/// the vertical plane of the horizontal direction `heading`; `sign` -1 points them against the
/// directions.
fn fan(
    apex: Point3<f64>,
    cone: &Cone,
    heading: Unit<Vector3<f64>>,
    sign: f64,
    (rays, length_m): (usize, f64),
) -> Vec<[Point3<f64>; 2]> {
    let n = rays.max(2);
    (0..n)
        .map(|k| {
            let a = cone.min_rad() + cone.width_rad() * k as f64 / (n - 1) as f64;
            let (sa, ca) = a.sin_cos();
            let direction = Vector3::new(ca * heading.x, ca * heading.y, sa);
            [apex, apex + direction * (sign * length_m)]
        })
        .collect()
}

impl Scene {
    /// The scene of `m`; `None` when it has no leg.
    pub(crate) fn new(m: &RecordedMission<'_>, options: &RecordOptions) -> Option<Self> {
        let (first, last) = (m.legs.first()?, m.legs.last()?);
        let (start, goal) = (first.slice.start, last.slice.goal);
        let origin = Point3::new(start[0], start[1], 0.0);
        let length_m = (goal[0] - start[0]).hypot(goal[1] - start[1]).max(1.0);
        // Cone rays: at least the option's length, and 4 % of the mission.
        let cone_length_m = options.cone_length_m.max(0.04 * length_m);
        let mesh = display_mesh(m.terrain, (start, goal), origin, &mesh_options(m, options));
        let in_frame = |s: &Slice, p| shift(Point3::from(s.world(p)), origin);
        let chain = m
            .legs
            .iter()
            .flat_map(|l| l.slice.vertices.iter().map(|&p| in_frame(l.slice, p)))
            .collect();
        let ends = [
            in_frame(first.slice, first.slice.chain_start()),
            in_frame(last.slice, last.slice.chain_goal()),
        ];
        let mut t0 = 0.0;
        let hops: Vec<SceneHop> = m
            .plan_hops()
            .zip(m.hops)
            .map(|((leg, h), h3)| {
                let hop = Hop3d {
                    takeoff: shift(h3.takeoff, origin),
                    landing: shift(h3.landing, origin),
                    ..*h3
                };
                let limits =
                    |seg: usize| leg.chain.segments().get(seg).and_then(|l| l.get(h.direction));
                let heading = slice_heading(leg.slice);
                let fan_of = |seg: usize, apex: Point3<f64>, landing: bool| {
                    limits(seg).map_or_else(Vec::new, |l| {
                        let (cone, sign) =
                            if landing { (&l.landing, -1.0) } else { (&l.takeoff, 1.0) };
                        fan(apex, cone, heading, sign, (options.cone_rays, cone_length_m))
                    })
                };
                let scene_hop = SceneHop {
                    takeoff_time_s: t0,
                    arc: hop.samples(options.arc_samples),
                    takeoff_fan: fan_of(h.takeoff_segment, hop.takeoff, false),
                    landing_fan: fan_of(h.landing_segment, hop.landing, true),
                    hop,
                };
                t0 += h3.flight_time_s;
                scene_hop
            })
            .collect();
        let end_s = t0;
        let step = options.pose_step_s;
        let steps = (end_s / step).ceil() as usize;
        // Each instant of the replay's clock with the hop flown then (the last one taken off).
        let times: Vec<(f64, usize)> = (0..=steps)
            .map(|k| {
                let t = (k as f64 * step).min(end_s);
                (t, hops.iter().rposition(|h| h.takeoff_time_s <= t).unwrap_or(0))
            })
            .collect();
        let poses = times
            .iter()
            .filter_map(|&(t, i)| {
                let h = hops.get(i)?;
                Some((t, h.hop.at((t - h.takeoff_time_s).min(h.hop.flight_time_s))))
            })
            .collect();
        let replay = m.replay.as_ref().map(|r| scene_replay(r, &hops, &times, origin));
        Some(Self { origin, mesh, chain, ends, hops, poses, replay, length_m })
    }

    /// A size of `share` of the mission's length, m.
    pub(crate) fn size_m(&self, share: f64) -> f64 {
        share * self.length_m
    }

    /// A radius of `share` of the mission's length, m, as rerun takes it.
    pub(crate) fn size(&self, share: f64) -> f32 {
        self.size_m(share) as f32
    }

    /// The end of the replay's clock, s.
    pub(crate) fn end_time_s(&self) -> f64 {
        self.hops.last().map_or(0.0, |h| h.takeoff_time_s + h.hop.flight_time_s)
    }
}

/// The replay as drawn, shifted by `origin`: each hop's trajectories and landings, the
/// open loop's robots at each instant of `times` (with the hop flown then), the closed loops'
/// paths and each hop's failures by kind.
fn scene_replay(
    r: &Replay<'_>,
    hops: &[SceneHop],
    times: &[(f64, usize)],
    origin: Point3<f64>,
) -> SceneReplay {
    let open = r.open_loop;
    let n = hops.len();
    let mut trajectories = vec![Vec::new(); n];
    for run in &open.traces {
        for (i, trace) in run.iter().enumerate().take(n) {
            trajectories[i].push(trace.iter().map(|&p| shift(p, origin)).collect());
        }
    }
    let contacts = open
        .contacts
        .iter()
        .map(|c| c.iter().map(|t| (shift(t.point, origin), t.failure.is_some())).collect())
        .collect();
    let h = r.config.noise.step_s;
    let robots = times
        .iter()
        .map(|&(t, i)| {
            let at = open
                .traces
                .iter()
                .filter_map(|run| {
                    let (trace, since) = match run.get(i) {
                        Some(tr) => (tr, t - hops.get(i)?.takeoff_time_s),
                        None => (run.last()?, f64::INFINITY),
                    };
                    let k =
                        if since.is_finite() { (since / h).floor() as usize } else { usize::MAX };
                    trace.get(k.min(trace.len().saturating_sub(1))).map(|&p| shift(p, origin))
                })
                .collect();
            (t, at)
        })
        .collect();
    let closed_paths = r
        .closed_loops
        .iter()
        .map(|l| {
            l.closed
                .runs
                .iter()
                .map(|run| run.path.iter().map(|&p| shift(p, origin)).collect())
                .collect()
        })
        .collect();
    let mut failures = vec![BTreeMap::new(); n];
    for e in &open.events {
        if let Some(f) = failures.get_mut(e.hop.wrapping_sub(1)) {
            *f.entry(e.failure.to_string()).or_default() += 1;
        }
    }
    SceneReplay { trajectories, contacts, robots, closed_paths, failures }
}
