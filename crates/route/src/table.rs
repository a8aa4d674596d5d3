//! A route as readable text, the way the CLI prints it.

use std::fmt::Write as _;

use crate::{Outcome, Route};

impl Route {
    /// The route as `saltus plan` prints it: a line for the route and the search, then each
    /// leg's plan.
    #[must_use]
    pub fn table(&self) -> String {
        let route = self;
        let r = &route.report.search;
        let mut out = String::new();
        let line = r.line_hops.map_or_else(|| "none".to_owned(), |h| format!("{h} hops"));
        let searched = format!(
            "{} legs solved ({} with a plan) over {} corridor(s); the line: {line}",
            r.legs_solved,
            r.legs_with_plan,
            r.corridors.len()
        );
        let Outcome::Found(legs) = &route.outcome else {
            let _ = writeln!(out, "no route: {}", route.not_found_reason());
            return out;
        };
        let hops: usize = legs.iter().map(|l| l.plan.hops().len()).sum();
        let _ = writeln!(
            out,
            "route: {hops} hops in {} legs (at least {} by the reach); {searched}",
            legs.len(),
            route.report.lower_bound_hops
        );
        for (i, leg) in legs.iter().enumerate() {
            let [a, b] = [leg.slice.start, leg.slice.goal];
            let _ = writeln!(
                out,
                "\nleg {}: [{:.3}, {:.3}, {:.3}] -> [{:.3}, {:.3}, {:.3}], heading {:.2}°, {:.3} m",
                i + 1,
                a[0],
                a[1],
                a[2],
                b[0],
                b[1],
                b[2],
                leg.slice.heading_rad.to_degrees(),
                leg.slice.length_m
            );
            out.push_str(&saltus_format::table::plan_table(&leg.plan));
        }
        out
    }
}
