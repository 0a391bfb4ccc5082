//! The processor features a build was compiled for, checked against the processor it runs on.
//!
//! A default build uses only what every x86-64 processor has. A build for newer processors (`RUSTFLAGS="-C
//! target-cpu=x86-64-v3"`, docs/benchmarks.md: the same results to the bit, simulations faster) would
//! stop with an illegal instruction on an older one, at whatever point first used a missing
//! instruction; the command line checks first and names what is missing instead.

/// The features of x86-64-v2 and v3 that the compiler may have been allowed to use, each with whether
/// this build was compiled for it and whether this processor has it.
#[cfg(target_arch = "x86_64")]
fn features() -> Vec<(&'static str, bool, bool)> {
    macro_rules! features {
        ($($name:tt),* $(,)?) => {
            vec![$(($name, cfg!(target_feature = $name), std::arch::is_x86_feature_detected!($name))),*]
        };
    }
    features![
        "sse3", "ssse3", "sse4.1", "sse4.2", "popcnt", "avx", "avx2", "bmi1", "bmi2", "fma", "f16c", "lzcnt", "movbe"
    ]
}

#[cfg(not(target_arch = "x86_64"))]
fn features() -> Vec<(&'static str, bool, bool)> {
    Vec::new()
}

/// The features in `features` that the build was compiled for and the processor lacks.
fn missing(features: &[(&'static str, bool, bool)]) -> Vec<&'static str> {
    features.iter().filter(|(_, built, present)| *built && !*present).map(|(name, ..)| *name).collect()
}

/// The one-line diagnostic for a build run on a processor without features it was compiled for, or
/// `None` when the processor has them all.
pub(super) fn unsupported_processor() -> Option<String> {
    describe(&missing(&features()))
}

fn describe(missing: &[&str]) -> Option<String> {
    (!missing.is_empty()).then(|| {
        format!(
            "error: this grasplab was compiled for processor features this processor lacks ({}); \
             build it without `-C target-cpu` to run it here",
            missing.join(", ")
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_feature_is_missing_only_when_the_build_uses_it_and_the_processor_lacks_it() {
        let features = [("avx2", true, false), ("fma", true, true), ("bmi2", false, false), ("lzcnt", true, false)];
        assert_eq!(missing(&features), ["avx2", "lzcnt"]);
        let line = describe(&missing(&features)).unwrap();
        assert!(line.contains("(avx2, lzcnt)"), "{line}");
        assert_eq!(describe(&[]), None);
    }

    #[test]
    fn this_build_runs_on_the_processor_that_runs_its_tests() {
        assert_eq!(unsupported_processor(), None);
    }
}
