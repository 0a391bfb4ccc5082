//! How a region is evaluated (full or adaptive) and under which models (a model set).

use super::*;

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
    pub(super) fn to_method(self, at: &str, errors: &mut Errors) -> Option<Method> {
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
        let max = crate::MAX_FINGER_FRICTION;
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
