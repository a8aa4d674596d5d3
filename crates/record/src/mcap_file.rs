//! The MCAP recording, for Foxglove: JSON messages with JSON Schemas, zstd chunks, summary and
//! indexes, log and publish times on the replay's clock.

use std::collections::BTreeMap;
use std::io::{BufWriter, Write as _};
use std::path::Path;

use nalgebra::Point3;
use serde::Serialize;
use serde_json::{Value, json};

use crate::foxglove::{
    Color, FrameTransform, IDENTITY, LinePrimitive, LineType, Pose, SceneEntity, SceneUpdate,
    SpherePrimitive, Time, TriangleListPrimitive, Unused, Vector3,
};
use crate::mesh::slope_color;
use crate::scene::{Scene, SceneHop, SceneReplay};
use crate::schema::{
    self, array, boolean, describe, nonnegative_integer, nullable, number, object, string,
};
use crate::{RecordError, RecordedMission, with_temporary};

/// The topics of an MCAP recording, with their schema names.
pub const TOPICS: [(&str, &str); 7] = [
    ("/scene", "foxglove.SceneUpdate"),
    ("/tf", "foxglove.FrameTransform"),
    ("/saltus/plan", "saltus.Plan"),
    ("/saltus/hop", "saltus.Hop"),
    ("/saltus/montecarlo/landing", "saltus.MonteCarloLanding"),
    ("/saltus/montecarlo/hop", "saltus.MonteCarloHop"),
    ("/saltus/montecarlo/reliability", "saltus.ReliabilityBin"),
];

/// The frame of the terrain's own coordinates.
pub const WORLD_FRAME: &str = "world";
/// The frame everything is drawn in: `world` shifted to s's (x, y).
pub const MISSION_FRAME: &str = "mission";
/// The frame of the planned hopper along the replay.
pub const HOPPER_FRAME: &str = "hopper";

/// `t_s` on the replay's clock as ns since the Unix epoch: the mission's epoch plus `t_s`.
fn ns(epoch_ns: u64, t_s: f64) -> u64 {
    epoch_ns.saturating_add((t_s.max(0.0) * 1e9).round() as u64)
}

fn vec3(p: Point3<f64>) -> Vector3 {
    p.into()
}

fn saltus_vector3() -> Value {
    object("saltus.Vector3", "A point, m", &[("x", number()), ("y", number()), ("z", number())])
}

fn plan_schema() -> Value {
    object(
        "saltus.Plan",
        "The plan: fewest hops, then least total take-off speed",
        &[
            ("mission", string()),
            ("feasible", boolean()),
            ("hops", nonnegative_integer()),
            ("total_takeoff_speed_mps", number()),
            ("flight_time_s", number()),
            ("points_per_segment", nonnegative_integer()),
            (
                "origin_m",
                describe(saltus_vector3(), "World position of the mission frame's origin"),
            ),
            ("start_m", describe(saltus_vector3(), "s on the surface, mission frame")),
            ("goal_m", describe(saltus_vector3(), "g on the surface, mission frame")),
        ],
    )
}

fn hop_schema() -> Value {
    let margins = object(
        "saltus.Margins",
        "Distance to every limit: angles in degrees, speeds in m/s",
        &[
            ("takeoff_cone_deg", number()),
            ("landing_cone_deg", number()),
            ("takeoff_speed_mps", number()),
            ("landing_speed_mps", number()),
            ("clearance_m", nullable(&number())),
        ],
    );
    object(
        "saltus.Hop",
        "One planned hop, mission frame",
        &[
            ("hop", nonnegative_integer()),
            ("takeoff_time_s", number()),
            ("flight_time_s", number()),
            ("takeoff_m", saltus_vector3()),
            ("landing_m", saltus_vector3()),
            ("heading_deg", number()),
            ("takeoff_angle_deg", number()),
            ("takeoff_speed_mps", number()),
            ("landing_angle_deg", number()),
            ("landing_speed_mps", number()),
            ("binding", array(string())),
            ("margins", margins),
        ],
    )
}

fn landing_schema() -> Value {
    object(
        "saltus.MonteCarloLanding",
        "Where one open-loop trajectory met the terrain, mission frame",
        &[
            ("hop", nonnegative_integer()),
            ("run", nonnegative_integer()),
            ("point_m", saltus_vector3()),
            ("error_m", number()),
            ("failure", nullable(&string())),
        ],
    )
}

fn stats_schema() -> Value {
    let names = ["min", "q1", "median", "q3", "max", "mean"];
    let fields: Vec<(&str, Value)> = names.iter().map(|n| (*n, number())).collect();
    object("saltus.Stats", "Order statistics, m", &fields)
}

fn montecarlo_hop_schema() -> Value {
    let failure = object(
        "saltus.FailureCount",
        "Failed trajectories of one kind",
        &[("kind", string()), ("count", nonnegative_integer())],
    );
    object(
        "saltus.MonteCarloHop",
        "One planned hop's landings over all open-loop runs",
        &[
            ("hop", nonnegative_integer()),
            ("planned_m", saltus_vector3()),
            ("trajectories", nonnegative_integer()),
            ("error_m", nullable(&stats_schema())),
            ("failures", array(failure)),
        ],
    )
}

fn reliability_schema() -> Value {
    object(
        "saltus.ReliabilityBin",
        "A closed loop's hops whose predicted success lies in [success_min, success_max)",
        &[
            ("planner", string()),
            ("success_min", number()),
            ("success_max", number()),
            ("hops", nonnegative_integer()),
            ("predicted_success", number()),
            ("observed_success", number()),
            ("wilson95", array(number())),
        ],
    )
}

/// The JSON Schema of each topic of [`TOPICS`], in order.
#[must_use]
pub fn schemas() -> [Value; 7] {
    [
        schema::foxglove::scene_update(),
        schema::foxglove::frame_transform(),
        plan_schema(),
        hop_schema(),
        landing_schema(),
        montecarlo_hop_schema(),
        reliability_schema(),
    ]
}

/// Messages to write: (log time ns, topic index, JSON).
struct Outbox {
    /// The mission's epoch, ns since the Unix epoch: log times are this plus `sim_time`.
    epoch_ns: u64,
    messages: Vec<(u64, usize, Vec<u8>)>,
}

impl Outbox {
    fn push(
        &mut self,
        t_s: f64,
        topic: usize,
        message: &impl Serialize,
    ) -> Result<(), RecordError> {
        let bytes = serde_json::to_vec(message).map_err(RecordError::Encode)?;
        self.messages.push((ns(self.epoch_ns, t_s), topic, bytes));
        Ok(())
    }
}

/// One open-loop landing of `/saltus/montecarlo/landing`, typed rather than a `json!` map:
/// there are tens of thousands. Its fields are in alphabetical order, as the other messages'
/// `json!` maps write their keys.
#[derive(Serialize)]
struct Landing {
    error_m: f64,
    failure: Option<saltus_montecarlo::Failure>,
    hop: usize,
    point_m: Vector3,
    run: usize,
}

fn scene(entities: Vec<SceneEntity>) -> SceneUpdate {
    SceneUpdate { deletions: Unused, entities }
}

fn spheres(
    points: impl Iterator<Item = (Point3<f64>, [u8; 4])>,
    size_m: f64,
) -> Vec<SpherePrimitive> {
    points
        .map(|(p, c)| SpherePrimitive {
            pose: Pose::at(p),
            size: Vector3 { x: size_m, y: size_m, z: size_m },
            color: c.into(),
        })
        .collect()
}

fn static_entities(s: &Scene, epoch_ns: u64) -> Vec<SceneEntity> {
    let t = Time::from_ns(epoch_ns);
    let mut terrain = SceneEntity::new(t, MISSION_FRAME, "terrain");
    let m = &s.mesh;
    terrain.triangles.push(TriangleListPrimitive {
        pose: Pose::at(Point3::origin()),
        points: m.positions.iter().map(|p| vec3(Point3::from(p.map(f64::from)))).collect(),
        color: Color::from([128, 128, 128, 255]),
        colors: m.slope_rad.iter().map(|&a| slope_color(a).into()).collect(),
        indices: m.triangles.iter().flatten().copied().collect(),
    });
    let mut chain = SceneEntity::new(t, MISSION_FRAME, "chain");
    chain.lines.push(LinePrimitive::new(
        LineType::Strip,
        s.chain.iter().map(|&p| vec3(p)).collect(),
        [20, 20, 20, 255],
        s.size_m(0.004),
    ));
    let mut ends = SceneEntity::new(t, MISSION_FRAME, "ends");
    ends.spheres = spheres(
        [(s.ends[0], [20, 160, 60, 255]), (s.ends[1], [200, 30, 30, 255])].into_iter(),
        s.size_m(0.024),
    );
    let mut out = vec![terrain, chain, ends];
    if s.hops.is_empty() {
        return out;
    }
    let mut arcs = SceneEntity::new(t, MISSION_FRAME, "plan/arcs");
    arcs.lines = s
        .hops
        .iter()
        .map(|h| {
            LinePrimitive::new(
                LineType::Strip,
                h.arc.iter().map(|&p| vec3(p)).collect(),
                [30, 110, 230, 255],
                s.size_m(0.006),
            )
        })
        .collect();
    let mut landings = SceneEntity::new(t, MISSION_FRAME, "plan/landings");
    landings.spheres =
        spheres(s.hops.iter().map(|h| (h.hop.landing, [30, 110, 230, 255])), s.size_m(0.014));
    let mut cones = SceneEntity::new(t, MISSION_FRAME, "plan/cones");
    let rays = |f: fn(&crate::scene::SceneHop) -> &Vec<[Point3<f64>; 2]>| -> Vec<Vector3> {
        s.hops.iter().flat_map(|h| f(h).iter().flatten().map(|&p| vec3(p))).collect()
    };
    cones.lines.push(LinePrimitive::new(
        LineType::List,
        rays(|h| &h.takeoff_fan),
        [40, 170, 90, 255],
        s.size_m(0.003),
    ));
    cones.lines.push(LinePrimitive::new(
        LineType::List,
        rays(|h| &h.landing_fan),
        [230, 140, 20, 255],
        s.size_m(0.003),
    ));
    let mut hopper = SceneEntity::new(t, HOPPER_FRAME, "hopper");
    hopper.frame_locked = true;
    hopper.spheres =
        spheres(std::iter::once((Point3::origin(), [250, 200, 0, 255])), s.size_m(0.024));
    out.extend([arcs, landings, cones, hopper]);
    out
}

fn deg(rad: f64) -> f64 {
    rad.to_degrees()
}

fn collect(m: &RecordedMission<'_>, s: &Scene) -> Result<Outbox, RecordError> {
    let epoch = m.epoch_unix_ns;
    let mut out = Outbox { epoch_ns: epoch, messages: Vec::new() };
    out.push(0.0, 0, &scene(static_entities(s, epoch)))?;
    let tf = |t_s: f64, parent: &str, child: &str, p: Point3<f64>| FrameTransform {
        timestamp: Time::from_ns(ns(epoch, t_s)),
        parent_frame_id: parent.to_owned(),
        child_frame_id: child.to_owned(),
        translation: vec3(p),
        rotation: IDENTITY,
    };
    out.push(0.0, 1, &tf(0.0, WORLD_FRAME, MISSION_FRAME, s.origin))?;
    for &(t, p) in &s.poses {
        out.push(t, 1, &tf(t, MISSION_FRAME, HOPPER_FRAME, p))?;
    }
    push_summary(&mut out, m, s)?;
    push_plan_hops(&mut out, m, s)?;
    let (Some(replay), Some(r)) = (&s.replay, &m.replay) else { return Ok(out) };
    for (i, sh) in s.hops.iter().enumerate() {
        push_hop_replay(&mut out, s, replay, i, sh)?;
        push_hop_landings(&mut out, s, (replay, r), i, sh)?;
    }
    // Each closed loop's reliability diagram, a message per bin, when the replay ends.
    for l in &r.closed_loops {
        for b in l.reliability {
            let bin = json!({
                "planner": l.planner,
                "success_min": b.success_min,
                "success_max": b.success_max,
                "hops": b.hops,
                "predicted_success": b.predicted_success,
                "observed_success": b.observed_success,
                "wilson95": b.wilson95,
            });
            out.push(s.end_time_s(), 6, &bin)?;
        }
    }
    Ok(out)
}

/// A point as JSON, m.
fn xyz(p: Point3<f64>) -> Value {
    json!({"x": p.x, "y": p.y, "z": p.z})
}

/// The mission's summary message.
fn push_summary(out: &mut Outbox, m: &RecordedMission<'_>, s: &Scene) -> Result<(), RecordError> {
    out.push(
        0.0,
        2,
        &json!({
            "mission": m.name,
            "feasible": m.feasible(),
            "hops": m.plan_hops().count(),
            "total_takeoff_speed_mps": m.legs.iter().map(|l| l.plan.total_takeoff_speed()).sum::<f64>(),
            "flight_time_s": s.end_time_s(),
            "points_per_segment": m.legs.first().map(|l| l.plan.points_per_segment),
            "origin_m": xyz(s.origin),
            "start_m": xyz(s.ends[0]),
            "goal_m": xyz(s.ends[1]),
        }),
    )?;
    Ok(())
}

/// A message for each planned hop, at its take-off.
fn push_plan_hops(out: &mut Outbox, m: &RecordedMission<'_>, s: &Scene) -> Result<(), RecordError> {
    for (i, ((_, h), sh)) in m.plan_hops().zip(&s.hops).enumerate() {
        let g = &h.margins;
        out.push(
            sh.takeoff_time_s,
            3,
            &json!({
                "hop": i + 1,
                "takeoff_time_s": sh.takeoff_time_s,
                "flight_time_s": h.flight_time_s,
                "takeoff_m": xyz(sh.hop.takeoff),
                "landing_m": xyz(sh.hop.landing),
                "heading_deg": deg(sh.hop.heading_rad),
                "takeoff_angle_deg": deg(h.takeoff_angle_rad),
                "takeoff_speed_mps": h.takeoff_speed,
                "landing_angle_deg": deg(h.landing_angle_rad),
                "landing_speed_mps": h.landing_speed,
                "binding": h.binding.iter().map(|c| c.name()).collect::<Vec<_>>(),
                "margins": {
                    "takeoff_cone_deg": deg(g.takeoff_cone_rad),
                    "landing_cone_deg": deg(g.landing_cone_rad),
                    "takeoff_speed_mps": g.takeoff_speed,
                    "landing_speed_mps": g.landing_speed,
                    "clearance_m": g.clearance_m,
                },
            }),
        )?;
    }
    Ok(())
}

/// The open loop's trajectories of hop `i` (from its take-off) and its landing points (at its
/// planned landing).
fn push_hop_replay(
    out: &mut Outbox,
    s: &Scene,
    replay: &SceneReplay,
    i: usize,
    sh: &SceneHop,
) -> Result<(), RecordError> {
    let hop = i + 1;
    let landed_s = sh.takeoff_time_s + sh.hop.flight_time_s;
    let mut tracks = SceneEntity::new(
        Time::from_ns(ns(out.epoch_ns, sh.takeoff_time_s)),
        MISSION_FRAME,
        &format!("montecarlo/hop_{hop}/trajectories"),
    );
    tracks.lines = replay
        .trajectories
        .get(i)
        .into_iter()
        .flatten()
        .map(|t| {
            LinePrimitive::new(
                LineType::Strip,
                t.iter().map(|&p| vec3(p)).collect(),
                [120, 120, 200, 90],
                s.size_m(0.0016),
            )
        })
        .collect();
    out.push(sh.takeoff_time_s, 0, &scene(vec![tracks]))?;
    let mut cloud = SceneEntity::new(
        Time::from_ns(ns(out.epoch_ns, landed_s)),
        MISSION_FRAME,
        &format!("montecarlo/hop_{hop}/landings"),
    );
    cloud.spheres =
        spheres(
            replay.contacts.get(i).into_iter().flatten().map(|&(p, failed)| {
                (p, if failed { [230, 20, 20, 255] } else { [200, 40, 160, 255] })
            }),
            s.size_m(0.004),
        );
    out.push(landed_s, 0, &scene(vec![cloud]))?;
    Ok(())
}

/// The open loop's landings of hop `i`, one message each, and their statistics, at its planned
/// landing.
fn push_hop_landings(
    out: &mut Outbox,
    s: &Scene,
    (replay, r): (&SceneReplay, &crate::Replay<'_>),
    i: usize,
    sh: &SceneHop,
) -> Result<(), RecordError> {
    let hop = i + 1;
    let landed_s = sh.takeoff_time_s + sh.hop.flight_time_s;
    for t in r.open_loop.contacts.get(i).into_iter().flatten() {
        let landing = Landing {
            error_m: t.error_m,
            failure: t.failure,
            hop,
            point_m: vec3(crate::scene::shift(t.point, s.origin)),
            run: t.run,
        };
        out.push(landed_s, 4, &landing)?;
    }
    if let Some(l) = r.open_loop.landings.get(i) {
        let failures = replay.failures.get(i).cloned().unwrap_or_default();
        out.push(
            landed_s,
            5,
            &json!({
                "hop": hop,
                "planned_m": xyz(crate::scene::shift(l.planned, s.origin)),
                "trajectories": l.trajectories,
                "error_m": l.error_m.map(|e| json!({
                    "min": e.min, "q1": e.q1, "median": e.median,
                    "q3": e.q3, "max": e.max, "mean": e.mean,
                })),
                "failures": failures.iter().map(|(k, n)| json!({"kind": k, "count": n})).collect::<Vec<_>>(),
            }),
        )?;
    }
    Ok(())
}

/// Writes the MCAP recording of `mission`, drawn as `scene`, to `path`, atomically.
pub(crate) fn write(
    mission: &RecordedMission<'_>,
    scene: &Scene,
    path: &Path,
) -> Result<(), RecordError> {
    let mut outbox = collect(mission, scene)?;
    // Foxglove plays messages in log-time order; keep each topic's own order within a time.
    outbox.messages.sort_by_key(|&(t, topic, _)| (t, topic));
    let bad = RecordError::Mcap;
    with_temporary(path, |tmp| {
        let file = std::fs::File::create(tmp)
            .map_err(|source| RecordError::Io { path: tmp.to_owned(), source })?;
        let mut w = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            // Level 1, not the default 3: on the Mars main job's recording 0.2 G fewer
            // instructions (of 2.2 G for both recordings) and a smaller file (4.93 MB against
            // 5.46 MB).
            .compression_level(1)
            // One thread: the same bytes on every machine.
            .compression_threads(0)
            .profile("")
            .library(concat!("saltus ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(bad)?;
        let mut channels = Vec::new();
        for ((topic, name), schema) in TOPICS.iter().zip(schemas()) {
            let data = serde_json::to_vec(&schema).map_err(RecordError::Encode)?;
            let id = w.add_schema(name, "jsonschema", &data).map_err(bad)?;
            channels.push(w.add_channel(id, topic, "json", &BTreeMap::new()).map_err(bad)?);
        }
        let mut metadata = BTreeMap::new();
        metadata.insert("mission".to_owned(), mission.name.to_owned());
        metadata.insert("origin_m".to_owned(), format!("{:?}", scene.origin));
        metadata.insert("epoch_unix_ns".to_owned(), mission.epoch_unix_ns.to_string());
        if let Some(r) = &mission.replay {
            metadata.insert("seed".to_owned(), r.config.seed.to_string());
            metadata.insert("runs".to_owned(), r.config.runs.to_string());
        }
        w.write_metadata(&mcap::records::Metadata { name: "saltus".to_owned(), metadata })
            .map_err(bad)?;
        let mut sequence = vec![0u32; channels.len()];
        for (t, topic, data) in &outbox.messages {
            sequence[*topic] += 1;
            let header = mcap::records::MessageHeader {
                channel_id: channels[*topic],
                sequence: sequence[*topic],
                log_time: *t,
                publish_time: *t,
            };
            w.write_to_known_channel(&header, data).map_err(bad)?;
        }
        w.finish().map_err(bad)?;
        let mut inner = w.into_inner();
        inner.flush().map_err(|source| RecordError::Io { path: tmp.to_owned(), source })?;
        drop(
            inner
                .into_inner()
                .map_err(|e| RecordError::Io { path: tmp.to_owned(), source: e.into_error() })?,
        );
        crate::inspect::mcap(tmp, |_, _, _, _| {}).map(|_| ())
    })
}
