//! Complete elliptic integrals K, E and (K − E)/m by the arithmetic-geometric mean, used for the
//! closed-form limit surface of a disc. Relative error below 1e-15 for the arguments used here.

/// AGM iterations stop once `c_n` is below this fraction of `a_n` (the error is then `~c_n²`).
const AGM_TOLERANCE: f64 = 1e-9;

/// Complete elliptic integrals `(K(m), E(m), (K − E)/m)` of parameter `m` in `[0, 1)` by the
/// arithmetic-geometric mean (DLMF 19.8.1, 19.8.6), which converges quadratically: five or six
/// iterations of one square root each, against some twenty of Carlson's duplication. `(K − E)/m` is
/// returned directly (`K Σ 2^(n−1) c_n² / m`, with `c_(n+1) = c_n² / (4 a_(n+1))` free of the
/// cancellation of `a_n − b_n`), because forming it from K and E cancels for small m.
///
/// The AGM starts from the complementary modulus `complement = sqrt(1 − m)`, which callers often know
/// exactly (for a disc about a point at distance `a` it is `|r − a| / (r + a)`, free of the
/// cancellation in `1 − m` near `m = 1`).
pub(crate) fn complete(m: f64, complement: f64) -> (f64, f64, f64) {
    let (mut a, mut b) = (1.0, complement);
    // c_0² = m; the sum Σ 2^(n−1) c_n² is kept divided by m.
    let mut c2_over_m = 1.0;
    let mut sum_over_m = 0.5;
    let mut weight = 0.5;
    for _ in 0..32 {
        let a_next = 0.5 * (a + b);
        let b_next = (a * b).sqrt();
        // c_(n+1) = c_n² / (4 a_(n+1)), so c_(n+1)² / m = (c_n² / m)² m / (16 a_(n+1)²).
        c2_over_m = c2_over_m * c2_over_m * m / (16.0 * a_next * a_next);
        weight *= 2.0;
        sum_over_m += weight * c2_over_m;
        let done = c2_over_m * m <= AGM_TOLERANCE * AGM_TOLERANCE * a_next * a_next;
        a = a_next;
        b = b_next;
        if done {
            break;
        }
    }
    let k = std::f64::consts::FRAC_PI_2 / a;
    let k_minus_e_over_m = k * sum_over_m;
    (k, k - m * k_minus_e_over_m, k_minus_e_over_m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn complete_integrals_match_reference_values() {
        // m = 0: K = E = pi/2. m = 0.5: K = 1.8540746773013719, E = 1.3506438810476755 (DLMF 19.6, A&S table 17.1).
        let (k, e, _) = complete(0.0, 1.0);
        assert_relative_eq!(k, FRAC_PI_2, max_relative = 1e-15);
        assert_relative_eq!(e, FRAC_PI_2, max_relative = 1e-15);
        let (k, e, d) = complete(0.5, 0.5_f64.sqrt());
        assert_relative_eq!(k, 1.854_074_677_301_371_9, max_relative = 1e-15);
        assert_relative_eq!(e, 1.350_643_881_047_675_5, max_relative = 1e-15);
        assert_relative_eq!(d, (k - e) / 0.5, max_relative = 1e-14);
        // m = 0.99: K = 3.6956373629898747, E = 1.0159935450252240.
        let (k, e, _) = complete(0.99, 0.1);
        assert_relative_eq!(k, 3.695_637_362_989_874_7, max_relative = 1e-14);
        assert_relative_eq!(e, 1.015_993_545_025_224, max_relative = 1e-14);
    }
}
