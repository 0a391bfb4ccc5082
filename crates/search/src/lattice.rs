//! Lattices of initial poses (a RegionSpec's `grid`): x = i·step, y = k·step (and theta = m·theta_step)
//! for whole numbers i, k, m, aligned to the world origin, inside closed ranges.

use grasplab_sim::geometry::Pose;

/// A value within this fraction of a step of a range end counts as inside it (so that 0.03 / 0.0005
/// is the 60th point despite rounding).
const ALIGNMENT_TOLERANCE: f64 = 1e-9;

/// Why a lattice cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LatticeError {
    /// The step is not a finite number > 0.
    #[error("the step must be a finite number > 0")]
    Step,
    /// The range is not `[min, max]` with finite `min <= max`.
    #[error("the range must be [min, max] with finite min <= max")]
    Range,
    /// No lattice point falls inside the range.
    #[error("no lattice point lies in the range")]
    Empty,
}

/// One axis: the values `(first + i) · step` for `i` in `0..count`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axis {
    /// Index of the first value (the value is `first · step`).
    pub first: i64,
    /// Number of values.
    pub count: usize,
    /// Spacing.
    pub step: f64,
}

impl Axis {
    /// The lattice values `i · step` inside `[min, max]`.
    pub fn new(min: f64, max: f64, step: f64) -> Result<Self, LatticeError> {
        if !(step.is_finite() && step > 0.0) {
            return Err(LatticeError::Step);
        }
        if !(min.is_finite() && max.is_finite() && min <= max) {
            return Err(LatticeError::Range);
        }
        let first = (min / step - ALIGNMENT_TOLERANCE).ceil();
        let last = (max / step + ALIGNMENT_TOLERANCE).floor();
        if last < first || !(first.abs() < 1e15 && last.abs() < 1e15) {
            return Err(LatticeError::Empty);
        }
        Ok(Axis { first: first as i64, count: (last - first) as usize + 1, step })
    }

    /// A single value (an axis that is not sampled).
    pub fn single(value_index: i64, step: f64) -> Self {
        Axis { first: value_index, count: 1, step }
    }

    /// The `i`-th value.
    pub fn value(&self, i: usize) -> f64 {
        (self.first + i as i64) as f64 * self.step
    }

    /// The first value.
    pub fn start(&self) -> f64 {
        self.value(0)
    }
}

/// A lattice of initial poses over (x, y) or (x, y, theta). Points are indexed
/// `(m · ny + k) · nx + i`; without an orientation axis theta is 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lattice {
    /// The X axis.
    pub x: Axis,
    /// The Y axis.
    pub y: Axis,
    /// The orientation axis, if any.
    pub theta: Option<Axis>,
}

impl Lattice {
    /// An (x, y) lattice.
    pub fn planar(x: Axis, y: Axis) -> Self {
        Lattice { x, y, theta: None }
    }

    /// Number of orientation layers (1 without an orientation axis).
    pub fn layers(&self) -> usize {
        self.theta.map_or(1, |t| t.count)
    }

    /// Number of points (saturating, so that an absurd lattice reads as too large rather than wrapping).
    pub fn len(&self) -> usize {
        self.x.count.saturating_mul(self.y.count).saturating_mul(self.layers())
    }

    /// Whether the lattice has no points (never, for a lattice built by [`Axis::new`]).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The flat index of `(i, k, m)`.
    pub fn index(&self, i: usize, k: usize, m: usize) -> usize {
        (m * self.y.count + k) * self.x.count + i
    }

    /// The `(i, k, m)` of a flat index.
    pub fn coordinates(&self, index: usize) -> (usize, usize, usize) {
        let i = index % self.x.count;
        let rest = index / self.x.count;
        (i, rest % self.y.count, rest / self.y.count)
    }

    /// The initial pose of a flat index.
    pub fn pose(&self, index: usize) -> Pose {
        let (i, k, m) = self.coordinates(index);
        Pose::new(self.x.value(i), self.y.value(k), self.theta.map_or(0.0, |t| t.value(m)))
    }

    /// The flat index of the lattice point with whole-number coordinates `(a, b, c)` (value = a·step),
    /// if it lies in the lattice.
    pub fn index_of(&self, a: i64, b: i64, c: i64) -> Option<usize> {
        let i = usize::try_from(a - self.x.first).ok().filter(|&i| i < self.x.count)?;
        let k = usize::try_from(b - self.y.first).ok().filter(|&k| k < self.y.count)?;
        let m = match self.theta {
            Some(t) => usize::try_from(c - t.first).ok().filter(|&m| m < t.count)?,
            None if c == 0 => 0,
            None => return None,
        };
        Some(self.index(i, k, m))
    }

    /// The area (2-D) or volume (3-D) one lattice cell stands for: step² or step² · theta_step.
    pub fn cell_measure(&self) -> f64 {
        self.x.step * self.y.step * self.theta.map_or(1.0, |t| t.step)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lattice_is_aligned_to_the_origin_and_includes_both_range_ends() {
        let a = Axis::new(-0.03, 0.03, 0.0005).unwrap();
        assert_eq!((a.first, a.count), (-60, 121));
        let b = Axis::new(0.0012, 0.0031, 0.001).unwrap();
        assert_eq!((b.first, b.count), (2, 2));
        assert_eq!(Axis::new(0.0011, 0.0019, 0.001).unwrap_err(), LatticeError::Empty);
        let l = Lattice::planar(a, a);
        assert_eq!(l.len(), 14_641);
        assert_eq!(l.index_of(0, 0, 0).map(|i| l.coordinates(i)), Some((60, 60, 0)));
    }
}
