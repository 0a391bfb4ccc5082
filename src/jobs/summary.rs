//! What a job list shows of a result: its counts and summaries, never the parts whose size grows
//! with the job (a region's cells, boundaries, failing R_a points and per-point success
//! probabilities; a search's trials), which the job's own document and its routes give. Computed
//! once, when the job completes, and stored beside the result (`jobs.summary`), so that a list
//! reads a few hundred bytes per job whatever is stored.

use crate::db::jobs::JobKind;
use serde_json::Value;

/// The fields of a RegionResult a summary leaves out: the cells and boundaries, which GET of the job
/// (or its `cells.csv`) gives. A list of completed Fig. 11 regions would otherwise carry 65,025
/// cells each.
const REGION_FIELDS_LEFT_OUT: [&str; 4] = ["rows", "layers", "boundary", "boundaries"];

/// The summary of a result of a job of `kind`: a RegionResult without its cells and boundaries,
/// with `ra_failures` the number of failing R_a points and `model_set` without
/// `success_probability`; a SearchResult without its `trials`; a DesignResult without its
/// candidates' per-part results (the best hand keeps its parts); any other result as it is. A summary
/// summarised again is unchanged.
pub fn summarise(kind: JobKind, mut result: Value) -> Value {
    let Some(fields) = result.as_object_mut() else { return result };
    match kind {
        JobKind::Region => {
            for field in REGION_FIELDS_LEFT_OUT {
                fields.remove(field);
            }
            if let Some(failures) = fields.get_mut("ra_failures") {
                if let Some(list) = failures.as_array() {
                    *failures = Value::from(list.len());
                }
            }
            if let Some(model_set) = fields.get_mut("model_set").and_then(Value::as_object_mut) {
                model_set.remove("success_probability");
            }
        }
        JobKind::Search => {
            fields.remove("trials");
        }
        JobKind::Design => {
            // Each candidate's per-part searches grow with hands × parts; the best hand keeps its own.
            for candidate in fields.get_mut("candidates").and_then(Value::as_array_mut).into_iter().flatten() {
                if let Some(c) = candidate.as_object_mut() {
                    c.remove("parts");
                }
            }
        }
        JobKind::Calibration => {}
    }
    result
}

/// The summary of a stored result's text, as stored (`None` for text that is not JSON).
pub fn summary_text(kind: JobKind, result: &str) -> Option<String> {
    let value: Value = serde_json::from_str(result).ok()?;
    Some(crate::spec::json::to_string(&summarise(kind, value)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn a_region_summary_counts_its_failures_and_leaves_out_its_cells_and_probabilities() {
        let result = json!({"rows": ["GG"], "boundary": [], "ra_failures": [[0.0, 0.1], [0.1, 0.0]],
            "permissible": 2, "model_set": {"finger_friction": [0.1, 0.2], "success_probability": [[[1.0]]],
            "permissible": [2, 1]}});
        let summary = summarise(JobKind::Region, result);
        assert_eq!(
            summary,
            json!({"ra_failures": 2, "permissible": 2, "model_set": {"finger_friction": [0.1, 0.2], "permissible": [2, 1]}})
        );
        assert_eq!(summarise(JobKind::Region, summary.clone()), summary);
    }

    #[test]
    fn a_design_summary_leaves_out_each_candidates_parts_and_keeps_the_best_hands() {
        let part = json!({"name": "washer", "status": "solved", "optimum": {"params": {"l0": 0.03}, "time": 1.5}});
        let result = json!({"best": {"hand": {"fingers": 3}, "total_time": 1.5, "parts": [part]},
            "candidates": [{"hand": {"fingers": 3}, "status": "optimal", "parts": [part]},
                           {"hand": {"fingers": 4}, "status": "pruned", "bound": 2.0, "parts": [part]}],
            "evaluations": 10, "certified": true});
        let summary = summarise(JobKind::Design, result);
        assert_eq!(
            summary,
            json!({"best": {"hand": {"fingers": 3}, "total_time": 1.5, "parts": [part]},
                "candidates": [{"hand": {"fingers": 3}, "status": "optimal"},
                               {"hand": {"fingers": 4}, "status": "pruned", "bound": 2.0}],
                "evaluations": 10, "certified": true})
        );
        assert_eq!(summarise(JobKind::Design, summary.clone()), summary);
    }
}
