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

/// One physical grasp as uploaded (docs/formats/bench.md).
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

/// The key under which poses within [`grasplab_search::agreement::SAME_POSE`] are one pose: their
/// coordinates rounded to 1e-9 (as `bench::compare` matches them).
fn pose_key(p: &Pose) -> (i64, i64, i64) {
    let q = |v: f64| (v / grasplab_search::agreement::SAME_POSE).round() as i64;
    (q(p.x), q(p.y), q(p.theta))
}

/// Each pose that repeats an earlier one, as `(its index, the earlier one's index)`. An upload
/// holds one outcome per initial pose: a pose listed twice would be counted twice, and listed once
/// as a success and once as a failure it would hide one of them.
pub fn repeated_poses(poses: impl IntoIterator<Item = Pose>) -> Vec<(usize, usize)> {
    let mut first = std::collections::HashMap::new();
    let mut repeats = Vec::new();
    for (k, p) in poses.into_iter().enumerate() {
        if let Some(&j) = first.get(&pose_key(&p)) {
            repeats.push((k, j));
        } else {
            first.insert(pose_key(&p), k);
        }
    }
    repeats
}

/// The error of outcome `k` repeating outcome `j`'s pose, under `at`.
pub fn repeated_pose_error(at: &str, k: usize, j: usize) -> FieldError {
    FieldError {
        pointer: format!("{at}/{k}"),
        message: format!("repeats the pose of {at}/{j}: give one outcome per initial pose"),
    }
}

/// Validates uploaded outcomes; pointers are under `at` (`/outcomes`). Each pose at most once.
pub fn validate_outcomes(docs: &[BenchOutcomeDoc], at: &str) -> Result<Vec<BenchOutcome>, Invalid> {
    validate(docs, at, false)
}

/// Validates bench trials for a calibration: like [`validate_outcomes`], but a pose may be tried
/// several times (repeated trials are independent evidence of the same pose, their flips of the
/// label noise).
pub fn validate_trials(docs: &[BenchOutcomeDoc], at: &str) -> Result<Vec<BenchOutcome>, Invalid> {
    validate(docs, at, true)
}

fn validate(docs: &[BenchOutcomeDoc], at: &str, repeats: bool) -> Result<Vec<BenchOutcome>, Invalid> {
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
        errors.at_most_chars(&format!("{p}/fingertip"), d.fingertip.as_deref(), MAX_FINGERTIP);
        errors.at_most_chars(&format!("{p}/notes"), d.notes.as_deref(), MAX_NOTES);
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
    if errors.is_empty() && !repeats {
        for (k, j) in repeated_poses(out.iter().map(|o| o.pose)).into_iter().take(MAX_REPORTED) {
            let e = repeated_pose_error(at, k, j);
            errors.push(e.pointer, e.message);
        }
    }
    errors.finish(Some(out))
}

/// Checks that every outcome lies in `window`, the region's lattice box `[min, max]` per axis
/// (`x`, `y`, and `theta` when the region has it), widened by half a lattice step. A pose outside
/// it is not evidence about the region; the error gives the window, and says so when the numbers
/// would fit it in millimetres.
pub fn check_window(outcomes: &[BenchOutcome], window: &Window, at: &str) -> Result<(), Invalid> {
    let mut errors = Errors::default();
    for (k, o) in outcomes.iter().enumerate() {
        let axes = [("x", o.pose.x, window.x), ("y", o.pose.y, window.y)];
        let theta = window.theta.map(|t| ("theta", o.pose.theta, t));
        for (name, v, (lo, hi)) in axes.into_iter().chain(theta) {
            let slack = window.slack(name);
            if v >= lo - slack && v <= hi + slack {
                continue;
            }
            let unit = if name == "theta" { "rad" } else { "m" };
            let mut message = format!("{v} {unit} is outside the region's window [{lo}, {hi}] {unit}");
            let scaled = v * 1e-3;
            if name != "theta" && scaled >= lo - slack && scaled <= hi + slack {
                message.push_str(&format!("; it looks like millimetres: the API takes metres ({v} mm is {scaled} m)"));
            }
            errors.push(format!("{at}/{k}/{name}"), message);
        }
        if errors.len() > MAX_REPORTED {
            break;
        }
    }
    errors.finish(Some(()))
}

/// The box of a region's lattice: `[min, max]` per axis and the lattice steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    /// X range (m).
    pub x: (f64, f64),
    /// Y range (m).
    pub y: (f64, f64),
    /// Orientation range (rad), for a region with an orientation axis.
    pub theta: Option<(f64, f64)>,
    /// The lattice step (m).
    pub step: f64,
    /// The orientation step (rad).
    pub theta_step: Option<f64>,
}

impl Window {
    /// The window of `lattice`.
    pub fn of(lattice: &grasplab_search::Lattice) -> Self {
        let range = |a: &grasplab_search::Axis| (a.value(0), a.value(a.count.saturating_sub(1)));
        Window {
            x: range(&lattice.x),
            y: range(&lattice.y),
            theta: lattice.theta.as_ref().map(range),
            step: lattice.x.step,
            theta_step: lattice.theta.map(|t| t.step),
        }
    }

    fn slack(&self, axis: &str) -> f64 {
        if axis == "theta" { self.theta_step.unwrap_or(0.0) / 2.0 } else { self.step / 2.0 }
    }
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
    for (i, h) in headers.iter().enumerate() {
        if headers.iter().take(i).any(|g| g.eq_ignore_ascii_case(h)) {
            return Err(invalid("".into(), format!("the CSV column {h:?} appears more than once")));
        }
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

    fn outcome(x: f64, y: f64, success: bool) -> BenchOutcomeDoc {
        BenchOutcomeDoc { x, y, theta: None, success, fingertip: None, notes: None }
    }

    #[test]
    fn a_pose_uploaded_twice_is_refused_at_both_pointers() {
        // One pose 1,000 times was counted 1,000 times; as success and failure, accepted.
        let docs = [outcome(0.001, 0.0, true), outcome(0.002, 0.0, true), outcome(0.001, 0.0, false)];
        let e = validate_outcomes(&docs, "/outcomes").unwrap_err();
        assert_eq!(e.0.len(), 1, "{e}");
        assert_eq!(e.0[0].pointer, "/outcomes/2");
        assert!(e.0[0].message.contains("/outcomes/0"), "{e}");
        let nearly = [outcome(0.001, 0.0, true), outcome(0.001 + 1e-12, 0.0, true)];
        assert!(validate_outcomes(&nearly, "/outcomes").is_err(), "poses within 1e-9 are one pose");
    }

    #[test]
    fn a_csv_naming_a_column_twice_is_refused() {
        // Regression: `x,x,y,success` used the first x.
        let e = parse_outcomes_csv(b"x,X,y,success\n0.001,0.002,0,true\n").unwrap_err();
        assert!(e.0[0].message.contains("more than once"), "{e}");
    }

    #[test]
    fn a_pose_outside_the_window_is_refused_with_the_window_and_a_millimetre_hint() {
        let window = Window { x: (-0.03, 0.03), y: (-0.03, 0.03), theta: None, step: 0.0005, theta_step: None };
        let ok = validate_outcomes(&[outcome(0.03, -0.0302, true)], "/outcomes").unwrap();
        assert!(check_window(&ok, &window, "/outcomes").is_ok(), "half a step of slack");
        let far = validate_outcomes(&[outcome(1e300, 0.0, true), outcome(4.0, 2.0, false)], "/outcomes").unwrap();
        let e = check_window(&far, &window, "/outcomes").unwrap_err();
        let pointers: Vec<&str> = e.0.iter().map(|e| e.pointer.as_str()).collect();
        assert_eq!(pointers, ["/outcomes/0/x", "/outcomes/1/x", "/outcomes/1/y"]);
        assert!(e.0[0].message.contains("[-0.03, 0.03]"), "{e}");
        assert!(!e.0[0].message.contains("millimetres"), "{e}");
        assert!(e.0[1].message.contains("millimetres") && e.0[1].message.contains("0.004 m"), "{e}");
    }
}
