//! The permissible initial pose error region R_g (section IV-A): the outcome of a grasp simulation
//! from every point of a lattice of initial poses.
//!
//! Two methods give the outcome of every lattice point:
//!
//! - [`Method::Full`] simulates every point (after the geometric pre-check: a finger overlapping the
//!   object at t = 0 is interference without any simulation);
//! - [`Method::Adaptive`] simulates a coarse sub-lattice, then every point of each coarse block whose
//!   corners disagree, then of every block next to which such a block found an outcome its own corners
//!   do not have, until that closes; the remaining blocks take their corners' common outcome.
//!
//! **When adaptive evaluation can be wrong.** It misses a feature that lies strictly inside blocks whose
//! corners all agree and that never reaches a block already refined: an island of one outcome smaller
//! than a coarse block (by default 4 × 4 lattice cells, and 4 orientation layers in 3-D), or a sliver
//! thinner than a block that crosses no block corner and touches no refined block. The paper's regions
//! are single blobs with smooth boundaries, where it is exact (tested); for an unknown hand, compare it
//! with [`Method::Full`] once, or keep the full lattice.
//!
//! Points are evaluated in parallel with rayon, in batches that depend only on the lattice and the
//! outcomes, so the result is the same for any thread count.

use crate::lattice::Lattice;
use grasplab_sim::grasp::{Outcome, Params, Scenario, interferes_at, simulate_at_with};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// Points evaluated between two checks of the cancellation flag.
const BATCH: usize = 256;

/// The computation was cancelled through its [`Control`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("cancelled")]
pub struct Cancelled;

/// Progress reporting and cancellation for long evaluations.
pub struct Control<'a> {
    /// Set to stop the computation; it returns [`Cancelled`] after the current batch.
    pub cancel: &'a AtomicBool,
    /// Called with `(points done, points in all)` after every batch, from any thread.
    pub progress: &'a (dyn Fn(u64, u64) + Sync),
}

impl std::fmt::Debug for Control<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Control").field("cancel", &self.cancel.load(Ordering::Relaxed)).finish_non_exhaustive()
    }
}

impl Control<'_> {
    /// Whether cancellation was requested.
    pub fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

/// A [`Control`] that never cancels and reports nothing.
pub fn no_control() -> Control<'static> {
    static NEVER: AtomicBool = AtomicBool::new(false);
    Control { cancel: &NEVER, progress: &|_, _| {} }
}

/// How the lattice's outcomes are obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Simulate every point that the pre-check does not settle.
    Full,
    /// Coarse-to-fine refinement where outcomes differ, with blocks of `block` cells per axis.
    Adaptive {
        /// Coarse block size in lattice cells (default 4).
        block: usize,
        /// Blocks around each block whose corners disagree that are refined too (default 0).
        margin: usize,
    },
}

impl Method {
    /// Adaptive evaluation with the default blocks (4 cells) and no margin.
    pub const ADAPTIVE: Method = Method::Adaptive { block: 4, margin: 0 };
}

/// How a region's outcomes were obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RegionStats {
    /// Lattice points.
    pub total: u64,
    /// Points simulated.
    pub simulated: u64,
    /// Points settled by the geometric pre-check (interference at t = 0).
    pub prechecked: u64,
    /// Points whose outcome adaptive evaluation inferred from a block's corners.
    pub inferred: u64,
}

impl RegionStats {
    /// Simulations avoided relative to simulating every point.
    pub fn saved(&self) -> u64 {
        self.total - self.simulated
    }
}

/// The outcome of every lattice point.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// The lattice.
    pub lattice: Lattice,
    /// The outcome of each point, by flat index.
    pub cells: Vec<Outcome>,
    /// How they were obtained.
    pub stats: RegionStats,
}

impl Region {
    /// Number of permissible (grasped) points.
    pub fn permissible(&self) -> usize {
        self.cells.iter().filter(|&&c| c == Outcome::Grasped).count()
    }

    /// Permissible points × step² (m²) for a 2-D lattice, × theta_step too (m²·rad) for a 3-D one.
    pub fn measure(&self) -> f64 {
        self.permissible() as f64 * self.lattice.cell_measure()
    }

    /// The outcome at flat index `index`.
    pub fn outcome(&self, index: usize) -> Outcome {
        self.cells[index]
    }

    /// The rows of layer `m` as outcome letters: row k is y = y0 + k·step, character i is x = x0 + i·step.
    pub fn rows(&self, m: usize) -> Vec<String> {
        let l = &self.lattice;
        (0..l.y.count).map(|k| (0..l.x.count).map(|i| self.cells[l.index(i, k, m)].letter()).collect()).collect()
    }
}

/// Evaluates the outcome of `scenario` from every point of `lattice`.
pub fn evaluate(
    scenario: &Scenario,
    lattice: &Lattice,
    method: Method,
    control: &Control<'_>,
) -> Result<Region, Cancelled> {
    let n = lattice.len();
    let mut known: Vec<Option<Outcome>> = vec![None; n];
    let mut stats = RegionStats { total: n as u64, ..RegionStats::default() };
    // The pre-check needs no simulation: a finger overlapping the object at t = 0.
    let interference: Vec<bool> = (0..n).into_par_iter().map(|i| interferes_at(scenario, lattice.pose(i))).collect();
    for (slot, &hit) in known.iter_mut().zip(&interference) {
        if hit {
            *slot = Some(Outcome::Interference);
            stats.prechecked += 1;
        }
    }
    let evaluator = Evaluator { scenario, lattice, control, done: AtomicU64::new(stats.prechecked), total: n as u64 };
    match method {
        Method::Full => {
            let todo: Vec<usize> = (0..n).filter(|&i| known[i].is_none()).collect();
            stats.simulated += evaluator.run(&todo, &mut known)?;
        }
        Method::Adaptive { block, margin } => {
            stats.simulated += adaptive(&evaluator, block.max(1), margin, &mut known)?;
        }
    }
    let mut cells = Vec::with_capacity(n);
    for k in known {
        cells.push(k.expect("every point has an outcome"));
    }
    stats.inferred = stats.total - stats.simulated - stats.prechecked;
    (control.progress)(n as u64, n as u64);
    Ok(Region { lattice: *lattice, cells, stats })
}

/// The outcomes of the lattice points `range` (flat indices) as [`Method::Full`] finds them — the
/// pre-check, then a simulation — with their stats (`total` the points of the range). The ranges of a
/// partition of the lattice, concatenated, give exactly the cells and stats of the full evaluation: how
/// one region is spread over several workers.
pub fn evaluate_range(
    scenario: &Scenario,
    lattice: &Lattice,
    range: std::ops::Range<usize>,
    control: &Control<'_>,
) -> Result<(Vec<Outcome>, RegionStats), Cancelled> {
    let range = range.start.min(lattice.len())..range.end.min(lattice.len());
    let n = range.len();
    let mut stats = RegionStats { total: n as u64, ..RegionStats::default() };
    let mut known: Vec<Option<Outcome>> = vec![None; lattice.len()];
    let interference: Vec<bool> =
        range.clone().into_par_iter().map(|i| interferes_at(scenario, lattice.pose(i))).collect();
    for (i, &hit) in range.clone().zip(&interference) {
        if hit {
            known[i] = Some(Outcome::Interference);
            stats.prechecked += 1;
        }
    }
    let evaluator = Evaluator { scenario, lattice, control, done: AtomicU64::new(stats.prechecked), total: n as u64 };
    let todo: Vec<usize> = range.clone().filter(|&i| known[i].is_none()).collect();
    stats.simulated = evaluator.run(&todo, &mut known)?;
    let cells = known[range].iter().map(|k| k.expect("every point has an outcome")).collect();
    (control.progress)(n as u64, n as u64);
    Ok((cells, stats))
}

struct Evaluator<'a> {
    scenario: &'a Scenario,
    lattice: &'a Lattice,
    control: &'a Control<'a>,
    done: AtomicU64,
    total: u64,
}

impl Evaluator<'_> {
    /// Simulates the points `todo` (flat indices) into `known`, in cancellable batches; returns how many
    /// it simulated.
    fn run(&self, todo: &[usize], known: &mut [Option<Outcome>]) -> Result<u64, Cancelled> {
        for chunk in todo.chunks(BATCH * rayon::current_num_threads().max(1)) {
            if self.control.cancelled() {
                return Err(Cancelled);
            }
            let outcomes: Vec<Outcome> = chunk
                .par_iter()
                .map(|&i| simulate_at_with(self.scenario, &Params::outcome_only(), self.lattice.pose(i)).outcome)
                .collect();
            for (&i, o) in chunk.iter().zip(outcomes) {
                known[i] = Some(o);
            }
            let done = self.done.fetch_add(chunk.len() as u64, Ordering::Relaxed) + chunk.len() as u64;
            (self.control.progress)(done.min(self.total), self.total);
        }
        Ok(todo.len() as u64)
    }
}

/// The coarse-to-fine evaluation of [`Method::Adaptive`]; returns the number of simulations.
fn adaptive(ev: &Evaluator<'_>, block: usize, margin: usize, known: &mut [Option<Outcome>]) -> Result<u64, Cancelled> {
    let l = ev.lattice;
    let dims = [l.x.count, l.y.count, l.layers()];
    // Block boundaries along each axis: multiples of the block size, and the last index.
    let cuts: Vec<Vec<usize>> = dims
        .iter()
        .map(|&d| {
            let mut c: Vec<usize> = (0..d).step_by(block).collect();
            if *c.last().unwrap() != d - 1 {
                c.push(d - 1);
            }
            c
        })
        .collect();
    let mut blocks = Vec::new();
    let spans = |axis: usize| -> Vec<(usize, usize)> {
        if cuts[axis].len() == 1 { vec![(0, 0)] } else { cuts[axis].windows(2).map(|w| (w[0], w[1])).collect() }
    };
    for z in spans(2) {
        for y in spans(1) {
            for x in spans(0) {
                blocks.push([x, y, z]);
            }
        }
    }
    let corners = |b: &[(usize, usize); 3]| -> Vec<usize> {
        let mut out = Vec::with_capacity(8);
        for &m in &[b[2].0, b[2].1] {
            for &k in &[b[1].0, b[1].1] {
                for &i in &[b[0].0, b[0].1] {
                    out.push(l.index(i, k, m));
                }
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    };
    let nodes = |b: &[(usize, usize); 3]| -> Vec<usize> {
        let mut out = Vec::new();
        for m in b[2].0..=b[2].1 {
            for k in b[1].0..=b[1].1 {
                for i in b[0].0..=b[0].1 {
                    out.push(l.index(i, k, m));
                }
            }
        }
        out
    };
    let mut simulated = 0;
    // 1. The coarse sub-lattice: every block corner.
    let mut todo: Vec<usize> = blocks.iter().flat_map(&corners).filter(|&i| known[i].is_none()).collect();
    todo.sort_unstable();
    todo.dedup();
    simulated += ev.run(&todo, known)?;
    // 2. Blocks whose corners disagree are refined.
    let uniform = |b: &[(usize, usize); 3], known: &[Option<Outcome>]| -> Option<Outcome> {
        let c = corners(b);
        let first = known[c[0]]?;
        c.iter().all(|&i| known[i] == Some(first)).then_some(first)
    };
    let mut refined = vec![false; blocks.len()];
    let disagreeing: Vec<usize> = (0..blocks.len()).filter(|&b| uniform(&blocks[b], known).is_none()).collect();
    // With a margin of blocks around them: a boundary that leaves a block between two corners of the
    // same outcome is then still inside the refined zone.
    let counts = [spans(0).len(), spans(1).len(), spans(2).len()];
    let mut marked = vec![false; blocks.len()];
    let r = margin as i64;
    for &b in &disagreeing {
        let (bx, by, bz) = (b % counts[0], (b / counts[0]) % counts[1], b / (counts[0] * counts[1]));
        for dz in -r..=r {
            for dy in -r..=r {
                for dx in -r..=r {
                    let (x, y, z) = (bx as i64 + dx, by as i64 + dy, bz as i64 + dz);
                    if x >= 0
                        && y >= 0
                        && z >= 0
                        && (x as usize) < counts[0]
                        && (y as usize) < counts[1]
                        && (z as usize) < counts[2]
                    {
                        marked[(z as usize * counts[1] + y as usize) * counts[0] + x as usize] = true;
                    }
                }
            }
        }
    }
    let mut frontier: Vec<usize> = (0..blocks.len()).filter(|&b| marked[b]).collect();
    // 3. Refine, then grow into every unrefined block in which a known point contradicts its corners.
    while !frontier.is_empty() {
        for &b in &frontier {
            refined[b] = true;
        }
        let mut todo: Vec<usize> =
            frontier.iter().flat_map(|&b| nodes(&blocks[b])).filter(|&i| known[i].is_none()).collect();
        todo.sort_unstable();
        todo.dedup();
        simulated += ev.run(&todo, known)?;
        frontier = (0..blocks.len())
            .filter(|&b| !refined[b])
            .filter(|&b| {
                let value = uniform(&blocks[b], known);
                nodes(&blocks[b]).iter().any(|&i| known[i].is_some_and(|o| Some(o) != value))
            })
            .collect();
    }
    // 4. Every other block takes its corners' common outcome.
    for (b, blk) in blocks.iter().enumerate() {
        if refined[b] {
            continue;
        }
        let value = uniform(blk, known).expect("unrefined blocks have agreeing corners");
        for i in nodes(blk) {
            known[i].get_or_insert(value);
        }
    }
    Ok(simulated)
}
