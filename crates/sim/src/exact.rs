//! Exact arithmetic on the numbers an `f64` holds. Every finite `f64` is a dyadic rational `m 2^e`
//! (`m` an integer), and sums, differences and products of dyadic rationals are dyadic: with a big
//! integer mantissa they are computed without rounding. The wedge certificates of
//! [`crate::frictional`] are checked in it, so that a sign they rely on is the sign of the exact value
//! and not of a rounded one.

use num_bigint::{BigInt, Sign};

/// The dyadic rational `m 2^e`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Exact {
    m: BigInt,
    e: i64,
}

/// A 3-vector (a twist or a wrench) of exact numbers.
pub type Exact3 = [Exact; 3];

impl Exact {
    /// Zero.
    pub fn zero() -> Self {
        Exact { m: BigInt::from(0), e: 0 }
    }

    /// The exact value of a finite `f64`.
    ///
    /// # Panics
    /// When `x` is not finite.
    pub fn from_f64(x: f64) -> Self {
        assert!(x.is_finite(), "only finite numbers are dyadic rationals");
        if x == 0.0 {
            return Exact::zero();
        }
        let bits = x.to_bits();
        let exponent = ((bits >> 52) & 0x7ff) as i64;
        let fraction = bits & ((1u64 << 52) - 1);
        let (mantissa, e) = if exponent == 0 { (fraction, -1074) } else { (fraction | (1u64 << 52), exponent - 1075) };
        let m = BigInt::from(mantissa);
        Exact { m: if x < 0.0 { -m } else { m }, e }
    }

    /// The sign of the value: −1, 0 or 1.
    pub fn signum(&self) -> i32 {
        match self.m.sign() {
            Sign::Minus => -1,
            Sign::NoSign => 0,
            Sign::Plus => 1,
        }
    }

    /// Whether the value is zero.
    pub fn is_zero(&self) -> bool {
        self.signum() == 0
    }

    /// `self + other`, exactly.
    pub fn add(&self, other: &Exact) -> Exact {
        if self.is_zero() {
            return other.clone();
        }
        if other.is_zero() {
            return self.clone();
        }
        let e = self.e.min(other.e);
        let a = &self.m << ((self.e - e) as u64);
        let b = &other.m << ((other.e - e) as u64);
        Exact { m: a + b, e }
    }

    /// `self − other`, exactly.
    pub fn sub(&self, other: &Exact) -> Exact {
        self.add(&other.neg())
    }

    /// `self × other`, exactly.
    pub fn mul(&self, other: &Exact) -> Exact {
        if self.is_zero() || other.is_zero() {
            return Exact::zero();
        }
        Exact { m: &self.m * &other.m, e: self.e + other.e }
    }

    /// `−self`.
    pub fn neg(&self) -> Exact {
        Exact { m: -&self.m, e: self.e }
    }

    /// The nearest `f64` to the value, to within a few units in the last place (for filters and
    /// heuristics only: no sign decision is taken on it).
    pub fn to_f64(&self) -> f64 {
        let (sign, digits) = self.m.to_u64_digits();
        let Some(&top) = digits.last() else { return 0.0 };
        let n = digits.len();
        let next = if n >= 2 { digits[n - 2] } else { 0 };
        // The top 128 bits of the mantissa, then the power of two of the lowest of them.
        let value = top as f64 * 2f64.powi(64) + next as f64;
        let exponent = self.e + 64 * (n as i64 - 2);
        let half = (exponent / 2).clamp(-1100, 1100) as i32;
        let rest = (exponent - half as i64).clamp(-1100, 1100) as i32;
        let v = value * 2f64.powi(half) * 2f64.powi(rest);
        if sign == Sign::Minus { -v } else { v }
    }
}

/// The exact value of a vector of `f64`.
pub fn exact3(v: &crate::geometry::Twist) -> Exact3 {
    [Exact::from_f64(v.x), Exact::from_f64(v.y), Exact::from_f64(v.z)]
}

/// `a · b`, exactly.
pub fn dot(a: &Exact3, b: &Exact3) -> Exact {
    a[0].mul(&b[0]).add(&a[1].mul(&b[1])).add(&a[2].mul(&b[2]))
}

/// `a × b`, exactly.
pub fn cross(a: &Exact3, b: &Exact3) -> Exact3 {
    [
        a[1].mul(&b[2]).sub(&a[2].mul(&b[1])),
        a[2].mul(&b[0]).sub(&a[0].mul(&b[2])),
        a[0].mul(&b[1]).sub(&a[1].mul(&b[0])),
    ]
}

/// `a s + b t`, exactly.
pub fn combine(a: &Exact3, s: &Exact, b: &Exact3, t: &Exact) -> Exact3 {
    std::array::from_fn(|i| a[i].mul(s).add(&b[i].mul(t)))
}

/// The nearest `f64` vector (see [`Exact::to_f64`]).
pub fn approx3(v: &Exact3) -> crate::geometry::Twist {
    crate::geometry::Twist::new(v[0].to_f64(), v[1].to_f64(), v[2].to_f64())
}
