//! The search use cases both front ends share: run a search to its end and certify its optimum.

use super::*;

/// A search run to its end by [`solve_search`].
#[derive(Debug)]
pub struct SolvedSearch {
    /// The search in its final state (its trials, its optimum).
    pub search: Search,
    /// Its result document, with the spec's warnings and the optimum's certificate.
    pub doc: SearchResultDoc,
    /// How long the certificate took by the caller's clock (s; 0 without `certify`).
    pub certify_seconds: f64,
}

/// Runs a prepared search of `spec` (from [`SearchSpec::search`]) to its end, certifies its
/// optimum when the spec asks for it, and makes its result document: the one use case behind
/// `grasplab search` and the Python package's `search`. `observe` sees the search after each trial.
pub fn solve_search(
    spec: &SearchSpec,
    mut search: Search,
    control: &grasplab_search::Control<'_>,
    clock: &(dyn Fn() -> f64 + Sync),
    observe: &mut dyn FnMut(&Search),
) -> Result<SolvedSearch, grasplab_search::Cancelled> {
    grasplab_search::search::run(&mut search, control, clock, observe)?;
    let certifying = clock();
    let certificate = if spec.certify { certify_optimum(spec, &search, control)? } else { None };
    let certify_seconds = if spec.certify { clock() - certifying } else { 0.0 };
    let doc = SearchResultDoc::new(&search).with_warnings(&spec.warnings).with_certificate(certificate);
    Ok(SolvedSearch { search, doc, certify_seconds })
}

/// Evaluates the optimum's R_g on its robustness lattice and certifies its time step with R_a's
/// points: the one use case behind `certify` in `grasplab search` and the service's certify unit.
/// `None` without an optimum.
pub fn certify_optimum(
    spec: &SearchSpec,
    search: &Search,
    control: &grasplab_search::Control<'_>,
) -> Result<Option<SearchCertificateDoc>, grasplab_search::Cancelled> {
    let Some(optimum) = search.outcome().optimum else { return Ok(None) };
    certify_strategy(spec, optimum, control).map(Some)
}

/// [`certify_optimum`] for the strategy of index `strategy` (which must be valid).
pub fn certify_strategy(
    spec: &SearchSpec,
    strategy: usize,
    control: &grasplab_search::Control<'_>,
) -> Result<SearchCertificateDoc, grasplab_search::Cancelled> {
    let problem = &spec.problem;
    let st = grasplab_search::search::build_strategy(problem, strategy);
    let scenario = st.scenario.as_ref().expect("a search's optimum is a valid strategy");
    let lattice = grasplab_search::search::robustness_lattice(problem, scenario);
    let region = grasplab_search::evaluate(scenario, &lattice, grasplab_search::Method::Full, control)?;
    let certified =
        grasplab_search::certify::certify(scenario, &region, &problem.ra_points, &crate::CERTIFY_PARAMS, control)?;
    let coverage = certified.coverage(&problem.ra_points);
    let with_theta = problem.theta_step.is_some();
    Ok(SearchCertificateDoc {
        params: ParamsDoc(st.params.iter().map(|(p, v)| (p.name(), *v)).collect()),
        ra_covered: coverage.covered,
        ra_failures: coverage
            .failures
            .iter()
            .map(|(_, p, _)| if with_theta { vec![p.x, p.y, p.theta] } else { vec![p.x, p.y] })
            .collect(),
        permissible: certified.region.permissible(),
        total: lattice.len(),
        simulations: region.stats.simulated + certified.certificate.simulations,
        region: crate::CertificateDoc::new(&certified.certificate, with_theta),
    })
}
