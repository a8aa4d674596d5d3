"""Plans: the same JSON as `saltus plan --json`, the hops as numpy arrays, overrides, routing,
objectives, no path."""

from __future__ import annotations

import json

import numpy as np
import pytest

import saltus

MARS = "configs/mars.toml"


def test_the_mars_plan_is_the_clis_byte_for_byte(in_repo, saltus_cli):
    cli = saltus_cli("plan", MARS, "--json").stdout
    plan = saltus.plan(saltus.Scenario.from_toml(MARS))
    assert plan.to_json() == cli
    file = json.loads(cli)
    assert plan.feasible is file["feasible"] is True
    assert plan.hop_count == file["hop_count"] == len(file["hops"])
    assert plan.predicted_success == file["predicted_success"]
    assert plan.routing == "line" and plan.reason is None


def test_hops_are_numpy_arrays_of_the_plan_files_numbers(in_repo):
    plan = saltus.plan(saltus.Scenario.from_toml(MARS))
    hops, file = plan.hops, json.loads(plan.to_json())["hops"]
    n = plan.hop_count
    shapes = {
        "takeoff_3d": (n, 3), "landing_3d": (n, 3), "apex_3d": (n, 3), "takeoff": (n, 2),
        "landing": (n, 2), "apex": (n, 2), "takeoff_speed": (n,), "takeoff_angle_deg": (n,),
        "landing_speed": (n,), "landing_angle_deg": (n,), "heading_deg": (n,),
        "flight_time_s": (n,), "success_probability": (n,), "clearance_m": (n,),
        "takeoff_geographic": (n, 3),
    }
    for name, shape in shapes.items():
        assert hops[name].shape == shape, name
        assert hops[name].dtype == np.float64, name
    assert hops["takeoff_segment"].dtype == np.int64
    assert hops["reverse"].dtype == np.bool_
    for key in ["takeoff_3d", "landing_3d", "takeoff_speed", "takeoff_angle_deg", "heading_deg",
                "flight_time_s", "success_probability", "takeoff_segment"]:
        np.testing.assert_array_equal(hops[key], np.array([h[key] for h in file]), err_msg=key)
    # Not geographic: no longitude and latitude.
    assert np.isnan(hops["takeoff_geographic"]).all()
    # A fresh dict of fresh arrays each time: changing one changes no plan.
    hops["takeoff_speed"][:] = 0.0
    assert (plan.hops["takeoff_speed"] > 0).all()


def test_overrides_replace_keys_as_the_cli_does(in_repo, saltus_cli):
    start, goal = (923.0, 369.0, 54.61), (923.0, 430.0, 58.366)
    cli = saltus_cli("plan", MARS, "--json", "--start", "923,369,54.61", "--goal", "923,430,58.366").stdout
    scenario = saltus.Scenario.from_toml(MARS, start=start, goal=np.array(goal))
    assert scenario.start == start and scenario.goal == goal
    assert saltus.plan(scenario).to_json() == cli
    renamed = saltus.Scenario.from_toml(MARS, name="other", montecarlo={"runs": 7})
    assert renamed.name == "other"
    with pytest.raises(saltus.InputError, match="unknown field `colour`"):
        saltus.Scenario.from_toml(MARS, colour="red")
    with pytest.raises(saltus.InputError, match="gravity"):
        saltus.Scenario.from_toml(MARS, gravity=-1.0)


def test_an_objective_argument_is_the_scenario_key(in_repo):
    by_key = saltus.plan(saltus.Scenario.from_toml(MARS, objective="safest"))
    by_arg = saltus.plan(saltus.Scenario.from_toml(MARS), objective="safest")
    assert by_arg.to_json() == by_key.to_json()
    assert json.loads(by_arg.to_json())["objective"] == "safest"
    with pytest.raises(saltus.InputError, match="unknown objective"):
        saltus.plan(saltus.Scenario.from_toml(MARS), objective="fastest")
    with pytest.raises(saltus.InputError, match="min_success"):
        saltus.plan(saltus.Scenario.from_toml(MARS), objective=1.5)


def test_waypoints_routing_is_the_clis_route(in_repo, saltus_cli):
    cli = saltus_cli("plan", "configs/demo.toml", "--routing", "waypoints", "--json").stdout
    route = saltus.plan(saltus.Scenario.from_toml("configs/demo.toml"), routing="waypoints")
    assert route.to_json() == cli
    assert route.routing == "waypoints" and route.predicted_success is None
    assert route.hops["takeoff_3d"].shape == (route.hop_count, 3)
    safest = saltus.plan(saltus.Scenario.from_toml("configs/ridge.toml"))
    cli = json.loads(saltus_cli("plan", "configs/ridge.toml", "--json").stdout)
    assert json.loads(safest.to_json()) == cli
    assert safest.predicted_success == cli["predicted_success"] and 0.9 < safest.predicted_success


def test_no_path_is_a_plan_not_an_error(in_repo, saltus_cli, tmp_path):
    # Take-off speeds of at most 1 m/s cannot cross the crater.
    slow = {"forward": {"takeoff_deg": [60.0, 90.0], "landing_deg": [-90.0, -60.0],
                        "relative_to_slope": True, "max_takeoff_speed": 1.0,
                        "max_landing_speed": 10.0}}
    plan = saltus.plan(saltus.Scenario.from_toml("configs/demo.toml", rules=slow))
    assert plan.feasible is False and plan.hop_count == 0
    assert isinstance(plan.reason, str) and plan.reason
    assert plan.hops["takeoff_3d"].shape == (0, 3)
    # The CLI on the same scenario file: exit 1, the same JSON.
    text = (in_repo / "configs/demo.toml").read_text()
    text = text.replace("max_takeoff_speed = 10.0", "max_takeoff_speed = 1.0")
    text = text.replace('"../assets/terrain/demo.asc"', f'"{in_repo}/assets/terrain/demo.asc"')
    toml = tmp_path / "slow.toml"
    toml.write_text(text)
    cli = saltus_cli("plan", str(toml), "--json", check=1).stdout
    assert saltus.plan(saltus.Scenario.from_toml(toml)).to_json() == cli
