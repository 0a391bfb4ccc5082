//! The RegionResult document: the region, its R_a coverage, its statistics, its certificate and, under
//! a model set, the robust region.

use super::*;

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
    pub warnings: Vec<crate::FieldError>,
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
    pub warnings: Vec<crate::FieldError>,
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
