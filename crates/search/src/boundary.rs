//! The boundary of R_g as closed polylines, by marching squares over the permissible indicator (the
//! `contour` crate, a port of d3-contour).

use crate::region::Region;
use grasplab_sim::grasp::Outcome;

/// The boundary of the permissible points of layer `m`: closed polylines in world coordinates (m),
/// through the midpoints between permissible and other lattice points (linear interpolation of the
/// 0/1 indicator at level 1/2).
pub fn boundary(region: &Region, m: usize) -> Vec<Vec<[f64; 2]>> {
    let l = &region.lattice;
    let (nx, ny) = (l.x.count, l.y.count);
    let values: Vec<f64> =
        (0..nx * ny).map(|j| if region.cells[m * nx * ny + j] == Outcome::Grasped { 1.0 } else { 0.0 }).collect();
    // d3-contour puts value (i, k) at the centre (i + 1/2, k + 1/2) of its pixel.
    let builder = contour::ContourBuilder::new(nx, ny, true)
        .x_origin(l.x.start() - 0.5 * l.x.step)
        .y_origin(l.y.start() - 0.5 * l.y.step)
        .x_step(l.x.step)
        .y_step(l.y.step);
    let lines = builder.lines(&values, &[0.5]).expect("values match the lattice's dimensions");
    lines.iter().flat_map(|line| line.geometry().0.iter()).map(|ls| ls.0.iter().map(|c| [c.x, c.y]).collect()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::{Axis, Lattice};
    use crate::region::RegionStats;

    #[test]
    fn the_boundary_of_a_block_passes_midway_between_lattice_points() {
        // Points 3..=5 along x and 2..=4 along y are permissible on a 10 × 8 lattice of step 1 mm.
        let l = Lattice::planar(Axis::new(0.0, 0.009, 0.001).unwrap(), Axis::new(0.0, 0.007, 0.001).unwrap());
        let cells = (0..l.len())
            .map(|j| {
                let (i, k, _) = l.coordinates(j);
                if (3..=5).contains(&i) && (2..=4).contains(&k) { Outcome::Grasped } else { Outcome::Escaped }
            })
            .collect();
        let r = Region { lattice: l, cells, stats: RegionStats::default() };
        let rings = boundary(&r, 0);
        assert_eq!(rings.len(), 1);
        let xs: Vec<f64> = rings[0].iter().map(|p| p[0]).collect();
        let ys: Vec<f64> = rings[0].iter().map(|p| p[1]).collect();
        let (min_x, max_x) = (xs.iter().copied().fold(f64::INFINITY, f64::min), xs.iter().copied().fold(0.0, f64::max));
        let (min_y, max_y) = (ys.iter().copied().fold(f64::INFINITY, f64::min), ys.iter().copied().fold(0.0, f64::max));
        assert!((min_x - 0.0025).abs() < 1e-12 && (max_x - 0.0055).abs() < 1e-12, "{min_x} {max_x}");
        assert!((min_y - 0.0015).abs() < 1e-12 && (max_y - 0.0045).abs() < 1e-12, "{min_y} {max_y}");
    }
}
