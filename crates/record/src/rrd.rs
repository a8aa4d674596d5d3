//! The rerun recording (.rrd).

use std::path::Path;

use rerun::{
    Color, LineStrips3D, Mesh3D, Points3D, RecordingStream, Scalars, TextLog, TextLogLevel,
    ViewCoordinates,
};

use saltus_montecarlo::Failure;

use crate::mesh::slope_color;
use crate::scene::Scene;
use crate::{Mission, RecordError, with_temporary};

/// The timeline of the replay, planned schedule: each hop takes off when the last one lands.
pub const SIM_TIME: &str = "sim_time";
/// The timeline of per-hop statistics: hop number, from 1.
pub const HOP: &str = "hop";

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

fn f32s(p: [f64; 3]) -> [f32; 3] {
    p.map(|c| c as f32)
}

fn strip(points: &[[f64; 3]]) -> Vec<[f32; 3]> {
    points.iter().map(|&p| f32s(p)).collect()
}

fn rgba(c: [u8; 4]) -> Color {
    Color::from_unmultiplied_rgba(c[0], c[1], c[2], c[3])
}

fn err(e: impl std::fmt::Display) -> RecordError {
    RecordError::Rerun(e.to_string())
}

/// Writes the rerun recording of `mission`, drawn as `scene`, to `path`, atomically: it
/// appears only complete, footer included.
pub(crate) fn write(mission: &Mission<'_>, scene: &Scene, path: &Path) -> Result<(), RecordError> {
    with_temporary(path, |tmp| {
        // A fresh recording id for every file: rerun merges recordings that share one.
        let rec = rerun::RecordingStreamBuilder::new("saltus")
            .enabled(true)
            .with_blueprint(blueprint(scene))
            .save(tmp)
            .map_err(err)?;
        // The SDK's own wall-clock timeline would be a second, meaningless clock in the viewer.
        rec.set_log_time_enabled(false);
        log_all(&rec, mission, scene).map_err(err)?;
        rec.flush_blocking().map_err(err)?;
        // The footer is written when the last handle goes.
        drop(rec);
        crate::inspect::rrd(tmp).map(|_| ())
    })
}

/// The default layout: the 3-D view of the mission beside the landing errors, the plan's
/// figures and the event log, the time panel on `sim_time`.
///
/// The Rust SDK's `Spatial3DView` (0.36.3) has no setter for the view's eye
/// (`EyeControls3D`; its `add_property` is crate-private), so the camera is the viewer's
/// default, which frames the scene's bounding box: that is why the terrain is drawn only
/// around the corridor (`MeshOptions::margin_m`), not over the whole tile.
fn blueprint(scene: &Scene) -> rerun::blueprint::Blueprint {
    use rerun::blueprint::{
        Blueprint, BlueprintPanel, Horizontal, SelectionPanel, Spatial3DView, TextLogView,
        TimePanel, TimeSeriesView, Vertical,
    };
    let view3d = Spatial3DView::new("mission").with_origin("/mission");
    let errors = TimeSeriesView::new("open-loop landing error, m")
        .with_origin("/stats/landing_error_m")
        .with_contents(["$origin/**", "- $origin/mean"]);
    let plan = TimeSeriesView::new("plan: take-off and landing speed, m/s; flight time, s")
        .with_origin("/stats/plan");
    let events = TextLogView::new("events").with_origin("/events");
    let side = if scene.replay.is_some() {
        Vertical::new([errors.into(), plan.into(), events.into()])
    } else {
        Vertical::new([plan.into(), events.into()])
    };
    Blueprint::new(Horizontal::new([view3d.into(), side.into()]).with_column_shares([0.62, 0.38]))
        .with_auto_layout(false)
        .with_auto_views(false)
        .with_blueprint_panel(
            BlueprintPanel::new().with_state(rerun::blueprint::components::PanelState::Collapsed),
        )
        .with_selection_panel(
            SelectionPanel::new().with_state(rerun::blueprint::components::PanelState::Collapsed),
        )
        .with_time_panel(TimePanel::new().with_timeline(SIM_TIME))
}

fn log_all(
    rec: &RecordingStream,
    m: &Mission<'_>,
    scene: &Scene,
) -> rerun::RecordingStreamResult<()> {
    let o = scene.origin;
    rec.set_duration_secs(SIM_TIME, 0.0);
    rec.log(
        "events",
        &TextLog::new(format!(
            "mission {}: the mission frame is the world shifted by ({}, {}, {}) m",
            m.name, -o[0], -o[1], -o[2]
        ))
        .with_level(TextLogLevel::INFO),
    )?;
    rec.reset_time();
    log_static(rec, scene)?;
    log_plan_stats(rec, m, scene)?;
    log_replay(rec, m, scene)?;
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

fn log_static(rec: &RecordingStream, scene: &Scene) -> rerun::RecordingStreamResult<()> {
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
    let rays = |f: &dyn Fn(&crate::scene::SceneHop) -> &Vec<[[f64; 3]; 2]>| {
        scene.hops.iter().flat_map(|h| f(h).iter().map(|r| strip(r))).collect::<Vec<_>>()
    };
    rec.log_static(
        "mission/plan/cones/takeoff",
        &LineStrips3D::new(rays(&|h| &h.takeoff_fan))
            .with_colors([rgba(TAKEOFF_CONE_COLOR)])
            .with_radii([scene.size(0.0015)]),
    )?;
    rec.log_static(
        "mission/plan/cones/landing",
        &LineStrips3D::new(rays(&|h| &h.landing_fan))
            .with_colors([rgba(LANDING_CONE_COLOR)])
            .with_radii([scene.size(0.0015)]),
    )?;
    Ok(())
}

/// The plan's figures of hop N, on both timelines: `hop` = N and `sim_time` = its take-off, so
/// that they show on the replay's clock too.
fn log_plan_stats(
    rec: &RecordingStream,
    m: &Mission<'_>,
    scene: &Scene,
) -> rerun::RecordingStreamResult<()> {
    for (i, (h, sh)) in m.plan.hops().iter().zip(&scene.hops).enumerate() {
        rec.set_time_sequence(HOP, i as i64 + 1);
        rec.set_duration_secs(SIM_TIME, sh.takeoff_time_s);
        rec.log("stats/plan/takeoff_speed_mps", &Scalars::single(h.takeoff_speed))?;
        rec.log("stats/plan/landing_speed_mps", &Scalars::single(h.landing_speed))?;
        rec.log("stats/plan/flight_time_s", &Scalars::single(h.flight_time_s))?;
    }
    rec.reset_time();
    Ok(())
}

fn log_replay(
    rec: &RecordingStream,
    m: &Mission<'_>,
    scene: &Scene,
) -> rerun::RecordingStreamResult<()> {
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
    let end = scene.end_time_s();
    rec.set_duration_secs(SIM_TIME, end);
    for (k, ((name, closed), paths)) in r.closed_loops.iter().zip(&replay.closed_paths).enumerate()
    {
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
                "legend: closed loop {name} in {} at /mission/closed_loop/{name}/paths \
                 ({reached} of {} runs reached the goal)",
                CLOSED_LOOP_COLOR_NAMES[k % CLOSED_LOOP_COLOR_NAMES.len()],
                closed.runs.len()
            ))
            .with_level(TextLogLevel::INFO),
        )?;
    }
    let Some((name, closed)) = r.closed_loops.first() else {
        rec.reset_time();
        return Ok(());
    };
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
                    p[0],
                    p[1],
                    p[2],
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
    rec.reset_time();
    // Each hop's landing errors on both timelines: `hop` and `sim_time` = its planned landing.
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
    rec.reset_time();
    Ok(())
}
