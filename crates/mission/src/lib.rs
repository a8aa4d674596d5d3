//! One mission from a scenario, the way `saltus plan` and `saltus run` make it: the terrain
//! (only the mission's corridor of a large GeoTIFF), the slice along the s-g plane and its
//! chain with the scenario's limits, a plan for the scenario's objective that has passed the
//! independent 2-D check and the 3-D terrain check, lifted into the world; and the closed
//! loop's [`Replanner`], which plans and checks every replan the same way.
//!
//! ```no_run
//! use saltus_mission::Mission;
//!
//! let scenario = saltus_format::scenario::read("configs/mars.toml".as_ref())?;
//! let mission = Mission::prepare(scenario)?;
//! let plan = mission.plan(false)?;
//! for hop in mission.lift(&plan) {
//!     println!("take off at {:?} with {:?} m/s", hop.takeoff, hop.takeoff_velocity);
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};

use saltus_chta::risk::{Objective, RiskOptions};
use saltus_chta::{Options, Outcome, Plan, PlanError, Resolution};
use saltus_collision::{CheckTolerances, TerrainCheck};
use saltus_format::scenario::Scenario;
use saltus_geom::Chain;
use saltus_lift::{Hop3d, lift};
use saltus_montecarlo::success::{SliceModel, SuccessModel};
use saltus_montecarlo::{ReplanError, Replanned};
use saltus_slice::rules::{RuleError, Rules};
use saltus_slice::{Slice, SliceError, SliceTolerances};
use saltus_terrain::{LoadOptions, Terrain, TerrainError};
use saltus_verify::{CheckTolerances as CheckTolerances2d, HopClaim, check_path};

/// Why a mission could not be prepared or planned.
#[derive(Debug, thiserror::Error)]
pub enum MissionError {
    /// The terrain file could not be used.
    #[error("cannot load the terrain")]
    Terrain(#[source] TerrainError),
    /// The s-g slice could not be cut (it leaves the terrain, say).
    #[error("cannot slice {} from start to goal", terrain.display())]
    Slice {
        /// The terrain file.
        terrain: PathBuf,
        /// Why.
        #[source]
        source: SliceError,
    },
    /// The scenario's rules give no limits somewhere on the chain.
    #[error("the scenario's rules do not give limits")]
    Rules(#[source] RuleError),
    /// The analysis refused the chain, or (for [`PlanError::Inconsistent`]) broke its own
    /// promise.
    #[error("cannot plan on the slice")]
    Plan(#[source] PlanError),
    /// A plan failed the independent 2-D check or the 3-D terrain check, or the terrain's
    /// triangles for the check could not be built: a bug of saltus, never the input's fault.
    #[error("internal error (please report): {0}")]
    Internal(String),
}

impl MissionError {
    /// Whether this is saltus's fault (exit 3), not the input's.
    #[must_use]
    pub fn is_internal(&self) -> bool {
        matches!(self, Self::Internal(_) | Self::Plan(PlanError::Inconsistent(_)))
    }
}

/// A prepared mission: the scenario, its terrain, the slice from start to goal and its chain.
pub struct Mission {
    /// The scenario.
    pub scenario: Scenario,
    /// The terrain (for a GeoTIFF, the mission's corridor of it).
    pub terrain: Terrain,
    /// The slice from the scenario's start to its goal.
    pub slice: Slice,
    /// The slice's chain with the scenario's limits.
    pub chain: Chain,
}

impl Mission {
    /// Loads the terrain, slices it from start to goal and fills in the limits.
    ///
    /// # Errors
    /// [`MissionError::Terrain`], [`MissionError::Slice`] or [`MissionError::Rules`].
    pub fn prepare(scenario: Scenario) -> Result<Self, MissionError> {
        // Of a GeoTIFF only the mission's corridor is read: DEMs larger than memory plan too.
        let corridor = saltus_slice::corridor(scenario.start, scenario.goal);
        let terrain = Terrain::load_window(
            &scenario.terrain,
            &LoadOptions { png: scenario.png },
            Some(&corridor),
        )
        .map_err(MissionError::Terrain)?;
        let (slice, chain) = slice_and_chain(&scenario, &terrain)?;
        Ok(Self { scenario, terrain, slice, chain })
    }

    /// The plan for the scenario's objective (with the frontier when asked), its hops scored by
    /// the success model, checked in 2-D and 3-D.
    ///
    /// # Errors
    /// [`MissionError::Plan`], or [`MissionError::Internal`] when a check fails.
    pub fn plan(&self, frontier: bool) -> Result<Plan, MissionError> {
        let risk = risk_options(&self.scenario, frontier);
        plan_checked(&self.scenario, &self.terrain, &self.slice, &self.chain, Some(risk))
    }

    /// The plan's hops in the world.
    #[must_use]
    pub fn lift(&self, plan: &Plan) -> Vec<Hop3d> {
        lift(plan, &self.slice, self.chain.gravity())
    }
}

/// The slice of `terrain` from the scenario's start to its goal, and its chain.
///
/// # Errors
/// [`MissionError::Slice`] or [`MissionError::Rules`].
pub fn slice_and_chain(
    scenario: &Scenario,
    terrain: &Terrain,
) -> Result<(Slice, Chain), MissionError> {
    let tol = SliceTolerances { snap_m: scenario.snap_tolerance_m, ..SliceTolerances::default() };
    let cut = saltus_slice::slice(terrain, scenario.start, scenario.goal, &tol)
        .map_err(|source| MissionError::Slice { terrain: scenario.terrain.clone(), source })?;
    let chain = saltus_slice::rules::chain(
        &cut,
        &scenario.rules,
        terrain.material_names(),
        scenario.gravity,
        scenario.clearance,
    )
    .map_err(MissionError::Rules)?;
    Ok((cut, chain))
}

/// The planning options of a scenario.
#[must_use]
pub fn options(scenario: &Scenario) -> Options {
    let resolution = match (scenario.points_per_segment, Options::default().resolution) {
        (Some(k), _) => Resolution::Fixed(k),
        (None, Resolution::Auto { patience, max_rounds, max_pairs_along_segments }) => {
            Resolution::Auto {
                patience: scenario.resolution_patience.unwrap_or(patience),
                max_rounds,
                max_pairs_along_segments,
            }
        }
        (None, fixed) => fixed,
    };
    Options { resolution, split: scenario.split, ..Options::default() }
}

/// The risk-aware options of a scenario: its objective, and the closed loop's hop budget
/// (`montecarlo.max_hops`) as the budget of every plan.
#[must_use]
pub fn risk_options(scenario: &Scenario, frontier: bool) -> RiskOptions {
    let max_hops =
        scenario.montecarlo.max_hops.unwrap_or(saltus_montecarlo::Config::default().max_hops);
    RiskOptions { objective: scenario.objective, max_hops: max_hops as u64, frontier }
}

/// [`risk_options`] where the scenario's objective needs the success model, `None` for the
/// paper's fewest hops (whose plans then carry no success probabilities).
#[must_use]
pub fn objective_risk(scenario: &Scenario) -> Option<RiskOptions> {
    (!matches!(scenario.objective, Objective::FewestHops)).then(|| risk_options(scenario, false))
}

/// The success model of a scenario on a slice of `terrain`.
#[must_use]
pub fn success_model<'a>(
    scenario: &'a Scenario,
    terrain: &'a Terrain,
    cut: &'a Slice,
) -> SliceModel<'a> {
    let noise = scenario
        .montecarlo
        .process_noise
        .unwrap_or(saltus_montecarlo::Config::default().noise.accel_psd);
    SliceModel {
        model: SuccessModel {
            terrain,
            rule: &scenario.rules.forward,
            gravity: scenario.gravity,
            accel_psd: noise,
        },
        slice: cut,
    }
}

/// Plans on the chain of a slice of `terrain` and checks the plan as every printed plan is
/// checked: the independent 2-D check, and for a feasible plan the 3-D check on the terrain
/// itself. With `risk`, the plan is made for its objective with the scenario's success model
/// and carries success probabilities.
///
/// # Errors
/// [`MissionError::Plan`]; [`MissionError::Internal`] when a check fails.
pub fn plan_checked(
    scenario: &Scenario,
    terrain: &Terrain,
    cut: &Slice,
    chain: &Chain,
    risk: Option<RiskOptions>,
) -> Result<Plan, MissionError> {
    let (s, g, options) = (cut.chain_start(), cut.chain_goal(), options(scenario));
    let plan = match risk {
        Some(r) => {
            let model = success_model(scenario, terrain, cut);
            saltus_chta::risk::plan_with_risk(chain, s, g, &options, &model, &r)
        }
        None => saltus_chta::plan(chain, s, g, &options),
    }
    .map_err(MissionError::Plan)?;
    check_plan(chain, &plan)?;
    if plan.is_feasible() {
        check_3d(terrain, cut, &plan, chain.gravity())?;
    }
    Ok(plan)
}

/// Re-verifies `plan` by evaluating each arc directly (`saltus-verify`).
///
/// # Errors
/// [`MissionError::Internal`] when a hop fails.
pub fn check_plan(chain: &Chain, plan: &Plan) -> Result<(), MissionError> {
    if !plan.is_feasible() {
        return Ok(());
    }
    let claims: Vec<HopClaim> = plan
        .hops()
        .iter()
        .map(|h| HopClaim {
            takeoff: h.takeoff,
            landing: h.landing,
            takeoff_angle_rad: h.takeoff_angle_rad,
            takeoff_speed: h.takeoff_speed,
        })
        .collect();
    check_path(chain, plan.start, plan.goal, &claims, &CheckTolerances2d::default())
        .map(|_| ())
        .map_err(|v| {
            MissionError::Internal(format!("the plan failed the independent ballistic check: {v}"))
        })
}

/// The 3-D check of a feasible plan on the terrain itself.
///
/// # Errors
/// [`MissionError::Internal`] when a hop meets the terrain or misses its landing.
pub fn check_3d(
    terrain: &Terrain,
    cut: &Slice,
    plan: &Plan,
    gravity: f64,
) -> Result<(), MissionError> {
    let hops = lift(plan, cut, gravity);
    let check = TerrainCheck::around(terrain, cut, 2.0)
        .map_err(|e| MissionError::Internal(e.to_string()))?;
    check
        .check(&hops, &CheckTolerances::default())
        .map_err(|e| MissionError::Internal(format!("the plan failed the 3-D terrain check: {e}")))
}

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
    /// Its name in montecarlo.json.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::FewestHops => "fewest_hops",
            Self::Safest => "safest",
            Self::MinSuccess(_) => "min_success",
        }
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

/// The closed loop's replanner: from where the robot is to the scenario's goal with `rules`
/// and a [`Planner`], within the hops left, planned and checked exactly as [`plan_checked`]
/// plans and checks.
pub struct Replanner<'a> {
    scenario: &'a Scenario,
    terrain: &'a Terrain,
    rules: Rules,
    planner: Planner,
    below: AtomicU64,
}

impl<'a> Replanner<'a> {
    /// A replanner for `scenario` on `terrain` with `rules` (the scenario's, or stricter).
    #[must_use]
    pub fn new(
        scenario: &'a Scenario,
        terrain: &'a Terrain,
        rules: Rules,
        planner: Planner,
    ) -> Self {
        Self { scenario, terrain, rules, planner, below: AtomicU64::new(0) }
    }

    /// The first hop of a plan from `at` within `hops_left` hops. No path is `Ok(None)`; a
    /// failed check (a bug) is [`ReplanError::Internal`]; any other error (the slice from
    /// there leaves the terrain, say) is [`ReplanError::Failed`] with its message. A
    /// `MinSuccess` replan that no plan meets flies the safest plan and counts in
    /// [`Replanner::below_min_success`].
    ///
    /// # Errors
    /// As above.
    pub fn replan(&self, at: [f64; 3], hops_left: usize) -> Replanned {
        let mut s = self.scenario.clone();
        s.start = at;
        s.rules.clone_from(&self.rules);
        let risk = |objective: Option<Objective>| {
            objective.map(|o| RiskOptions {
                objective: o,
                max_hops: hops_left as u64,
                frontier: false,
            })
        };
        let planned = slice_and_chain(&s, self.terrain).and_then(|(cut, chain)| {
            let mut plan =
                plan_checked(&s, self.terrain, &cut, &chain, risk(self.planner.objective()))?;
            if matches!(plan.outcome, Outcome::Unsafe(_)) {
                self.below.fetch_add(1, Ordering::Relaxed);
                plan = plan_checked(&s, self.terrain, &cut, &chain, risk(Some(Objective::Safest)))?;
            }
            Ok((cut, chain, plan))
        });
        let message = |e: &MissionError| {
            let mut text = e.to_string();
            let mut source = std::error::Error::source(e);
            while let Some(s) = source {
                text = format!("{text}: {s}");
                source = s.source();
            }
            text
        };
        match planned {
            Ok((_, _, plan)) if !plan.is_feasible() => Ok(None),
            Ok((cut, chain, plan)) => match lift(&plan, &cut, chain.gravity()).into_iter().next() {
                Some(hop) => Ok(Some(hop)),
                None => Err(ReplanError::Failed("the plan from there has no hop".to_owned())),
            },
            Err(e) if e.is_internal() => Err(ReplanError::Internal(message(&e))),
            Err(e) => Err(ReplanError::Failed(message(&e))),
        }
    }

    /// `MinSuccess` replans so far where no plan reached the threshold.
    #[must_use]
    pub fn below_min_success(&self) -> u64 {
        self.below.load(Ordering::Relaxed)
    }
}
