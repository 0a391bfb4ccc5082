//! DesignSpec and DesignResult (docs/formats/design.md): one hand for a family of parts.
//!
//! A DesignSpec is validated by building, for every candidate hand and every part, the SearchSpec
//! that the pair amounts to (the part's fields, the hand's fingers, the shared space and steps) and
//! validating it as a SearchSpec; its errors are moved to the design's own pointers (`/object/radius`
//! of part 2 is `/parts/2/object/radius`, `/fingers/radius` of the second radius is
//! `/hands/finger_radius/1`).

mod result;
mod validate;

pub use result::*;
pub use validate::parse_design_spec;

use crate::search::{RangeDoc, SearchSpec, SpaceDoc};
use crate::{ErrorRegionDoc, FieldError, ModelSetDoc, ObjectDoc, PoseDoc, SupportDoc, ToleranceDoc};
use grasplab_search::design::{Design, DesignMethod, PartInfo, lower_bound};
use grasplab_search::search::{MethodKind, Search};
use serde::{Deserialize, Serialize};

/// Most parts in one family.
pub const MAX_PARTS: usize = 32;
/// Most candidate hands (the product of the hand lists).
pub const MAX_CANDIDATES: usize = 256;
/// Most (hand, part) searches one design may need.
pub const MAX_SEARCHES: usize = 2048;
/// Longest part name.
pub const MAX_PART_NAME: usize = 64;
/// Largest part weight.
pub const MAX_WEIGHT: f64 = 1e6;
/// A part's own range may reach this far (relative to the shared range's width, or absolutely for a
/// single value) beyond the shared range and still count as inside it: the decimals of a document.
pub const NARROWING_TOLERANCE: f64 = 1e-9;

/// The kinds of candidate hands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum HandKind {
    /// A chuck whose fingers close on the origin while turning about it.
    Chuck,
}

/// The candidate hands: every combination of the listed values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DesignHandsDoc {
    /// The hand kind (`chuck`).
    pub kind: HandKind,
    /// Finger counts.
    pub fingers: Vec<u64>,
    /// Finger radii r_F (m).
    pub finger_radius: Vec<f64>,
    /// Fingertip frictions mu_c (default `[0.0]`). Through the service an entry may instead be
    /// `{"calibration_id": id}`, a completed fingertip-friction calibration standing for its fitted mu_c.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<Vec<f64>>,
}

/// One part of the family: what a SearchSpec says about it, its name and its weight in the cycle.
/// Through the service `object` and `support` may instead come from a completed centre-of-pressure
/// calibration named by `calibration_id` (the calibrated part on its feet).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DesignPartSpecDoc {
    /// Unique name.
    pub name: String,
    /// The object.
    pub object: ObjectDoc,
    /// Floor friction and load (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub support: Option<SupportDoc>,
    /// The error region to absorb.
    pub ra: ErrorRegionDoc,
    /// Its share of the cycle (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weight: Option<f64>,
    /// Its own strategy bounds, each within the shared space's (default: the shared ones).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<std::collections::BTreeMap<String, RangeDoc>>)]
    pub space: Option<SpaceDoc>,
    /// The planned grasp pose (default: the world origin, theta 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal_pose: Option<PoseDoc>,
    /// The success tolerance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<ToleranceDoc>,
    /// Require R_a ⊆ R_g under every model of this set.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_set: Option<ModelSetDoc>,
}

/// How the candidates are explored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum DesignMethodDoc {
    /// Bounds, pruning and active searches, certified (default).
    #[default]
    Active,
    /// Brute force: every hand and part searched exhaustively (for checking).
    Exhaustive,
}

/// A DesignSpec: a family of parts, the candidate hands and the shared strategy space.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DesignSpecDoc {
    /// The parts.
    pub parts: Vec<DesignPartSpecDoc>,
    /// The candidate hands.
    pub hands: DesignHandsDoc,
    /// The strategy space every part is searched over (the hand's limits).
    #[schema(value_type = std::collections::BTreeMap<String, RangeDoc>)]
    pub space: SpaceDoc,
    /// The lattice step on which R_a ⊆ R_g is checked (m).
    pub grid_step: f64,
    /// The orientation step for parts whose R_a has an orientation range (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta_step: Option<f64>,
    /// Nominal time step (default: 1e-3 s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// `active` (default) or `exhaustive`.
    #[serde(default)]
    pub method: DesignMethodDoc,
}

/// A candidate hand.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct DesignHandDoc {
    /// `chuck`.
    pub kind: HandKind,
    /// Finger count.
    pub fingers: usize,
    /// Finger radius r_F (m).
    pub finger_radius: f64,
    /// Fingertip friction mu_c.
    pub friction: f64,
}

/// A validated part.
#[derive(Debug, Clone)]
pub struct DesignPart {
    /// Its name.
    pub name: String,
    /// Its weight in the cycle.
    pub weight: f64,
}

/// A validated DesignSpec.
#[derive(Debug, Clone)]
pub struct DesignSpec {
    /// The candidate hands, fingers varying slowest, then radius, then friction.
    pub hands: Vec<DesignHandDoc>,
    /// The parts.
    pub parts: Vec<DesignPart>,
    /// The search of each (hand, part): `specs[hand][part]`.
    pub specs: Vec<Vec<SearchSpec>>,
    /// The method.
    pub method: DesignMethod,
    /// Valid but implausible values, each at its pointer.
    pub warnings: Vec<FieldError>,
}

impl DesignSpec {
    /// Every (hand, part) search, prepared (strategies, their times and pre-checks).
    pub fn searches(&self) -> Vec<Vec<Search>> {
        self.specs.iter().map(|row| row.iter().map(SearchSpec::search).collect()).collect()
    }

    /// The same design by another method (each pair's search by the method's own: active or
    /// exhaustive).
    pub fn with_method(&self, method: DesignMethod) -> Self {
        let kind = match method {
            DesignMethod::Active => MethodKind::Active,
            DesignMethod::Exhaustive => MethodKind::Exhaustive,
        };
        let mut out = self.clone();
        out.method = method;
        for spec in out.specs.iter_mut().flatten() {
            spec.method = kind;
        }
        out
    }

    /// A fresh design over the prepared searches.
    pub fn design(&self, searches: &[Vec<Search>]) -> Design {
        let info = self
            .parts
            .iter()
            .zip(&self.specs[0])
            .map(|(part, spec)| PartInfo { weight: part.weight, ra_measure: ra_measure(spec) })
            .collect();
        let bounds = searches.iter().map(|row| row.iter().map(lower_bound).collect()).collect();
        Design::new(self.method, info, bounds)
    }
}

/// R_a's measure on its lattice: points × step² (× theta_step in 3-D), as R_g's is counted.
fn ra_measure(spec: &SearchSpec) -> f64 {
    let p = &spec.problem;
    p.ra_points.len() as f64 * p.step * p.step * p.theta_step.unwrap_or(1.0)
}
