//! Bench uploads: physical grasp outcomes on a lattice of initial poses (the paper's Fig. 14), as JSON
//! or CSV, validated into one list with a JSON pointer per bad field. CSV rows are reported at the
//! pointer their JSON twin would have (`/outcomes/3/success` for the fourth data row), so both formats
//! read the same in an error.

use super::{Errors, FieldError, Invalid};
use grasplab_sim::geometry::Pose;
use serde::{Deserialize, Serialize};

/// Longest fingertip label.
pub const MAX_FINGERTIP: usize = 100;
/// Longest note.
pub const MAX_NOTES: usize = 2000;
/// Field errors reported before validation gives up (an upload of garbage gets a short answer).
const MAX_REPORTED: usize = 100;
/// Most outcomes in one upload.
pub const MAX_OUTCOMES: usize = 100_000;

/// One physical grasp as uploaded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct BenchOutcomeDoc {
    /// X of the object's initial position (m).
    pub x: f64,
    /// Y of the object's initial position (m).
    pub y: f64,
    /// The object's initial orientation (rad); 0 when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta: Option<f64>,
    /// Whether the planned grasp was reached.
    pub success: bool,
    /// Which fingertip was used (the paper compares `frictionless` bearings with `normal` tips).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fingertip: Option<String>,
    /// Free notes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub notes: Option<String>,
}

/// A validated physical grasp.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchOutcome {
    /// The initial pose.
    pub pose: Pose,
    /// Whether the orientation was given.
    pub has_theta: bool,
    /// Whether the planned grasp was reached.
    pub success: bool,
    /// The fingertip label (empty when not given).
    pub fingertip: String,
    /// Notes (empty when not given).
    pub notes: String,
}

/// Validates uploaded outcomes; pointers are under `at` (`/outcomes`).
pub fn validate_outcomes(docs: &[BenchOutcomeDoc], at: &str) -> Result<Vec<BenchOutcome>, Invalid> {
    let mut errors = Errors::default();
    if docs.is_empty() {
        errors.push(at, "must hold at least one outcome");
    }
    if docs.len() > MAX_OUTCOMES {
        errors.push(at, format!("must hold at most {MAX_OUTCOMES} outcomes"));
    }
    let mut out = Vec::with_capacity(docs.len());
    for (k, d) in docs.iter().enumerate() {
        let p = format!("{at}/{k}");
        let x = errors.finite(&format!("{p}/x"), d.x);
        let y = errors.finite(&format!("{p}/y"), d.y);
        let theta = match d.theta {
            Some(t) => errors.finite(&format!("{p}/theta"), t),
            None => Some(0.0),
        };
        if d.fingertip.as_ref().is_some_and(|f| f.chars().count() > MAX_FINGERTIP) {
            errors.push(format!("{p}/fingertip"), format!("must be at most {MAX_FINGERTIP} characters"));
        }
        if d.notes.as_ref().is_some_and(|n| n.chars().count() > MAX_NOTES) {
            errors.push(format!("{p}/notes"), format!("must be at most {MAX_NOTES} characters"));
        }
        if let (Some(x), Some(y), Some(theta)) = (x, y, theta) {
            out.push(BenchOutcome {
                pose: Pose::new(x, y, theta),
                has_theta: d.theta.is_some(),
                success: d.success,
                fingertip: d.fingertip.clone().unwrap_or_default().trim().to_string(),
                notes: d.notes.clone().unwrap_or_default(),
            });
        }
        if errors.len() > MAX_REPORTED {
            break;
        }
    }
    errors.finish(Some(out))
}

/// Words accepted for `success` in CSV (case-insensitive).
const SUCCESS_WORDS: [&str; 7] = ["true", "1", "yes", "y", "success", "grasped", "o"];
/// Words accepted for failure in CSV.
const FAILURE_WORDS: [&str; 7] = ["false", "0", "no", "n", "failure", "failed", "x"];

/// Parses a CSV upload: a header row naming `x`, `y`, `success` and optionally `theta`, `fingertip` and
/// `notes` (any order, any case), then one row per grasp.
pub fn parse_outcomes_csv(text: &[u8]) -> Result<Vec<BenchOutcomeDoc>, Invalid> {
    let invalid = |pointer: String, message: String| Invalid(vec![FieldError { pointer, message }]);
    let mut reader = csv::ReaderBuilder::new().trim(csv::Trim::All).flexible(false).from_reader(text);
    let headers = reader.headers().map_err(|e| invalid("".into(), format!("unreadable CSV header: {e}")))?.clone();
    let column = |name: &str| headers.iter().position(|h| h.eq_ignore_ascii_case(name));
    for h in headers.iter() {
        if !["x", "y", "theta", "success", "fingertip", "notes"].iter().any(|n| h.eq_ignore_ascii_case(n)) {
            return Err(invalid(
                "".into(),
                format!("unknown CSV column {h:?}; expected x, y, success and optionally theta, fingertip, notes"),
            ));
        }
    }
    let (Some(cx), Some(cy), Some(cs)) = (column("x"), column("y"), column("success")) else {
        return Err(invalid("".into(), "the CSV header must name the columns x, y and success".into()));
    };
    let (ct, cf, cn) = (column("theta"), column("fingertip"), column("notes"));
    let mut out = Vec::new();
    for (k, record) in reader.records().enumerate() {
        let p = format!("/outcomes/{k}");
        let record = record.map_err(|e| invalid(p.clone(), format!("unreadable CSV row: {e}")))?;
        if out.len() >= MAX_OUTCOMES {
            return Err(invalid("/outcomes".into(), format!("must hold at most {MAX_OUTCOMES} outcomes")));
        }
        let number = |c: usize, name: &str| -> Result<f64, Invalid> {
            let field = record.get(c).unwrap_or("");
            field.parse::<f64>().map_err(|_| invalid(format!("{p}/{name}"), format!("{field:?} is not a number")))
        };
        let success_text = record.get(cs).unwrap_or("").to_ascii_lowercase();
        let success = if SUCCESS_WORDS.contains(&success_text.as_str()) {
            true
        } else if FAILURE_WORDS.contains(&success_text.as_str()) {
            false
        } else {
            return Err(invalid(
                format!("{p}/success"),
                format!("{success_text:?} is neither a success (true, 1, yes) nor a failure (false, 0, no)"),
            ));
        };
        let text = |c: Option<usize>| c.and_then(|c| record.get(c)).filter(|s| !s.is_empty()).map(str::to_string);
        out.push(BenchOutcomeDoc {
            x: number(cx, "x")?,
            y: number(cy, "y")?,
            theta: match ct {
                Some(c) if !record.get(c).unwrap_or("").is_empty() => Some(number(c, "theta")?),
                _ => None,
            },
            success,
            fingertip: text(cf),
            notes: text(cn),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_uploads_take_columns_in_any_order_and_common_success_words() {
        let text = b"Success,y,x,fingertip,notes\nyes,0.002,0.004,frictionless,\n0,-0.002,0.0,normal,slipped\n";
        let docs = parse_outcomes_csv(text).unwrap();
        assert_eq!(docs.len(), 2);
        assert_eq!((docs[0].x, docs[0].y, docs[0].success), (0.004, 0.002, true));
        assert_eq!(docs[0].fingertip.as_deref(), Some("frictionless"));
        assert_eq!(docs[0].notes, None);
        assert_eq!((docs[1].success, docs[1].notes.as_deref()), (false, Some("slipped")));
    }

    #[test]
    fn a_bad_csv_cell_is_named_by_the_pointer_of_its_json_twin() {
        let e = parse_outcomes_csv(b"x,y,success\n0,0,true\n0,zero,true\n").unwrap_err();
        assert_eq!(e.0[0].pointer, "/outcomes/1/y");
        let e = parse_outcomes_csv(b"x,y,success\n0,0,maybe\n").unwrap_err();
        assert_eq!(e.0[0].pointer, "/outcomes/0/success");
        let e = parse_outcomes_csv(b"x,y\n0,0\n").unwrap_err();
        assert!(e.0[0].message.contains("success"));
    }

    #[test]
    fn outcomes_must_be_finite_and_labels_short() {
        let doc = |x: f64| BenchOutcomeDoc { x, y: 0.0, theta: None, success: true, fingertip: None, notes: None };
        let e = validate_outcomes(&[doc(0.0), doc(f64::NAN)], "/outcomes").unwrap_err();
        assert_eq!(e.0[0].pointer, "/outcomes/1/x");
        let long = BenchOutcomeDoc { fingertip: Some("f".repeat(MAX_FINGERTIP + 1)), ..doc(0.0) };
        assert_eq!(validate_outcomes(&[long], "/outcomes").unwrap_err().0[0].pointer, "/outcomes/0/fingertip");
        assert_eq!(validate_outcomes(&[], "/outcomes").unwrap_err().0[0].pointer, "/outcomes");
    }
}
