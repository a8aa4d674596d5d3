//! The risk-aware search against a brute force: with a model whose success depends only on
//! where a hop lands (so the angle cannot matter), the best path of every hop count is the best
//! product over all node paths of that count; every hop passes the independent checker; the
//! objectives pick as documented.

use super::support;

use crate::graph::HopGraph;
use crate::risk::{
    Candidate, Objective, RiskOptions, SuccessModel, plan_with_risk, plan_with_risks,
};
use crate::{Options, Outcome, Resolution, plan};
use proptest::prelude::*;
use saltus_geom::Point2;
use support::{arb_mission, verify};

/// Success by landing place: a smooth bump of safety in x, the same for the quick estimate.
struct ByLanding {
    phase: f64,
}

impl ByLanding {
    fn p(&self, landing: Point2) -> f64 {
        0.8 + 0.19 * (0.37 * landing.x + self.phase).sin()
    }
}

impl SuccessModel for ByLanding {
    type Ground = f64;
    fn ground(&self, landing: Point2) -> [f64; 2] {
        [self.p(landing); 2]
    }
    fn quick(&self, _: &Candidate, ground: &f64) -> f64 {
        *ground
    }
    type Error = std::convert::Infallible;
    fn success(&self, hop: &Candidate) -> Result<f64, Self::Error> {
        Ok(self.p(hop.landing))
    }
}

fn options() -> Options {
    Options { resolution: Resolution::Fixed(1), ..Options::default() }
}

/// For k = 0..=`max_k`, the best product over node paths of exactly k single hops, by
/// brute-force dynamic programming over every ordered node pair with a feasible single hop.
fn brute_best(graph: &HopGraph<'_>, model: &ByLanding, max_k: usize) -> Vec<f64> {
    let n = graph.nodes().len();
    let feasible: Vec<Vec<bool>> = (0..n)
        .map(|a| (0..n).map(|b| a != b && graph.single_hop(a, b).is_some()).collect())
        .collect();
    let mut value = vec![0.0f64; n];
    value[graph.start()] = 1.0;
    let mut out = vec![value[graph.goal()]];
    for _ in 0..max_k {
        let mut next = vec![0.0f64; n];
        for (a, &va) in value.iter().enumerate() {
            for (b, slot) in next.iter_mut().enumerate() {
                if va > 0.0 && feasible[a][b] {
                    *slot = slot.max(va * model.p(graph.nodes()[b].point));
                }
            }
        }
        value = next;
        out.push(value[graph.goal()]);
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn the_frontier_is_the_brute_force_best_and_every_hop_checks(
        m in arb_mission(5, false),
        phase in 0.0f64..6.0,
    ) {
        let chain = m.chain.clone();
        let model = ByLanding { phase };
        let base = plan(&chain, m.start, m.goal, &options()).unwrap();
        // Infeasible missions and missions already at the goal have nothing to choose (not
        // rejected: that would exhaust proptest's global rejects over 200 cases).
        if !base.is_feasible() || base.hops().is_empty() {
            return Ok(());
        }
        let fewest = base.hops().len() as u64;
        let risk = RiskOptions { objective: Objective::Safest, max_hops: fewest + 3, frontier: true };
        let p = plan_with_risk(&chain, m.start, m.goal, &options(), &model, &risk).unwrap();
        verify(&chain, &p).unwrap();
        let r = p.risk.clone().unwrap();
        // The node set the search used: the base plan's, with its hop ends.
        let tol = options().on_chain_tolerance_m;
        let extra: Vec<_> = base
            .hops()
            .iter()
            .flat_map(|h| [h.takeoff, h.landing])
            .map(|q| chain.locate(q, tol).unwrap())
            .collect();
        let graph = HopGraph::with_extra(
            &chain,
            base.points_per_segment,
            &extra,
            chain.locate(base.start, tol).unwrap(),
            chain.locate(base.goal, tol).unwrap(),
            options().split,
            options().tolerances,
        );
        let top_k = r.frontier.last().map_or(0, |f| f.hops as usize);
        let brute = brute_best(&graph, &model, top_k);
        for f in &r.frontier {
            let best_so_far = brute[1..=f.hops as usize].iter().copied().fold(0.0, f64::max);
            // Frontier points are "at most k hops", with the fewest-hops plan itself among them.
            let own: f64 = base.hops().iter().map(|h| model.p(h.landing)).product();
            let want = best_so_far.max(if f.hops >= fewest { own } else { 0.0 });
            prop_assert!((f.predicted_success - want).abs() < 1e-12,
                "{} hops: {} vs brute force {want}", f.hops, f.predicted_success);
        }
        // Safest: the frontier's best within the budget, fewer hops on a tie; its hops carry
        // their probabilities and the product is the plan's.
        let top = r.frontier.iter().map(|f| f.predicted_success).fold(0.0, f64::max);
        prop_assert!((r.predicted_success - top).abs() < 1e-12);
        let product: f64 = p.hops().iter().map(|h| h.success_probability.unwrap()).product();
        prop_assert!((product - r.predicted_success).abs() < 1e-12);
        // MinSuccess between the fewest-hops success and the best: the fewest hops reaching it.
        let own: f64 = base.hops().iter().map(|h| model.p(h.landing)).product();
        let threshold = 0.5 * (own + top);
        let min = RiskOptions { objective: Objective::MinSuccess(threshold), ..risk };
        let q = plan_with_risk(&chain, m.start, m.goal, &options(), &model, &min).unwrap();
        verify(&chain, &q).unwrap();
        let first = r.frontier.iter().find(|f| f.predicted_success >= threshold).unwrap();
        prop_assert_eq!(q.hops().len() as u64, first.hops);
        prop_assert!(q.risk.unwrap().predicted_success >= threshold);
        // Above the best, no plan: the outcome says so with the best found.
        let unreachable = RiskOptions { objective: Objective::MinSuccess(top + 1e-9), ..risk };
        let u = plan_with_risk(&chain, m.start, m.goal, &options(), &model, &unreachable).unwrap();
        match u.outcome {
            Outcome::Unsafe(x) => {
                prop_assert!((x.best_success - top).abs() < 1e-12);
                prop_assert_eq!(x.max_hops, fewest + 3);
            }
            other => prop_assert!(false, "expected no plan to reach it: {:?}", other),
        }
        // Planned together, each objective gets the plan it gets alone.
        let objectives = [
            Objective::Safest,
            Objective::MinSuccess(threshold),
            Objective::MinSuccess(top + 1e-9),
            Objective::FewestHops,
        ];
        let together = plan_with_risks(
            &chain, m.start, m.goal, &options(), &model, (fewest + 3, true), &objectives,
        )
        .unwrap();
        for (objective, joint) in objectives.into_iter().zip(&together) {
            let alone = RiskOptions { objective, ..risk };
            let single = plan_with_risk(&chain, m.start, m.goal, &options(), &model, &alone);
            prop_assert_eq!(joint, &single.unwrap(), "{:?}", objective);
        }
    }
}
