//! The closed loops' replanner ([`Replanner`]): from where the robot is to the goal, for each
//! [`Planner`], planned and checked as every printed plan is; and plan repair ([`Repair`]),
//! which keeps a risk-aware plan when the robot takes off near where it planned to and the
//! next hop, aimed again from there at its planned landing, is about as likely to succeed.

use std::collections::{HashMap, VecDeque};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use nalgebra::Point3;
use saltus_chta::risk::{Objective, RiskOptions};
use saltus_chta::{Outcome, Plan};
use saltus_format::plan::ObjectiveFile;
use saltus_format::scenario::Scenario;
use saltus_geom::Chain;
use saltus_lift::{Hop3d, lift};
use saltus_montecarlo::{ReplanError, Replanned};
use saltus_slice::Slice;
use saltus_slice::rules::Rules;
use saltus_terrain::Terrain;

use crate::{error_chain, plan_checked, plans_checked, slice_and_chain};

/// The planner a closed loop replans with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Planner {
    /// The paper's plan.
    FewestHops,
    /// The highest predicted success.
    Safest,
    /// The fewest hops reaching the threshold; the safest where none does.
    MinSuccess(f64),
}

impl Planner {
    /// Its objective as montecarlo.json and plan files name it (its threshold aside).
    #[must_use]
    pub fn objective_file(self) -> ObjectiveFile {
        match self {
            Self::FewestHops => ObjectiveFile::FewestHops,
            Self::Safest => ObjectiveFile::Safest,
            Self::MinSuccess(_) => ObjectiveFile::MinSuccess,
        }
    }

    /// Its name in montecarlo.json.
    #[must_use]
    pub fn name(self) -> &'static str {
        self.objective_file().name()
    }

    /// The objective its plans are made for; `None` for the paper's plan (no success model).
    #[must_use]
    pub fn objective(self) -> Option<Objective> {
        match self {
            Self::FewestHops => None,
            Self::Safest => Some(Objective::Safest),
            Self::MinSuccess(p) => Some(Objective::MinSuccess(p)),
        }
    }
}

/// The closed loops' replanner: from where the robot is to the scenario's goal with `rules`,
/// for each of its [`Planner`]s, within the hops left, planned and checked exactly as
/// [`plan_checked`] plans and checks.
///
/// The risk-aware planners are planned together, from one search ([`plans_checked`]), and
/// every replan is kept by place and hops left: a replan is a function of those two alone,
/// every run of a closed loop starts with the same one (from s, with the whole budget), and
/// closed loops that draw the same noise fly the same hops for as long as their planners
/// agree.
pub struct Replanner<'a> {
    scenario: &'a Scenario,
    terrain: &'a Terrain,
    rules: Rules,
    planners: Vec<Planner>,
    /// Per planner: its `MinSuccess` replans that flew the safest plan instead.
    below: Vec<AtomicU64>,
    made: Mutex<HashMap<Place, Vec<Made>>>,
    repair: Option<Repair>,
    /// Legs planned to rejoin a course, by take-off, target and most hops.
    legs: Mutex<HashMap<LegKey, Leg>>,
    /// The waypoints on the way to the goal; none along the line.
    waypoints: Waypoints,
}

/// The waypoints a closed loop flies through on its way to the goal, one at the end of each leg
/// of a route but the last, and the hops each leg keeps for the legs after it.
///
/// A run flies to its leg's waypoint, replanning from each landing to it, and goes on to the
/// next leg once it has flown the last hop of a plan to the waypoint (it landed where that plan
/// ends, give or take the flight's noise). A replan on leg i may use the hops left less those
/// kept for the legs after it: each leg keeps the hops of its route plan and a share of the
/// budget's spare hops in proportion to its length.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Waypoints {
    points: Vec<[f64; 3]>,
    /// Per leg: the hops kept for the legs after it.
    kept_after: Vec<usize>,
}

/// One leg of a route as [`Waypoints::new`] takes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RouteLeg {
    /// Where it ends, m, world (the last leg at the goal).
    pub end: [f64; 3],
    /// The hops of its plan in the route.
    pub hops: usize,
    /// Its horizontal length, m.
    pub length_m: f64,
}

impl Waypoints {
    /// The waypoints of a route of `legs` (in order, the last ending at the goal) flown within
    /// `max_hops` hops.
    #[must_use]
    pub fn new(legs: &[RouteLeg], max_hops: usize) -> Self {
        let planned: usize = legs.iter().map(|l| l.hops).sum();
        let spare = max_hops.saturating_sub(planned) as f64;
        let total_m: f64 = legs.iter().map(|l| l.length_m).sum::<f64>().max(f64::MIN_POSITIVE);
        // Each leg's own: its hops and its share of the spare, rounded down.
        #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "a hop count")]
        let own: Vec<usize> =
            legs.iter().map(|l| l.hops + (spare * l.length_m / total_m).floor() as usize).collect();
        let kept_after =
            (0..legs.len()).map(|i| own.iter().skip(i + 1).sum()).collect::<Vec<usize>>();
        let points = legs.iter().take(legs.len().saturating_sub(1)).map(|l| l.end).collect();
        Self { points, kept_after }
    }

    /// The waypoints, in order (the goal not among them).
    #[must_use]
    pub fn points(&self) -> &[[f64; 3]] {
        &self.points
    }

    /// The hops a replan on leg `leg` may use out of `hops_left`: those the later legs keep
    /// aside, but at least one.
    fn budget(&self, leg: usize, hops_left: usize) -> usize {
        let kept = self.kept_after.get(leg).copied().unwrap_or(0);
        hops_left.saturating_sub(kept).max(hops_left.min(1))
    }
}

/// When a risk-aware closed loop keeps its plan rather than replanning. Within `within_m`
/// (horizontally) of the planned take-off of the plan's next hop, that hop is aimed again from
/// where the robot is at its planned landing, or else a leg of at most [`REJOIN_HOPS`] hops
/// goes to the landing of the plan's hop that many ahead; within twice `within_m`, only the
/// leg. A leg is the safest on its own slice, checked in 2-D and 3-D, and kept when the model
/// gives it at least the planned probability of the hops it replaces less `slack` (for
/// `MinSuccess`, also when the plan with it still reaches the threshold); the rest of the plan
/// stays as planned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Repair {
    /// Farthest take-off from the planned one that keeps the plan, m.
    pub within_m: f64,
    /// How much less likely than planned the aimed hop may be.
    pub slack: f64,
}

/// A hop of a plan after the one flown, with the model's probability that it succeeds.
#[derive(Clone, Debug)]
struct Planned {
    hop: Hop3d,
    success_probability: f64,
}

/// A leg planned to rejoin a course, each hop with its probability; `None` where no leg within
/// its hops reaches the target.
type Leg = Result<Option<Vec<Planned>>, ReplanError>;

/// The take-off and the target of a leg planned to rejoin a course (the bits of their points),
/// and its most hops.
type LegKey = ([u64; 3], [u64; 3], usize);

/// Most hops of the course a leg from farther than [`Repair::within_m`] rejoins it after.
pub const REJOIN_HOPS: usize = 2;

/// The rest of the plan a closed-loop run follows (the planned hops after the one in flight),
/// and what it has flown. Each run starts with an empty one; [`Replanner::next`] keeps it.
#[derive(Clone, Debug, Default)]
pub struct Course {
    rest: VecDeque<Planned>,
    flown: Vec<Option<f64>>,
    repairs: u64,
    /// The leg of the route being flown (0 along the line).
    leg: usize,
    /// Hops of the latest plan to the leg's end after the one given; `None` before the first
    /// plan of the leg.
    to_leg_end: Option<usize>,
}

impl Course {
    /// Each hop given so far, in order, with the model's probability that it succeeds (`None`
    /// where the planner does not score).
    #[must_use]
    pub fn flown(&self) -> &[Option<f64>] {
        &self.flown
    }

    /// The hops given so far that were repaired, not a replan's first.
    #[must_use]
    pub fn repairs(&self) -> u64 {
        self.repairs
    }

    /// The leg of the route being flown, from 0 (always 0 along the line).
    #[must_use]
    pub fn leg(&self) -> usize {
        self.leg
    }
}

/// What a closed loop flies next ([`Replanner::next`]).
#[derive(Clone, Debug)]
pub struct Next {
    /// The hop, as [`Replanner::replan`] gives it.
    pub hop: Replanned,
    /// The model's probability that the hop succeeds; `None` where the planner does not score.
    pub success_probability: Option<f64>,
    /// Whether it is the plan's next hop aimed again, not a replan's first.
    pub repaired: bool,
}

/// Where a replan starts (the bits of its point), the hops it may use and its leg.
type Place = ([u64; 3], usize, usize);

/// One replan for one planner: its first hop, whether it missed `MinSuccess`, its predicted
/// success, and its scored hops after the first.
#[derive(Clone)]
struct Made {
    replanned: Replanned,
    below_min_success: bool,
    scores: Scores,
    rest: Vec<Planned>,
    /// The plan's hops after its first.
    hops_after_first: usize,
}

/// What the success model predicts for a replan's plan; `None` for the paper's plan, whose hops
/// are not scored, or when there is no plan.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Scores {
    /// The predicted mission success of the plan.
    pub predicted_success: Option<f64>,
    /// The probability that its first hop succeeds, flown from where the replan starts.
    pub first_hop_success: Option<f64>,
}

impl<'a> Replanner<'a> {
    /// A replanner for `planners` on `scenario` and `terrain` with `rules` (the scenario's,
    /// or stricter).
    #[must_use]
    pub fn new(
        scenario: &'a Scenario,
        terrain: &'a Terrain,
        rules: Rules,
        planners: &[Planner],
    ) -> Self {
        Self {
            scenario,
            terrain,
            rules,
            planners: planners.to_vec(),
            below: planners.iter().map(|_| AtomicU64::new(0)).collect(),
            made: Mutex::new(HashMap::new()),
            repair: None,
            legs: Mutex::new(HashMap::new()),
            waypoints: Waypoints::default(),
        }
    }

    /// This replanner, its closed loops flying through `waypoints` to the goal.
    #[must_use]
    pub fn through(mut self, waypoints: Waypoints) -> Self {
        self.waypoints = waypoints;
        self
    }

    /// This replanner, its risk-aware planners repairing their plans in [`Replanner::next`]
    /// as `repair` says.
    #[must_use]
    pub fn with_repair(mut self, repair: Repair) -> Self {
        self.repair = Some(repair);
        self
    }

    /// What `planner`'s closed loop flies next from `at` within `hops_left` hops, following
    /// `course`: with [`Repair`], the course's next hop aimed again from `at` when it
    /// qualifies, else the first hop of a replan ([`Replanner::replan`]), whose other hops
    /// become the course. Through [`Waypoints`], the replans go to the leg's waypoint, and to
    /// the next leg's once a plan to it has been flown. A hop given is recorded in the course
    /// as flown.
    pub fn next(
        &self,
        planner: Planner,
        at: Point3<f64>,
        hops_left: usize,
        course: &mut Course,
    ) -> Next {
        if course.to_leg_end == Some(0) && course.leg < self.waypoints.points.len() {
            course.leg += 1;
            course.to_leg_end = None;
            course.rest.clear();
        }
        let budget = self.waypoints.budget(course.leg, hops_left);
        let next = match self.repaired(planner, at, budget, course) {
            Ok(Some((hop, p))) => {
                course.to_leg_end = Some(course.rest.len());
                Next { hop: Ok(Some(hop)), success_probability: Some(p), repaired: true }
            }
            Ok(None) => match self.counted(planner, at, budget, course.leg) {
                Ok(made) => {
                    course.rest = made.rest.into();
                    course.to_leg_end = Some(made.hops_after_first);
                    let flies = matches!(made.replanned, Ok(Some(_)));
                    let p = made.scores.first_hop_success.filter(|_| flies);
                    Next { hop: made.replanned, success_probability: p, repaired: false }
                }
                Err(e) => Next { hop: Err(e), success_probability: None, repaired: false },
            },
            Err(e) => Next { hop: Err(e), success_probability: None, repaired: false },
        };
        if matches!(next.hop, Ok(Some(_))) {
            course.flown.push(next.success_probability);
            course.repairs += u64::from(next.repaired);
        }
        next
    }

    /// The course's next hop aimed again from `at`, or the first of a leg that rejoins it,
    /// with its probability, when [`Repair`] keeps it (the leg's later hops then lead the
    /// course); `Ok(None)` to replan.
    fn repaired(
        &self,
        planner: Planner,
        at: Point3<f64>,
        hops_left: usize,
        course: &mut Course,
    ) -> Result<Option<(Hop3d, f64)>, ReplanError> {
        let (Some(repair), Some(_)) = (self.repair, planner.objective()) else {
            return Ok(None);
        };
        let Some(next) = course.rest.front() else { return Ok(None) };
        if course.rest.len() > hops_left {
            return Ok(None);
        }
        let off = (at.x - next.hop.takeoff.x).hypot(at.y - next.hop.takeoff.y);
        // Near: the next hop aimed again, else the plan rejoined after it; farther: rejoined.
        let tries: &[usize] = if off <= repair.within_m {
            &[1, REJOIN_HOPS]
        } else if off <= 2.0 * repair.within_m {
            &[REJOIN_HOPS]
        } else {
            &[]
        };
        for &k in tries.iter().filter(|&&k| k <= course.rest.len()) {
            let Some(leg) = self.rejoined(planner, at, course, repair, k)? else { continue };
            let mut leg = leg.into_iter();
            let Some(first) = leg.next() else { continue };
            course.rest.drain(..k);
            for (i, h) in leg.enumerate() {
                course.rest.insert(i, h);
            }
            return Ok(Some((first.hop, first.success_probability)));
        }
        Ok(None)
    }

    /// The leg from `at` that replaces the course's first `k` hops, landing where the `k`-th
    /// lands, when [`Repair`] keeps it.
    fn rejoined(
        &self,
        planner: Planner,
        at: Point3<f64>,
        course: &Course,
        repair: Repair,
        k: usize,
    ) -> Result<Option<Vec<Planned>>, ReplanError> {
        let planned: f64 = course.rest.iter().take(k).map(|h| h.success_probability).product();
        let target = course.rest[k - 1].hop.landing;
        let Some(leg) = self.leg(at, target, k)? else { return Ok(None) };
        let product: f64 = leg.iter().map(|h| h.success_probability).product();
        // MinSuccess asks only that the plan reach its threshold: the course with the leg,
        // as many hops as it had, is such a plan when its product does.
        let rest: f64 = course.rest.iter().skip(k).map(|h| h.success_probability).product();
        let reaches = matches!(planner, Planner::MinSuccess(p) if product * rest >= p);
        Ok((product >= planned - repair.slack || reaches).then_some(leg))
    }

    /// The safest leg of at most `max_hops` hops from `at` to `target` on their slice,
    /// checked, each hop with its probability; `None` where there is none or the slice cannot
    /// be cut there.
    fn leg(&self, at: Point3<f64>, target: Point3<f64>, max_hops: usize) -> Leg {
        let key = (bits(at), bits(target), max_hops);
        kept(&self.legs, key, || self.plan_leg(at, target, max_hops), Clone::clone)
    }

    fn plan_leg(&self, at: Point3<f64>, target: Point3<f64>, max_hops: usize) -> Leg {
        let s = self.scenario_from(at, target.into());
        let planned = slice_and_chain(&s, self.terrain).and_then(|(cut, chain)| {
            let safest = [Objective::Safest];
            let plans = plans_checked(&s, self.terrain, &cut, &chain, max_hops as u64, &safest)?;
            Ok((cut, chain, plans))
        });
        let (cut, chain, plans) = match planned {
            Ok(done) => done,
            Err(e) if e.is_internal() => return Err(ReplanError::Internal(error_chain(&e))),
            Err(_) => return Ok(None),
        };
        let Some(plan) = plans.first().filter(|p| p.is_feasible()) else { return Ok(None) };
        if plan.hops().len() > max_hops {
            return Ok(None);
        }
        let scored = rest_of_from(plan, &cut, &chain, 0);
        Ok((scored.len() == plan.hops().len() && !scored.is_empty()).then_some(scored))
    }

    /// The first hop of `planner`'s plan from `at` within `hops_left` hops. No path is
    /// `Ok(None)`; a failed check (a bug) is [`ReplanError::Internal`]; any other error (the
    /// slice from there leaves the terrain, say) is [`ReplanError::Failed`] with its message. A
    /// `MinSuccess` replan that no plan meets flies the safest plan and counts in
    /// [`Replanner::below_min_success`].
    ///
    /// # Errors
    /// As above, and [`ReplanError::Internal`] for a planner this replanner was not made for.
    pub fn replan(&self, planner: Planner, at: Point3<f64>, hops_left: usize) -> Replanned {
        let budget = self.waypoints.budget(0, hops_left);
        self.counted(planner, at, budget, 0)?.replanned
    }

    /// `planner`'s replan from `at`, counted in [`Replanner::below_min_success`] when it
    /// missed the threshold.
    fn counted(
        &self,
        planner: Planner,
        at: Point3<f64>,
        hops_left: usize,
        leg: usize,
    ) -> Result<Made, ReplanError> {
        let (i, made) = self.made(planner, at, hops_left, leg)?;
        if made.below_min_success {
            self.below[i].fetch_add(1, Ordering::Relaxed);
        }
        Ok(made)
    }

    /// What the success model predicts for the plan [`Replanner::replan`] makes for `planner`
    /// from `at` within `hops_left` hops.
    ///
    /// # Errors
    /// As [`Replanner::replan`].
    pub fn scores(
        &self,
        planner: Planner,
        at: Point3<f64>,
        hops_left: usize,
    ) -> Result<Scores, ReplanError> {
        let budget = self.waypoints.budget(0, hops_left);
        let (_, made) = self.made(planner, at, budget, 0)?;
        made.replanned.as_ref().map_err(Clone::clone)?;
        Ok(made.scores)
    }

    /// The predicted mission success of `planner`'s first plan from `at` within `hops_left`
    /// hops: through [`Waypoints`], the product over the legs of each leg's first plan, each
    /// from where the one before ends, within the hops the legs before it left; `None` where the
    /// planner does not score or a leg has no plan.
    ///
    /// # Errors
    /// As [`Replanner::replan`].
    pub fn first_plan_success(
        &self,
        planner: Planner,
        at: Point3<f64>,
        hops_left: usize,
    ) -> Result<Option<f64>, ReplanError> {
        let (mut from, mut left, mut product) = (at, hops_left, 1.0);
        let last = self.waypoints.points.len();
        for leg in 0..=last {
            let (_, made) = self.made(planner, from, self.waypoints.budget(leg, left), leg)?;
            let replanned = made.replanned.as_ref().map_err(Clone::clone)?;
            let Some(p) = made.scores.predicted_success else { return Ok(None) };
            product *= p;
            let Some(first) = replanned else { return Ok((leg == last).then_some(product)) };
            left = left.saturating_sub(made.hops_after_first + 1);
            from = made.rest.last().map_or(first.landing, |h| h.hop.landing);
        }
        Ok(Some(product))
    }

    /// `planner`'s `MinSuccess` replans so far where no plan reached the threshold.
    #[must_use]
    pub fn below_min_success(&self, planner: Planner) -> u64 {
        self.planners
            .iter()
            .position(|&p| p == planner)
            .map_or(0, |i| self.below[i].load(Ordering::Relaxed))
    }

    fn made(
        &self,
        planner: Planner,
        at: Point3<f64>,
        hops_left: usize,
        leg: usize,
    ) -> Result<(usize, Made), ReplanError> {
        let i = self.planners.iter().position(|&p| p == planner).ok_or_else(|| {
            ReplanError::Internal(format!("no replanner was made for {}", planner.name()))
        })?;
        let made = kept(
            &self.made,
            (bits(at), hops_left, leg),
            || self.make(at, hops_left, leg),
            |all| all[i].clone(),
        );
        Ok((i, made))
    }

    /// The scenario from `at` to `goal` with this replanner's rules.
    fn scenario_from(&self, at: Point3<f64>, goal: [f64; 3]) -> Scenario {
        let mut s = self.scenario.clone();
        (s.start, s.goal) = (at.into(), goal);
        s.rules.clone_from(&self.rules);
        s
    }

    /// Every planner's replan from `at` to the end of leg `leg`.
    fn make(&self, at: Point3<f64>, hops_left: usize, leg: usize) -> Vec<Made> {
        let end = self.waypoints.points.get(leg).copied().unwrap_or(self.scenario.goal);
        let s = self.scenario_from(at, end);
        let mut objectives: Vec<Objective> =
            self.planners.iter().filter_map(|p| p.objective()).collect();
        let fallback = objectives.iter().any(|o| matches!(o, Objective::MinSuccess(_)));
        if fallback && !objectives.contains(&Objective::Safest) {
            objectives.push(Objective::Safest);
        }
        let planned = slice_and_chain(&s, self.terrain).and_then(|(cut, chain)| {
            let paper = if self.planners.contains(&Planner::FewestHops) {
                // Scored by the model where it judges as the replay does (the scenario's own
                // rules): the same hops, each with its probability.
                let scored = (self.rules == self.scenario.rules).then_some(RiskOptions {
                    objective: Objective::FewestHops,
                    max_hops: hops_left as u64,
                    frontier: false,
                });
                Some(plan_checked(&s, self.terrain, &cut, &chain, scored)?)
            } else {
                None
            };
            let risk = if objectives.is_empty() {
                Vec::new()
            } else {
                plans_checked(&s, self.terrain, &cut, &chain, hops_left as u64, &objectives)?
            };
            Ok((cut, chain, paper, risk))
        });
        let first_hop = |plan: &Plan, cut: &Slice, chain: &Chain| -> Replanned {
            if !plan.is_feasible() {
                return Ok(None);
            }
            match lift(plan, cut, chain.gravity()).into_iter().next() {
                Some(hop) => Ok(Some(hop)),
                None => Err(ReplanError::Failed("the plan from there has no hop".to_owned())),
            }
        };
        let made = |plan: &Plan, below_min_success: bool, cut: &Slice, chain: &Chain| Made {
            replanned: first_hop(plan, cut, chain),
            below_min_success,
            scores: Scores {
                predicted_success: plan.risk.as_ref().map(|r| r.predicted_success),
                first_hop_success: plan.hops().first().and_then(|h| h.success_probability),
            },
            rest: rest_of(plan, cut, chain),
            hops_after_first: plan.hops().len().saturating_sub(1),
        };
        match planned {
            Ok((cut, chain, paper, risk)) => {
                let of = |objective: Objective| {
                    objectives.iter().position(|&o| o == objective).map(|k| &risk[k])
                };
                self.planners
                    .iter()
                    .map(|planner| {
                        let plan = match planner.objective() {
                            None => paper.as_ref(),
                            Some(objective) => of(objective),
                        };
                        match plan {
                            Some(p) if matches!(p.outcome, Outcome::Unsafe(_)) => {
                                match of(Objective::Safest) {
                                    Some(safest) => made(safest, true, &cut, &chain),
                                    None => internal_made("no safest plan to fall back on"),
                                }
                            }
                            Some(p) => made(p, false, &cut, &chain),
                            None => internal_made("a planner without its plan"),
                        }
                    })
                    .collect()
            }
            Err(e) => {
                let replanned = Err(if e.is_internal() {
                    ReplanError::Internal(error_chain(&e))
                } else {
                    ReplanError::Failed(error_chain(&e))
                });
                let made = Made {
                    replanned,
                    below_min_success: false,
                    scores: Scores::default(),
                    rest: Vec::new(),
                    hops_after_first: 0,
                };
                vec![made; self.planners.len()]
            }
        }
    }
}

/// The bits of a point: a key that tells every point apart.
fn bits(p: Point3<f64>) -> [u64; 3] {
    <[f64; 3]>::from(p).map(f64::to_bits)
}

/// `pick` of the value kept in `map` for `key`, made by `make` (and kept) the first time: a
/// replan or a leg is a function of its key alone. Two threads may make the same one; the
/// first kept stays.
fn kept<K: std::hash::Hash + Eq, V, R>(
    map: &Mutex<HashMap<K, V>>,
    key: K,
    make: impl FnOnce() -> V,
    pick: impl Fn(&V) -> R,
) -> R {
    if let Some(known) = map.lock().ok().and_then(|m| m.get(&key).map(&pick)) {
        return known;
    }
    let made = make();
    let picked = pick(&made);
    if let Ok(mut m) = map.lock() {
        m.entry(key).or_insert(made);
    }
    picked
}

/// The scored hops of a feasible `plan` after its first, lifted; none where a hop is not
/// scored (the paper's plan by stricter rules than the replay's).
fn rest_of(plan: &Plan, cut: &Slice, chain: &Chain) -> Vec<Planned> {
    rest_of_from(plan, cut, chain, 1)
}

/// The scored hops of a feasible `plan` from its hop `first` (from 0), lifted; none where a
/// hop is not scored.
fn rest_of_from(plan: &Plan, cut: &Slice, chain: &Chain, first: usize) -> Vec<Planned> {
    if !plan.is_feasible() {
        return Vec::new();
    }
    let lifted = lift(plan, cut, chain.gravity());
    let scored: Option<Vec<Planned>> = lifted
        .into_iter()
        .zip(plan.hops())
        .skip(first)
        .map(|(hop, h)| h.success_probability.map(|p| Planned { hop, success_probability: p }))
        .collect();
    scored.unwrap_or_default()
}

/// A replan that cannot be made for a reason of saltus itself.
fn internal_made(why: &str) -> Made {
    Made {
        replanned: Err(ReplanError::Internal(why.to_owned())),
        below_min_success: false,
        scores: Scores::default(),
        rest: Vec::new(),
        hops_after_first: 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_leg_keeps_its_hops_and_its_share_of_the_spare_for_the_legs_after_it() {
        let leg = |hops, length_m| RouteLeg { end: [length_m, 0.0, 0.0], hops, length_m };
        // 6 hops planned, 12 allowed: 6 spare, shared 1 : 2 : 1 by length.
        let w = Waypoints::new(&[leg(2, 10.0), leg(3, 20.0), leg(1, 10.0)], 12);
        assert_eq!(w.points(), &[[10.0, 0.0, 0.0], [20.0, 0.0, 0.0]]);
        assert_eq!(w.kept_after, vec![6 + 2, 2, 0]);
        assert_eq!(w.budget(0, 12), 4);
        assert_eq!(w.budget(1, 7), 5);
        assert_eq!(w.budget(2, 1), 1);
        // Behind plan: a leg still gets a hop while any is left, none when none is.
        assert_eq!(w.budget(0, 3), 1);
        assert_eq!(w.budget(0, 0), 0);
        // Along the line: the whole budget.
        assert_eq!(Waypoints::default().budget(0, 9), 9);
    }
}
