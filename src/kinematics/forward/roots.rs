//! Real roots of a real polynomial for the forward kinematics' hidden-leg polynomial
//! (docs/model.md §10; [`super::general`], module notes step 3): [`real_roots`] takes the
//! certified Laguerre roots of [`super::laguerre`] (every root by Laguerre's method with
//! deflation, proven complete by Braess–Hadeler inclusion discs) and, where that certificate
//! fails (close or multiple roots), the Rolle isolation below ([`rolle_roots`]).
//!
//! # Method of the fallback
//! Between two consecutive real roots of p' the polynomial p is monotone, so it has at most one
//! root there, and has one exactly when its values at the two ends differ in sign. The real
//! roots of p' come the same way from those of p'', and so on down to p^(n−1), which is linear.
//! With q_n = p and q_{d−1} = q_d' / d (degree d, the same roots as p^(n−d)), the roots of q_d
//! are found for d = 1, 2, …, n, each level's roots being the interval ends ("knots") of the
//! next, the outermost ends ±B with B a bound on every root's modulus (Fujiwara's bound on p;
//! by the Gauss–Lucas theorem it bounds the roots of every derivative too). Each bracketed root
//! is found by Laguerre's method (cubic, with q, q', q'' from the ladder) safeguarded by
//! bisection (it never leaves the bracket; [`Search::step`]); the
//! two outer intervals are first narrowed by probing outwards from their knot
//! ([`outer_search`]), as the bound is often far beyond the outermost root; the searches of
//! one level then run side by side, a step each in turn ([`Search`]), so that the processor
//! overlaps their Horner chains.
//!
//! A real root of p is therefore missed only when round-off moves a knot across a root, which
//! needs a root of p within round-off of a critical point: a (nearly) double root. Those show as
//! a critical point c where p keeps its sign and the quadratic model
//! p(c) + ½ p''(c) (t − c)² has the complex roots c ± iy with y small: such c are reported as
//! candidates too, when the caller's test `near(c, y)` accepts them (the companion
//! eigenvalues split a double root into such a pair: the caller keeps the same criterion).
//!
//! Data flow: coefficients a_0 … a_n (increasing powers, a_n ≠ 0, n ≤ [`MAX_DEGREE`]) =>
//! the certified roots, or the derivative ladder q_1 … q_n => the sorted real roots of p, then
//! the near-real candidates. Real arithmetic only here. Cost at n = 16 on the forward
//! kinematics' polynomials of the `tsai-3rps` bench trajectory (14 real roots of 16 on average;
//! callgrind, per call): ≈ 23 000 instructions with the certified Laguerre roots (≈ 20 500;
//! the ≈ 2 % of polynomials whose certificate fails fall back), against ≈ 142 000 for Rolle isolation alone (≈ 130 brackets) and
//! ≈ 260 000 for the balanced companion matrix's Francis QR.

/// Largest degree handled (the forward kinematics' 16).
pub const MAX_DEGREE: usize = 16;
/// A bracketed root t is refined until the bracket is below this × |t| + [`ROOT_ATOL`] …
pub const ROOT_RTOL: f64 = 4.0 * f64::EPSILON;
/// … or a Newton step is below this × |t| + [`ROOT_ATOL`] (quadratic convergence: the error
/// left is of the order of its square).
pub const NEWTON_RTOL: f64 = 1e-9;
/// Absolute part of the stopping tests (t = tan(ψ/2): 2e-16 rad in the angle near t = 0).
pub const ROOT_ATOL: f64 = 1e-16;
/// Safeguarded Newton: at most this many iterations per root (bisection alone needs ≈ 60 to
/// shrink a bracket of 10³ to round-off).
pub const ROOT_ITER: usize = 120;

/// Coefficients c (increasing powers) and x => q(x), by Horner's rule on the even and the odd
/// part in x² (q = E(x²) + x O(x²)): two independent chains of half the length, since a
/// single Horner chain is bound by the latency of its multiply–add pairs.
#[inline]
fn value(c: &[f64], x: f64) -> f64 {
    let y = x * x;
    let pairs = c.chunks_exact(2);
    let mut e = match pairs.remainder() {
        [top] => *top,
        _ => 0.0,
    };
    let mut o = 0.0;
    for pr in pairs.rev() {
        e = e * y + pr[0];
        o = o * y + pr[1];
    }
    e + x * o
}

/// The ladder's level d (coefficients c) and the two below (dc, ddc: q_d' = d·q_{d−1},
/// q_d'' = d (d − 1)·q_{d−2}) at x => (q_d(x), q_d'(x), q_d''(x)): three independent [`value`]
/// evaluations.
#[inline]
fn value_slope_curvature(c: &[f64], dc: &[f64], ddc: &[f64], x: f64) -> (f64, f64, f64) {
    let d = (c.len() - 1) as f64;
    (value(c, x), d * value(dc, x), d * (d - 1.0) * value(ddc, x))
}

/// Fujiwara's bound 2 max(|a_{n−1}/a_n|, |a_{n−2}/a_n|^{1/2}, …, |a_0/(2a_n)|^{1/n}) on the
/// moduli of the roots, enlarged by 1 % so that p(±B) ≠ 0. a (degree n ≥ 1) => B, m-free.
fn root_bound(a: &[f64]) -> f64 {
    let n = a.len() - 1;
    let lead = a[n].abs();
    let mut m = 0.0f64;
    for k in 1..=n {
        let mut r = a[n - k].abs() / lead;
        if k == n {
            r *= 0.5;
        }
        if r > 0.0 {
            m = m.max(r.powf(1.0 / k as f64));
        }
    }
    // Only the zero polynomial's lower terms give m = 0: every root is 0.
    2.02 * m.max(f64::MIN_POSITIVE)
}

/// A search for the root of q in a bracket (a, b) where q(a) = fa and q(b) = fb have
/// opposite signs and q is monotone, advanced one step at a time ([`Search::step`]) so that the
/// searches of one level run side by side: their Horner chains are independent, and the
/// processor overlaps them. Newton from `x0` (inside the bracket; the midpoint otherwise), a
/// bisection step instead whenever Newton would leave the bracket or does not halve the step
/// (Numerical Recipes `rtsafe`); done after a Newton step below [`NEWTON_RTOL`] (the error is
/// then of its square), after a Newton step h following one of h0 ≥ 2h whose predicted error
/// K h² ≈ h³/h0² (K = q''/(2q') estimated from the two steps) is below [`ROOT_RTOL`] × |t|, or
/// once the bracket is below [`ROOT_RTOL`] (plus [`ROOT_ATOL`] each).
#[derive(Debug, Clone, Copy, Default)]
struct Search {
    /// Bracket ends with q(lo) < 0 < q(hi).
    lo: f64,
    hi: f64,
    /// Current iterate.
    x: f64,
    /// Last and previous step.
    dx: f64,
    dx_old: f64,
    /// |last step| when it was a Newton step, else ∞ (the quadratic-convergence estimate).
    newton_prev: f64,
    /// Converged (or an exact root).
    done: bool,
}

impl Search {
    /// (a, b, q(a), start) => the search (module notes).
    fn new(a: f64, b: f64, fa: f64, x0: f64) -> Self {
        let (lo, hi) = if fa < 0.0 { (a, b) } else { (b, a) };
        let x = if x0 > a.min(b) && x0 < a.max(b) {
            x0
        } else {
            0.5 * (a + b)
        };
        let w = (b - a).abs();
        Search {
            lo,
            hi,
            x,
            dx: w,
            dx_old: w,
            newton_prev: f64::INFINITY,
            done: false,
        }
    }

    /// An exact root x: a finished search.
    fn exact(x: f64) -> Self {
        Search {
            x,
            done: true,
            ..Search::default()
        }
    }

    /// One safeguarded Laguerre step on q of degree d (coefficients c; q' = d·q_{d−1} from dc,
    /// q'' = d (d − 1)·q_{d−2} from ddc): with G = q'/q and H = G² − q''/q the step is
    /// d / (G + sign(G) √((d − 1)(d H − G²))), in Newton's direction and, for a polynomial whose
    /// roots are all real, never beyond the nearest root that way (the bracket's root: q is
    /// monotone in the bracket), with cubic convergence and no slow start far from the roots
    /// (Newton's (1 − 1/d) contraction there). The bracket safeguard and the tests are those
    /// of Newton; a negative discriminant (possible when q has complex roots) gives the Newton
    /// step.
    #[inline]
    fn step(&mut self, c: &[f64], dc: &[f64], ddc: &[f64]) {
        let x = self.x;
        let (f, df, ddf) = value_slope_curvature(c, dc, ddc, x);
        if f == 0.0 {
            self.done = true;
            return;
        }
        // With D = (d − 1)(d (q'² − q q'') − q'²) = q² (d − 1)(d H − G²), the step is
        // d q / (q' + sign(q') √D): a Newton step f/df' with df' = (q' + sign(q') √D)/d, formed
        // without the divisions by q (one square root on the latency chain, not three divisions).
        let deg = (c.len() - 1) as f64;
        let disc = (deg - 1.0) * (deg * (df * df - f * ddf) - df * df);
        let df = if disc >= 0.0 {
            (df + disc.sqrt().copysign(df)) / deg
        } else {
            df
        };
        if f < 0.0 {
            self.lo = x;
        } else {
            self.hi = x;
        }
        let outside = ((x - self.hi) * df - f) * ((x - self.lo) * df - f) >= 0.0;
        let slow = (2.0 * f).abs() > (self.dx_old * df).abs();
        self.dx_old = self.dx;
        if outside || slow {
            self.dx = 0.5 * (self.hi - self.lo);
            self.x = self.lo + self.dx;
            self.done = self.dx.abs() <= ROOT_RTOL * self.x.abs() + ROOT_ATOL;
            self.newton_prev = f64::INFINITY;
        } else {
            self.dx = f / df;
            self.x = x - self.dx;
            let (h, h0) = (self.dx.abs(), self.newton_prev);
            // Two Newton steps in a row, the second at most half the first: the error left
            // is ≈ K h² with K ≈ h/h0² (module notes), so h³/h0² at round-off is converged.
            let quadratic =
                h0.is_finite() && h <= 0.5 * h0 && h * h * h <= ROOT_RTOL * self.x.abs() * h0 * h0;
            self.done = h <= NEWTON_RTOL * self.x.abs() + ROOT_ATOL || quadratic;
            self.newton_prev = h;
        }
    }
}

/// The regula falsi point of the bracket (a, b) with q(a) = fa, q(b) = fb.
fn secant(a: f64, b: f64, fa: f64, fb: f64) -> f64 {
    a - fa * (b - a) / (fb - fa)
}

/// The outer interval (knot, end) of a level, end = ±B, where q is monotone and q(knot) = fk,
/// q(end) = fe: probes knot + 2^i h, h = `step` (towards end), until q changes sign from fk,
/// which gives a bracket of ratio 2 around the root (the outer root typically lies within a
/// knot spacing, much nearer than the bound). => the search for the root in that bracket, or
/// None when q keeps its sign (no root out there).
fn outer_search(c: &[f64], knot: f64, end: f64, fk: f64, fe: f64, step: f64) -> Option<Search> {
    if !(fk * fe < 0.0) {
        return None;
    }
    let (mut xa, mut fa) = (knot, fk);
    let mut h = step.abs().copysign(end - knot);
    loop {
        let x = knot + h;
        if !((x - end) * h < 0.0) {
            return Some(Search::new(xa, end, fa, secant(xa, end, fa, fe)));
        }
        let f = value(c, x);
        if f * fk <= 0.0 {
            if f == 0.0 {
                return Some(Search::exact(x));
            }
            return Some(Search::new(xa, x, fa, secant(xa, x, fa, f)));
        }
        (xa, fa) = (x, f);
        h *= 2.0;
    }
}

/// Real roots and near-real candidates of p: first the certified Laguerre roots
/// ([`super::laguerre::certified_roots`]: the real roots, then the real parts x of the non-real
/// pairs x ± iy, y > 0, that `near(x, y)` accepts, as for the companion eigenvalues), and
/// where that certificate fails (close or multiple roots) Rolle isolation ([`rolle_roots`]).
/// Arguments and result as [`rolle_roots`].
pub fn real_roots(
    a: &[f64],
    near: impl Fn(f64, f64) -> bool,
    out: &mut [f64; MAX_DEGREE],
) -> Option<usize> {
    if let Some(r) = super::laguerre::certified_roots(a) {
        out[..r.n_real].copy_from_slice(&r.real[..r.n_real]);
        let mut k = r.n_real;
        for z in &r.pairs[..r.n_pairs] {
            if near(z.re, z.im) {
                out[k] = z.re;
                k += 1;
            }
        }
        return Some(k);
    }
    rolle_roots(a, near, out)
}

/// Real roots and near-real candidates of p by Rolle isolation (module notes).
///
/// a: coefficients a_0 … a_n in increasing powers, 1 ≤ n ≤ [`MAX_DEGREE`], a_n ≠ 0, all finite.
/// near(c, y): whether a critical point c of p, where p keeps its sign, with the quadratic
/// model's roots c ± iy (y > 0), is to be a candidate. => the number k of values written to
/// out: first the real roots of p in increasing order (a root at a critical point, exactly
/// zero there, once), then the accepted critical points. None when the data are out of range
/// or p overflows at the bound (the caller falls back to another method).
pub fn rolle_roots(
    a: &[f64],
    near: impl Fn(f64, f64) -> bool,
    out: &mut [f64; MAX_DEGREE],
) -> Option<usize> {
    let n = a.len().checked_sub(1)?;
    if n == 0 || n > MAX_DEGREE || a[n] == 0.0 || !a.iter().all(|v| v.is_finite()) {
        return None;
    }
    // The derivative ladder: q[d] has degree d; q[n] = p, q[d − 1] = q[d]' / d.
    let mut q = [[0.0f64; MAX_DEGREE + 1]; MAX_DEGREE + 1];
    q[n][..=n].copy_from_slice(a);
    for d in (0..n).rev() {
        let (lower, upper) = q.split_at_mut(d + 1);
        let inv = 1.0 / (d + 1) as f64;
        for (j, v) in lower[d][..=d].iter_mut().enumerate() {
            *v = (j + 1) as f64 * upper[0][j + 1] * inv;
        }
    }
    let b = root_bound(a);
    // Level 1 (linear): its one root.
    let mut roots = [0.0f64; MAX_DEGREE];
    roots[0] = -q[1][0] / q[1][1];
    let mut nr = 1;
    let mut knots = [0.0f64; MAX_DEGREE];
    for d in 2..=n {
        let nk = nr;
        knots[..nk].copy_from_slice(&roots[..nk]);
        nr = 0;
        let c = &q[d][..=d];
        let dc = &q[d - 1][..d];
        let ddc = &q[d - 2][..d - 1];
        let (f_left, f_right) = (value(c, -b), value(c, b));
        if !f_left.is_finite() || !f_right.is_finite() {
            return None;
        }
        // The outer intervals are probed outwards from their knot in steps of the knots'
        // mean spacing (or of max(|knot|, 1) for a single knot).
        let step = if nk > 1 {
            (knots[nk - 1] - knots[0]) / (nk - 1) as f64
        } else {
            knots[0].abs().max(1.0)
        };
        let fk0 = value(c, knots[0]);
        // The level's searches, in the order of their roots.
        let mut search = [Search::default(); MAX_DEGREE];
        if let Some(s) = outer_search(c, knots[0], -b, fk0, f_left, step) {
            search[nr] = s;
            nr += 1;
        }
        let (mut xa, mut fa) = (knots[0], fk0);
        for i in 1..=nk {
            if fa == 0.0 {
                // A multiple root exactly at a critical point.
                search[nr] = Search::exact(xa);
                nr += 1;
            }
            if i == nk {
                break;
            }
            let (xb, fb) = (knots[i], value(c, knots[i]));
            if fa * fb < 0.0 {
                search[nr] = Search::new(xa, xb, fa, secant(xa, xb, fa, fb));
                nr += 1;
            }
            (xa, fa) = (xb, fb);
        }
        if let Some(s) = outer_search(c, xa, b, fa, f_right, step) {
            search[nr] = s;
            nr += 1;
        }
        // All searches of the level a step at a time, side by side.
        for _ in 0..ROOT_ITER {
            let mut running = false;
            for s in search[..nr].iter_mut().filter(|s| !s.done) {
                s.step(c, dc, ddc);
                running = true;
            }
            if !running {
                break;
            }
        }
        for (r, s) in roots.iter_mut().zip(&search[..nr]) {
            *r = s.x;
        }
        if d == n {
            // Critical points where p keeps its sign: near-real pairs c ± iy with
            // y² = 2 p(c) / p''(c), p'' = n q[n−1]'.
            out[..nr].copy_from_slice(&roots[..nr]);
            let mut k = nr;
            let ddc = &q[n - 2][..n - 1];
            for &x in &knots[..nk] {
                let f = value(c, x);
                // p'' = n q_{n−1}' = n (n − 1) q_{n−2}.
                let curv = (n * (n - 1)) as f64 * value(ddc, x);
                let ratio = 2.0 * f / curv;
                if f != 0.0 && ratio > 0.0 && k < MAX_DEGREE && near(x, ratio.sqrt()) {
                    out[k] = x;
                    k += 1;
                }
            }
            return Some(k);
        }
    }
    // n == 1.
    out[0] = roots[0];
    Some(1)
}

#[cfg(test)]
mod tests {
    use super::super::test_polys::{self, test_rng};
    use super::*;

    /// Coefficients of lead · Π (t − r_k) in increasing powers.
    fn from_roots(lead: f64, r: &[f64]) -> Vec<f64> {
        test_polys::from_roots(lead, r, &[])
    }

    #[test]
    fn wilkinson_sixteen_and_low_degrees() {
        let r: Vec<f64> = (1..=16).map(|k| k as f64).collect();
        let mut out = [0.0; MAX_DEGREE];
        let k = real_roots(&from_roots(1.0, &r), |_, _| false, &mut out).unwrap();
        assert_eq!(k, 16);
        for (i, v) in out.iter().enumerate() {
            assert!((v - (i + 1) as f64).abs() < 1e-3, "{out:?}");
        }
        // t² + 1: no real root, its critical point 0 with the pair ±i (y = 1).
        let k = real_roots(&[1.0, 0.0, 1.0], |c, y| y > 0.5 && c == 0.0, &mut out).unwrap();
        assert_eq!((k, out[0]), (1, 0.0));
        assert_eq!(
            real_roots(&[1.0, 0.0, 1.0], |_, y| y < 0.5, &mut out),
            Some(0)
        );
        // Linear, and a double root exactly at a critical point (reported once).
        assert_eq!(real_roots(&[-3.0, 2.0], |_, _| true, &mut out), Some(1));
        assert_eq!(out[0], 1.5);
        assert_eq!(
            real_roots(&from_roots(2.0, &[1.0, 1.0]), |_, _| true, &mut out),
            Some(1)
        );
        assert_eq!(out[0], 1.0);
        // Bad data.
        assert_eq!(real_roots(&[1.0, 0.0], |_, _| true, &mut out), None);
        assert_eq!(
            real_roots(&[1.0, f64::NAN, 1.0], |_, _| true, &mut out),
            None
        );
        assert_eq!(real_roots(&[1.0], |_, _| true, &mut out), None);
    }

    /// Random polynomials of degree 16 with known roots: 0 to 16 real ones over four decades of
    /// magnitude (at least 1e-3 apart relative), complex pairs near (Im ≥ 0.05) and far from
    /// the axis. Every real root is found once, each a root to round-off
    /// (backward error) and within 1e-6 of the true one, and nothing else: by [`real_roots`]
    /// (mostly the certified Laguerre roots) and by [`rolle_roots`] alone.
    #[test]
    fn random_known_roots() {
        let mut rnd = test_rng(0x9e37_79b9_7f4a_7c15);
        for case in 0..2000 {
            let n_real = 2 * (case % 9);
            // Well separated real roots only (the well-conditioned case).
            let real = test_polys::separated_real_roots(&mut rnd, n_real);
            let lead = 1.0 + rnd();
            // Complex pairs x ± iy near and far from the axis.
            let pairs: Vec<(f64, f64)> = (0..(16 - real.len()) / 2)
                .map(|_| ((rnd() - 0.5) * 20.0, 0.05 + 5.0 * rnd()))
                .collect();
            let p = test_polys::from_roots(lead, &real, &pairs);
            assert_eq!(p.len(), 17);
            for rolle in [false, true] {
                let mut out = [0.0; MAX_DEGREE];
                let k = if rolle {
                    rolle_roots(&p, |_, _| false, &mut out).unwrap()
                } else {
                    real_roots(&p, |_, _| false, &mut out).unwrap()
                };
                assert_eq!(k, real.len(), "case {case}: {:?} vs {real:?}", &out[..k]);
                for (got, want) in out[..k].iter().zip(&real) {
                    // The coefficients' own rounding moves these roots by up to ~1e-9 relative.
                    assert!(
                        (got - want).abs() <= 1e-6 * want.abs().max(1.0),
                        "case {case}: {got} vs {want}"
                    );
                    // Backward error: a root of p to round-off.
                    let size = p.iter().rev().fold(0.0, |acc, c| acc * got.abs() + c.abs());
                    assert!(value(&p, *got).abs() <= 1e-13 * size, "case {case}: {got}");
                }
            }
        }
    }
}
