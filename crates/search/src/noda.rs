//! The estimation models behind eq. (10), the active search of Noda et al. that the paper adopts.
//!
//! The paper does not name its models; these are the choices made here, and why:
//!
//! - **F_n(x)**, the objective model, is the objective itself: `1/T` is known in closed form for every
//!   strategy (or from one simulation at the goal), so there is nothing to estimate.
//! - **f_n(x) = 0**, the constraint boundary, is the zero level of a Gaussian-process posterior mean
//!   fitted to the trial labels (+1 feasible, −1 infeasible; strategies the geometric pre-check proves
//!   infeasible are labels too), with a squared-exponential kernel of length scale 0.25 on the
//!   parameter lattice mapped to the unit cube and noise variance 0.01. A GP gives a smooth boundary
//!   from a handful of labels and, above all, an exact closed form for how one more label moves it.
//! - **g_{n+1} and h_{n+1}**, the boundaries under the hypotheses "s is feasible" and "s is infeasible",
//!   are the same posterior with (s, +1) or (s, −1) added, by the rank-one update of the GP mean.
//! - **D_fg and D_fh**, the "volume between the boundaries", are the numbers of strategies of the
//!   lattice whose predicted feasibility flips under each hypothesis.
//!
//! The next trial maximises `(D_fg + D_fh)/(|D_fg − D_fh| + 1) · F_n(s)` over the untested strategies;
//! to keep each step `O(K·M·n)` rather than `O(M²·n)` (M strategies, n labels), the maximum is taken over
//! the [`CANDIDATES`] untested strategies with the best objective, which the factor F_n(s) favours anyway.

use crate::strategy::Space;
use nalgebra::{DMatrix, DVector};

/// Kernel length scale on the unit cube.
pub const LENGTH_SCALE: f64 = 0.25;
/// Observation noise variance of the ±1 labels.
pub const NOISE: f64 = 0.01;
/// Untested strategies (best objective first) among which eq. (10) is maximised.
pub const CANDIDATES: usize = 128;

/// The GP classifier over a strategy lattice.
#[derive(Debug, Clone)]
pub struct NodaModel {
    unit: Vec<Vec<f64>>,
}

fn kernel(a: &[f64], b: &[f64]) -> f64 {
    let d2: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    (-0.5 * d2 / (LENGTH_SCALE * LENGTH_SCALE)).exp()
}

impl NodaModel {
    /// The model for a space.
    pub fn new(space: &Space) -> Self {
        NodaModel { unit: (0..space.len()).map(|i| space.unit_point(i)).collect() }
    }

    /// The strategy of `candidates` that maximises eq. (10), given the labelled strategies
    /// `(index, +1.0 | −1.0)` and the objective `objective(index) = F(s)`. Ties go to the earlier candidate.
    pub fn choose(
        &self,
        labelled: &[(usize, f64)],
        candidates: &[usize],
        objective: &dyn Fn(usize) -> f64,
    ) -> Option<usize> {
        let mut ranked: Vec<usize> = candidates.to_vec();
        ranked.sort_by(|&a, &b| objective(b).total_cmp(&objective(a)).then(a.cmp(&b)));
        ranked.truncate(CANDIDATES);
        if labelled.is_empty() {
            // No boundary yet: every D is zero, and eq. (10) reduces to the objective.
            return ranked.first().copied();
        }
        let n = labelled.len();
        let m = self.unit.len();
        let mut k = DMatrix::from_fn(n, n, |i, j| kernel(&self.unit[labelled[i].0], &self.unit[labelled[j].0]));
        for i in 0..n {
            k[(i, i)] += NOISE;
        }
        let chol = k.cholesky()?;
        let y = DVector::from_iterator(n, labelled.iter().map(|l| l.1));
        let alpha = chol.solve(&y);
        // k(x_i, g) for every label i and strategy g.
        let kg = DMatrix::from_fn(n, m, |i, g| kernel(&self.unit[labelled[i].0], &self.unit[g]));
        let mean: Vec<f64> = (0..m).map(|g| kg.column(g).dot(&alpha)).collect();
        let mut best: Option<(f64, usize)> = None;
        for &s in &ranked {
            // Posterior covariance Σ(g, s) = k(g, s) − k_g ᵀ K⁻¹ k_s for every g.
            let w = chol.solve(&kg.column(s).into_owned());
            let sigma: Vec<f64> = (0..m).map(|g| kernel(&self.unit[g], &self.unit[s]) - kg.column(g).dot(&w)).collect();
            let denom = sigma[s] + NOISE;
            let flips = |label: f64| -> usize {
                let gain = (label - mean[s]) / denom;
                (0..m).filter(|&g| (mean[g] >= 0.0) != (mean[g] + sigma[g] * gain >= 0.0)).count()
            };
            let (d_fg, d_fh) = (flips(1.0) as f64, flips(-1.0) as f64);
            let score = (d_fg + d_fh) / ((d_fg - d_fh).abs() + 1.0) * objective(s);
            if best.is_none_or(|(b, _)| score > b) {
                best = Some((score, s));
            }
        }
        best.map(|(_, s)| s)
    }
}
