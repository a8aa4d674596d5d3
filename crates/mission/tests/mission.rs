//! The mission library: the Mars mission in one call, its errors by variant, the replanner.

#![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]

use std::path::Path;

use nalgebra::Point3;
use saltus_format::scenario::{Scenario, parse};
use saltus_mission::{Mission, MissionError, Planner, Replanner};

fn mars(edit: impl Fn(&str) -> String) -> Scenario {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let text = std::fs::read_to_string(root.join("configs/mars.toml")).unwrap();
    parse(&edit(&text), &root.join("configs")).unwrap()
}

#[test]
fn the_mars_mission_plans_checks_and_lifts_in_one_call() {
    let mission = Mission::prepare(mars(str::to_owned)).unwrap();
    let plan = mission.plan(true).unwrap();
    assert_eq!(plan.hops().len(), 4, "the paper's plan");
    let hops = mission.lift(&plan);
    assert_eq!(hops.len(), 4);
    assert!((hops[0].takeoff[1] - 369.0).abs() < 0.01 && (hops[3].landing[1] - 445.0).abs() < 0.01);
    let risk = plan.risk.clone().unwrap();
    assert!(risk.frontier.len() == 7 && risk.frontier[6].predicted_success > 0.9);
    assert!(
        plan.hops().iter().all(|h| h.success_probability.is_some_and(|p| (0.0..=1.0).contains(&p)))
    );
}

#[test]
fn errors_come_as_variants() {
    let missing = mars(|t| t.replace("../assets/mars/tile.png", "../assets/mars/nothing.png"));
    assert!(matches!(Mission::prepare(missing), Err(MissionError::Terrain(_))));
    let outside =
        mars(|t| t.replace("goal = [923.0, 445.0, 59.24]", "goal = [923.0, 5445.0, 59.24]"));
    let e = Mission::prepare(outside).err().unwrap();
    assert!(matches!(e, MissionError::Slice { .. }) && !e.is_internal(), "{e}");
}

#[test]
fn the_replanner_gives_a_checked_first_hop_from_anywhere_on_the_way() {
    let mission = Mission::prepare(mars(str::to_owned)).unwrap();
    let rules = mission.scenario.rules.clone();
    let safest = Replanner::new(&mission.scenario, &mission.terrain, rules, &[Planner::Safest]);
    let at = Point3::new(923.0, 400.0, mission.terrain.height_at(923.0, 400.0).unwrap());
    let hop = safest.replan(Planner::Safest, at, 6).unwrap().unwrap();
    assert!((hop.takeoff[1] - 400.0).abs() < 0.01 && hop.landing[1] > 400.0, "{hop:?}");
    assert_eq!(safest.below_min_success(Planner::Safest), 0);
    // One hop left and 45 m to go: the budget becomes the fewest hops any plan needs (the
    // closed loop itself then stops at its limit), and the hop still heads for the goal.
    let bounded = safest.replan(Planner::Safest, at, 1).unwrap().unwrap();
    assert!(bounded.landing[1] > 400.0, "{bounded:?}");
}

#[test]
fn a_replan_asked_for_by_many_threads_at_once_is_made_once() {
    let mission = Mission::prepare(mars(str::to_owned)).unwrap();
    let rules = mission.scenario.rules.clone();
    let planners = [Planner::Safest, Planner::MinSuccess(0.95)];
    let replanner = Replanner::new(&mission.scenario, &mission.terrain, rules, &planners);
    let at = Point3::new(923.0, 390.0, mission.terrain.height_at(923.0, 390.0).unwrap());
    let start = std::sync::Barrier::new(4);
    let hops: Vec<_> = std::thread::scope(|s| {
        let asks: Vec<_> = (0..4)
            .map(|k| {
                let (replanner, start) = (&replanner, &start);
                s.spawn(move || {
                    start.wait();
                    replanner.replan(planners[k % 2], at, 8)
                })
            })
            .collect();
        asks.into_iter().map(|a| a.join().unwrap()).collect()
    });
    assert_eq!(replanner.replans_made(), 1);
    assert!(hops[0].as_ref().unwrap().is_some() && hops[0] == hops[2] && hops[1] == hops[3]);
    // Another place or another budget is another replan.
    let _ = replanner.replan(Planner::Safest, at, 7);
    assert_eq!(replanner.replans_made(), 2);
}

#[test]
fn risk_aware_planners_planned_together_fly_what_each_flies_alone() {
    let mission = Mission::prepare(mars(str::to_owned)).unwrap();
    let (scenario, terrain) = (&mission.scenario, &mission.terrain);
    let rules = &scenario.rules;
    // 0.999 is out of reach from s: the MinSuccess planner falls back on the safest plan.
    let planners = [Planner::Safest, Planner::MinSuccess(0.95), Planner::MinSuccess(0.999)];
    let together = Replanner::new(scenario, terrain, rules.clone(), &planners);
    for y in [369.0, 390.0, 421.5] {
        let at = Point3::new(923.0, y, terrain.height_at(923.0, y).unwrap());
        for planner in planners {
            let alone = Replanner::new(scenario, terrain, rules.clone(), &[planner]);
            let before = together.below_min_success(planner);
            assert_eq!(
                together.replan(planner, at, 8),
                alone.replan(planner, at, 8),
                "{planner:?}"
            );
            assert_eq!(
                together.predicted_success(planner, at, 8),
                alone.predicted_success(planner, at, 8)
            );
            let below = together.below_min_success(planner) - before;
            assert_eq!(below, alone.below_min_success(planner));
        }
    }
    assert!(together.below_min_success(Planner::MinSuccess(0.999)) > 0);
    assert_eq!(together.below_min_success(Planner::Safest), 0);
    let other = together.replan(Planner::FewestHops, Point3::new(923.0, 369.0, 54.61), 8);
    assert!(matches!(other, Err(saltus_montecarlo::ReplanError::Internal(_))), "{other:?}");
}

#[test]
#[expect(clippy::float_cmp, reason = "longitudes shifted by whole turns are exact")]
fn longitudes_are_taken_into_the_dems_own_and_the_long_way_round_is_refused() {
    use saltus_mission::on_dem_longitudes;
    use saltus_slice::{MissionEnd, SliceError};
    use saltus_terrain::GeoExtent;
    let r = 3_396_190.0;
    let across =
        GeoExtent { lon_min_deg: 179.5, lon_max_deg: 180.5, lat_min_deg: 0.0, lat_max_deg: 1.0 };
    // -179.8 deg is 180.2 on a DEM written from 179.5 to 180.5; ends already on it stay as given.
    let (s, g) = on_dem_longitudes([179.9, 0.5, 0.0], [-179.8, 0.5, 0.0], &across, r).unwrap();
    assert_eq!((s[0], g[0]), (179.9, -179.8 + 360.0));
    let west = GeoExtent { lon_min_deg: -180.5, lon_max_deg: -179.5, ..across };
    let (s, _) = on_dem_longitudes([179.9, 0.5, 0.0], [-179.8, 0.5, 0.0], &west, r).unwrap();
    assert_eq!(s[0], 179.9 - 360.0);
    assert!(matches!(
        on_dem_longitudes([179.9, 0.5, 0.0], [178.0, 0.5, 0.0], &across, r),
        Err(SliceError::OutsideGeographicExtent { which: MissionEnd::Goal, lon_deg, .. }) if lon_deg == 178.0
    ));
    // Both ends on a DEM all round the body, but only the long way round.
    let ring =
        GeoExtent { lon_min_deg: 0.0, lon_max_deg: 359.0, lat_min_deg: -2.0, lat_max_deg: 0.0 };
    assert!(matches!(
        on_dem_longitudes([358.5, -1.0, 0.0], [0.5, -1.0, 0.0], &ring, r),
        Err(SliceError::AcrossLongitudeEdge { edge_lon_deg, .. }) if edge_lon_deg == 359.0
    ));
    // Within the mission's length of a pole the corridor takes every longitude: no edge.
    let cap =
        GeoExtent { lon_min_deg: 0.0, lon_max_deg: 359.5, lat_min_deg: 89.99, lat_max_deg: 90.0 };
    assert!(on_dem_longitudes([10.0, 89.9992, 0.0], [200.0, 89.9996, 0.0], &cap, r).is_ok());
}
