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
/// `success_probability`; a SearchResult without its `trials`; any other result as it is. A summary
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
        JobKind::Calibration => {}
    }
    result
}

/// The summary of a stored result's text, as stored (`None` for text that is not JSON).
pub fn summary_text(kind: JobKind, result: &str) -> Option<String> {
    let value: Value = serde_json::from_str(result).ok()?;
    Some(crate::json::to_string(&summarise(kind, value)))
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
}
