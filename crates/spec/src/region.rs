//! RegionSpec and RegionResult (docs/formats/region.md): the permissible initial pose error region R_g.

use super::{Errors, Invalid, MAX_SIZE, ObjectDoc, Setup, grasp_document};
use grasplab_search::coverage::Coverage;
use grasplab_search::{Axis, ErrorRegion, Lattice, Method, Region};
use grasplab_sim::geometry::Vec2;
use grasplab_sim::shape::Shape;
use serde::{Deserialize, Serialize};

/// Most lattice points one region may have.
pub const MAX_LATTICE_POINTS: usize = 4_000_000;
/// Smallest accepted lattice step (m).
pub const MIN_STEP: f64 = 1e-6;
/// Smallest accepted orientation step (rad).
pub const MIN_THETA_STEP: f64 = 1e-5;
/// Fewest lattice points along X and along Y: a coarser lattice cannot resolve a region (a step of
/// 0.5 m, a millimetre-for-metre slip, made one cell larger than the window and "covered" R_a).
pub const MIN_AXIS_POINTS: usize = 5;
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

/// The lattice of initial poses: `{"x": [min, max], "y": [min, max], "step": s}`, optionally with
/// `"theta": [min, max]` and `"theta_step"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct GridDoc {
    /// X range (m).
    pub x: [f64; 2],
    /// Y range (m).
    pub y: [f64; 2],
    /// Lattice step (m).
    pub step: f64,
    /// Orientation range (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta: Option<[f64; 2]>,
    /// Orientation step (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta_step: Option<f64>,
}

impl GridDoc {
    /// Validates the grid into a lattice; `object` says whether orientation means anything.
    pub fn to_lattice(&self, at: &str, object: Option<&Shape>, errors: &mut Errors) -> Option<Lattice> {
        let step = errors.within(&format!("{at}/step"), self.step, MIN_STEP, 1.0);
        let axis = |errors: &mut Errors, name: &str, r: [f64; 2], s: f64| -> Option<Axis> {
            match Axis::new(r[0], r[1], s) {
                Ok(a) if r[0].abs() <= MAX_SIZE && r[1].abs() <= MAX_SIZE => Some(a),
                Ok(_) => {
                    errors.push(format!("{at}/{name}"), format!("must lie within [-{MAX_SIZE}, {MAX_SIZE}]"));
                    None
                }
                Err(e) => {
                    errors.push(format!("{at}/{name}"), e.to_string());
                    None
                }
            }
        };
        let x = step.and_then(|s| axis(errors, "x", self.x, s));
        let y = step.and_then(|s| axis(errors, "y", self.y, s));
        let theta = match (self.theta, self.theta_step) {
            (None, None) => Some(None),
            (Some(_), None) => {
                errors.push(format!("{at}/theta_step"), "is required with an orientation range");
                None
            }
            (None, Some(_)) => {
                errors.push(format!("{at}/theta"), "is required with an orientation step");
                None
            }
            (Some(_), Some(_)) if matches!(object, Some(Shape::Disc { .. })) => {
                errors.push(format!("{at}/theta"), "a disc's orientation has no effect: omit the orientation axis");
                None
            }
            (Some(r), Some(ts)) => {
                let ts = errors.within(&format!("{at}/theta_step"), ts, MIN_THETA_STEP, std::f64::consts::TAU);
                let bounded = r.iter().all(|t| t.abs() <= 100.0);
                if !bounded {
                    errors.push(format!("{at}/theta"), "must lie within [-100, 100] rad");
                }
                match ts.filter(|_| bounded) {
                    Some(ts) => axis(errors, "theta", r, ts).map(Some),
                    None => None,
                }
            }
        };
        let lattice = Lattice { x: x?, y: y?, theta: theta? };
        let mut coarse = false;
        for (name, axis, [lo, hi]) in [("x", &lattice.x, self.x), ("y", &lattice.y, self.y)] {
            if axis.count < MIN_AXIS_POINTS {
                let finest = (hi - lo) / (MIN_AXIS_POINTS - 1) as f64;
                let hint = if finest > 0.0 {
                    format!("a step of at most {finest} m")
                } else {
                    "a range wider than one value".to_string()
                };
                errors.push(
                    format!("{at}/step"),
                    format!(
                        "gives {} lattice points along {name} over [{lo}, {hi}] m; at least {MIN_AXIS_POINTS} per \
                         axis are needed to resolve a region ({hint})",
                        axis.count
                    ),
                );
                coarse = true;
            }
        }
        if coarse {
            return None;
        }
        if lattice.len() > MAX_LATTICE_POINTS {
            errors.push(at, format!("has {} lattice points; at most {MAX_LATTICE_POINTS} are allowed", lattice.len()));
            return None;
        }
        Some(lattice)
    }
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
                    shape: super::ShapeKind::Polygon,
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

/// `{"method": "full"}` or `{"method": "adaptive", "block": 4, "margin": 0}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct EvaluationDoc {
    /// `full` (default) or `adaptive`.
    pub method: EvaluationMethod,
    /// Adaptive block size in lattice cells (default 4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub block: Option<usize>,
    /// Adaptive margin in blocks (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin: Option<usize>,
}

/// How the region's lattice is evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum EvaluationMethod {
    /// Every lattice point.
    Full,
    /// Coarse-to-fine refinement (see `grasplab_search::region`).
    Adaptive,
}

impl EvaluationDoc {
    fn to_method(self, at: &str, errors: &mut Errors) -> Option<Method> {
        match self.method {
            EvaluationMethod::Full => {
                if self.block.is_some() || self.margin.is_some() {
                    errors.push(at, "block and margin apply to adaptive evaluation only");
                    return None;
                }
                Some(Method::Full)
            }
            EvaluationMethod::Adaptive => {
                let block = self.block.unwrap_or(4);
                let margin = self.margin.unwrap_or(0);
                if !(1..=64).contains(&block) {
                    errors.push(format!("{at}/block"), "must be a whole number in [1, 64]");
                    return None;
                }
                if margin > 8 {
                    errors.push(format!("{at}/margin"), "must be a whole number in [0, 8]");
                    return None;
                }
                Some(Method::Adaptive { block, margin })
            }
        }
    }
}

grasp_document! {
    /// A RegionSpec: a Scenario without `initial_pose`, plus the lattice and optionally R_a
    /// (docs/formats/region.md).
    pub struct RegionSpecDoc {
        /// The fingers.
        fingers,
        /// The grasping strategy.
        motion,
        /// The lattice of initial poses.
        pub grid: GridDoc,
        /// The error region to absorb (optional).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub ra: Option<ErrorRegionDoc>,
        /// How to evaluate the lattice (default full).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub evaluation: Option<EvaluationDoc>,
        /// Evaluate under every model of a set (e.g. a calibration's confidence set) instead of one.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub model_set: Option<ModelSetDoc>,
        /// Certify the time step: re-simulate the boundary of R_g and R_a at finer steps until two
        /// successive steps agree, and report it in the result's `certificate` (default false).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub certify: Option<bool>,
    }
}

/// Most models of a model set.
pub const MAX_MODELS: usize = 21;
/// Most lattice points over all models of a model set (a region under each model).
pub const MAX_MODEL_SET_POINTS: usize = 2_000_000;

/// A set of models: `{"finger_friction": [mu, ...]}` or `{"finger_friction": {"min", "max",
/// "samples"?}}` (evenly spaced, both ends included; default 5 samples).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ModelSetDoc {
    /// The fingertip frictions of the models.
    pub finger_friction: ModelValuesDoc,
}

/// Values of a model parameter: a list, or a sampled range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(untagged)]
pub enum ModelValuesDoc {
    /// These values.
    List(Vec<f64>),
    /// `samples` values spread evenly over [min, max].
    Range {
        /// Smallest value.
        min: f64,
        /// Largest value.
        max: f64,
        /// How many (default 5).
        #[serde(default)]
        samples: Option<usize>,
    },
}

impl ModelSetDoc {
    /// The fingertip frictions of the models; errors under `at`.
    pub fn frictions(&self, at: &str, errors: &mut Errors) -> Option<Vec<f64>> {
        let at = format!("{at}/finger_friction");
        let max = super::MAX_FINGER_FRICTION;
        let values = match &self.finger_friction {
            ModelValuesDoc::List(v) => {
                let mut ok = true;
                for (i, mu) in v.iter().enumerate() {
                    ok &= errors.within(&format!("{at}/{i}"), *mu, 0.0, max).is_some();
                }
                ok.then(|| v.clone())?
            }
            ModelValuesDoc::Range { min, max: hi, samples } => {
                let lo = errors.within(&format!("{at}/min"), *min, 0.0, max);
                let hi = errors.within(&format!("{at}/max"), *hi, 0.0, max);
                let (lo, hi) = (lo?, hi?);
                if lo > hi {
                    errors.push(format!("{at}/max"), format!("must be at least min ({lo})"));
                    return None;
                }
                // Checked before sampling: the count alone sizes the list.
                let count = samples.unwrap_or(5);
                if !(1..=MAX_MODELS).contains(&count) {
                    errors.push(format!("{at}/samples"), format!("must be a whole number in [1, {MAX_MODELS}]"));
                    return None;
                }
                grasplab_search::robust::sample(lo, hi, count)
            }
        };
        if values.is_empty() || values.len() > MAX_MODELS {
            errors.push(at, format!("needs 1 to {MAX_MODELS} models"));
            return None;
        }
        Some(values)
    }
}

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

/// A checked point whose outcome a certificate changed, or that never agreed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct CertificateChangeDoc {
    /// X (m).
    pub x: f64,
    /// Y (m).
    pub y: f64,
    /// Orientation (rad; on an (x, y, theta) lattice or a search's R_a with an orientation range).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta: Option<f64>,
    /// The outcome letter at the nominal step.
    pub before: String,
    /// The converged outcome letter (the finest step's when it never agreed).
    pub after: String,
    /// The finer step of the first two successive steps that agreed, or the finest tried (s).
    pub dt: f64,
    /// Whether two successive steps agreed.
    pub agreed: bool,
}

/// A region's time-step certificate (docs/formats/region.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct CertificateDoc {
    /// The nominal step of the outcomes before certification (s).
    pub dt: f64,
    /// Cells and R_a points re-simulated at dt/2.
    pub checked: u64,
    /// Of them, cells on the boundary of R_g.
    pub boundary: u64,
    /// Of them, R_a lattice points.
    pub ra: u64,
    /// Checked points whose outcome changed.
    pub changed: usize,
    /// Checked points whose outcome never agreed at two successive steps within `max_halvings`.
    pub unconverged: usize,
    /// The finest step at which a checked outcome agreed with the step before it (s).
    pub agreed_dt: f64,
    /// Most halvings of dt tried per point.
    pub max_halvings: u32,
    /// Rounds of checking the cells that changed outcomes put on the boundary.
    pub rounds: u32,
    /// Whether no boundary cell was left unchecked.
    pub settled: bool,
    /// Boundary cells left unchecked when the rounds ran out (`max_rounds`).
    pub unchecked: u64,
    /// Most rounds allowed.
    pub max_rounds: u32,
    /// Simulations the certification ran.
    pub simulations: u64,
    /// Every checked point whose outcome changed or never agreed.
    pub changes: Vec<CertificateChangeDoc>,
}

impl CertificateDoc {
    /// The document of a certificate; `with_theta` writes each change's orientation.
    pub fn new(c: &grasplab_search::certify::Certificate, with_theta: bool) -> Self {
        CertificateDoc {
            dt: c.dt,
            checked: c.checked,
            boundary: c.boundary,
            ra: c.ra,
            changed: c.changed(),
            unconverged: c.unconverged(),
            agreed_dt: c.agreed_dt,
            max_halvings: c.params.max_halvings,
            rounds: c.rounds,
            settled: c.settled,
            unchecked: c.unchecked,
            max_rounds: c.params.max_rounds,
            simulations: c.simulations,
            changes: c
                .changes
                .iter()
                .map(|ch| CertificateChangeDoc {
                    x: ch.pose.x,
                    y: ch.pose.y,
                    theta: with_theta.then_some(ch.pose.theta),
                    before: ch.before.letter().to_string(),
                    after: ch.after.letter().to_string(),
                    dt: ch.dt,
                    agreed: ch.agreed,
                })
                .collect(),
        }
    }
}

/// The lattice description of a RegionResult.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct GridResultDoc {
    /// First X value (m).
    pub x0: f64,
    /// First Y value (m).
    pub y0: f64,
    /// Step (m).
    pub step: f64,
    /// Points along X.
    pub nx: usize,
    /// Points along Y.
    pub ny: usize,
}

/// How the result was computed.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct RegionStatsDoc {
    /// `full` or `adaptive`.
    pub method: &'static str,
    /// Grasp simulations run (including R_a points outside the lattice).
    pub simulations: u64,
    /// Points settled by the interference pre-check.
    pub prechecked: u64,
    /// Points inferred by adaptive evaluation.
    pub inferred: u64,
    /// Simulations avoided relative to simulating every lattice point.
    pub saved: u64,
}

/// A RegionResult: the outcome of every lattice point and whether R_a ⊆ R_g (docs/formats/region.md).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct RegionResultDoc {
    /// The lattice.
    pub grid: GridResultDoc,
    /// Outcome letters per row (2-D).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rows: Option<Vec<String>>,
    /// First orientation (rad, 3-D).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub theta0: Option<f64>,
    /// Orientation step (rad, 3-D).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub theta_step: Option<f64>,
    /// Orientation layers (3-D).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ntheta: Option<usize>,
    /// One rows array per orientation (3-D).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub layers: Option<Vec<Vec<String>>>,
    /// Permissible points × step² (m², 2-D).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub area: Option<f64>,
    /// Permissible points × step² × theta_step (m²·rad, 3-D).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub volume: Option<f64>,
    /// Permissible lattice points.
    pub permissible: usize,
    /// Lattice points.
    pub total: usize,
    /// Whether R_a ⊆ R_g on R_a's lattice points (null without R_a).
    pub ra_covered: Option<bool>,
    /// R_a's lattice points, on which `ra_covered` was checked (null without R_a): with `grid.nx`
    /// and `grid.ny`, the resolution to judge the result by.
    pub ra_points: Option<usize>,
    /// The failing R_a lattice points, `[x, y]` or `[x, y, theta]`.
    pub ra_failures: Vec<Vec<f64>>,
    /// The boundary of the permissible points as closed polylines (2-D).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub boundary: Option<Vec<Vec<[f64; 2]>>>,
    /// The boundary of each orientation layer (3-D).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub boundaries: Option<Vec<Vec<Vec<[f64; 2]>>>>,
    /// How it was computed.
    pub stats: RegionStatsDoc,
    /// Under a model set: the models and each point's success probability (`rows` and `layers` then
    /// hold the robust R_g, the points every model grasps).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model_set: Option<ModelSetResultDoc>,
    /// With `certify`: the time-step certificate of the boundary of R_g and of R_a (`rows` and
    /// `layers` then hold the converged outcomes, `ra_covered` is checked on them).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub certificate: Option<CertificateDoc>,
    /// Valid but implausible values of the spec, each at its pointer (an angular rate that looks
    /// like degrees per second); absent when there are none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<super::FieldError>,
}

/// A RegionResult as a job list shows it: its counts and summaries, without the parts that grow with
/// the lattice (cells, boundaries, the failing points and the per-point success probabilities),
/// which the job's own document gives. Documents the list's shape; lists make it from the stored
/// result (the service's job summaries).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct RegionSummaryDoc {
    /// The lattice.
    pub grid: GridResultDoc,
    /// First orientation (rad, 3-D).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub theta0: Option<f64>,
    /// Orientation step (rad, 3-D).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub theta_step: Option<f64>,
    /// Orientation layers (3-D).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ntheta: Option<usize>,
    /// Permissible points × step² (m², 2-D).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub area: Option<f64>,
    /// Permissible points × step² × theta_step (m²·rad, 3-D).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub volume: Option<f64>,
    /// Permissible lattice points.
    pub permissible: usize,
    /// Lattice points.
    pub total: usize,
    /// Whether R_a ⊆ R_g on R_a's lattice points (null without R_a).
    pub ra_covered: Option<bool>,
    /// R_a's lattice points (null without R_a).
    pub ra_points: Option<usize>,
    /// How many R_a lattice points fail (the job's document lists them).
    pub ra_failures: usize,
    /// How it was computed.
    pub stats: RegionStatsDoc,
    /// Under a model set: the models and the permissible points under each.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model_set: Option<ModelSetSummaryDoc>,
    /// Valid but implausible values of the spec; absent when there are none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<super::FieldError>,
}

/// A model set's result as a job list shows it.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct ModelSetSummaryDoc {
    /// The fingertip friction of each model.
    pub finger_friction: Vec<f64>,
    /// Permissible points under each model.
    pub permissible: Vec<usize>,
}

/// A region under a model set.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct ModelSetResultDoc {
    /// The fingertip friction of each model.
    pub finger_friction: Vec<f64>,
    /// Per orientation layer (one for a 2-D region), per row y, per point x: the fraction of models
    /// under which the grasp succeeds.
    pub success_probability: Vec<Vec<Vec<f64>>>,
    /// Permissible points under each model.
    pub permissible: Vec<usize>,
}

impl ModelSetResultDoc {
    /// The document of a robust region.
    pub fn new(r: &grasplab_search::robust::RobustRegion) -> Self {
        let l = &r.robust.lattice;
        let (nx, ny) = (l.x.count, l.y.count);
        let success_probability = (0..l.layers())
            .map(|m| (0..ny).map(|k| (0..nx).map(|i| r.probability(m * nx * ny + k * nx + i)).collect()).collect())
            .collect();
        ModelSetResultDoc {
            finger_friction: r.frictions.clone(),
            success_probability,
            permissible: r.regions.iter().map(Region::permissible).collect(),
        }
    }
}

impl RegionResultDoc {
    /// The document of an evaluated region and its R_a coverage.
    pub fn new(spec: &RegionSpec, region: &Region, coverage: Option<&Coverage>) -> Self {
        RegionResultDoc {
            warnings: spec.setup.warnings.clone(),
            ..Self::of(region, spec.method, spec.ra.as_ref(), coverage)
        }
    }

    /// The document of a region evaluated by `method`, with the coverage of `ra` if checked.
    pub fn of(region: &Region, method: Method, ra: Option<&ErrorRegion>, coverage: Option<&Coverage>) -> Self {
        let l = &region.lattice;
        let boundary = |m| grasplab_search::boundary::boundary(region, m);
        let three_d = l.theta.is_some();
        let with_theta = three_d || ra.is_some_and(ErrorRegion::has_orientation);
        let ra_failures = coverage
            .map(|c| {
                c.failures
                    .iter()
                    .map(|(_, p, _)| if with_theta { vec![p.x, p.y, p.theta] } else { vec![p.x, p.y] })
                    .collect()
            })
            .unwrap_or_default();
        let extra_simulations = coverage.map_or(0, |c| c.simulated);
        RegionResultDoc {
            grid: GridResultDoc { x0: l.x.start(), y0: l.y.start(), step: l.x.step, nx: l.x.count, ny: l.y.count },
            rows: (!three_d).then(|| region.rows(0)),
            theta0: l.theta.map(|t| t.start()),
            theta_step: l.theta.map(|t| t.step),
            ntheta: l.theta.map(|t| t.count),
            layers: three_d.then(|| (0..l.layers()).map(|m| region.rows(m)).collect()),
            area: (!three_d).then(|| region.measure()),
            volume: three_d.then(|| region.measure()),
            permissible: region.permissible(),
            total: l.len(),
            ra_covered: coverage.map(|c| c.covered),
            ra_points: ra.map(|r| r.lattice_points(l.x.step, l.theta.map(|t| t.step)).len()),
            ra_failures,
            boundary: (!three_d).then(|| boundary(0)),
            boundaries: three_d.then(|| (0..l.layers()).map(boundary).collect()),
            stats: RegionStatsDoc {
                method: match method {
                    Method::Full => "full",
                    Method::Adaptive { .. } => "adaptive",
                },
                simulations: region.stats.simulated + extra_simulations,
                prechecked: region.stats.prechecked,
                inferred: region.stats.inferred,
                saved: region.stats.saved(),
            },
            model_set: None,
            certificate: None,
            warnings: Vec::new(),
        }
    }
}

/// Evaluates a region spec with its R_a check and its result document: the one use case behind
/// `grasplab region` and the service's whole-region units. Returns the region to store (the robust
/// one under a model set).
pub fn evaluate_region_spec(
    spec: &RegionSpec,
    control: &grasplab_search::Control<'_>,
) -> Result<(Region, RegionResultDoc), grasplab_search::Cancelled> {
    if spec.models.is_empty() {
        let region = grasplab_search::evaluate(&spec.setup.scenario, &spec.lattice, spec.method, control)?;
        return region_result(spec, region, control);
    }
    let robust = grasplab_search::robust::evaluate_models(
        &spec.setup.scenario,
        &spec.models,
        &spec.lattice,
        spec.method,
        control,
    )?;
    let coverage = match spec.ra {
        Some(_) => Some(grasplab_search::robust::coverage_all(
            &spec.setup.scenario,
            &robust,
            &spec.ra_points(),
            COVERAGE_BATCH,
            control,
        )?),
        None => None,
    };
    let mut doc = RegionResultDoc::new(spec, &robust.robust, coverage.as_ref());
    doc.model_set = Some(ModelSetResultDoc::new(&robust));
    Ok((robust.robust, doc))
}

/// R_a points checked per batch (between cancellation checks) when a region's coverage is computed.
const COVERAGE_BATCH: usize = 256;

/// The RegionResult of an evaluated one-model region, its time step certified when the spec asks
/// for it and its R_a coverage checked with every failing point listed: shared by
/// [`evaluate_region_spec`] and the service's unit that puts a region together from its ranges.
/// Returns the region to store (the converged one when certified).
pub fn region_result(
    spec: &RegionSpec,
    region: Region,
    control: &grasplab_search::Control<'_>,
) -> Result<(Region, RegionResultDoc), grasplab_search::Cancelled> {
    use grasplab_search::coverage::{self, Mode};
    if spec.certify {
        let points = spec.ra_points();
        let scenario = &spec.setup.scenario;
        let certified = grasplab_search::certify::certify(scenario, &region, &points, &CERTIFY_PARAMS, control)?;
        let coverage = spec.ra.as_ref().map(|_| certified.coverage(&points));
        let mut doc = RegionResultDoc::new(spec, &certified.region, coverage.as_ref());
        let with_theta = spec.lattice.theta.is_some() || spec.ra.as_ref().is_some_and(ErrorRegion::has_orientation);
        doc.stats.simulations += certified.certificate.simulations;
        doc.certificate = Some(CertificateDoc::new(&certified.certificate, with_theta));
        return Ok((certified.region, doc));
    }
    let coverage = match spec.ra {
        Some(_) => Some(coverage::check(
            &spec.setup.scenario,
            &spec.ra_points(),
            Some(&region),
            Mode::AllFailures,
            COVERAGE_BATCH,
            control,
        )?),
        None => None,
    };
    let doc = RegionResultDoc::new(spec, &region, coverage.as_ref());
    Ok((region, doc))
}

/// The limits of every certificate: the crate's defaults (4 halvings, down to dt/16; 8 rounds).
pub const CERTIFY_PARAMS: grasplab_search::certify::Params =
    grasplab_search::certify::Params { max_halvings: 4, max_rounds: 8 };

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
