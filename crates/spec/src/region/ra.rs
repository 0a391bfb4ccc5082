//! The error region R_a (a disc, a box or a polygon of poses) and the limits on its lattice points.

use super::*;

/// Fewest lattice points of R_a on which R_a ⊆ R_g is checked: fewer say little about R_a (one point
/// of a 10 mm disc "certified" an optimum of T = 1.667 s instead of 3.667 s).
pub const MIN_RA_POINTS: usize = 9;

/// Most lattice points of R_a one region or search checks (each is a simulation of every trial).
pub const MAX_RA_POINTS: usize = 200_000;
/// Most cells of R_a's bounding box searched for its lattice points: the points are counted (and
/// later listed) by visiting the box, so its size bounds the work before anything is allocated (an
/// R_a disc of 10 m at a 0.5 mm step is 1.6e9 cells, some 60 GB as a list).
pub const MAX_RA_BOX_CELLS: u64 = 4_000_000;
/// Most edge tests finding a polygonal R_a's lattice points takes: bounding-box cells times the
/// polygon's vertices (each cell is tested against every edge; about a second of one core).
pub const MAX_RA_SCAN_WORK: u64 = 400_000_000;

/// Counts R_a's lattice points at `step` (and `theta_step`) without listing them, refusing at
/// `pointer` an R_a whose bounding box is too large to search, that holds more than
/// [`MAX_RA_POINTS`] or fewer than [`MIN_RA_POINTS`] points.
pub(crate) fn count_ra_points(
    ra: &ErrorRegion,
    step: f64,
    theta_step: Option<f64>,
    pointer: &str,
    errors: &mut Errors,
) -> Option<usize> {
    let cells = ra.box_cells(step, theta_step);
    if cells > MAX_RA_BOX_CELLS {
        errors.push(
            pointer,
            format!(
                "R_a's bounding box holds {cells} lattice cells at a step of {step} m; at most {MAX_RA_BOX_CELLS} are \
                 searched for its points (use a coarser step or a smaller R_a)"
            ),
        );
        return None;
    }
    let work = ra.scan_work(step, theta_step);
    if work > MAX_RA_SCAN_WORK {
        errors.push(
            pointer,
            format!(
                "R_a's bounding box holds {cells} lattice cells, each tested against every edge of its outline: \
                 {work} edge tests is more than {MAX_RA_SCAN_WORK} (use fewer vertices, a coarser step or a smaller R_a)"
            ),
        );
        return None;
    }
    let Some(n) = ra.count_lattice_points(step, theta_step, MAX_RA_POINTS) else {
        errors.push(
            pointer,
            format!("R_a holds more than {MAX_RA_POINTS} lattice points at a step of {step} m; at most {MAX_RA_POINTS} are allowed"),
        );
        return None;
    };
    if n < MIN_RA_POINTS {
        errors.push(
            pointer,
            format!(
                "R_a holds {n} lattice points at a step of {step} m; at least {MIN_RA_POINTS} are needed to check \
                 R_a ⊆ R_g (use a smaller step)"
            ),
        );
        return None;
    }
    Some(n)
}

/// The kind of an error region.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum RegionKind {
    /// `center` and `radius`.
    Disc,
    /// `vertices`, counter-clockwise.
    Polygon,
    /// `x`, `y` and optionally `theta` ranges.
    Box,
}

/// R_a: `{"shape":"disc","center":[x,y],"radius":r}`, `{"shape":"polygon","vertices":[[x,y],..]}` or
/// `{"shape":"box","x":[..],"y":[..],"theta":[..]}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ErrorRegionDoc {
    /// The region kind.
    pub shape: RegionKind,
    /// Disc centre (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<[f64; 2]>,
    /// Disc radius (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Polygon vertices (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vertices: Option<Vec<[f64; 2]>>,
    /// Box X range (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x: Option<[f64; 2]>,
    /// Box Y range (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y: Option<[f64; 2]>,
    /// Box orientation range (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta: Option<[f64; 2]>,
}

/// Most vertices of a polygonal R_a. R_a is only tested for containment, so it may be a finely sampled
/// smooth outline (an ellipse of 720 vertices), far beyond the cap of a simulated shape.
pub const MAX_RA_VERTICES: usize = 4096;

impl ErrorRegionDoc {
    /// Validates R_a.
    pub fn to_region(&self, at: &str, errors: &mut Errors) -> Option<ErrorRegion> {
        let range = |errors: &mut Errors, name: &str, r: [f64; 2], bound: f64| -> Option<[f64; 2]> {
            if r.iter().all(|v| v.is_finite() && v.abs() <= bound) && r[0] <= r[1] {
                Some(r)
            } else {
                errors.push(
                    format!("{at}/{name}"),
                    format!("must be [min, max] with min <= max within [-{bound}, {bound}]"),
                );
                None
            }
        };
        let given = [
            ("center", self.center.is_some()),
            ("radius", self.radius.is_some()),
            ("vertices", self.vertices.is_some()),
            ("x", self.x.is_some()),
            ("y", self.y.is_some()),
            ("theta", self.theta.is_some()),
        ];
        let (takes, kind): (&[&str], _) = match self.shape {
            RegionKind::Disc => (&["center", "radius"], "a disc region"),
            RegionKind::Polygon => (&["vertices"], "a polygon region"),
            RegionKind::Box => (&["x", "y", "theta"], "a box region"),
        };
        errors.foreign_fields(at, &given, takes, kind);
        match self.shape {
            RegionKind::Disc => {
                let c = errors.required(&format!("{at}/center"), self.center, "for a disc region").and_then(|c| {
                    let ok = c.iter().all(|v| v.is_finite() && v.abs() <= MAX_SIZE);
                    if !ok {
                        errors.push(format!("{at}/center"), "must be a pair of finite numbers");
                    }
                    ok.then_some(c)
                });
                let r = errors
                    .required(&format!("{at}/radius"), self.radius, "for a disc region")
                    .and_then(|r| errors.positive(&format!("{at}/radius"), r))
                    .and_then(|r| {
                        if r > MAX_SIZE {
                            errors.push(format!("{at}/radius"), format!("must be at most {MAX_SIZE} m"));
                            return None;
                        }
                        Some(r)
                    });
                Some(ErrorRegion::Disc { center: Vec2::new(c?[0], c?[1]), radius: r? })
            }
            RegionKind::Polygon => {
                let doc = ObjectDoc {
                    shape: crate::ShapeKind::Polygon,
                    radius: None,
                    width: None,
                    height: None,
                    vertices: self.vertices.clone(),
                };
                match doc.to_shape_capped(at, MAX_RA_VERTICES, errors)? {
                    Shape::Polygon(p) => Some(ErrorRegion::Polygon(p)),
                    Shape::Disc { .. } => None,
                }
            }
            RegionKind::Box => {
                let x = errors
                    .required(&format!("{at}/x"), self.x, "for a box region")
                    .and_then(|r| range(errors, "x", r, MAX_SIZE));
                let y = errors
                    .required(&format!("{at}/y"), self.y, "for a box region")
                    .and_then(|r| range(errors, "y", r, MAX_SIZE));
                let theta = match self.theta {
                    Some(t) => Some(Some(range(errors, "theta", t, 100.0)?)),
                    None => Some(None),
                };
                Some(ErrorRegion::Box { x: x?, y: y?, theta: theta? })
            }
        }
    }
}
