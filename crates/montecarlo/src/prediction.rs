//! The closed loop as the success model sees it ([`predict_closed_loop`]): the loop's own
//! replanner flies the loop, but every hop's outcome and landing come from the model instead
//! of the noisy flight. A run carries the product of its hops' predicted successes (the
//! probability that it got where it is), lands at the hop's planned landing moved by the
//! model's landing spread along and across the motion, drifts as the replay does, and ends at
//! the goal tolerance, at the hop budget or where no plan goes on. The prediction is the mean
//! of those products over the runs: the end game (the short hops a landing beside the goal
//! needs), the replans from drifted take-offs and the hop budget are in it, as they are in the
//! loop it predicts. It reads nothing of the replay's own flights.

use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;
use serde::Serialize;

use crate::success::SuccessModel;
use crate::{Config, ReplanError, Replanned, ReplayError, World, drift_point, run_seed};

/// A run's product below which it counts as failed: it adds less than this to the mean.
const NEGLIGIBLE: f64 = 1e-12;

/// What the model predicts for a closed loop.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LoopPrediction {
    /// Predicted share of runs that reach the goal.
    pub success: f64,
    /// The standard error of `success` from the model's runs (their products' spread).
    pub standard_error: f64,
    /// The model's runs.
    pub runs: usize,
    /// Mean hops a model run flies, to the goal or where it stops.
    pub mean_hops: f64,
}

/// The closed loop of `replan` from `start` to `goal` flown `runs` times through `model`: each
/// hop scored by the model and landing at a draw of its landing covariance, a run scoring the
/// product of its hops' successes where it ends within the goal tolerance and 0 elsewhere;
/// with the replay's goal tolerance, hop budget, drift and seed (its draws a stream of their
/// own). A run's state `C` is made and handed to its replans as in
/// [`crate::closed_loop_with`].
///
/// # Errors
/// [`ReplayError::Judge`] where the model cannot judge a landing, [`ReplayError::Replan`] for
/// a replan with [`ReplanError::Internal`]: the first in run order.
pub fn predict_closed_loop<C: Default + Send>(
    world: &World<'_>,
    model: &SuccessModel<'_>,
    (start, goal): (Point3<f64>, Point3<f64>),
    replan: &(dyn Fn(Point3<f64>, usize, &mut C) -> Replanned + Sync),
    config: &Config,
    runs: usize,
) -> Result<LoopPrediction, ReplayError> {
    let ends: Vec<(f64, usize)> = (0..runs)
        .into_par_iter()
        .map(|run| {
            let mut state = C::default();
            let replan = |at: Point3<f64>, left: usize| replan(at, left, &mut state);
            model_run(world, model, (start, goal), replan, config, run)
        })
        .collect::<Result<_, _>>()?;
    let n = runs.max(1) as f64;
    let success = ends.iter().map(|e| e.0).sum::<f64>() / n;
    let spread = ends.iter().map(|e| (e.0 - success).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    Ok(LoopPrediction {
        success,
        standard_error: (spread / n).sqrt(),
        runs,
        mean_hops: ends.iter().map(|e| e.1 as f64).sum::<f64>() / n,
    })
}

/// One run of the model's loop: the product of its hops' successes where it reaches the goal
/// (0 where it does not), and the hops it flew.
fn model_run(
    world: &World<'_>,
    model: &SuccessModel<'_>,
    (start, goal): (Point3<f64>, Point3<f64>),
    mut replan: impl FnMut(Point3<f64>, usize) -> Replanned,
    config: &Config,
    run: usize,
) -> Result<(f64, usize), ReplayError> {
    let mut rng = ChaCha12Rng::seed_from_u64(run_seed(config.seed ^ 0x9E0D_E110_0000_0000, run));
    let to_goal = |p: Point3<f64>| (p.x - goal.x).hypot(p.y - goal.y);
    if to_goal(start) <= config.goal_tolerance_m {
        return Ok((1.0, 0));
    }
    let (mut at, mut product) = (start, 1.0);
    for hops in 0..config.max_hops {
        let hop = match replan(at, config.max_hops - hops) {
            Ok(Some(hop)) => hop,
            Ok(None) | Err(ReplanError::Failed(_)) => return Ok((0.0, hops)),
            Err(ReplanError::Internal(message)) => {
                return Err(ReplayError::Replan { run, replan: hops as u64 + 1, at, message });
            }
        };
        let predicted = model
            .predict(hop.takeoff, hop.takeoff_velocity, hop.flight_time_s)
            .map_err(|source| ReplayError::Judge { run, hop: hops + 1, source })?;
        product *= predicted.success;
        if product < NEGLIGIBLE {
            return Ok((0.0, hops + 1));
        }
        let Some(landing) = spread_landing(world, &hop, &predicted, &mut rng) else {
            return Ok((0.0, hops + 1));
        };
        if to_goal(landing) <= config.goal_tolerance_m {
            return Ok((product, hops + 1));
        }
        at = drift_point(world, landing, &config.drift, &mut rng);
    }
    Ok((0.0, config.max_hops))
}

/// The hop's planned landing moved by a draw of the model's landing covariance along and
/// across its horizontal motion, on the surface; `None` off the terrain.
fn spread_landing(
    world: &World<'_>,
    hop: &saltus_lift::Hop3d,
    predicted: &crate::success::Prediction,
    rng: &mut impl Rng,
) -> Option<Point3<f64>> {
    let v = hop.takeoff_velocity;
    let horizontal = Vector3::new(v.x, v.y, 0.0);
    let along = if horizontal.norm() > 0.0 { horizontal.normalize() } else { Vector3::x() };
    let across = Vector3::new(-along.y, along.x, 0.0);
    let (a, c): (f64, f64) = (rng.sample(StandardNormal), rng.sample(StandardNormal));
    // The Cholesky factor of the landing's covariance in (along, across).
    let l00 = predicted.along_m;
    let l10 = if l00 > 0.0 { predicted.along_across_m2 / l00 } else { 0.0 };
    let l11 = (predicted.across_m.powi(2) - l10 * l10).max(0.0).sqrt();
    let p = hop.landing + along * (l00 * a) + across * (l10 * a + l11 * c);
    world.terrain.height_at(p.x, p.y).map(|z| Point3::new(p.x, p.y, z))
}
