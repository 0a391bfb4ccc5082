//! R_g over a set of models: when a calibration leaves the fingertip friction uncertain within a
//! confidence set, a strategy should work for every model the set allows. Each lattice point gets the
//! fraction of models under which its grasp succeeds (a success-probability map), the robust R_g is
//! the points that succeed under all of them, and R_a ⊆ R_g must hold for each.
//!
//! The models are sampled (the outcome is not proved monotone in mu_c: a larger friction can wedge a
//! part that a smaller one lets slip into the grasp, and the reverse near the boundary), so the cost is
//! one region per sampled model; the set's ends are always among the samples.

use crate::coverage::{self, Coverage, Mode};
use crate::region::{Cancelled, Control, Method, Region, evaluate};
use crate::{Lattice, calibration::with_friction};
use grasplab_sim::Outcome;
use grasplab_sim::geometry::Pose;
use grasplab_sim::grasp::Scenario;

/// A region evaluated under every model of a set.
#[derive(Debug, Clone)]
pub struct RobustRegion {
    /// The fingertip friction of each model.
    pub frictions: Vec<f64>,
    /// Each model's region, in the order of `frictions`.
    pub regions: Vec<Region>,
    /// The robust region: a point is grasped when every model grasps it; otherwise it takes the first
    /// failing model's outcome.
    pub robust: Region,
    /// Per lattice point, how many models grasp it.
    pub successes: Vec<u32>,
}

impl RobustRegion {
    /// The fraction of models that grasp from lattice point `index`.
    pub fn probability(&self, index: usize) -> f64 {
        self.successes[index] as f64 / self.frictions.len().max(1) as f64
    }
}

/// `count` values spread evenly over `[min, max]`, both ends included (one value when they agree).
pub fn sample(min: f64, max: f64, count: usize) -> Vec<f64> {
    if count <= 1 || max <= min {
        return vec![min];
    }
    (0..count).map(|i| min + (max - min) * i as f64 / (count - 1) as f64).collect()
}

/// Evaluates `scenario`'s region on `lattice` under each fingertip friction of `frictions`.
pub fn evaluate_models(
    scenario: &Scenario,
    frictions: &[f64],
    lattice: &Lattice,
    method: Method,
    control: &Control<'_>,
) -> Result<RobustRegion, Cancelled> {
    let mut regions = Vec::with_capacity(frictions.len());
    for &mu in frictions {
        regions.push(evaluate(&with_friction(scenario, mu), lattice, method, control)?);
    }
    let n = lattice.len();
    let mut successes = vec![0u32; n];
    let mut cells = vec![Outcome::Grasped; n];
    for r in &regions {
        for (i, c) in r.cells.iter().enumerate() {
            if *c == Outcome::Grasped {
                successes[i] += 1;
            } else if cells[i] == Outcome::Grasped {
                cells[i] = *c;
            }
        }
    }
    let mut stats = regions.first().map(|r| r.stats).unwrap_or_default();
    for r in regions.iter().skip(1) {
        stats.simulated += r.stats.simulated;
        stats.prechecked += r.stats.prechecked;
        stats.inferred += r.stats.inferred;
        stats.total += r.stats.total;
    }
    let robust = Region { lattice: *lattice, cells, stats };
    Ok(RobustRegion { frictions: frictions.to_vec(), regions, robust, successes })
}

/// R_a ⊆ R_g under every model: each model's coverage of `points` on its own region; the failures are
/// the union over the models (each point once, in check order), the simulations the sum.
pub fn coverage_all(
    scenario: &Scenario,
    robust: &RobustRegion,
    points: &[([i64; 3], Pose)],
    batch: usize,
    control: &Control<'_>,
) -> Result<Coverage, Cancelled> {
    let mut all = Coverage { covered: true, failures: Vec::new(), simulated: 0, looked_up: 0 };
    for (mu, region) in robust.frictions.iter().zip(&robust.regions) {
        let c =
            coverage::check(&with_friction(scenario, *mu), points, Some(region), Mode::AllFailures, batch, control)?;
        all.covered &= c.covered;
        all.simulated += c.simulated;
        all.looked_up += c.looked_up;
        for f in c.failures {
            if !all.failures.iter().any(|g| g.0 == f.0) {
                all.failures.push(f);
            }
        }
    }
    all.failures.sort_by_key(|f| f.0);
    Ok(all)
}
