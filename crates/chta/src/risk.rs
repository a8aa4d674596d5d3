//! Risk-aware planning: hops chosen for their probability of success under the noise, within a
//! hop budget.
//!
//! The analysis stays exact: every hop is a single hop between two nodes of the fewest-hops
//! plan's own node set (its hop ends included), flown at an angle inside its exact feasible
//! interval (the exact one-hop solution of the crate's `hop` module). What changes is the choice:
//! - each candidate hop takes off at the angle in its interval that maximises the model's
//!   quick estimate ([`SuccessModel::quick`], a sampled search then golden-section refinement);
//! - a dynamic programme over hop counts finds, for every count up to the budget, the path
//!   with the highest product of quick estimates;
//! - each of those paths is scored by the full model ([`SuccessModel::success`]), and the
//!   objective picks among them: the highest full-model product (`Safest`, fewer hops on a
//!   tie), or the fewest hops whose product reaches a threshold (`MinSuccess`).
//!
//! The quick estimate ranks; the full model decides and is what a plan reports. A plan's
//! predicted success is the product of its hops' probabilities (each hop flown from its
//! planned take-off point).

use saltus_geom::{Chain, ChainPlace, Direction, Point2};

use crate::graph::{HopGraph, to_frame};
use crate::hop::HopSolution;
use crate::plan::{HopSpec, Inconsistency, Rebuild, describe};
pub use crate::scoring::{Candidate, FrontierPoint, Objective, Risk, Unsafe};
use crate::{Hop, Options, Outcome, Plan, PlanError, plan};

/// A model of a hop's success, supplied by the caller (the terrain and the noise live there).
pub trait SuccessModel: Sync {
    /// What the quick estimate keeps of the ground around one landing point.
    type Ground: Copy;
    /// The ground around `landing` for hops arriving forward (+x) and in reverse, in that order.
    fn ground(&self, landing: Point2) -> [Self::Ground; 2];
    /// A fast estimate of the probability of success, for ranking.
    fn quick(&self, hop: &Candidate, ground: &Self::Ground) -> f64;
    /// Why the model cannot judge a hop.
    type Error: std::error::Error;
    /// The probability of success.
    ///
    /// # Errors
    /// When the model cannot judge the hop (a rule without limits there, say).
    fn success(&self, hop: &Candidate) -> Result<f64, Self::Error>;
}

/// Options of the risk-aware choice.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RiskOptions {
    /// The objective.
    pub objective: Objective,
    /// Most hops a plan may take; when even the fewest-hops plan needs more, its hop count is
    /// the budget (a closed loop then ends at its own limit).
    pub max_hops: u64,
    /// Compute the frontier (the best success for each hop count from the fewest to six more).
    pub frontier: bool,
}

/// Hop counts past the fewest that the frontier reports.
pub(crate) const FRONTIER_EXTRA_HOPS: u64 = 6;
/// Take-off angles sampled across an interval before refinement.
const ANGLE_SAMPLES: usize = 5;
/// Passes of refinement of the arcs the best paths use.
const MAX_REFINE_PASSES: usize = 4;
/// Golden-section steps of the arcs a path uses.
const ANGLE_STEPS: usize = 8;

/// One usable single hop between two nodes, with its best angle so far.
#[derive(Clone, Copy)]
struct Arc<G> {
    from: usize,
    to: usize,
    /// The best quick estimate found, with its angle and speed below.
    quick: f64,
    tan: f64,
    speed: f64,
    solution: HopSolution,
    direction: Direction,
    ground: G,
    /// The feasible angles (open ends kept out) and the sampling step; `None` once refined.
    bracket: Option<(f64, f64, f64)>,
}

/// Plans on `chain` for `risk.objective` with `model`: the fewest-hops plan first (its node
/// set, its proofs), then, unless that plan is infeasible, the risk-aware choice on its nodes.
///
/// # Errors
/// The [`PlanError`] of the fewest-hops plan, [`PlanError::Model`] when the model cannot judge
/// a hop, [`PlanError::Inconsistent`] on a bug.
pub fn plan_with_risk<M: SuccessModel>(
    chain: &Chain,
    start: Point2,
    goal: Point2,
    options: &Options,
    model: &M,
    risk: &RiskOptions,
) -> Result<Plan, PlanError> {
    let mut plans = plan_with_risks(
        chain,
        start,
        goal,
        options,
        model,
        (risk.max_hops, risk.frontier),
        &[risk.objective],
    )?;
    plans.pop().ok_or(PlanError::Inconsistent(Inconsistency::NoRiskAwarePlan))
}

/// One plan for each of `objectives`, within `max_hops` and with the frontier when asked, from
/// one search: each is the plan [`plan_with_risk`] makes for that objective alone (the node
/// set, the arcs and their refinement do not depend on the objective, only the choice does).
///
/// The full model scores a candidate path hop by hop and gives it up once its product falls
/// below the best so far (`Safest`) or the threshold (`MinSuccess`): it could not be chosen.
/// So a hop the model cannot judge fails the plan only on a path still in the running. With
/// the frontier every candidate is scored in full.
///
/// # Errors
/// As [`plan_with_risk`].
pub fn plan_with_risks<M: SuccessModel>(
    chain: &Chain,
    start: Point2,
    goal: Point2,
    options: &Options,
    model: &M,
    (max_hops, with_frontier): (u64, bool),
    objectives: &[Objective],
) -> Result<Vec<Plan>, PlanError> {
    plans(chain, (start, goal), options, model, (max_hops, with_frontier), objectives, true)
}

/// [`plan_with_risks`]; with `give_up` false every arc is computed and every candidate path
/// scored in full, as earlier versions did (the reference of the tests).
fn plans<M: SuccessModel>(
    chain: &Chain,
    (start, goal): (Point2, Point2),
    options: &Options,
    model: &M,
    (max_hops, with_frontier): (u64, bool),
    objectives: &[Objective],
    give_up: bool,
) -> Result<Vec<Plan>, PlanError> {
    let base = plan(chain, start, goal, options)?;
    if !base.is_feasible() {
        return Ok(vec![base; objectives.len()]);
    }
    let mut fewest = base.hops().len() as u64;
    let budget = max_hops.max(fewest);
    let needs_search =
        with_frontier || objectives.iter().any(|o| !matches!(o, Objective::FewestHops));
    let search = if needs_search && fewest > 0 {
        let searched = search_paths(chain, &base, options, model, (budget, give_up))?;
        // The hop ends of the base plan as nodes may allow fewer hops than it has.
        fewest = searched.paths.first().map_or(fewest, |p| p.0.min(fewest));
        Some(searched)
    } else {
        None
    };
    let choice = Choice {
        base: &base,
        model,
        with_frontier,
        give_up,
        fewest,
        budget,
        search,
        memo: std::cell::RefCell::new(std::collections::HashMap::new()),
    };
    objectives.iter().map(|&o| choice.choose(o)).collect()
}

/// The node set of the fewest-hops plan with its arcs, and the best path of each hop count.
struct Searched<'c, G> {
    graph: HopGraph<'c>,
    arcs: Vec<Arc<G>>,
    /// By hop count, with the product of quick estimates (see [`best_paths`]).
    paths: Vec<(u64, Vec<usize>, f64)>,
}

impl<G> Searched<'_, G> {
    /// The hops of the path of arcs `path`.
    fn build(&self, path: &[usize]) -> Result<Vec<Hop>, PlanError> {
        build(&self.graph, &self.arcs, path)
    }
}

/// The arcs on the node set of `base` and the best paths of each hop count up to `budget`;
/// with `prune`, only the arcs a path within the budget can take.
fn search_paths<'c, M: SuccessModel>(
    chain: &'c Chain,
    base: &Plan,
    options: &Options,
    model: &M,
    (budget, prune): (u64, bool),
) -> Result<Searched<'c, M::Ground>, PlanError> {
    let graph = risk_graph(chain, base, options)?;
    let mut arcs = arcs(&graph, model, prune.then_some(budget));
    // By hop count, with the product of quick estimates; the arcs of the best paths are
    // refined until the paths use refined arcs only.
    let mut paths = best_paths(&graph, &arcs, budget);
    for _ in 0..MAX_REFINE_PASSES {
        let mut used: Vec<usize> = paths.iter().flat_map(|p| p.1.iter().copied()).collect();
        used.retain(|&i| arcs[i].bracket.is_some());
        if used.is_empty() {
            break;
        }
        for i in used {
            refine(&graph, model, &mut arcs[i]);
        }
        paths = best_paths(&graph, &arcs, budget);
    }
    Ok(Searched { graph, arcs, paths })
}

/// What [`plans`] chooses from for each objective: the fewest-hops plan, the paths searched,
/// and the full model's scores so far.
struct Choice<'a, 'c, M: SuccessModel> {
    base: &'a Plan,
    model: &'a M,
    with_frontier: bool,
    give_up: bool,
    fewest: u64,
    budget: u64,
    search: Option<Searched<'c, M::Ground>>,
    /// Paths of neighbouring counts share most hops: each is scored once.
    memo: std::cell::RefCell<std::collections::HashMap<[u64; 6], f64>>,
}

impl<M: SuccessModel> Choice<'_, '_, M> {
    /// `hops` scored by the full model, hop by hop, and given up (`None`) once its product
    /// falls below `floor`: each probability is at most 1, so its later hops can only lower it.
    fn scored_above(&self, mut hops: Vec<Hop>, floor: f64) -> Result<Option<Scored>, PlanError> {
        let mut product = 1.0;
        for h in &mut hops {
            let c = h.candidate();
            let key = [
                c.takeoff.x,
                c.takeoff.z,
                c.landing.x,
                c.landing.z,
                c.takeoff_angle_rad,
                c.takeoff_speed,
            ]
            .map(f64::to_bits);
            let known = self.memo.borrow().get(&key).copied();
            let p = match known {
                Some(p) => p,
                None => {
                    let p = self
                        .model
                        .success(&c)
                        .map_err(|e| PlanError::Model { hop: c, reason: e.to_string() })?;
                    self.memo.borrow_mut().insert(key, p);
                    p
                }
            };
            h.success_probability = Some(p);
            product *= p;
            if product < floor {
                return Ok(None);
            }
        }
        Ok(Some(Scored { hops_count: hops.len() as u64, product, hops }))
    }

    fn scored(&self, hops: Vec<Hop>) -> Result<Scored, PlanError> {
        self.scored_above(hops, 0.0)?
            .ok_or(PlanError::Inconsistent(Inconsistency::PathWithoutFloor))
    }

    /// The floor below which a path is given up.
    fn floor(&self, f: f64) -> f64 {
        // The frontier reports every count's product: no path is given up for it.
        if self.give_up && !self.with_frontier { f } else { 0.0 }
    }

    /// The plan for `objective`.
    fn choose(&self, objective: Objective) -> Result<Plan, PlanError> {
        let mut plan = self.base.clone();
        let found = self.candidates(objective)?;
        let frontier = self.frontier(&found);
        let safest = || {
            found.iter().max_by(|a, b| {
                a.product.total_cmp(&b.product).then(b.hops_count.cmp(&a.hops_count))
            })
        };
        let chosen = match objective {
            Objective::FewestHops => found.first(),
            Objective::Safest => safest(),
            Objective::MinSuccess(p) => {
                let ok = found.iter().filter(|f| f.product >= p).min_by(|a, b| {
                    a.hops_count.cmp(&b.hops_count).then(b.product.total_cmp(&a.product))
                });
                if ok.is_none() {
                    let (best_hops, best_success) =
                        safest().map_or((self.fewest, 0.0), |b| (b.hops_count, b.product));
                    plan.outcome = Outcome::Unsafe(Unsafe {
                        min_success: p,
                        best_success,
                        best_hops,
                        max_hops: self.budget,
                    });
                    plan.risk = Some(Risk { objective, predicted_success: best_success, frontier });
                    return Ok(plan);
                }
                ok
            }
        };
        let chosen = chosen.ok_or(PlanError::Inconsistent(Inconsistency::NoRiskAwareCandidate))?;
        plan.outcome = Outcome::Feasible(chosen.hops.clone());
        plan.risk = Some(Risk { objective, predicted_success: chosen.product, frontier });
        Ok(plan)
    }

    /// The candidates scored for `objective`, in the order scored.
    fn candidates(&self, objective: Objective) -> Result<Vec<Scored>, PlanError> {
        // The fewest-hops plan is scored when it is the answer or a point of the frontier.
        let mut found: Vec<Scored> = Vec::new();
        if matches!(objective, Objective::FewestHops) || self.with_frontier {
            found.push(self.scored(self.base.hops().to_vec())?);
        }
        let needs_search = self.with_frontier || !matches!(objective, Objective::FewestHops);
        let Some(searched) = self.search.as_ref().filter(|_| needs_search) else {
            return Ok(found);
        };
        let paths = &searched.paths;
        let frontier_top = self.fewest + FRONTIER_EXTRA_HOPS;
        let mut chosen: Vec<usize> = Vec::new();
        let mut done = vec![false; paths.len()];
        if self.with_frontier {
            chosen.extend((0..paths.len()).filter(|&i| paths[i].0 <= frontier_top));
        }
        match objective {
            Objective::FewestHops => {}
            Objective::Safest => self.score_safest(searched, &mut found, &mut done)?,
            Objective::MinSuccess(p) => {
                self.score_min_success(searched, p, &mut found, &mut done)?
            }
        }
        chosen.sort_unstable();
        chosen.dedup();
        for i in chosen {
            if !done[i] {
                found.push(self.scored(searched.build(&paths[i].1)?)?);
            }
        }
        Ok(found)
    }

    /// The paths of `searched` that `Safest` scores, added to `found` (each marked `done`).
    fn score_safest(
        &self,
        searched: &Searched<'_, M::Ground>,
        found: &mut Vec<Scored>,
        done: &mut [bool],
    ) -> Result<(), PlanError> {
        let paths = &searched.paths;
        // The full model decides among the counts the quick estimate ranks within
        // SAFEST_BAND of its best, at most SAFEST_RESCORED of them.
        let mut order: Vec<usize> = (0..paths.len()).collect();
        order.sort_by(|&a, &b| paths[b].2.total_cmp(&paths[a].2).then(paths[a].0.cmp(&paths[b].0)));
        let top = order.first().map_or(0.0, |&i| paths[i].2);
        // The best by the quick estimate first: a path that falls below the best
        // product so far cannot be the safest (nor tie with it), and is given up.
        for i in
            order.into_iter().filter(|&i| paths[i].2 >= top - SAFEST_BAND).take(SAFEST_RESCORED)
        {
            let best = found.iter().map(|f| f.product).fold(0.0, f64::max);
            if let Some(s) = self.scored_above(searched.build(&paths[i].1)?, self.floor(best))? {
                found.push(s);
            }
            done[i] = true;
        }
        Ok(())
    }

    /// The paths of `searched` that `MinSuccess(p)` scores, added to `found` (each marked
    /// `done`).
    fn score_min_success(
        &self,
        searched: &Searched<'_, M::Ground>,
        p: f64,
        found: &mut Vec<Scored>,
        done: &mut [bool],
    ) -> Result<(), PlanError> {
        // Counts in increasing order until one reaches the threshold. A path that
        // falls below it on the way is given up, and scored in full only when none
        // reaches it (the best found is then reported).
        let (mut reached, mut given_up) = (false, Vec::new());
        for (i, path) in searched.paths.iter().enumerate() {
            let Some(s) = self.scored_above(searched.build(&path.1)?, self.floor(p))? else {
                given_up.push(i);
                continue;
            };
            reached = s.product >= p;
            found.push(s);
            done[i] = true;
            if reached {
                break;
            }
        }
        if !reached {
            for i in given_up {
                found.push(self.scored(searched.build(&searched.paths[i].1)?)?);
                done[i] = true;
            }
        }
        Ok(())
    }

    /// The frontier of `found`, when asked: the best product within each hop count.
    fn frontier(&self, found: &[Scored]) -> Vec<FrontierPoint> {
        if !self.with_frontier {
            return Vec::new();
        }
        (self.fewest..=(self.fewest + FRONTIER_EXTRA_HOPS).min(self.budget))
            .map(|k| FrontierPoint {
                hops: k,
                predicted_success: found
                    .iter()
                    .filter(|f| f.hops_count <= k)
                    .map(|f| f.product)
                    .fold(0.0, f64::max),
            })
            .collect()
    }
}

/// Most hop counts the `Safest` objective scores with the full model.
const SAFEST_RESCORED: usize = 6;
/// The `Safest` objective scores with the full model every count whose best path the quick
/// estimate puts within this of its best (the quick estimate ranks, it does not decide).
const SAFEST_BAND: f64 = 0.03;

/// A candidate plan scored by the full model.
struct Scored {
    hops_count: u64,
    product: f64,
    hops: Vec<Hop>,
}

/// The node set of the fewest-hops plan, with every end of its hops as a node.
fn risk_graph<'c>(
    chain: &'c Chain,
    base: &Plan,
    options: &Options,
) -> Result<HopGraph<'c>, PlanError> {
    let tol = options.on_chain_tolerance_m;
    // The ends come from a plan on this chain: one off it is a bug, not a bad start.
    let locate = |p: Point2| {
        chain.locate(p, tol).map_err(|e| PlanError::Inconsistent(Inconsistency::PlanEndOffChain(e)))
    };
    let mut extra: Vec<ChainPlace> = Vec::new();
    for h in base.hops() {
        extra.push(locate(h.takeoff)?);
        extra.push(locate(h.landing)?);
    }
    let start = chain.locate(base.start, tol).map_err(PlanError::Start)?;
    let goal = chain.locate(base.goal, tol).map_err(PlanError::Goal)?;
    Ok(HopGraph::with_extra(
        chain,
        base.points_per_segment,
        &extra,
        start,
        goal,
        options.split,
        options.tolerances,
    ))
}

/// Every single hop between two nodes within reach that a path from the start to the goal of
/// at most `budget` hops can take (every one for `None`), at the best of a few angles of its
/// interval by the quick estimate ([`refine`] finishes the ones a path uses).
fn arcs<M: SuccessModel>(
    graph: &HopGraph<'_>,
    model: &M,
    budget: Option<u64>,
) -> Vec<Arc<M::Ground>> {
    let nodes = graph.nodes();
    let mut grounds: Vec<Option<[M::Ground; 2]>> = vec![None; nodes.len()];
    let mut out = Vec::new();
    for (a, hops) in hops_within(graph, budget).into_iter().enumerate() {
        for (b, direction, solution) in hops {
            let slot = usize::from(direction == Direction::Reverse);
            let ground = grounds[b].get_or_insert_with(|| model.ground(nodes[b].point))[slot];
            let mut arc = Arc {
                from: a,
                to: b,
                quick: 0.0,
                tan: solution.tan_takeoff,
                speed: solution.takeoff_speed,
                solution,
                direction,
                ground,
                bracket: None,
            };
            let lo = solution.interval.lower.tan.atan().max(solution.los.beta_rad() + 1e-6);
            let hi = solution.interval.upper.tan.atan().min(std::f64::consts::FRAC_PI_2 - 1e-6);
            if lo <= hi {
                let step = (hi - lo) / (ANGLE_SAMPLES - 1) as f64;
                for i in 0..ANGLE_SAMPLES {
                    consider(graph, model, &mut arc, lo + step * i as f64);
                }
                arc.bracket = Some((lo, hi, step));
            } else {
                consider(graph, model, &mut arc, solution.tan_takeoff.atan());
            }
            if arc.quick > 0.0 {
                out.push(arc);
            }
        }
    }
    out
}

/// A node's single hops, as [`HopGraph::single_hops_from`] gives them.
type SingleHops = Vec<(usize, Direction, HopSolution)>;

/// The single hops from each node, as [`HopGraph::single_hops_from`] gives them, of those a
/// path from the start to the goal of at most `budget` hops can take; every one for `None`.
/// The nodes are reached from the start, breadth first: a node `budget - 1` hops away needs its
/// hop to the goal only. A hop from `a` to `b` stays when the fewest hops to `a`, one, and the
/// fewest from `b` to the goal fit the budget; every path within it takes only such hops, so
/// the best paths of each count are the same as over every hop, ties broken alike (the hops
/// keep their order).
fn hops_within(graph: &HopGraph<'_>, budget: Option<u64>) -> Vec<SingleHops> {
    let n = graph.nodes().len();
    let Some(budget) = budget else {
        return (0..n).map(|a| graph.single_hops_from(a)).collect();
    };
    let (start, goal) = (graph.start(), graph.goal());
    let mut depth = vec![u64::MAX; n];
    let mut hops: Vec<SingleHops> = vec![Vec::new(); n];
    depth[start] = 0;
    let mut level = vec![start];
    for d in 0..budget {
        let mut next = Vec::new();
        for &a in &level {
            hops[a] = if d + 1 == budget {
                graph
                    .single_hop(a, goal)
                    .map(|(dir, sol, _)| (goal, dir, sol))
                    .into_iter()
                    .collect()
            } else {
                graph.single_hops_from(a)
            };
            for &(b, _, _) in &hops[a] {
                if depth[b] == u64::MAX {
                    depth[b] = d + 1;
                    next.push(b);
                }
            }
        }
        if next.is_empty() {
            break;
        }
        level = next;
    }
    let to_goal = hops_to(&hops, goal);
    for (a, from_a) in hops.iter_mut().enumerate() {
        let ahead = budget.saturating_sub(depth[a].saturating_add(1));
        from_a.retain(|&(b, _, _)| to_goal[b] <= ahead);
    }
    hops
}

/// The fewest hops from each node to `goal` over `hops` (`u64::MAX` where it cannot).
fn hops_to(hops: &[SingleHops], goal: usize) -> Vec<u64> {
    let n = hops.len();
    let mut into: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (a, from_a) in hops.iter().enumerate() {
        for &(b, _, _) in from_a {
            into[b].push(a);
        }
    }
    let mut fewest = vec![u64::MAX; n];
    fewest[goal] = 0;
    let mut level = vec![goal];
    let mut d = 0;
    while !level.is_empty() {
        d += 1;
        let mut next = Vec::new();
        for &b in &level {
            for &a in &into[b] {
                if fewest[a] == u64::MAX {
                    fewest[a] = d;
                    next.push(a);
                }
            }
        }
        level = next;
    }
    fewest
}

/// The arc at take-off angle `theta` (its frame): the quick estimate, tan(theta) and the
/// speed; `None` when the speed is not finite there.
fn at_angle<M: SuccessModel>(
    graph: &HopGraph<'_>,
    model: &M,
    arc: &Arc<M::Ground>,
    theta: f64,
) -> Option<(f64, f64, f64)> {
    let nodes = graph.nodes();
    let d = arc.direction;
    let (pa, pb) = (to_frame(nodes[arc.from].point, d), to_frame(nodes[arc.to].point, d));
    let (sin, cos) = theta.sin_cos();
    let tan = sin / cos;
    let speed = arc.solution.los.speed_for(arc.solution.los.range_m, tan, graph.chain().gravity());
    speed.is_finite().then(|| {
        (model.quick(&frame_candidate(d, (pa, pb), (theta, cos), speed), &arc.ground), tan, speed)
    })
}

/// Keeps the arc at `theta` when its quick estimate is better; that estimate (0 when none).
fn consider<M: SuccessModel>(
    graph: &HopGraph<'_>,
    model: &M,
    arc: &mut Arc<M::Ground>,
    theta: f64,
) -> f64 {
    let Some((p, tan, speed)) = at_angle(graph, model, arc, theta) else { return 0.0 };
    if p > arc.quick {
        (arc.quick, arc.tan, arc.speed) = (p, tan, speed);
    }
    p
}

/// Golden-section search of an arc's angle within one sampling step of its best sample.
fn refine<M: SuccessModel>(graph: &HopGraph<'_>, model: &M, arc: &mut Arc<M::Ground>) {
    let Some((lo, hi, step)) = arc.bracket.take() else { return };
    let best = arc.tan.atan();
    let (mut a, mut b) = ((best - step).max(lo), (best + step).min(hi));
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - r * (b - a), a + r * (b - a));
    let (mut fc, mut fd) = (consider(graph, model, arc, c), consider(graph, model, arc, d));
    for _ in 0..ANGLE_STEPS {
        if fc >= fd {
            (b, d, fd) = (d, c, fc);
            c = b - r * (b - a);
            fc = consider(graph, model, arc, c);
        } else {
            (a, c, fc) = (c, d, fd);
            d = a + r * (b - a);
            fd = consider(graph, model, arc, d);
        }
    }
}

/// The candidate of a hop in the frame of `direction` from `pa` to `pb` at `theta`, of cosine
/// `cos`.
fn frame_candidate(
    direction: Direction,
    (pa, pb): (Point2, Point2),
    (theta, cos): (f64, f64),
    speed: f64,
) -> Candidate {
    let flight_time_s = (pb.x - pa.x) / (speed * cos);
    let global = match direction {
        Direction::Forward => theta,
        Direction::Reverse => std::f64::consts::PI - theta,
    };
    Candidate {
        direction,
        takeoff: to_frame(pa, direction),
        landing: to_frame(pb, direction),
        takeoff_angle_rad: global,
        takeoff_speed: speed,
        flight_time_s,
    }
}

/// For every hop count up to `budget` at which the goal is reachable, the arcs of the path
/// with the highest product of quick estimates with exactly that many hops, and that product.
fn best_paths<G>(
    graph: &HopGraph<'_>,
    arcs: &[Arc<G>],
    budget: u64,
) -> Vec<(u64, Vec<usize>, f64)> {
    let n = graph.nodes().len();
    let (start, goal) = (graph.start(), graph.goal());
    let mut value = vec![f64::NEG_INFINITY; n];
    value[start] = 0.0;
    // prev[k][v]: the arc that reaches v with k + 1 hops.
    let mut prev: Vec<Vec<usize>> = Vec::new();
    let mut out = Vec::new();
    // Each level reads every arc: the few bytes it needs, packed (an arc is hundreds).
    let steps: Vec<(usize, usize, f64)> =
        arcs.iter().map(|a| (a.from, a.to, a.quick.ln())).collect();
    for k in 1..=budget {
        let mut next = vec![f64::NEG_INFINITY; n];
        let mut via = vec![usize::MAX; n];
        for (i, &(from, to, log)) in steps.iter().enumerate() {
            let v = value[from] + log;
            if v > next[to] {
                next[to] = v;
                via[to] = i;
            }
        }
        prev.push(via);
        value = next;
        if value[goal].is_finite() {
            let mut path = Vec::with_capacity(k as usize);
            let mut at = goal;
            for level in (0..k as usize).rev() {
                let i = prev[level][at];
                path.push(i);
                at = arcs[i].from;
            }
            path.reverse();
            out.push((k, path, value[goal].exp()));
        }
        if value.iter().all(|v| !v.is_finite()) {
            break;
        }
    }
    out
}

/// The hops of a path of arcs, each at its best angle.
fn build<G>(graph: &HopGraph<'_>, arcs: &[Arc<G>], path: &[usize]) -> Result<Vec<Hop>, PlanError> {
    path.iter()
        .map(|&i| {
            let arc = &arcs[i];
            let direction = arc.direction;
            let spec = HopSpec {
                direction,
                t: to_frame(graph.nodes()[arc.from].point, direction),
                l: to_frame(graph.nodes()[arc.to].point, direction),
                theta: arc.tan.atan(),
                v: arc.speed,
                interval: arc.solution.interval,
            };
            describe(graph, &spec, graph.between(arc.from, arc.to, direction)).map_err(
                |e| match e {
                    Rebuild::Unprintable(u) => {
                        u.into_error(1, graph.nodes()[arc.from].point, graph.nodes()[arc.to].point)
                    }
                    Rebuild::Plan(e) => e,
                },
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]

    use proptest::prelude::*;
    use saltus_geom::{Chain, Cone, HopLimits, Point2, SegmentLimits};

    use super::{Candidate, Objective, SuccessModel, plans};
    use crate::{Options, Resolution, plan};

    /// Success by landing place, hop length and take-off place: shorter hops are safer, so
    /// more hops can pay, and the quick estimate does not see the take-off, so it ranks the
    /// paths otherwise than the full model does.
    struct Skewed {
        landing_phase: f64,
        takeoff_phase: f64,
    }

    impl SuccessModel for Skewed {
        type Ground = ();
        fn ground(&self, _: Point2) -> [(); 2] {
            [(); 2]
        }
        fn quick(&self, hop: &Candidate, (): &()) -> f64 {
            let dx = hop.landing.x - hop.takeoff.x;
            (0.8 + 0.19 * (0.37 * hop.landing.x + self.landing_phase).sin())
                * (-0.02 * dx * dx).exp()
        }
        type Error = std::convert::Infallible;
        fn success(&self, hop: &Candidate) -> Result<f64, Self::Error> {
            let takeoff = 0.85 + 0.15 * (0.23 * hop.takeoff.x + self.takeoff_phase).sin();
            Ok(self.quick(hop, &()) * takeoff)
        }
    }

    /// Gentle chains of 4 to 10 segments under wide cones, with their first and last vertex:
    /// mostly several hops, with room for more.
    fn arb_gentle() -> impl Strategy<Value = (Chain, Point2, Point2)> {
        let segment = (1.5..6.0f64, -15.0..15.0f64, 0.0..10.0f64);
        prop::collection::vec(segment, 4..=10).prop_map(|segments| {
            let deg = f64::to_radians;
            let mut vertices = vec![Point2::new(0.0, 0.0)];
            let mut limits = Vec::new();
            for (dx, slope, drop) in segments {
                let last = vertices[vertices.len() - 1];
                vertices.push(Point2::new(last.x + dx, last.z + dx * deg(slope).tan()));
                let landing = slope - 90.0 - drop;
                let forward = HopLimits {
                    takeoff: Cone::new(deg(slope + 40.0), deg(slope + 85.0)).unwrap(),
                    max_takeoff_speed: 6.0,
                    landing: Cone::new(deg(landing), deg(landing + 60.0)).unwrap(),
                    max_landing_speed: 6.0,
                };
                limits.push(SegmentLimits { forward, reverse: None });
            }
            let (start, goal) = (vertices[0], vertices[vertices.len() - 1]);
            (Chain::new(3.711, 0.02, vertices, limits).unwrap(), start, goal)
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        /// Giving up on a path once its product falls below the best so far (`Safest`) or the
        /// threshold (`MinSuccess`), and leaving out the arcs no path within the budget takes
        /// (tight budgets too), chooses the plans that scoring every path of every arc in full
        /// chooses.
        #[test]
        fn giving_up_on_paths_changes_no_choice(
            (chain, start, goal) in arb_gentle(),
            landing_phase in 0.0f64..6.0,
            takeoff_phase in 0.0f64..6.0,
            extra_hops in 0u64..4,
        ) {
            let model = Skewed { landing_phase, takeoff_phase };
            let options = Options { resolution: Resolution::Fixed(2), ..Options::default() };
            let base = plan(&chain, start, goal, &options).unwrap();
            prop_assume!(base.is_feasible());
            let budget = base.hops().len() as u64 + extra_hops;
            let run = |objectives: &[Objective], frontier: bool, give_up: bool| {
                let ends = (start, goal);
                plans(&chain, ends, &options, &model, (budget, frontier), objectives, give_up)
                    .unwrap()
            };
            // Thresholds at, between and above the frontier's points.
            let with_frontier = run(&[Objective::Safest], true, true);
            let points: Vec<f64> = with_frontier[0].risk.as_ref().unwrap().frontier.iter()
                .map(|f| f.predicted_success).collect();
            let mut objectives = vec![Objective::Safest, Objective::FewestHops];
            for w in points.windows(2) {
                objectives.push(Objective::MinSuccess(w[1]));
                objectives.push(Objective::MinSuccess(0.5 * (w[0] + w[1])));
            }
            let top = points.iter().copied().fold(0.0, f64::max);
            objectives.push(Objective::MinSuccess(top + 1e-9));
            let given_up = run(&objectives, false, true);
            let in_full = run(&objectives, false, false);
            for ((objective, a), b) in objectives.iter().zip(&given_up).zip(&in_full) {
                prop_assert_eq!(a, b, "{:?}", objective);
            }
        }
    }
}
