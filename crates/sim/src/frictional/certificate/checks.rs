//! The exact checks of one piece of a mode's cone: a dual twist's Farkas conditions, the turn about a
//! contact, and the floating-point proposals of duals that the checks then decide (see the parent
//! module's steps 2 and 3).

use super::*;

impl Data {
    /// The Farkas conditions of the dual twist `y0 − a d` at the extreme rays `rays` (exact):
    /// - `(y0 − a d) · g >= 0` for every force generator `g` (linear in `d`, so at the rays);
    /// - in a pivot mode `v_k(y0) = 0` and `a = 0`, so that the still foot's force does no work on `y`;
    /// - `f(P) = v_P(y0) · v_P(d) <= 0` on the support (linear in `d`); the term `−a |v_P(d)|²` of
    ///   `v_P(y) · v_P(d)` is never positive, and with `a > 0` it makes `y · ∇D(q) <= −a D(q) < 0`
    ///   (for `a = 0`, `f` must not vanish on the support).
    pub(super) fn dual_holds(
        &self,
        modes: &[ContactMode],
        pivot: Option<usize>,
        rays: &[Exact3],
        y0: &Twist,
        a: f64,
    ) -> bool {
        if !(a >= 0.0 && a.is_finite() && y0.iter().all(|v| v.is_finite())) {
            return false;
        }
        // In a pivot mode the still foot's force does no work on `y0` (`v_k(y0) = 0`), but it could on
        // `−a d`: the mode's relaxed rows leave `v_k(d)` small, not zero.
        if pivot.is_some() && a != 0.0 {
            return false;
        }
        let (y0, a) = (exact3(y0), Exact::from_f64(a));
        if let (Some(k), Region::Feet(feet)) = (pivot, &self.region) {
            let v = velocity(&y0, &feet[k]);
            if !v[0].is_zero() || !v[1].is_zero() {
                return false;
            }
        }
        if !a.is_zero() && !self.dissipates(pivot) {
            return false;
        }
        let generators = self.generators(modes);
        rays.iter().all(|d| {
            let y = combine(&y0, &Exact::from_f64(1.0), d, &a.neg());
            generators.iter().all(|g| dot(&y, g).signum() >= 0) && self.opposes(pivot, &y0, d, a.is_zero())
        })
    }

    /// The conditions of [`Cover::Turn`] at the extreme rays `rays` (exact). With `y = y_w ρ_c` the
    /// rotation about `c`, `y · ∇D(q) = y_w M_c(q)`, the floor's moment about `c`, and at a twist
    /// turning at `omega` whose point `c` moves at `v_c`, with `ρ = |v_c| / |omega|`:
    /// - the integrand `(P − c) × v̂_P` of `M_c / omega`'s sign is negative only within `ρ` of `c`
    ///   (at most `π ρ³` in all), and at least `|P − c| / 3` beyond `2ρ`;
    /// - so `|M_c| > 0` with `omega`'s sign when `I_c / 3 > (16π/9 + π) ρ³`, where
    ///   `I_c = ∫ |P − c| dA >= A |c|` (Jensen, the centroid at the origin): `A |c| > (25π/3) ρ³`.
    ///
    /// `ρ` over a piece is at most its largest value at a ray (a mediant), so the conditions are:
    /// every force generator `g` has `y · g >= 0`, and at every ray `y_w omega < 0` and
    /// `A² |c|² omega⁶ > (25π/3)² |v_c|⁶`, compared after multiplying through by `y_w⁶`.
    pub(super) fn turn_holds(&self, modes: &[ContactMode], rays: &[Exact3], i: usize, negate: bool) -> bool {
        let area = match &self.region {
            Region::Feet(_) => return false,
            // The f64 nearest π is below it.
            Region::Disc(r) => Exact::from_f64(std::f64::consts::PI).mul(&r.mul(r)),
            Region::Polygon(v) => {
                let twice = (0..v.len()).fold(Exact::zero(), |acc, k| {
                    let (a, b) = (&v[k], &v[(k + 1) % v.len()]);
                    acc.add(&a[0].mul(&b[1]).sub(&a[1].mul(&b[0])))
                });
                twice.mul(&Exact::from_f64(0.5))
            }
        };
        if area.signum() <= 0 {
            return false;
        }
        let c = &self.contacts[i];
        let y = cross(&c.an, &c.at);
        let y = if negate { neg3(&y) } else { y };
        if y[2].is_zero() || self.generators(modes).iter().any(|g| dot(&y, g).signum() < 0) {
            return false;
        }
        // 25π/3 < 26.18.
        let k2 = Exact::from_f64(26.18).mul(&Exact::from_f64(26.18));
        let square = |a: &Exact| a.mul(a);
        let cube = |a: &Exact| a.mul(a).mul(a);
        let c2 = square(&y[0]).add(&square(&y[1]));
        let lhs_factor = square(&area).mul(&c2).mul(&square(&square(&y[2])));
        rays.iter().all(|d| {
            let w = [y[2].mul(&d[0]).sub(&d[2].mul(&y[0])), y[2].mul(&d[1]).sub(&d[2].mul(&y[1]))];
            let w2 = square(&w[0]).add(&square(&w[1]));
            y[2].mul(&d[2]).signum() < 0 && lhs_factor.mul(&cube(&square(&d[2]))).sub(&k2.mul(&cube(&w2))).signum() > 0
        })
    }

    /// Whether `D(q) > 0` at every admissible twist `q != 0` of a mode: always under uniform pressure;
    /// on feet when two feet stand apart (one of them the still foot, in a pivot mode).
    pub(super) fn dissipates(&self, pivot: Option<usize>) -> bool {
        match &self.region {
            Region::Feet(feet) => {
                let apart = |a: &[Exact; 2], b: &[Exact; 2]| !a[0].sub(&b[0]).is_zero() || !a[1].sub(&b[1]).is_zero();
                match pivot {
                    Some(k) => feet.iter().any(|f| apart(f, &feet[k])),
                    None => feet.iter().any(|f| apart(f, &feet[0])),
                }
            }
            _ => true,
        }
    }

    /// Whether `f(P) = v_P(y) · v_P(d)` is `<= 0` over the support (and, when `strict`, not
    /// identically zero there).
    pub(super) fn opposes(&self, pivot: Option<usize>, y: &Exact3, d: &Exact3, strict: bool) -> bool {
        let alpha = y[0].mul(&d[0]).add(&y[1].mul(&d[1]));
        let beta = [y[1].mul(&d[2]).add(&y[2].mul(&d[1])), y[0].mul(&d[2]).add(&y[2].mul(&d[0])).neg()];
        let gamma = y[2].mul(&d[2]);
        let affine = |p: &[Exact; 2]| alpha.add(&beta[0].mul(&p[0])).add(&beta[1].mul(&p[1]));
        let at = |p: &[Exact; 2]| affine(p).add(&gamma.mul(&p[0].mul(&p[0]).add(&p[1].mul(&p[1]))));
        let beta2 = beta[0].mul(&beta[0]).add(&beta[1].mul(&beta[1]));
        // A concave f is at most its unconstrained maximum α − |β|²/4γ: <= 0 when 4γα − |β|² >= 0.
        let concave_peak = || {
            let four = Exact::from_f64(4.0);
            gamma.signum() < 0 && four.mul(&gamma).mul(&alpha).sub(&beta2).signum() >= 0
        };
        let vanishes = alpha.is_zero() && beta[0].is_zero() && beta[1].is_zero() && gamma.is_zero();
        let nonzero = !strict || !vanishes;
        match &self.region {
            Region::Feet(feet) => {
                let values: Vec<i32> =
                    feet.iter().enumerate().filter(|(k, _)| Some(*k) != pivot).map(|(_, p)| at(p).signum()).collect();
                values.iter().all(|&s| s <= 0) && (!strict || values.contains(&-1))
            }
            Region::Polygon(vertices) => {
                nonzero
                    && if gamma.signum() >= 0 {
                        vertices.iter().all(|v| at(v).signum() <= 0)
                    } else {
                        concave_peak() || vertices.iter().all(|v| affine(v).signum() <= 0)
                    }
            }
            Region::Disc(r) => {
                let r2 = r.mul(r);
                // a + R|β| <= 0, by squares.
                let rim = |a: &Exact| a.signum() <= 0 && a.mul(a).sub(&r2.mul(&beta2)).signum() >= 0;
                nonzero
                    && if gamma.signum() >= 0 {
                        rim(&alpha.add(&gamma.mul(&r2)))
                    } else {
                        concave_peak() || rim(&alpha)
                    }
            }
        }
    }

    /// Dual twists worth checking at a piece with extreme rays `rays` (a float search: the exact
    /// check decides).
    pub(super) fn dual_candidates(
        &self,
        modes: &[ContactMode],
        pivot: Option<usize>,
        rays: &[Exact3],
    ) -> Vec<(Twist, f64)> {
        if let (Some(k), Region::Feet(feet)) = (pivot, &self.region) {
            // Turning about the still foot: v_k(y) = (r_y − r_y, −r_x + r_x) = 0 exactly.
            let (x, y) = (feet[k][0].to_f64(), feet[k][1].to_f64());
            let turn = Twist::new(y, -x, 1.0);
            return self.scaled(modes, rays, [Twist::zeros(), turn, -turn]);
        }
        let directions: Vec<Twist> = rays.iter().map(|r| approx3(r).normalize()).collect();
        // Constraints n · y >= 0 of the search.
        let mut constraints: Vec<Twist> = self.generators(modes).iter().map(approx3).collect();
        for d in &directions {
            for p in &self.samples {
                let v = Vec2::new(d.x - d.z * p.y, d.y + d.z * p.x);
                constraints.push(-Twist::new(v.x, v.y, p.x * v.y - p.y * v.x));
            }
        }
        let unit: Vec<Twist> = constraints.iter().filter(|n| n.norm() > 0.0).map(|n| n.normalize()).collect();
        let mut rays_of_y: Vec<Twist> = Vec::new();
        for a in 0..unit.len() {
            for b in a + 1..unit.len() {
                let c = unit[a].cross(&unit[b]);
                if c.norm() < 1e-12 {
                    continue;
                }
                let c = c.normalize();
                for r in [c, -c] {
                    if unit.iter().all(|n| n.dot(&r) >= -1e-12) && rays_of_y.iter().all(|q| q.dot(&r) < 1.0 - 1e-12) {
                        rays_of_y.push(r);
                    }
                }
            }
        }
        let mut out = vec![Twist::zeros()];
        if !rays_of_y.is_empty() {
            out.push(rays_of_y.iter().sum::<Twist>());
        }
        out.extend(rays_of_y.iter().take(8));
        out.push(-directions.iter().sum::<Twist>());
        self.scaled(modes, rays, out)
    }

    /// Each candidate `ŷ` as the pair `(t ŷ, 1)` with `t` large enough that `(t ŷ − d) · g >= 0`
    /// wherever `ŷ · g > 0` (the power term `−d` then helps), and as `(ŷ, 0)`; `(0, 1)` is the power
    /// argument alone: no generator does positive work on any admissible direction.
    pub(super) fn scaled(
        &self,
        modes: &[ContactMode],
        rays: &[Exact3],
        candidates: impl IntoIterator<Item = Twist>,
    ) -> Vec<(Twist, f64)> {
        let generators: Vec<Twist> = self.generators(modes).iter().map(approx3).collect();
        let directions: Vec<Twist> = rays.iter().map(approx3).collect();
        let mut out = Vec::new();
        for y in candidates {
            if !y.iter().all(|v| v.is_finite()) {
                continue;
            }
            let mut t: f64 = 0.0;
            for g in &generators {
                let yg = y.dot(g);
                for d in &directions {
                    let dg = d.dot(g);
                    if dg > 0.0 && yg > 0.0 {
                        t = t.max(dg / yg);
                    }
                }
            }
            if t.is_finite() {
                out.push((y * (2.0 * t).max(1.0), 1.0));
            }
            if y.norm() > 0.0 {
                out.push((y, 0.0));
            }
        }
        out
    }
}
