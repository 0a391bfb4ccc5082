//! Certifying a region's time step: the cells whose outcome decides R_g are simulated again at finer
//! nominal steps until two successive steps agree, so that every letter the result keeps on the
//! boundary of R_g and in R_a is the outcome the simulation converges to as dt -> 0, not an artefact
//! of the one step it was run at.
//!
//! The algorithm ([`certify`]):
//!
//! 1. The cells to check are every cell on the boundary of the permissible region (a grasped cell
//!    with a 4-neighbour that is not grasped, or the reverse; on an (x, y, theta) lattice the two
//!    theta neighbours count too) and every lattice point of R_a. Interference cells are left out:
//!    the pre-check settles them geometrically at t = 0, whatever the step.
//! 2. Each is simulated at dt/2. A cell whose outcome there is the one it had at dt has agreed; one
//!    that changed is simulated at dt/4, dt/8, … until two successive steps agree, at most
//!    [`Params::max_halvings`] halvings. The cell takes the outcome of the finer step of the agreeing
//!    pair; a cell that never agrees keeps its finest outcome and is reported as unconverged.
//! 3. Changed outcomes move the boundary: the cells on the new boundary that were not checked yet are
//!    checked in turn, for at most [`Params::max_rounds`] rounds. A certificate whose last round
//!    still found unchecked boundary cells is not settled.
//!
//! R_a points that lie outside the lattice are simulated at dt and then converged the same way, so
//! that [`Certified::coverage`] is R_a ⊆ R_g at the converged outcomes.
//!
//! **What a certificate does not prove.** Two agreeing steps are evidence of convergence, not a
//! proof: an outcome that flips only below the finest step tried goes unseen. Cells strictly inside
//! one outcome (no differing neighbour) are not re-simulated: a time-step artefact there would have
//! to be an island of one cell's width, which would put it on the boundary, or one wider whose own
//! edge is checked.

use crate::coverage::Coverage;
use crate::region::{Cancelled, Control, Region};
use grasplab_sim::geometry::Pose;
use grasplab_sim::grasp::{Outcome, Params as SimParams, Scenario, interferes_at, simulate_at_with};
use rayon::prelude::*;

/// Cells converged between two checks of the cancellation flag.
const BATCH: usize = 64;

/// Limits of a certification.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Params {
    /// Most halvings of the nominal step per cell (default: 4, down to dt/16). A cell's cost grows as
    /// 1/dt, so a cell that never agrees costs 2 + 4 + 8 + 16 = 30 simulations at dt.
    pub max_halvings: u32,
    /// Most rounds of checking the cells a changed outcome put on the boundary (default: 8).
    pub max_rounds: u32,
}

impl Default for Params {
    fn default() -> Self {
        Params { max_halvings: 4, max_rounds: 8 }
    }
}

/// One cell (or off-lattice R_a point) whose outcome the certificate changed, or that never agreed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Change {
    /// The initial pose.
    pub pose: Pose,
    /// The flat lattice index, or `None` for an R_a point off the lattice.
    pub index: Option<usize>,
    /// The outcome at the nominal step.
    pub before: Outcome,
    /// The converged outcome (the finest one tried when it never agreed).
    pub after: Outcome,
    /// The finer step of the first two successive steps that agreed (the finest tried if none did) (s).
    pub dt: f64,
    /// Whether two successive steps agreed within [`Params::max_halvings`].
    pub agreed: bool,
}

/// What a certification checked and found.
#[derive(Debug, Clone, PartialEq)]
pub struct Certificate {
    /// The nominal step of the outcomes before certification (s).
    pub dt: f64,
    /// Cells and R_a points re-simulated at dt/2.
    pub checked: u64,
    /// Of them, on the boundary of R_g (when first checked).
    pub boundary: u64,
    /// Of them, R_a lattice points.
    pub ra: u64,
    /// Simulations the certification ran (each at its own step; off-lattice R_a points' runs at dt
    /// included).
    pub simulations: u64,
    /// The finest step at which a checked outcome agreed with the step before it (s): every checked
    /// outcome had agreed by then (dt/2 when none changed).
    pub agreed_dt: f64,
    /// Rounds of boundary checking run.
    pub rounds: u32,
    /// Whether no boundary cell was left unchecked (false when [`Params::max_rounds`] ran out).
    pub settled: bool,
    /// Boundary cells left unchecked when the rounds ran out.
    pub unchecked: u64,
    /// The limits used.
    pub params: Params,
    /// Every checked point whose converged outcome differs from its outcome at dt, or that never
    /// agreed, in lattice order (off-lattice R_a points last, in R_a order).
    pub changes: Vec<Change>,
}

impl Certificate {
    /// Checked points whose outcome changed.
    pub fn changed(&self) -> usize {
        self.changes.iter().filter(|c| c.before != c.after).count()
    }

    /// Checked points that never agreed within the halvings allowed.
    pub fn unconverged(&self) -> usize {
        self.changes.iter().filter(|c| !c.agreed).count()
    }
}

/// A certified region: its converged cells, the converged outcome of every R_a point, and the
/// certificate.
#[derive(Debug, Clone, PartialEq)]
pub struct Certified {
    /// The region with the converged outcomes (its stats are the evaluation's: the certificate
    /// counts its own simulations).
    pub region: Region,
    /// The outcome of each R_a point given to [`certify`], in that order.
    pub ra_outcomes: Vec<Outcome>,
    /// What was checked and changed.
    pub certificate: Certificate,
}

impl Certified {
    /// R_a ⊆ R_g at the converged outcomes, every failure listed (as
    /// [`coverage::Mode::AllFailures`](crate::coverage::Mode::AllFailures) finds it at one step);
    /// `points` are the R_a points given to [`certify`]. Every point is looked up: the simulations of
    /// the off-lattice ones are the certificate's.
    pub fn coverage(&self, points: &[([i64; 3], Pose)]) -> Coverage {
        let mut c = Coverage { covered: true, failures: Vec::new(), simulated: 0, looked_up: 0 };
        for (position, ((_, pose), &outcome)) in points.iter().zip(&self.ra_outcomes).enumerate() {
            c.looked_up += 1;
            if outcome != Outcome::Grasped {
                c.covered = false;
                c.failures.push((position, *pose, outcome));
            }
        }
        c
    }
}

/// How one point's outcome converged.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Converged {
    outcome: Outcome,
    dt: f64,
    agreed: bool,
    simulations: u64,
}

/// Simulates `pose` at `scenario.dt / 2`, `/ 4`, … until two successive steps agree, starting from
/// its outcome `at_dt` at the nominal step.
fn converge(scenario: &Scenario, pose: Pose, at_dt: Outcome, params: &Params) -> Converged {
    let mut finer = scenario.clone();
    let mut previous = at_dt;
    let mut simulations = 0;
    for _ in 0..params.max_halvings.max(1) {
        finer.dt *= 0.5;
        let outcome = simulate_at_with(&finer, &SimParams::outcome_only(), pose).outcome;
        simulations += 1;
        if outcome == previous {
            return Converged { outcome, dt: finer.dt, agreed: true, simulations };
        }
        previous = outcome;
    }
    Converged { outcome: previous, dt: finer.dt, agreed: false, simulations }
}

/// Whether the cell at `index` is on the boundary of the permissible region of `cells`: a
/// 4-neighbour (and on an (x, y, theta) lattice a theta neighbour) is grasped where it is not, or the
/// reverse.
pub fn on_boundary(region: &Region, cells: &[Outcome], index: usize) -> bool {
    let l = &region.lattice;
    let (i, k, m) = l.coordinates(index);
    let grasped = cells[index] == Outcome::Grasped;
    let mut neighbours = Vec::with_capacity(6);
    if i > 0 {
        neighbours.push(l.index(i - 1, k, m));
    }
    if i + 1 < l.x.count {
        neighbours.push(l.index(i + 1, k, m));
    }
    if k > 0 {
        neighbours.push(l.index(i, k - 1, m));
    }
    if k + 1 < l.y.count {
        neighbours.push(l.index(i, k + 1, m));
    }
    if m > 0 {
        neighbours.push(l.index(i, k, m - 1));
    }
    if m + 1 < l.layers() {
        neighbours.push(l.index(i, k, m + 1));
    }
    neighbours.into_iter().any(|j| (cells[j] == Outcome::Grasped) != grasped)
}

/// Certifies the time step of `region`, evaluated for `scenario` at its nominal step, and of the R_a
/// points `ra_points` (lattice coordinates and pose, as [`ErrorRegion::lattice_points`] lists them;
/// empty without R_a). See the module docs for the algorithm.
///
/// [`ErrorRegion::lattice_points`]: crate::ra::ErrorRegion::lattice_points
pub fn certify(
    scenario: &Scenario,
    region: &Region,
    ra_points: &[([i64; 3], Pose)],
    params: &Params,
    control: &Control<'_>,
) -> Result<Certified, Cancelled> {
    let l = &region.lattice;
    let n = l.len();
    let mut cells = region.cells.clone();
    let mut checked = vec![false; n];
    let mut changes: Vec<Change> = Vec::new();
    let mut simulations = 0u64;
    let mut agreed_dt = 0.5 * scenario.dt;
    let mut certificate = Certificate {
        dt: scenario.dt,
        checked: 0,
        boundary: 0,
        ra: 0,
        simulations: 0,
        agreed_dt,
        rounds: 0,
        settled: true,
        unchecked: 0,
        params: *params,
        changes: Vec::new(),
    };
    let is_boundary = |cells: &[Outcome], i: usize| cells[i] != Outcome::Interference && on_boundary(region, cells, i);
    // R_a points: on the lattice (flat index) or off it (their position in `ra_points`).
    let mut ra_cells = vec![false; n];
    let mut off_lattice = Vec::new();
    for (position, (abc, _)) in ra_points.iter().enumerate() {
        match l.index_of(abc[0], abc[1], abc[2]) {
            Some(i) => ra_cells[i] = true,
            None => off_lattice.push(position),
        }
    }
    let mut todo: Vec<usize> =
        (0..n).filter(|&i| cells[i] != Outcome::Interference && (ra_cells[i] || is_boundary(&cells, i))).collect();
    certificate.boundary = todo.iter().filter(|&&i| is_boundary(&cells, i)).count() as u64;
    certificate.ra = todo.iter().filter(|&&i| ra_cells[i]).count() as u64;
    let total_estimate = (todo.len() + off_lattice.len()) as u64;
    let mut done = 0u64;
    let mut rounds = 0;
    while !todo.is_empty() {
        if rounds == params.max_rounds.max(1) {
            certificate.settled = false;
            certificate.unchecked = todo.len() as u64;
            break;
        }
        rounds += 1;
        for chunk in todo.chunks(BATCH * rayon::current_num_threads().max(1)) {
            if control.cancelled() {
                return Err(Cancelled);
            }
            let converged: Vec<Converged> =
                chunk.par_iter().map(|&i| converge(scenario, l.pose(i), cells[i], params)).collect();
            for (&i, c) in chunk.iter().zip(converged) {
                checked[i] = true;
                simulations += c.simulations;
                if c.agreed {
                    agreed_dt = agreed_dt.min(c.dt);
                }
                if c.outcome != cells[i] || !c.agreed {
                    changes.push(Change {
                        pose: l.pose(i),
                        index: Some(i),
                        before: cells[i],
                        after: c.outcome,
                        dt: c.dt,
                        agreed: c.agreed,
                    });
                }
                cells[i] = c.outcome;
            }
            done += chunk.len() as u64;
            (control.progress)(done.min(total_estimate), total_estimate.max(done));
        }
        certificate.checked += todo.len() as u64;
        // Changed outcomes can put unchecked cells on the boundary.
        let moved: Vec<usize> = changes.iter().filter(|c| c.before != c.after).filter_map(|c| c.index).collect();
        let mut next: Vec<usize> = Vec::new();
        for i in moved {
            let (a, b, c) = l.coordinates(i);
            for (da, db, dc) in [(-1i64, 0i64, 0i64), (1, 0, 0), (0, -1, 0), (0, 1, 0), (0, 0, -1), (0, 0, 1)] {
                let (x, y, z) = (a as i64 + da, b as i64 + db, c as i64 + dc);
                if x < 0 || y < 0 || z < 0 || x as usize >= l.x.count || y as usize >= l.y.count {
                    continue;
                }
                if z as usize >= l.layers() {
                    continue;
                }
                let j = l.index(x as usize, y as usize, z as usize);
                if !checked[j] && is_boundary(&cells, j) {
                    next.push(j);
                }
            }
        }
        next.sort_unstable();
        next.dedup();
        certificate.boundary += next.len() as u64;
        todo = next;
    }
    // R_a points off the lattice: their outcome at dt, then converged.
    let mut ra_outcomes: Vec<Outcome> = ra_points
        .iter()
        .map(|(abc, _)| l.index_of(abc[0], abc[1], abc[2]).map_or(Outcome::Interference, |i| cells[i]))
        .collect();
    let mut off_changes = Vec::new();
    for chunk in off_lattice.chunks(BATCH * rayon::current_num_threads().max(1)) {
        if control.cancelled() {
            return Err(Cancelled);
        }
        let converged: Vec<(Outcome, Option<Converged>)> = chunk
            .par_iter()
            .map(|&p| {
                let pose = ra_points[p].1;
                if interferes_at(scenario, pose) {
                    return (Outcome::Interference, None);
                }
                let at_dt = simulate_at_with(scenario, &SimParams::outcome_only(), pose).outcome;
                (at_dt, Some(converge(scenario, pose, at_dt, params)))
            })
            .collect();
        for (&p, (at_dt, c)) in chunk.iter().zip(converged) {
            let Some(c) = c else { continue };
            certificate.checked += 1;
            certificate.ra += 1;
            simulations += 1 + c.simulations;
            if c.agreed {
                agreed_dt = agreed_dt.min(c.dt);
            }
            if c.outcome != at_dt || !c.agreed {
                off_changes.push(Change {
                    pose: ra_points[p].1,
                    index: None,
                    before: at_dt,
                    after: c.outcome,
                    dt: c.dt,
                    agreed: c.agreed,
                });
            }
            ra_outcomes[p] = c.outcome;
        }
        done += chunk.len() as u64;
        (control.progress)(done.min(total_estimate), total_estimate.max(done));
    }
    changes.sort_by_key(|c| c.index);
    changes.extend(off_changes);
    certificate.changes = changes;
    certificate.simulations = simulations;
    certificate.agreed_dt = agreed_dt;
    certificate.rounds = rounds;
    Ok(Certified { region: Region { lattice: *l, cells, stats: region.stats }, ra_outcomes, certificate })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::{Axis, Lattice};
    use crate::region::{Method, RegionStats, evaluate, no_control};
    use grasplab_sim::grasp::Object;
    use grasplab_sim::motion::{Chuck, Motion};
    use grasplab_sim::shape::Shape;
    use std::sync::atomic::AtomicBool;

    /// Table I (a): r_O = 10 mm, r_F = 5 mm, l0 = 30 mm, l_dot = -1.875 mm/s, no rotation.
    fn table1_a() -> Scenario {
        let chuck = Chuck::new(3, 0.03, -1.875e-3, 0.0, 0.015).unwrap();
        Scenario::new(Object::new(Shape::disc(0.01).unwrap()), 0.005, Motion::Chuck(chuck), Pose::IDENTITY).unwrap()
    }

    fn planar(half_width: f64, step: f64) -> Lattice {
        let a = Axis::new(-half_width, half_width, step).unwrap();
        Lattice::planar(a, a)
    }

    #[test]
    fn a_cell_is_on_the_boundary_when_a_four_neighbour_differs_in_being_grasped() {
        // A 5 × 5 lattice grasped in its middle 3 × 3 block, escaped around it, one jammed corner.
        let l = planar(0.002, 0.001);
        let cells: Vec<Outcome> = (0..l.len())
            .map(|j| match l.coordinates(j) {
                (0, 0, _) => Outcome::Jammed,
                (i, k, _) if (1..=3).contains(&i) && (1..=3).contains(&k) => Outcome::Grasped,
                _ => Outcome::Escaped,
            })
            .collect();
        let r = Region { lattice: l, cells: cells.clone(), stats: RegionStats::default() };
        let boundary: Vec<(usize, usize)> = (0..l.len())
            .filter(|&j| on_boundary(&r, &cells, j))
            .map(|j| (l.coordinates(j).0, l.coordinates(j).1))
            .collect();
        // The middle cell has only grasped neighbours; a jammed corner next to escaped cells is not on
        // R_g's boundary (only diagonal to it); the block's rim and the cells beside it are.
        assert!(!boundary.contains(&(2, 2)));
        assert!(!boundary.contains(&(0, 0)));
        assert!(boundary.contains(&(1, 1)) && boundary.contains(&(0, 1)) && boundary.contains(&(2, 4)));
        assert_eq!(boundary.len(), 8 + 12);
    }

    #[test]
    fn a_wrong_letter_is_corrected_and_listed_with_what_it_was() {
        // Table I (a) on a coarse lattice, then two letters made wrong on purpose: a cell deep in R_g
        // marked escaped, and a far corner marked grasped. Both are then on the boundary (their
        // neighbours differ), so certification re-simulates them and restores the simulated outcome.
        let s = table1_a();
        let l = planar(0.02, 0.002);
        let mut region = evaluate(&s, &l, Method::Full, &no_control()).unwrap();
        let centre = l.index_of(0, 0, 0).unwrap();
        let corner = l.index(0, 0, 0);
        assert_eq!(region.cells[centre], Outcome::Grasped);
        assert_ne!(region.cells[corner], Outcome::Grasped);
        let truth = region.cells.clone();
        region.cells[centre] = Outcome::Escaped;
        region.cells[corner] = Outcome::Grasped;
        let c = certify(&s, &region, &[], &Params::default(), &no_control()).unwrap();
        assert_eq!(c.region.cells[centre], Outcome::Grasped);
        assert_eq!(c.region.cells[corner], truth[corner]);
        let listed: Vec<(Option<usize>, Outcome, Outcome)> = c
            .certificate
            .changes
            .iter()
            .filter(|ch| ch.before != ch.after)
            .map(|ch| (ch.index, ch.before, ch.after))
            .collect();
        assert!(listed.contains(&(Some(centre), Outcome::Escaped, Outcome::Grasped)), "{listed:?}");
        assert!(listed.contains(&(Some(corner), Outcome::Grasped, truth[corner])), "{listed:?}");
        assert!(c.certificate.settled);
        assert!(c.certificate.checked >= c.certificate.boundary);
        assert!(c.certificate.simulations >= c.certificate.checked);
    }

    #[test]
    fn cells_a_correction_puts_on_the_boundary_are_checked_in_a_further_round() {
        // A 3 × 3 block of wrong letters deep in R_g: its centre has only (wrong) escaped neighbours, so
        // it is not on the boundary until the block's rim is corrected; a second round then finds it.
        let s = table1_a();
        let l = planar(0.004, 0.001);
        let mut region = evaluate(&s, &l, Method::Full, &no_control()).unwrap();
        assert!(region.cells.iter().all(|&o| o == Outcome::Grasped), "a lattice deep inside R_g");
        for a in -1..=1 {
            for b in -1..=1 {
                region.cells[l.index_of(a, b, 0).unwrap()] = Outcome::Escaped;
            }
        }
        let c = certify(&s, &region, &[], &Params::default(), &no_control()).unwrap();
        assert!(c.region.cells.iter().all(|&o| o == Outcome::Grasped));
        assert_eq!(c.certificate.rounds, 2);
        assert_eq!(c.certificate.changed(), 9);
        assert!(c.certificate.settled);
        // With one round only the centre is left unchecked, and the certificate says so.
        let one = certify(&s, &region, &[], &Params { max_rounds: 1, ..Params::default() }, &no_control()).unwrap();
        assert!(!one.certificate.settled);
        assert_eq!(one.certificate.unchecked, 1);
        assert_eq!(one.region.cells[l.index_of(0, 0, 0).unwrap()], Outcome::Escaped);
    }

    #[test]
    fn r_a_points_off_the_lattice_are_simulated_and_converged_for_the_coverage() {
        let s = table1_a();
        let l = planar(0.004, 0.001);
        let region = evaluate(&s, &l, Method::Full, &no_control()).unwrap();
        // One R_a point on the lattice, one off it (a finger overlaps the disc there: interference,
        // which is not re-simulated), one off it in R_g.
        let points = [
            ([0, 0, 0], Pose::IDENTITY),
            ([-30, 0, 0], Pose::new(-0.03, 0.0, 0.0)),
            ([6, 0, 0], Pose::new(0.006, 0.0, 0.0)),
        ];
        let c = certify(&s, &region, &points, &Params::default(), &no_control()).unwrap();
        assert_eq!(c.ra_outcomes[0], Outcome::Grasped);
        assert_eq!(c.ra_outcomes[1], Outcome::Interference);
        assert_ne!(c.ra_outcomes[2], Outcome::Interference);
        let coverage = c.coverage(&points);
        assert!(!coverage.covered);
        let failing: Vec<usize> = (0..3).filter(|&p| c.ra_outcomes[p] != Outcome::Grasped).collect();
        assert_eq!(coverage.failures.iter().map(|f| f.0).collect::<Vec<_>>(), failing);
        assert!(failing.contains(&1));
        assert_eq!(c.certificate.ra, 2, "the lattice point and the simulated off-lattice one");
    }

    #[test]
    fn a_cancelled_certification_stops() {
        let s = table1_a();
        let l = planar(0.02, 0.002);
        let region = evaluate(&s, &l, Method::Full, &no_control()).unwrap();
        let cancel = AtomicBool::new(true);
        let control = Control { cancel: &cancel, progress: &|_, _| {} };
        assert_eq!(certify(&s, &region, &[], &Params::default(), &control).unwrap_err(), Cancelled);
    }
}
