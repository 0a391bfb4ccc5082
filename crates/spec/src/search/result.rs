//! The SearchResult document: the trials, the optimum, its certificate and the parameters of a
//! strategy.

use super::*;

/// Parameter values as a JSON object in the space's order.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamsDoc(pub Vec<(&'static str, f64)>);

impl Serialize for ParamsDoc {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_map(self.0.iter().copied())
    }
}

/// Read back from a stored record (a unit's payload, a bench proposal): every name must be a
/// searchable parameter.
impl<'de> serde::Deserialize<'de> for ParamsDoc {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let entry = |_: &[_], name: String, value: f64| match Param::from_name(&name) {
            Some(param) => Ok((param.name(), value)),
            None => Err(format!("`{name}` is not a strategy parameter")),
        };
        ordered_entries(deserializer, "an object of strategy parameters", entry).map(ParamsDoc)
    }
}

impl ParamsDoc {
    /// The parameters of `strategy` in the space's order.
    pub fn of(search: &Search, strategy: usize) -> Self {
        ParamsDoc(search.strategies()[strategy].params.iter().map(|(p, v)| (p.name(), *v)).collect())
    }
}

/// One trial of a SearchResult.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct TrialDoc {
    /// 1-based trial number.
    pub index: usize,
    /// The strategy's parameters.
    #[schema(value_type = std::collections::BTreeMap<String, f64>)]
    pub params: ParamsDoc,
    /// Whether R_a ⊆ R_g.
    pub feasible: bool,
    /// The strategy's time T (s).
    pub time: f64,
    /// Failing R_a points found (a trial stops at the first).
    pub failed_points: usize,
    /// The failing points, `[x, y]` or `[x, y, theta]`.
    pub failures: Vec<Vec<f64>>,
    /// Grasp simulations (or physical grasps) of the trial.
    pub simulations: u64,
    /// Wall time (s).
    pub seconds: f64,
    /// `simulation` or `bench`.
    pub oracle: &'static str,
}

/// The optimum of a SearchResult.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct OptimumDoc {
    /// Its parameters.
    #[schema(value_type = std::collections::BTreeMap<String, f64>)]
    pub params: ParamsDoc,
    /// Its time T (s).
    pub time: f64,
    /// The measure of its whole R_g (m², or m²·rad), when ties were broken by it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robustness: Option<f64>,
}

/// A SearchResult: every trial, the optimum and its ties (docs/formats/search.md).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct SearchResultDoc {
    /// The method.
    pub method: &'static str,
    /// The optimum, or null when no feasible strategy was found.
    pub optimum: Option<OptimumDoc>,
    /// Every trial, in order (left out of the API's search lists: its job's `trials` route pages them).
    #[schema(required = false)]
    pub trials: Vec<TrialDoc>,
    /// The parameters of every feasible strategy tied with the optimum's time.
    #[schema(value_type = Vec<std::collections::BTreeMap<String, f64>>)]
    pub ties: Vec<ParamsDoc>,
    /// 1-based index of the trial that evaluated the optimum.
    pub trials_to_optimum: Option<usize>,
    /// Grasp simulations in all (trials and tie-breaking regions).
    pub evaluations: u64,
    /// Strategies the geometric pre-check found infeasible without a trial.
    pub prechecked: usize,
    /// Strategies settled infeasible without a trial by a failed strategy along the same hand path.
    pub inferred: usize,
    /// Whether no untried strategy can beat the optimum.
    pub certified: bool,
    /// Strategies in the space.
    pub space_size: usize,
    /// The lattice step on which R_a ⊆ R_g was checked (m).
    pub grid_step: f64,
    /// R_a's lattice points at `grid_step`, checked in every feasible trial: the resolution to judge
    /// the result by.
    pub ra_points: usize,
    /// With `certify`: the time-step certificate of the optimum's R_g and its R_a coverage at the
    /// converged outcomes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub certificate: Option<SearchCertificateDoc>,
    /// Valid but implausible values of the spec, each at its pointer; absent when there are none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<crate::FieldError>,
}

/// The certificate of a search's optimum (docs/formats/search.md): its whole R_g on the robustness
/// lattice (`grid_step` around the goal), its boundary and R_a certified.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct SearchCertificateDoc {
    /// The optimum's strategy parameters, which the certificate is about.
    #[schema(value_type = std::collections::BTreeMap<String, f64>)]
    pub params: ParamsDoc,
    /// Whether R_a ⊆ R_g at the converged outcomes.
    pub ra_covered: bool,
    /// The R_a points that fail at the converged outcomes, `[x, y]` or `[x, y, theta]`.
    pub ra_failures: Vec<Vec<f64>>,
    /// Permissible points of the optimum's R_g at the converged outcomes.
    pub permissible: usize,
    /// Lattice points of that R_g.
    pub total: usize,
    /// Simulations in all: the R_g at the nominal step and the certificate's.
    pub simulations: u64,
    /// The region's certificate.
    pub region: crate::CertificateDoc,
}

impl SearchResultDoc {
    /// The document of a search's state.
    pub fn new(search: &Search) -> Self {
        let outcome: SearchOutcome = search.outcome();
        let problem = search.problem();
        let with_theta = problem.theta_step.is_some();
        let point = |p: usize| {
            let pose = problem.ra_points[p].1;
            if with_theta { vec![pose.x, pose.y, pose.theta] } else { vec![pose.x, pose.y] }
        };
        let trials = search
            .trials()
            .iter()
            .map(|t| TrialDoc {
                index: t.index,
                params: ParamsDoc::of(search, t.strategy),
                feasible: t.outcome.feasible,
                time: search.strategies()[t.strategy].time,
                failed_points: t.outcome.failed_points.len(),
                failures: t.outcome.failed_points.iter().map(|&p| point(p)).collect(),
                simulations: t.outcome.simulations,
                seconds: t.outcome.seconds,
                oracle: match t.outcome.oracle {
                    Oracle::Simulation => "simulation",
                    Oracle::Bench => "bench",
                },
            })
            .collect();
        SearchResultDoc {
            method: search.method().name(),
            optimum: outcome.optimum.map(|o| OptimumDoc {
                params: ParamsDoc::of(search, o),
                time: search.strategies()[o].time,
                robustness: search.robustness().get(&o).map(|r| r.0),
            }),
            trials,
            ties: outcome.ties.iter().map(|&s| ParamsDoc::of(search, s)).collect(),
            trials_to_optimum: outcome.trials_to_optimum,
            evaluations: outcome.evaluations,
            prechecked: outcome.prechecked,
            inferred: outcome.inferred,
            certified: outcome.certified,
            space_size: search.strategies().len(),
            grid_step: problem.step,
            ra_points: problem.ra_points.len(),
            certificate: None,
            warnings: Vec::new(),
        }
    }

    /// The document with its optimum's certificate, whose simulations count in `evaluations`.
    pub fn with_certificate(mut self, certificate: Option<SearchCertificateDoc>) -> Self {
        self.evaluations += certificate.as_ref().map_or(0, |c| c.simulations);
        self.certificate = certificate;
        self
    }

    /// The document with its spec's warnings.
    pub fn with_warnings(mut self, warnings: &[crate::FieldError]) -> Self {
        self.warnings = warnings.to_vec();
        self
    }
}
