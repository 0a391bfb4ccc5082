//! Carlson's symmetric elliptic integrals R_F and R_D (duplication algorithm, Carlson 1995), used for
//! the closed-form limit surface of a disc. Relative error below 1e-15 for the arguments used here.

/// Duplication stops when every relative deviation from the mean is below this; the truncation error
/// of the fifth-order series then scales as its sixth power (about 2e-16).
const RF_TOLERANCE: f64 = 0.0025;
/// As [`RF_TOLERANCE`] for R_D (error about 1e-17).
const RD_TOLERANCE: f64 = 0.0015;

/// `R_F(x, y, z)` for non-negative arguments with at most one of them zero.
pub(crate) fn carlson_rf(mut x: f64, mut y: f64, mut z: f64) -> f64 {
    loop {
        let mean = (x + y + z) / 3.0;
        let (dx, dy, dz) = (1.0 - x / mean, 1.0 - y / mean, 1.0 - z / mean);
        if dx.abs().max(dy.abs()).max(dz.abs()) < RF_TOLERANCE {
            let e2 = dx * dy - dz * dz;
            let e3 = dx * dy * dz;
            return (1.0 + (e2 / 24.0 - 0.1 - 3.0 * e3 / 44.0) * e2 + e3 / 14.0) / mean.sqrt();
        }
        let (sx, sy, sz) = (x.sqrt(), y.sqrt(), z.sqrt());
        let lambda = sx * (sy + sz) + sy * sz;
        x = 0.25 * (x + lambda);
        y = 0.25 * (y + lambda);
        z = 0.25 * (z + lambda);
    }
}

/// `R_D(x, y, z)` for non-negative `x`, `y` (at most one zero) and positive `z`.
pub(crate) fn carlson_rd(mut x: f64, mut y: f64, mut z: f64) -> f64 {
    const C1: f64 = 3.0 / 14.0;
    const C2: f64 = 1.0 / 6.0;
    const C3: f64 = 9.0 / 22.0;
    const C4: f64 = 3.0 / 26.0;
    const C5: f64 = 0.25 * C3;
    const C6: f64 = 1.5 * C4;
    let mut sum = 0.0;
    let mut factor = 1.0;
    loop {
        let (sx, sy, sz) = (x.sqrt(), y.sqrt(), z.sqrt());
        let lambda = sx * (sy + sz) + sy * sz;
        sum += factor / (sz * (z + lambda));
        factor *= 0.25;
        x = 0.25 * (x + lambda);
        y = 0.25 * (y + lambda);
        z = 0.25 * (z + lambda);
        let mean = 0.2 * (x + y + 3.0 * z);
        let (dx, dy, dz) = ((mean - x) / mean, (mean - y) / mean, (mean - z) / mean);
        if dx.abs().max(dy.abs()).max(dz.abs()) <= RD_TOLERANCE {
            let ea = dx * dy;
            let eb = dz * dz;
            let ec = ea - eb;
            let ed = ea - 6.0 * eb;
            let ee = ed + ec + ec;
            let series = 1.0 + ed * (-C1 + C5 * ed - C6 * dz * ee) + dz * (C2 * ee + dz * (-C3 * ec + dz * C4 * ea));
            return 3.0 * sum + factor * series / (mean * mean.sqrt());
        }
    }
}

/// Complete elliptic integrals `(K(m), E(m), (K − E)/m)` of parameter `m` in `[0, 1)`; the last is
/// returned directly (as `R_D(0, 1 − m, 1)/3`) because forming it from K and E cancels for small m.
pub(crate) fn complete(m: f64) -> (f64, f64, f64) {
    let k = carlson_rf(0.0, 1.0 - m, 1.0);
    let k_minus_e_over_m = carlson_rd(0.0, 1.0 - m, 1.0) / 3.0;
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
        let (k, e, _) = complete(0.0);
        assert_relative_eq!(k, FRAC_PI_2, max_relative = 1e-15);
        assert_relative_eq!(e, FRAC_PI_2, max_relative = 1e-15);
        let (k, e, d) = complete(0.5);
        assert_relative_eq!(k, 1.854_074_677_301_371_9, max_relative = 1e-15);
        assert_relative_eq!(e, 1.350_643_881_047_675_5, max_relative = 1e-15);
        assert_relative_eq!(d, (k - e) / 0.5, max_relative = 1e-14);
        // m = 0.99: K = 3.6956373629898747, E = 1.0159935450252240.
        let (k, e, _) = complete(0.99);
        assert_relative_eq!(k, 3.695_637_362_989_874_7, max_relative = 1e-14);
        assert_relative_eq!(e, 1.015_993_545_025_224, max_relative = 1e-14);
    }
}
