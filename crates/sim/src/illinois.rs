//! The Illinois variant of regula falsi, shared by the root finders that locate a contact's onset in
//! a step and a stationary point of the dissipation along a line: each decides when it is done and
//! what it returns; the bracket's narrowing is the same.

/// A bracket `[a, b]` of a function that changes sign on it, narrowed by the Illinois method.
///
/// Plain regula falsi keeps one end for good once the function is convex on the bracket, and then
/// converges only linearly; halving the value at an end kept twice running moves the secant's root
/// past the root, so that the other end moves too.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Bracket {
    /// One end.
    pub(crate) a: f64,
    /// The function's value at `a` (halved each time `b` is replaced twice running).
    fa: f64,
    /// The other end.
    pub(crate) b: f64,
    /// The function's value at `b` (halved each time `a` is replaced twice running).
    fb: f64,
    /// Which end the last narrowing replaced: 1 for `a`, −1 for `b`, 0 before the first.
    side: i8,
}

impl Bracket {
    /// The bracket `[a, b]` with the function's values `fa` and `fb` of opposite signs.
    #[inline]
    pub(crate) fn new(a: f64, fa: f64, b: f64, fb: f64) -> Self {
        Bracket { a, fa, b, fb, side: 0 }
    }

    /// The next point to evaluate: the secant's root, or the midpoint where that is not strictly
    /// inside the bracket (rounding, or values too close to tell apart).
    #[inline]
    pub(crate) fn next(&self) -> f64 {
        let (a, b) = (self.a, self.b);
        let c = (a * self.fb - b * self.fa) / (self.fb - self.fa);
        if c.is_finite() && c > a.min(b) && c < a.max(b) { c } else { 0.5 * (a + b) }
    }

    /// Whether `fc` has the sign of the value at `a`, so that a point where the function is `fc`
    /// replaces `a`.
    #[inline]
    pub(crate) fn on_the_side_of_a(&self, fc: f64) -> bool {
        fc.signum() == self.fa.signum()
    }

    /// Narrows the bracket to `c`, where the function is `fc`: `c` replaces `a` when `replaces_a`
    /// (the caller's sign test, such as [`Bracket::on_the_side_of_a`]), else `b`.
    #[inline]
    pub(crate) fn narrow(&mut self, c: f64, fc: f64, replaces_a: bool) {
        if replaces_a {
            self.a = c;
            self.fa = fc;
            if self.side == 1 {
                self.fb *= 0.5;
            }
            self.side = 1;
        } else {
            self.b = c;
            self.fb = fc;
            if self.side == -1 {
                self.fa *= 0.5;
            }
            self.side = -1;
        }
    }

    /// The bracket's midpoint.
    #[inline]
    pub(crate) fn midpoint(&self) -> f64 {
        0.5 * (self.a + self.b)
    }
}
