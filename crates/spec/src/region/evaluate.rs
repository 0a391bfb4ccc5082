//! The region use case both front ends share: evaluate a spec, check R_a, certify, make the result.

use super::*;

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
