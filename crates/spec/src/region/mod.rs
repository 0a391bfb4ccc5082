//! RegionSpec and RegionResult (docs/formats/region.md): the permissible initial pose error region R_g.

use super::{Errors, Invalid, MAX_SIZE, ObjectDoc, Setup, grasp_document};
use grasplab_search::coverage::Coverage;
use grasplab_search::{Axis, ErrorRegion, Lattice, Method, Region};
use grasplab_sim::geometry::Vec2;
use grasplab_sim::shape::Shape;
use serde::{Deserialize, Serialize};

mod evaluate;
mod evaluation;
mod grid;
mod ra;
mod result;

pub use evaluate::*;
pub use evaluation::*;
pub use grid::*;
pub use ra::*;
pub use result::*;

/// A validated RegionSpec.
#[derive(Debug, Clone)]
pub struct RegionSpec {
    /// The scenario (its initial pose unused).
    pub setup: Setup,
    /// The lattice of initial poses.
    pub lattice: Lattice,
    /// R_a, if given.
    pub ra: Option<ErrorRegion>,
    /// How to evaluate the lattice.
    pub method: Method,
    /// The fingertip frictions of a model set (empty: the setup's own model alone).
    pub models: Vec<f64>,
    /// Whether to certify the time step of the boundary of R_g and of R_a.
    pub certify: bool,
}

impl RegionSpec {
    /// R_a's lattice points that lie outside the region's lattice: each is simulated (per model) when
    /// R_a ⊆ R_g is checked, beside the lattice's own points. Counted without listing them.
    pub fn ra_points_off_lattice(&self) -> usize {
        let Some(ra) = &self.ra else { return 0 };
        let mut n = 0;
        ra.visit_lattice_points(self.lattice.x.step, self.lattice.theta.map(|t| t.step), |[a, b, c], _| {
            n += usize::from(self.lattice.index_of(a, b, c).is_none());
            true
        });
        n
    }

    /// The simulations the region can run: every lattice point and every R_a point off the lattice,
    /// under each model of its model set.
    pub fn cost(&self) -> u64 {
        let per_model = (self.lattice.len() as u64).saturating_add(self.ra_points_off_lattice() as u64);
        per_model.saturating_mul(self.models.len().max(1) as u64)
    }

    /// The lattice points of R_a, likeliest failures first (empty without R_a).
    pub fn ra_points(&self) -> Vec<([i64; 3], grasplab_sim::geometry::Pose)> {
        let theta_step = self.lattice.theta.map(|t| t.step);
        self.ra.as_ref().map_or_else(Vec::new, |ra| ra.lattice_points(self.lattice.x.step, theta_step))
    }
}

impl RegionSpecDoc {
    /// Validates the document.
    pub fn validate(&self) -> Result<RegionSpec, Invalid> {
        let mut errors = Errors::default();
        let setup = self.setup().validate(&mut errors);
        let shape = self.object.to_shape("/object", &mut Errors::default());
        let lattice = self.grid.to_lattice("/grid", shape.as_ref(), &mut errors);
        let ra = match &self.ra {
            Some(doc) => {
                let ra = doc.to_region("/ra", &mut errors);
                if let (Some(r), Some(l)) = (&ra, &lattice) {
                    if r.has_orientation() && l.theta.is_none() {
                        errors.push("/ra/theta", "an orientation range needs the grid's theta and theta_step");
                    } else {
                        count_ra_points(r, l.x.step, l.theta.map(|t| t.step), "/grid/step", &mut errors);
                    }
                }
                ra.map(Some)
            }
            None => Some(None),
        };
        let method = self.evaluation.map_or(Some(Method::Full), |e| e.to_method("/evaluation", &mut errors));
        let models = match &self.model_set {
            Some(m) => m.frictions("/model_set", &mut errors),
            None => Some(Vec::new()),
        };
        if let (Some(models), Some(l)) = (&models, &lattice) {
            if !models.is_empty() && models.len() * l.len() > MAX_MODEL_SET_POINTS {
                errors.push(
                    "/model_set",
                    format!(
                        "{} models × {} lattice points is more than {MAX_MODEL_SET_POINTS} simulations: use fewer models or a coarser grid",
                        models.len(),
                        l.len()
                    ),
                );
            }
        }
        let certify = self.certify.unwrap_or(false);
        check_certify_model_set(certify, self.model_set.is_some(), &mut errors);
        let spec = (|| {
            Some(RegionSpec { setup: setup?, lattice: lattice?, ra: ra?, method: method?, models: models?, certify })
        })();
        errors.finish(spec)
    }
}

/// Refuses `certify` beside a model set: a certificate converges one model's outcomes, and a robust
/// region's letters mix every model's.
pub(crate) fn check_certify_model_set(certify: bool, model_set: bool, errors: &mut Errors) {
    if certify && model_set {
        errors.push("/certify", "certifies one model's time step: leave out model_set or certify");
    }
}

/// Parses and validates a RegionSpec document.
pub fn parse_region_spec(text: &[u8]) -> Result<RegionSpec, Invalid> {
    let doc: RegionSpecDoc = super::parse_document(text)?;
    doc.validate()
}

impl super::Document for RegionSpecDoc {
    fn salvage(value: &serde_json::Value, errors: &mut Errors) {
        super::scenario::salvage_setup(value, super::scenario::SalvagedMotion::Complete, errors);
        if let Some(ra) = value.get("ra").and_then(|v| <ErrorRegionDoc as serde::Deserialize>::deserialize(v).ok()) {
            ra.to_region("/ra", errors);
        }
    }
}
