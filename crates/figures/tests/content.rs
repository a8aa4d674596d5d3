//! The figures' content: each parses as XML, and holds its title, axis labels, computed ticks
//! and one mark per datum.

#![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]

use saltus_figures::{
    BoxStats, DistanceBand, Observed, PlanFigure, PlanHop, Relief, RouteMap, Trajectories, View,
    batch_summary, frontier, landing_errors, plan, route_map, trajectories,
};

/// The figure parsed; a figure that is not well-formed XML fails here.
fn parse(svg: &str) -> roxmltree::Document<'_> {
    roxmltree::Document::parse(svg).unwrap_or_else(|e| panic!("not XML ({e}): {svg}"))
}

/// How many elements named `tag`.
fn count(doc: &roxmltree::Document<'_>, tag: &str) -> usize {
    doc.descendants().filter(|n| n.has_tag_name(tag)).count()
}

/// The texts of the `<text>` elements, unescaped, with their text-anchor.
fn texts(doc: &roxmltree::Document<'_>) -> Vec<(String, String)> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| {
            let anchor = n.attribute("text-anchor").unwrap_or("").to_owned();
            (anchor, n.text().unwrap_or("").to_owned())
        })
        .collect()
}

fn title(doc: &roxmltree::Document<'_>) -> String {
    let t = doc.descendants().find(|n| n.has_tag_name("title")).unwrap();
    t.text().unwrap_or("").to_owned()
}

/// The numeric labels anchored `anchor` (x ticks are centred, y ticks end at the axis).
fn ticks(doc: &roxmltree::Document<'_>, anchor: &str) -> Vec<String> {
    texts(doc)
        .into_iter()
        .filter(|(a, t)| a == anchor && t.parse::<f64>().is_ok())
        .map(|(_, t)| t)
        .collect()
}

/// Two hops along a 1.2 m chain with a step, the second hop's apex above the first's.
fn two_hops() -> (Vec<(f64, f64)>, Vec<PlanHop>) {
    let chain = vec![(0.0, 0.0), (0.6, 0.0), (0.6, 0.05), (1.2, 0.05)];
    let g = 3.711;
    let hop = |from: (f64, f64), to: (f64, f64)| {
        // 45 deg take-off: range R = v^2 / g on level ground; close enough for a drawing.
        let (theta, d) = (std::f64::consts::FRAC_PI_4, to.0 - from.0);
        let v = (g * d).sqrt();
        let t = d / (v * theta.cos());
        PlanHop {
            takeoff_m: from,
            takeoff_angle_rad: theta,
            takeoff_speed_m_s: v,
            flight_time_s: t,
            apex_m: (from.0 + d / 2.0, from.1 + d / 4.0),
        }
    };
    (chain, vec![hop((0.0, 0.0), (0.6, 0.0)), hop((0.6, 0.05), (1.2, 0.05))])
}

#[test]
fn the_plan_figure_has_its_title_escaped_one_arc_per_hop_and_computed_ticks() {
    let (chain, hops) = two_hops();
    let materials = [None, Some(1), None];
    let figure = PlanFigure {
        name: "a & <b>",
        chain_m: &chain,
        materials: &materials,
        points_per_segment: 2,
        gravity_m_s2: 3.711,
        hops: &hops,
    };
    let svg = plan(&figure).unwrap();
    assert!(svg.contains("a &amp; &lt;b&gt;") && !svg.contains("a & <b>"), "{svg}");
    let doc = parse(&svg);
    assert_eq!(title(&doc), "saltus plan: a & <b> — 2 hops");
    assert_eq!(count(&doc, "polyline"), 2, "one arc per hop");
    // Dots: 3 segments x (1 vertex + 2 points), and an apex circle per hop.
    assert_eq!(count(&doc, "circle"), 3 * 3 + 2);
    // One line per segment, under the grid lines of both axes.
    let segments = doc
        .descendants()
        .filter(|n| n.has_tag_name("line") && n.attribute("stroke-width") == Some("2.5"))
        .count();
    assert_eq!(segments, 3);
    let labels: Vec<String> = texts(&doc).into_iter().map(|t| t.1).collect();
    for expected in ["u: distance from the start along start → goal (m)", "z (m)", "s", "g"] {
        assert!(labels.iter().any(|l| l == expected), "no label {expected:?} in {labels:?}");
    }
    // u spans 0..1.2 m: ticks every 0.2 m, each computed from its index.
    assert_eq!(ticks(&doc, "middle"), ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0", "1.2"]);
    assert!(!svg.contains("0000000001"), "{svg}");
}

#[test]
fn a_chain_without_extent_draws_nothing() {
    let chain = [(1.0, 0.0), (1.0, 2.0)];
    let figure = PlanFigure {
        name: "wall",
        chain_m: &chain,
        materials: &[],
        points_per_segment: 0,
        gravity_m_s2: 9.81,
        hops: &[],
    };
    assert_eq!(plan(&figure), None);
}

#[test]
fn the_landing_errors_have_a_box_per_hop_with_statistics() {
    let a = BoxStats { min: 0.1, q1: 0.2, median: 0.3, q3: 0.5, max: 0.9 };
    let b = BoxStats { min: 0.0, q1: 0.4, median: 0.6, q3: 0.8, max: 1.7 };
    let doc_text = landing_errors(&[Some(a), None, Some(b)]);
    let doc = parse(&doc_text);
    assert_eq!(title(&doc), "open-loop landing errors");
    assert_eq!(count(&doc, "polygon"), 2, "a box per hop with statistics");
    assert_eq!(count(&doc, "polyline"), 2, "a median per box");
    let labels: Vec<String> = texts(&doc).into_iter().map(|t| t.1).collect();
    assert!(labels.iter().any(|l| l == "distance error (m)"), "{labels:?}");
    // Errors up to 1.7 m: y ticks every 0.5 m.
    assert_eq!(ticks(&doc, "end"), ["0.0", "0.5", "1.0", "1.5"]);
    // Hops 1 to 3 on an axis from 0 to 4.
    assert_eq!(
        ticks(&doc, "middle"),
        ["0.0", "0.5", "1.0", "1.5", "2.0", "2.5", "3.0", "3.5", "4.0"]
    );
}

#[test]
fn the_frontier_labels_each_observed_loop_escaped() {
    let observed = [
        Observed { name: "safest", success: 0.9, interval: [0.85, 0.94], median_hops: 7.0 },
        Observed { name: "x<y", success: 0.5, interval: [0.4, 0.6], median_hops: 5.0 },
    ];
    let svg = frontier(&[(5, 0.6), (6, 0.8), (7, 0.95)], &observed);
    let doc = parse(&svg);
    let labels: Vec<String> = texts(&doc).into_iter().map(|t| t.1).collect();
    for expected in ["safest (observed)", "x<y (observed)", "mission success"] {
        assert!(labels.iter().any(|l| l == expected), "no label {expected:?} in {labels:?}");
    }
    assert_eq!(count(&doc, "polyline"), 1, "the predicted line");
    assert_eq!(count(&doc, "polygon"), 3 + 2, "a point per budget, a diamond per loop");
    // An empty frontier still draws its axes.
    parse(&frontier(&[], &[]));
}

#[test]
fn the_trajectories_are_drawn_from_above_and_from_the_side() {
    let planned = vec![vec![[10.0, 20.0, 1.0], [13.0, 24.0, 2.0], [16.0, 28.0, 1.0]]];
    let (f1, f2) = ([[10.0, 20.0, 1.0], [16.5, 28.5, 1.0]], [[10.0, 20.0, 1.0], [15.5, 27.5, 0.9]]);
    let flown: [&[[f64; 3]]; 2] = [&f1, &f2];
    let chain = [(0.0, 1.0), (10.0, 1.0)];
    let t = Trajectories {
        start_m: [10.0, 20.0, 1.0],
        heading_rad: 4.0_f64.atan2(3.0),
        chain_m: &chain,
        planned_m: &planned,
        flown_m: &flown,
    };
    let top = parse_owned(trajectories(&t, View::Top));
    let side = parse_owned(trajectories(&t, View::Side));
    assert!(top.contains("x east (m)") && top.contains("y north (m)"), "{top}");
    assert!(side.contains("z (m)") && side.contains("from the side"), "{side}");
    assert_eq!(top.matches("<polyline").count(), 1 + 2, "the plan and the flights");
    assert_eq!(side.matches("<polyline").count(), 1 + 1 + 2, "the ground too");
    // From the side, the plan's samples lie 0, 5 and 10 m along the heading (a 3-4-5 triangle).
    let doc = parse(&side);
    let ticks = ticks(&doc, "middle");
    assert_eq!(ticks.first().map(String::as_str), Some("0"), "{ticks:?}");
    assert_eq!(ticks.last().map(String::as_str), Some("10"), "{ticks:?}");
}

/// The figure, once checked to parse.
fn parse_owned(svg: String) -> String {
    parse(&svg);
    svg
}

#[test]
fn the_batch_summary_has_a_bar_per_band_and_per_hop_count() {
    let bands = [
        DistanceBand { from_m: 0, feasible: 3, missions: 4 },
        DistanceBand { from_m: 25, feasible: 1, missions: 2 },
    ];
    let svg = batch_summary(&bands, &[(3, 2), (4, 1), (6, 1)]);
    let doc = parse(&svg);
    // The background and one bar per band and per hop count.
    assert_eq!(count(&doc, "rect"), 1 + 2 + 3);
    let labels: Vec<String> = texts(&doc).into_iter().map(|t| t.1).collect();
    for expected in ["75%", "50%", "25", "6", "feasible share by distance (m)"] {
        assert!(labels.iter().any(|l| l == expected), "no label {expected:?} in {labels:?}");
    }
    parse(&batch_summary(&[], &[]));
}

#[test]
fn the_route_map_has_a_rectangle_per_run_of_one_grey_a_line_per_leg_and_the_ends() {
    // Row 0 one grey, row 1 three greys around a cell without ground, row 2 two greys.
    let shade = [0.5, 0.5, 0.5, 0.5, 0.0, 0.25, f64::NAN, 1.0, 0.3, 0.3, 0.9, 0.9];
    let legs = vec![vec![(0.5, 0.5), (1.5, 1.0), (2.5, 2.5)], vec![(2.5, 2.5), (3.5, 2.0)]];
    let svg = route_map(&RouteMap {
        name: "a <route>",
        relief: Relief { cols: 4, rows: 3, origin_m: (0.0, 0.0), cell_m: 1.0, shade: &shade },
        ends_m: [(0.5, 0.5), (3.5, 2.0)],
        legs_m: &legs,
    });
    let doc = parse(&svg);
    assert_eq!(title(&doc), "saltus route: a <route> — 2 legs, 3 hops");
    // A rectangle per run of one grey in a row, one polyline per leg.
    assert_eq!(count(&doc, "polygon"), 1 + 3 + 2);
    assert_eq!(count(&doc, "polyline"), 2);
    // A dot per point of each leg, and one ring at the waypoint.
    assert_eq!(count(&doc, "circle"), 5 + 1);
    let labels: Vec<String> = texts(&doc).into_iter().map(|t| t.1).collect();
    for want in ["s", "g", "x east (m)", "y north (m)"] {
        assert!(labels.iter().any(|l| l == want), "{want} in {labels:?}");
    }
}
