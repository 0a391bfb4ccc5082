//! Prometheus metrics (OpenMetrics text at `/metrics`): requests by route and status with their
//! latency, jobs by kind and status, the grasp simulations this process ran and how long its units
//! (trials, lattice ranges) took.

use axum::extract::{MatchedPath, Request, State};
use axum::middleware::Next;
use axum::response::Response;
use prometheus_client::encoding::EncodeLabelSet;
use prometheus_client::metrics::counter::Counter;
use prometheus_client::metrics::family::Family;
use prometheus_client::metrics::gauge::Gauge;
use prometheus_client::metrics::histogram::{Histogram, exponential_buckets};
use prometheus_client::registry::Registry;
use std::sync::Arc;
use std::time::Instant;

/// The `method` label of a request method outside `METHODS`: any token is a valid method, so
/// labelling each by its name would let anonymous clients create series without bound.
pub const OTHER_METHOD: &str = "other";
/// The `route` label of a request that matched no route.
pub const UNMATCHED_ROUTE: &str = "unmatched";
/// The methods labelled by their own name (RFC 9110's and PATCH).
const METHODS: [&str; 9] = ["GET", "HEAD", "POST", "PUT", "DELETE", "CONNECT", "OPTIONS", "TRACE", "PATCH"];

/// Labels of a request, each from a closed set: a label value never comes from the request itself.
#[derive(Debug, Clone, Hash, PartialEq, Eq, EncodeLabelSet)]
pub struct RequestLabels {
    /// The HTTP method: one of RFC 9110's methods or PATCH, else [`OTHER_METHOD`].
    pub method: &'static str,
    /// The matched route (`/api/regions/{id}`, one of the router's), or [`UNMATCHED_ROUTE`]: never
    /// the raw path, so that ids do not make new series.
    pub route: String,
    /// The status code.
    pub status: u16,
}

/// Labels of a job count.
#[derive(Debug, Clone, Hash, PartialEq, Eq, EncodeLabelSet)]
pub struct JobLabels {
    /// `region` or `search`.
    pub kind: String,
    /// The job status, or `waiting`: a search waiting for bench outcomes (status `running` in the API).
    pub status: String,
}

/// The registry and its metrics.
#[derive(Debug)]
pub struct Metrics {
    registry: Registry,
    requests: Family<RequestLabels, Counter>,
    latency: Family<RequestLabels, Histogram, fn() -> Histogram>,
    jobs: Family<JobLabels, Gauge>,
    running: Gauge,
    optimum_computations: Counter,
}

fn latency_histogram() -> Histogram {
    // 1 ms to about 16 s: a synchronous simulation of a rectangle can take a second.
    Histogram::new(exponential_buckets(0.001, 2.0, 15))
}

/// Job states, so that a state with no jobs reads 0 rather than keeping its last value: the API's
/// statuses, and `waiting` for a search whose API status is `running` while it waits for bench
/// outcomes ([`crate::db::jobs::counts`]).
const STATUSES: [&str; 6] = ["queued", "running", "waiting", "completed", "failed", "cancelled"];

impl Metrics {
    /// A registry with every metric, counting simulations from `simulations` and request
    /// computations stopped because their request went away from `cancelled`.
    pub fn new(simulations: Counter, units: crate::jobs::UnitDurations, cancelled: Counter) -> Arc<Self> {
        let mut registry = Registry::with_prefix("grasplab");
        let requests = Family::<RequestLabels, Counter>::default();
        let latency = Family::<RequestLabels, Histogram, fn() -> Histogram>::new_with_constructor(latency_histogram);
        let jobs = Family::<JobLabels, Gauge>::default();
        let running = Gauge::default();
        registry.register("http_requests", "HTTP requests answered", requests.clone());
        registry.register("http_request_duration_seconds", "Time to answer HTTP requests", latency.clone());
        registry.register(
            "jobs",
            "Jobs in the database by kind and status (status=\"waiting\": a search waiting for bench outcomes)",
            jobs.clone(),
        );
        registry.register("jobs_running_here", "Jobs this process is running", running.clone());
        registry.register("simulations", "Grasp simulations run by this process's jobs", simulations);
        registry.register(
            "computations_cancelled",
            "Computations of requests skipped or stopped early because the request timed out or its client went away",
            cancelled,
        );
        let optimum_computations = Counter::default();
        registry.register(
            "optimum_computations",
            "R_g of a search's optimum computed for requests (one for all the requests that ask for it at once)",
            optimum_computations.clone(),
        );
        registry.register(
            "unit_duration_seconds",
            "Time to compute a unit of a job, by kind (kind=\"trial\": a search trial)",
            units,
        );
        Arc::new(Metrics { registry, requests, latency, jobs, running, optimum_computations })
    }

    /// Records the job counts read from the database and the jobs running here.
    pub fn set_jobs(&self, counts: &[(String, String, i64)], running_here: usize) {
        for kind in ["region", "search"] {
            for status in STATUSES {
                let n = counts.iter().find(|(k, s, _)| k == kind && s == status).map_or(0, |c| c.2);
                self.jobs.get_or_create(&JobLabels { kind: kind.into(), status: status.into() }).set(n);
            }
        }
        self.running.set(running_here as i64);
    }

    /// Counts an R_g of a search's optimum computed for requests.
    pub fn optimum_computed(&self) {
        self.optimum_computations.inc();
    }

    /// The text exposition.
    pub fn encode(&self) -> String {
        let mut text = String::new();
        // Writing to a String cannot fail.
        let _ = prometheus_client::encoding::text::encode(&mut text, &self.registry);
        text
    }
}

/// The `method` label of `method`.
pub fn method_label(method: &axum::http::Method) -> &'static str {
    METHODS.into_iter().find(|m| *m == method.as_str()).unwrap_or(OTHER_METHOD)
}

/// Counts and times every request.
pub async fn track(State(metrics): State<Arc<Metrics>>, request: Request, next: Next) -> Response {
    let started = Instant::now();
    let method = method_label(request.method());
    let route = request
        .extensions()
        .get::<MatchedPath>()
        .map_or_else(|| UNMATCHED_ROUTE.to_string(), |p| p.as_str().to_string());
    let response = next.run(request).await;
    let labels = RequestLabels { method, route, status: response.status().as_u16() };
    metrics.requests.get_or_create(&labels).inc();
    metrics.latency.get_or_create(&labels).observe(started.elapsed().as_secs_f64());
    response
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::http::Method;

    #[test]
    fn standard_methods_keep_their_name_and_every_other_token_is_other() {
        assert_eq!(method_label(&Method::GET), "GET");
        assert_eq!(method_label(&Method::PATCH), "PATCH");
        for token in ["FOO", "get", "X-1", "PROPFIND", "BREW"] {
            let method = Method::from_bytes(token.as_bytes()).unwrap();
            assert_eq!(method_label(&method), OTHER_METHOD, "{token}");
        }
    }
}
