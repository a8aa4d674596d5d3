//! The rerun recording (.rrd).

use std::path::Path;

use nalgebra::Point3;
use rerun::{
    Color, LineStrips2D, LineStrips3D, Mesh3D, Points2D, Points3D, RecordingStream, Scalars,
    TextLog, TextLogLevel, ViewCoordinates,
};

use saltus_montecarlo::{ClosedLoop, Failure};

use crate::mesh::slope_color;
use crate::scene::{Scene, SceneReplay};
use crate::{BlueprintGap, RecordError, RecordedMission, with_temporary};

/// The timeline of the replay, planned schedule: each hop takes off when the last one lands.
pub const SIM_TIME: &str = "sim_time";
/// The timeline of per-hop statistics: hop number, from 1.
pub const HOP: &str = "hop";
/// The timeline of the closed loops' running success rates: runs flown so far, from 1.
pub const RUN: &str = "run";

const ARC_COLOR: [u8; 4] = [30, 110, 230, 255];
const CHAIN_COLOR: [u8; 4] = [20, 20, 20, 255];
const TAKEOFF_CONE_COLOR: [u8; 4] = [40, 170, 90, 255];
const LANDING_CONE_COLOR: [u8; 4] = [230, 140, 20, 255];
const TRAJECTORY_COLOR: [u8; 4] = [120, 120, 200, 90];
const CONTACT_COLOR: [u8; 4] = [200, 40, 160, 255];
const FAILURE_COLOR: [u8; 4] = [230, 20, 20, 255];
const HOPPER_COLOR: [u8; 4] = [250, 200, 0, 255];

/// The colours of the closed loops' paths, in the order of [`crate::Replay::closed_loops`]
/// (cycled past the fourth): magenta, cyan, orange, violet, none of them the chain's, the
/// arcs' or the slope colours'.
pub const CLOSED_LOOP_COLORS: [[u8; 4]; 4] =
    [[230, 40, 200, 255], [0, 200, 220, 255], [255, 120, 0, 255], [140, 80, 255, 255]];

/// The colour's name, for the legend in the event log.
const CLOSED_LOOP_COLOR_NAMES: [&str; 4] = ["magenta", "cyan", "orange", "violet"];

/// The f32 the viewer takes.
fn f32s(p: Point3<f64>) -> [f32; 3] {
    [p.x as f32, p.y as f32, p.z as f32]
}

fn strip(points: &[Point3<f64>]) -> Vec<[f32; 3]> {
    points.iter().map(|&p| f32s(p)).collect()
}

fn rgba(c: [u8; 4]) -> Color {
    Color::from_unmultiplied_rgba(c[0], c[1], c[2], c[3])
}

/// What every logging step writes to and draws from.
#[derive(Clone, Copy)]
struct Log<'a> {
    rec: &'a RecordingStream,
    scene: &'a Scene,
}

/// Writes the rerun recording of `mission`, drawn as `scene`, to `path`, atomically: it
/// appears only complete, footer included.
pub(crate) fn write(
    mission: &RecordedMission<'_>,
    scene: &Scene,
    path: &Path,
) -> Result<(), RecordError> {
    with_temporary(path, |tmp| {
        // A fresh recording id for every file: rerun merges recordings that share one.
        let rec = rerun::RecordingStreamBuilder::new("saltus")
            .enabled(true)
            .save(tmp)
            .map_err(RecordError::Rerun)?;
        send_blueprint(&rec, scene)?;
        // The SDK's own wall-clock timeline would be a second, meaningless clock in the viewer.
        rec.set_log_time_enabled(false);
        log_all(Log { rec: &rec, scene }, mission).map_err(RecordError::Rerun)?;
        rec.flush_blocking().map_err(RecordError::RerunFlush)?;
        // The footer is written when the last handle goes.
        drop(rec);
        crate::inspect::rrd(tmp).map(|_| ())
    })
}

/// The default layout: the 3-D view of the mission beside the landing errors, the plan's
/// figures, the closed loops' success and the event log, the time panel on `sim_time`.
///
/// Returns the blueprint and the store path of its 3-D view.
fn blueprint(scene: &Scene) -> (rerun::blueprint::Blueprint, Option<String>) {
    use rerun::blueprint::{
        Blueprint, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial2DView,
        Spatial3DView, TextLogView, TimePanel, TimeSeriesView, Vertical,
    };
    let view3d: ContainerLike = Spatial3DView::new("mission").with_origin("/mission").into();
    let view3d_path = match &view3d {
        ContainerLike::View(v) => Some(v.blueprint_path().to_string()),
        _ => None,
    };
    let errors = TimeSeriesView::new("open-loop landing error, m")
        .with_origin("/stats/landing_error_m")
        .with_contents(["$origin/**", "- $origin/mean"]);
    let plan = TimeSeriesView::new("plan: take-off and landing speed, m/s; flight time, s")
        .with_origin("/stats/plan");
    let success = TimeSeriesView::new(
        "closed loops: success, share of runs reaching g (timeline run: running rate)",
    )
    .with_origin("/stats/success");
    let reliability = Spatial2DView::new(
        "hop reliability: failure per hop, log10, predicted (right: more) against observed (up: more)",
    )
    .with_origin("/stats/reliability");
    let events = TextLogView::new("events").with_origin("/events");
    let side = if scene.replay.is_some() {
        Vertical::new([
            errors.into(),
            plan.into(),
            success.into(),
            reliability.into(),
            events.into(),
        ])
    } else {
        Vertical::new([plan.into(), events.into()])
    };
    let bp =
        Blueprint::new(Horizontal::new([view3d, side.into()]).with_column_shares([0.62, 0.38]))
            .with_auto_layout(false)
            .with_auto_views(false)
            .with_blueprint_panel(
                BlueprintPanel::new()
                    .with_state(rerun::blueprint::components::PanelState::Collapsed),
            )
            .with_selection_panel(
                SelectionPanel::new()
                    .with_state(rerun::blueprint::components::PanelState::Collapsed),
            )
            .with_time_panel(TimePanel::new().with_timeline(SIM_TIME));
    (bp, view3d_path)
}

/// Where the 3-D view's eye starts, in the mission frame: (position, look target), m.
///
/// It looks at the middle of s-g, half-way up the arcs, from the right of the direction of
/// travel (s on the left, g on the right), raised 30 deg and drawn back towards s by a fifth of
/// the mission, at 1.1 mission lengths: the whole s-g line and every apex in frame at the
/// viewer's default field of view, terrain around them.
fn eye(scene: &Scene) -> (Point3<f64>, Point3<f64>) {
    let [s, g] = scene.ends;
    let (dx, dy) = (g[0] - s[0], g[1] - s[1]);
    let l = dx.hypot(dy).max(1e-9);
    let (ux, uy) = (dx / l, dy / l);
    let ground = s[2].min(g[2]);
    let apex =
        scene.hops.iter().flat_map(|h| h.arc.iter().map(|p| p[2])).fold(s[2].max(g[2]), f64::max);
    let target = Point3::new(0.5 * (s.x + g.x), 0.5 * (s.y + g.y), 0.5 * (ground + apex));
    let distance = 1.1 * scene.length_m;
    let (horizontal, up) =
        (distance * 30f64.to_radians().cos(), distance * 30f64.to_radians().sin());
    // The right of the direction of travel, turned back towards s.
    let (back, side) = (
        0.2 * scene.length_m,
        (horizontal * horizontal - 0.04 * scene.length_m * scene.length_m).max(0.0).sqrt(),
    );
    let position = Point3::new(
        target.x + side * uy - back * ux,
        target.y - side * ux - back * uy,
        target.z + up,
    );
    (position, target)
}

/// Sends the default layout to `rec`, made active and default.
///
/// The Rust SDK (0.36.3) builds views without their properties (`View::add_property` is
/// crate-private, and `Spatial3DView` has no setter for `EyeControls3D`), so the eye is logged
/// as the Python SDK's `Spatial3DView(eye_controls=...)` does: the `EyeControls3D` archetype at
/// the view's path plus `/EyeControls3D`, in the same blueprint store, at blueprint time 0.
fn send_blueprint(rec: &RecordingStream, scene: &Scene) -> Result<(), RecordError> {
    use rerun::external::re_sdk_types::blueprint::archetypes::EyeControls3D;
    use rerun::external::re_sdk_types::blueprint::components::Eye3DKind;
    use rerun::log::LogMsg;
    let (bp, view3d) = blueprint(scene);
    let view3d = view3d.ok_or(RecordError::Blueprint(BlueprintGap::No3dView))?;
    // The SDK's blueprint messages, caught in memory.
    let (sink, storage) =
        rerun::RecordingStreamBuilder::new("saltus").memory().map_err(RecordError::Rerun)?;
    bp.send(&sink, rerun::blueprint::BlueprintActivation { make_active: true, make_default: true })
        .map_err(RecordError::Rerun)?;
    let mut msgs = Vec::new();
    let mut activation = None;
    for msg in storage.take() {
        match msg {
            LogMsg::BlueprintActivationCommand(cmd) => activation = Some(cmd),
            m if m.store_id().kind() == rerun::StoreKind::Blueprint => msgs.push(m),
            _ => {}
        }
    }
    let Some(activation) = activation else {
        return Err(RecordError::Blueprint(BlueprintGap::NoActivation));
    };
    let id = activation.blueprint_id.clone();
    let (eye_stream, eye_storage) = rerun::RecordingStreamBuilder::new(id.application_id().clone())
        .recording_id(id.recording_id().clone())
        .blueprint()
        .memory()
        .map_err(RecordError::Rerun)?;
    eye_stream.set_time_sequence("blueprint", 0);
    let (position, target) = eye(scene);
    eye_stream
        .log(
            format!("{view3d}/EyeControls3D"),
            &EyeControls3D::new()
                .with_kind(Eye3DKind::Orbital)
                .with_position(f32s(position))
                .with_look_target(f32s(target))
                .with_eye_up([0.0, 0.0, 1.0]),
        )
        .map_err(RecordError::Rerun)?;
    msgs.extend(
        eye_storage
            .take()
            .into_iter()
            .filter(|m| matches!(m, LogMsg::ArrowMsg(..)) && *m.store_id() == id),
    );
    rec.send_blueprint(msgs, activation);
    Ok(())
}

fn log_all(log: Log<'_>, m: &RecordedMission<'_>) -> rerun::RecordingStreamResult<()> {
    let Log { rec, scene } = log;
    let o = scene.origin;
    rec.set_duration_secs(SIM_TIME, 0.0);
    rec.log(
        "events",
        &TextLog::new(format!(
            "mission {}: the mission frame is the world shifted by ({}, {}, {}) m",
            m.name, -o.x, -o.y, -o.z
        ))
        .with_level(TextLogLevel::INFO),
    )?;
    rec.reset_time();
    log_static(log)?;
    log_plan_stats(log, m)?;
    log_replay(log, m)?;
    Ok(())
}

/// Each statistic's line in the plots: its name and a colour of its own (the viewer's automatic
/// colours gave min and q3 nearly the same yellow).
const SERIES: [(&str, &str, [u8; 4]); 9] = [
    ("stats/landing_error_m/min", "min", [120, 180, 255, 255]),
    ("stats/landing_error_m/q1", "q1", [30, 110, 230, 255]),
    ("stats/landing_error_m/median", "median", [20, 20, 20, 255]),
    ("stats/landing_error_m/q3", "q3", [255, 120, 0, 255]),
    ("stats/landing_error_m/max", "max", [220, 30, 30, 255]),
    ("stats/landing_error_m/mean", "mean", [140, 140, 140, 255]),
    ("stats/plan/takeoff_speed_mps", "take-off speed, m/s", [40, 170, 90, 255]),
    ("stats/plan/landing_speed_mps", "landing speed, m/s", [230, 140, 20, 255]),
    ("stats/plan/flight_time_s", "flight time, s", [30, 110, 230, 255]),
];

fn log_static(log: Log<'_>) -> rerun::RecordingStreamResult<()> {
    let Log { rec, scene } = log;
    rec.log_static("mission", &ViewCoordinates::RIGHT_HAND_Z_UP())?;
    for (path, name, color) in SERIES {
        // Only for statistics the file has: no landing errors without a replay.
        let has = !scene.hops.is_empty()
            && (scene.replay.is_some() || !path.starts_with("stats/landing_error_m"));
        if !has {
            continue;
        }
        rec.log_static(
            path,
            &rerun::SeriesLines::new()
                .with_names([name])
                .with_colors([rgba(color)])
                .with_widths([2.0]),
        )?;
    }
    let mesh = &scene.mesh;
    rec.log_static(
        "mission/terrain",
        &Mesh3D::new(mesh.positions.iter().copied())
            .with_triangle_indices(
                mesh.triangles.iter().map(|&[a, b, c]| rerun::datatypes::UVec3D::new(a, b, c)),
            )
            .with_vertex_colors(mesh.slope_rad.iter().map(|&s| rgba(slope_color(s))))
            .with_vertex_normals(mesh.normals.iter().copied()),
    )?;
    rec.log_static(
        "mission/chain",
        &LineStrips3D::new([strip(&scene.chain)])
            .with_colors([rgba(CHAIN_COLOR)])
            .with_radii([scene.size(0.002)]),
    )?;
    rec.log_static(
        "mission/ends",
        &Points3D::new(scene.ends.map(f32s))
            .with_labels(["s", "g"])
            .with_radii([scene.size(0.012)])
            .with_colors([rgba([20, 160, 60, 255]), rgba([200, 30, 30, 255])]),
    )?;
    if scene.hops.is_empty() {
        return Ok(());
    }
    let labels: Vec<String> = (1..=scene.hops.len()).map(|i| format!("hop {i}")).collect();
    rec.log_static(
        "mission/plan/arcs",
        &LineStrips3D::new(scene.hops.iter().map(|h| strip(&h.arc)))
            .with_labels(labels)
            .with_colors([rgba(ARC_COLOR)])
            .with_radii([scene.size(0.003)]),
    )?;
    rec.log_static(
        "mission/plan/landings",
        &Points3D::new(scene.hops.iter().map(|h| f32s(h.hop.landing)))
            .with_radii([scene.size(0.007)])
            .with_colors([rgba(ARC_COLOR)]),
    )?;
    type Fan = fn(&crate::scene::SceneHop) -> &Vec<[Point3<f64>; 2]>;
    let cones: [(&str, Fan, [u8; 4]); 2] = [
        ("takeoff", |h| &h.takeoff_fan, TAKEOFF_CONE_COLOR),
        ("landing", |h| &h.landing_fan, LANDING_CONE_COLOR),
    ];
    for (end, fan, color) in cones {
        let rays = scene.hops.iter().flat_map(|h| fan(h).iter().map(|r| strip(r)));
        rec.log_static(
            format!("mission/plan/cones/{end}"),
            &LineStrips3D::new(rays.collect::<Vec<_>>())
                .with_colors([rgba(color)])
                .with_radii([scene.size(0.0015)]),
        )?;
    }
    Ok(())
}

/// The plan's figures of hop N, on both timelines: `hop` = N and `sim_time` = its take-off, so
/// that they show on the replay's clock too.
fn log_plan_stats(log: Log<'_>, m: &RecordedMission<'_>) -> rerun::RecordingStreamResult<()> {
    let Log { rec, scene } = log;
    for (i, ((_, h), sh)) in m.plan_hops().zip(&scene.hops).enumerate() {
        rec.set_time_sequence(HOP, i as i64 + 1);
        rec.set_duration_secs(SIM_TIME, sh.takeoff_time_s);
        rec.log("stats/plan/takeoff_speed_mps", &Scalars::single(h.takeoff_speed))?;
        rec.log("stats/plan/landing_speed_mps", &Scalars::single(h.landing_speed))?;
        rec.log("stats/plan/flight_time_s", &Scalars::single(h.flight_time_s))?;
    }
    rec.reset_time();
    Ok(())
}

fn log_replay(log: Log<'_>, m: &RecordedMission<'_>) -> rerun::RecordingStreamResult<()> {
    let Log { rec, scene } = log;
    for &(t, p) in &scene.poses {
        rec.set_duration_secs(SIM_TIME, t);
        rec.log(
            "mission/hopper",
            &Points3D::new([f32s(p)])
                .with_radii([scene.size(0.012)])
                .with_colors([rgba(HOPPER_COLOR)]),
        )?;
    }
    let Some((replay, r)) = scene.replay.as_ref().zip(m.replay.as_ref()) else {
        rec.reset_time();
        return Ok(());
    };
    log_open_loop(log, replay)?;
    let end = scene.end_time_s();
    rec.set_duration_secs(SIM_TIME, end);
    log_closed_loop_paths(log, r, replay)?;
    rec.reset_time();
    log_success(log, r)?;
    log_reliability(log, r)?;
    let Some((name, closed)) = r.closed_loops.first().map(|l| (l.planner, l.closed)) else {
        return Ok(());
    };
    rec.set_duration_secs(SIM_TIME, end);
    log_closed_loop_runs(log, name, closed)?;
    rec.reset_time();
    // Each hop's landing errors on both timelines: `hop` and `sim_time` = its planned landing.
    log_landing_errors(log, r)?;
    rec.reset_time();
    Ok(())
}

/// The open loop's robots over time, and each hop's trajectories, landings and failures.
fn log_open_loop(log: Log<'_>, replay: &SceneReplay) -> rerun::RecordingStreamResult<()> {
    let Log { rec, scene } = log;
    for (t, at) in &replay.robots {
        rec.set_duration_secs(SIM_TIME, *t);
        rec.log(
            "mission/montecarlo/robots",
            &Points3D::new(at.iter().map(|&p| f32s(p))).with_radii([scene.size(0.004)]),
        )?;
    }
    for (i, h) in scene.hops.iter().enumerate() {
        let hop = i + 1;
        rec.set_duration_secs(SIM_TIME, h.takeoff_time_s);
        rec.log(
            format!("mission/montecarlo/hop_{hop}/trajectories"),
            &LineStrips3D::new(replay.trajectories.get(i).into_iter().flatten().map(|t| strip(t)))
                .with_colors([rgba(TRAJECTORY_COLOR)])
                .with_radii([scene.size(0.0008)]),
        )?;
        rec.set_duration_secs(SIM_TIME, h.takeoff_time_s + h.hop.flight_time_s);
        let contacts = replay.contacts.get(i).map_or(&[][..], Vec::as_slice);
        rec.log(
            format!("mission/montecarlo/hop_{hop}/landings"),
            &Points3D::new(contacts.iter().map(|&(p, _)| f32s(p)))
                .with_colors(
                    contacts.iter().map(|&(_, failed)| {
                        rgba(if failed { FAILURE_COLOR } else { CONTACT_COLOR })
                    }),
                )
                .with_radii([scene.size(0.002)]),
        )?;
        // One line per hop: each failed trajectory is a red landing point (and an MCAP message).
        let kinds = replay.failures.get(i).cloned().unwrap_or_default();
        let failed: u64 = kinds.values().sum();
        let detail: Vec<String> = kinds.iter().map(|(k, n)| format!("{k} {n}")).collect();
        let lost = kinds.get("lost").copied().unwrap_or(0);
        let flown = contacts.len() as u64 + lost;
        rec.log(
            "events",
            &TextLog::new(format!(
                "open loop, hop {hop}: {failed} of {flown} trajectories failed{}",
                if detail.is_empty() { String::new() } else { format!(" ({})", detail.join(", ")) }
            ))
            .with_level(if failed == 0 {
                TextLogLevel::INFO
            } else {
                TextLogLevel::WARN
            }),
        )?;
    }
    Ok(())
}

/// Each closed loop's paths, in its colour, with a legend event.
fn log_closed_loop_paths(
    log: Log<'_>,
    r: &crate::Replay<'_>,
    replay: &SceneReplay,
) -> rerun::RecordingStreamResult<()> {
    let Log { rec, scene } = log;
    for (k, (l, paths)) in r.closed_loops.iter().zip(&replay.closed_paths).enumerate() {
        let (name, closed) = (l.planner, l.closed);
        let color = CLOSED_LOOP_COLORS[k % CLOSED_LOOP_COLORS.len()];
        rec.log(
            format!("mission/closed_loop/{name}/paths"),
            &LineStrips3D::new(paths.iter().map(|p| strip(p)))
                .with_colors([rgba(color)])
                .with_radii([scene.size(0.0025)]),
        )?;
        let reached = closed.runs.iter().filter(|run| run.failure.is_none()).count();
        rec.log(
            "events",
            &TextLog::new(format!(
                "legend: closed loop {name} in {} at /mission/closed_loop/{name}/paths and \
                 /stats/success/{name} ({reached} of {} runs reached the goal{})",
                CLOSED_LOOP_COLOR_NAMES[k % CLOSED_LOOP_COLOR_NAMES.len()],
                closed.runs.len(),
                l.predicted_success
                    .map_or_else(String::new, |p| format!("; predicted {:.1} %", 100.0 * p))
            ))
            .with_level(TextLogLevel::INFO),
        )?;
    }
    Ok(())
}

/// An event for each replan and for the end of each run of the closed loop `name`.
fn log_closed_loop_runs(
    log: Log<'_>,
    name: &str,
    closed: &ClosedLoop,
) -> rerun::RecordingStreamResult<()> {
    let Log { rec, scene } = log;
    for (k, run) in closed.runs.iter().enumerate() {
        for (n, p) in run.path.iter().take(run.replans as usize).enumerate() {
            let p = crate::scene::shift(*p, scene.origin);
            let last = n + 1 == run.replans as usize;
            let found =
                !(last && matches!(run.failure, Some(Failure::NoReplan | Failure::ReplanError)));
            rec.log(
                "events",
                &TextLog::new(format!(
                    "closed loop {name}, run {k}: replan {} from ({:.2}, {:.2}, {:.2}){}",
                    n + 1,
                    p.x,
                    p.y,
                    p.z,
                    match (found, &run.message) {
                        (true, _) => String::new(),
                        (false, Some(m)) => format!(": replan failed: {m}"),
                        (false, None) => ": no plan".to_owned(),
                    }
                ))
                .with_level(TextLogLevel::DEBUG),
            )?;
        }
        let (level, what) = match run.failure {
            None => (TextLogLevel::INFO, "reached the goal".to_owned()),
            Some(f) => (
                TextLogLevel::WARN,
                match &run.message {
                    Some(m) => format!("failed: {f} ({m})"),
                    None => format!("failed: {f}"),
                },
            ),
        };
        rec.log(
            "events",
            &TextLog::new(format!(
                "closed loop {name}, run {k}: {what} after {} hops, {} replans, {:.2} m from the goal",
                run.hops(),
                run.replans,
                run.final_error_m
            ))
            .with_level(level),
        )?;
    }
    Ok(())
}

/// The open loop's landing error statistics of each hop.
fn log_landing_errors(log: Log<'_>, r: &crate::Replay<'_>) -> rerun::RecordingStreamResult<()> {
    let Log { rec, scene } = log;
    for l in &r.open_loop.landings {
        rec.set_time_sequence(HOP, l.hop as i64);
        if let Some(h) = scene.hops.get(l.hop.wrapping_sub(1)) {
            rec.set_duration_secs(SIM_TIME, h.takeoff_time_s + h.hop.flight_time_s);
        }
        if let Some(e) = l.error_m {
            for (name, v) in [
                ("min", e.min),
                ("q1", e.q1),
                ("median", e.median),
                ("q3", e.q3),
                ("max", e.max),
                ("mean", e.mean),
            ] {
                rec.log(format!("stats/landing_error_m/{name}"), &Scalars::single(v))?;
            }
        }
    }
    Ok(())
}

/// The most the reliability diagram zooms in on failure, as a power of ten: failure rates
/// below 10^-4 per hop (none observed, say) are drawn at its edge, as in reliability.svg.
const RELIABILITY_FLOOR_LOG10: f64 = -4.0;

/// Each closed loop's reliability diagram, static, under `/stats/reliability` (a 2-D view, whose
/// y axis points down): for each bin of predicted hop success, a point at x = log10 of the
/// predicted failure per hop and y = -log10 of the observed, labelled with its hops, and the
/// observed rate's 95 % Wilson interval as a segment; the diagonal is perfect calibration.
fn log_reliability(log: Log<'_>, r: &crate::Replay<'_>) -> rerun::RecordingStreamResult<()> {
    let rec = log.rec;
    let floor = RELIABILITY_FLOOR_LOG10;
    let log10 = |success: f64| (1.0 - success).max(10f64.powf(floor)).log10() as f32;
    let floor = floor as f32;
    if r.closed_loops.iter().all(|l| l.reliability.is_empty()) {
        return Ok(());
    }
    rec.log_static(
        "stats/reliability/diagonal",
        &LineStrips2D::new([[[floor, -floor], [0.0, 0.0]]])
            .with_colors([rgba([150, 150, 150, 255])])
            .with_radii([0.005]),
    )?;
    for (k, l) in r.closed_loops.iter().enumerate() {
        if l.reliability.is_empty() {
            continue;
        }
        let colour = rgba(CLOSED_LOOP_COLORS[k % CLOSED_LOOP_COLORS.len()]);
        let bins = l.reliability;
        let at = |b: &saltus_montecarlo::ReliabilityBin| {
            [log10(b.predicted_success), -log10(b.observed_success)]
        };
        rec.log_static(
            format!("stats/reliability/{}", l.planner),
            &Points2D::new(bins.iter().map(at))
                .with_radii([0.04])
                .with_colors([colour])
                .with_labels(bins.iter().map(|b| format!("{}: {} hops", l.planner, b.hops))),
        )?;
        let intervals = bins.iter().map(|b| {
            let x = log10(b.predicted_success);
            [[x, -log10(b.wilson95[1])], [x, -log10(b.wilson95[0])]]
        });
        rec.log_static(
            format!("stats/reliability/{}/wilson95", l.planner),
            &LineStrips2D::new(intervals).with_colors([colour]).with_radii([0.01]),
        )?;
    }
    Ok(())
}

/// The series of one closed loop's success plot, under `/stats/success/<planner>/`: name,
/// legend, and how it is drawn (width, px; share of the loop's colour's brightness; opacity).
const SUCCESS_SERIES: [(&str, &str, f32, f32, u8); 4] = [
    ("observed", "observed", 3.0, 1.0, 255),
    ("wilson95_low", "observed, 95 % Wilson low", 1.0, 1.0, 150),
    ("wilson95_high", "observed, 95 % Wilson high", 1.0, 1.0, 150),
    ("predicted", "predicted (the model's closed loop)", 2.0, 0.55, 255),
];

/// Each closed loop's predicted success and observed success rate, in the loop's colour:
/// - on `run` (runs flown so far, from 1), the running rate with its 95 % Wilson interval, and
///   the first plan's prediction;
/// - on `sim_time`, where the layout opens, the same over all runs as levels across the
///   mission's clock (at its start and its end): the viewer plots a view against the time
///   panel's timeline only, so this is what shows on open.
fn log_success(log: Log<'_>, r: &crate::Replay<'_>) -> rerun::RecordingStreamResult<()> {
    let Log { rec, scene } = log;
    use saltus_montecarlo::wilson95;
    for (k, l) in r.closed_loops.iter().enumerate() {
        let runs = l.closed.runs.len();
        if runs == 0 {
            continue;
        }
        let base = format!("stats/success/{}", l.planner);
        let c = CLOSED_LOOP_COLORS[k % CLOSED_LOOP_COLORS.len()];
        for (series, legend, width, shade, alpha) in SUCCESS_SERIES {
            if series == "predicted" && l.predicted_success.is_none() {
                continue;
            }
            let rgb = [0, 1, 2].map(|i| (f32::from(c[i]) * shade).round() as u8);
            rec.log_static(
                format!("{base}/{series}"),
                &rerun::SeriesLines::new()
                    .with_names([format!("{}: {legend}", l.planner)])
                    .with_colors([rgba([rgb[0], rgb[1], rgb[2], alpha])])
                    .with_widths([width]),
            )?;
        }
        let log = |ok: u64, n: u64| -> rerun::RecordingStreamResult<()> {
            let [low, high] = wilson95(ok, n);
            rec.log(format!("{base}/observed"), &Scalars::single(ok as f64 / n as f64))?;
            rec.log(format!("{base}/wilson95_low"), &Scalars::single(low))?;
            rec.log(format!("{base}/wilson95_high"), &Scalars::single(high))?;
            if let Some(p) = l.predicted_success {
                rec.log(format!("{base}/predicted"), &Scalars::single(p))?;
            }
            Ok(())
        };
        let mut ok = 0;
        for (n, run) in (1..).zip(&l.closed.runs) {
            ok += u64::from(run.failure.is_none());
            rec.set_time_sequence(RUN, n as i64);
            log(ok, n)?;
        }
        rec.reset_time();
        for t in [0.0, scene.end_time_s()] {
            rec.set_duration_secs(SIM_TIME, t);
            log(ok, runs as u64)?;
        }
        rec.reset_time();
    }
    Ok(())
}
