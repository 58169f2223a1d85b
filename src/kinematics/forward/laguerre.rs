//! Every root of a real polynomial by Laguerre's method with deflation, certified by inclusion
//! discs: the fast path of the forward kinematics' root finding ([`super::roots::real_roots`],
//! docs/model.md §10), which falls back to Rolle isolation whenever the certificate fails.
//!
//! # Method
//! 1. **Laguerre with deflation** (Numerical Recipes `zroots`): from t = 0, then from the root
//!    found last, Laguerre's iteration on the monic working polynomial w converges (cubically,
//!    and from almost any start) to a nearby root, in real arithmetic while it stays real (its
//!    discriminant is ≥ 0 whenever every root is real), in complex arithmetic once it does not;
//!    a root with |Im z| ≤ [`REAL_SNAP`]·|z| is
//!    taken as real and divided out as (t − x), any other with its conjugate as
//!    (t² − 2 Re z t + |z|²), so that w stays real. The last one or two roots come from the
//!    linear or quadratic factor left.
//! 2. **Polish** on the original p: Newton steps (real ones for the real roots, complex ones for
//!    the pairs), which removes the deflation's error.
//! 3. **Certificate** (Braess & Hadeler 1973): for a monic p of degree n and distinct
//!    approximations z_1 … z_n, p(t)/Π(t − z_j) = 1 + Σ_i W_i/(t − z_i) with
//!    W_i = p(z_i)/Π_{j≠i}(z_i − z_j); at a zero t, 1 ≤ Σ |W_i|/|t − z_i|, so every zero lies in
//!    a disc D_i = {|t − z_i| ≤ n|W_i|}, and (by the homotopy p_s = q + s(p − q), q = Π(t − z_j),
//!    whose zeros stay in the same discs) a union of m discs disjoint from the others holds
//!    exactly m zeros. Here |p(z_i)| is enlarged by its rounding bound 8nε Σ|a_k||z_i|^k. When
//!    the n discs are pairwise disjoint, each holds exactly one zero: a disc centred on the
//!    real axis a real one (the conjugate of a non-real zero would be in the same disc), the
//!    disc of z with Im z > 0 a non-real one (it is disjoint from that of z̄). So the real
//!    roots of p are exactly the real approximations, each within its radius, and none is
//!    missed. The radii of the real roots must also be below [`CERT_RTOL`]·(1 + |x|) (an accurate
//!    root for the back-substitution). Otherwise (close or multiple roots, a Laguerre iteration that does not
//!    settle) the result is None and the caller isolates by Rolle's theorem.
//!
//! Data flow: coefficients a_0 … a_n (increasing powers, a_n ≠ 0, finite, 1 ≤ n ≤
//! [`MAX_DEGREE`]) => [`Roots`]: the real roots sorted, and one of each non-real pair (Im > 0),
//! or None. Real arithmetic on real data; stack only, no allocation.

use nalgebra::Complex;

type C = Complex<f64>;

/// Largest degree handled (the forward kinematics' 16).
pub const MAX_DEGREE: usize = 16;
/// Laguerre iterations allowed per root (a fractional step every 10th breaks limit cycles).
pub const LAGUERRE_ITER: usize = 80;
/// A Laguerre iteration has converged when its step is below this × |z| (the error left is of
/// the order of its cube; the polish on the original polynomial finishes the job).
pub const LAGUERRE_RTOL: f64 = 1e-7;
/// A root of the working polynomial with |Im z| ≤ this × |z| is divided out as a real root.
pub const REAL_SNAP: f64 = 1e-9;
/// Newton polish on the original polynomial: at most this many steps per root, …
pub const POLISH_ITER: usize = 4;
/// … done after a step below this × |z| (quadratic convergence: the error left is of the order
/// of its square).
pub const POLISH_RTOL: f64 = 1e-8;
/// The certificate also asks the inclusion radius of every real root x to be at most this ×
/// (1 + |x|) (an accurate root for the back-substitution; for the pairs, disjoint discs are
/// enough).
pub const CERT_RTOL: f64 = 1e-6;

/// The certified roots of a real polynomial (module notes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Roots {
    /// Real roots in increasing order (the first `n_real`).
    pub real: [f64; MAX_DEGREE],
    /// How many real roots.
    pub n_real: usize,
    /// One root of each non-real conjugate pair, Im > 0 (the first `n_pairs`).
    pub pairs: [C; MAX_DEGREE / 2],
    /// How many pairs.
    pub n_pairs: usize,
}

/// Principal square root of a complex number, without trigonometric calls.
#[inline]
fn csqrt(w: C) -> C {
    let r = (w.re * w.re + w.im * w.im).sqrt();
    if r == 0.0 {
        return C::new(0.0, 0.0);
    }
    let s = (0.5 * (r + w.re.abs())).sqrt();
    if w.re >= 0.0 {
        C::new(s, 0.5 * w.im / s)
    } else {
        C::new(0.5 * w.im.abs() / s, s.copysign(w.im))
    }
}

/// |z|² (no square root).
#[inline]
fn abs2(z: C) -> f64 {
    z.re * z.re + z.im * z.im
}

/// Real coefficients c (increasing powers, degree m ≥ 1) and a complex z => (p(z), p'(z),
/// p''(z)/2): Horner's rule, the three chains interleaved.
#[inline]
fn eval2(c: &[f64], z: C) -> (C, C, C) {
    let m = c.len() - 1;
    let mut b = C::new(c[m], 0.0);
    let mut d = C::new(0.0, 0.0);
    let mut f = C::new(0.0, 0.0);
    for &ck in c[..m].iter().rev() {
        f = z * f + d;
        d = z * d + b;
        b = z * b + ck;
    }
    (b, d, f)
}

/// The same at a real x => (p(x), p'(x), p''(x)/2).
#[inline]
fn eval2_real(c: &[f64], x: f64) -> (f64, f64, f64) {
    let m = c.len() - 1;
    let (mut b, mut d, mut f) = (c[m], 0.0, 0.0);
    for &ck in c[..m].iter().rev() {
        f = f * x + d;
        d = d * x + b;
        b = b * x + ck;
    }
    (b, d, f)
}

/// The fractions of the shortened steps (every 10th) that break Laguerre's rare limit cycles.
const FRAC: [f64; 8] = [0.5, 0.25, 0.75, 0.13, 0.38, 0.62, 0.88, 1.0];

/// Laguerre's iteration on the real polynomial c (degree m ≥ 2) from the real x: with
/// G = p'/p and H = G² − p''/p the step is m / (G ± √((m − 1)(mH − G²))), the sign giving the
/// larger denominator (Numerical Recipes `laguer`); every 10th step is shortened by a
/// fraction. It stays real while the discriminant is ≥ 0 (always, when every root is real),
/// in real arithmetic, and goes on in complex arithmetic ([`laguerre_complex`]) once it is
/// not. => the root, or None after [`LAGUERRE_ITER`] steps or on a non-finite value.
fn laguerre(c: &[f64], mut x: f64) -> Option<C> {
    let m = (c.len() - 1) as f64;
    for it in 1..=LAGUERRE_ITER {
        let (p, dp, hp) = eval2_real(c, x);
        if p == 0.0 {
            return Some(C::new(x, 0.0));
        }
        // (m − 1)² p'² − m (m − 1) p p'' = p² (m − 1)(mH − G²), p'' = 2 hp.
        let disc = (m - 1.0) * ((m - 1.0) * dp * dp - 2.0 * m * p * hp);
        if disc < 0.0 {
            return laguerre_complex(c, C::new(x, 0.0), it);
        }
        let den = dp + disc.sqrt().copysign(dp);
        let dx = if den != 0.0 {
            m * p / den
        } else {
            1.0 + x.abs()
        };
        let x1 = x - dx;
        if !x1.is_finite() {
            return None;
        }
        if dx.abs() <= LAGUERRE_RTOL * x1.abs() || x1 == x {
            return Some(C::new(x1, 0.0));
        }
        x = if it % 10 != 0 {
            x1
        } else {
            x - FRAC[(it / 10 - 1) % FRAC.len()] * dx
        };
    }
    None
}

/// [`laguerre`] in complex arithmetic from z, iterations from `first` on.
fn laguerre_complex(c: &[f64], mut z: C, first: usize) -> Option<C> {
    let m = (c.len() - 1) as f64;
    for it in first..=LAGUERRE_ITER {
        let (b, d, f) = eval2(c, z);
        let nb = abs2(b);
        if nb == 0.0 {
            return Some(z);
        }
        if !nb.is_finite() {
            return None;
        }
        let inv = b.conj() / nb;
        let g = d * inv;
        let g2 = g * g;
        let h = g2 - 2.0 * f * inv;
        let sq = csqrt((m - 1.0) * (m * h - g2));
        let (gp, gm) = (g + sq, g - sq);
        let (ap, am) = (abs2(gp), abs2(gm));
        let den = if ap >= am { gp } else { gm };
        let dx = if ap.max(am) > 0.0 {
            m * den.conj() / abs2(den)
        } else {
            let a = abs2(z).sqrt();
            let t = it as f64;
            C::new((1.0 + a) * t.cos(), (1.0 + a) * t.sin())
        };
        let z1 = z - dx;
        if !(z1.re.is_finite() && z1.im.is_finite()) {
            return None;
        }
        if abs2(dx) <= LAGUERRE_RTOL * LAGUERRE_RTOL * abs2(z1) || z1 == z {
            return Some(z1);
        }
        z = if it % 10 != 0 {
            z1
        } else {
            z - FRAC[(it / 10 - 1) % FRAC.len()] * dx
        };
    }
    None
}

/// w (degree m) divided by (t − x) in place => degree m − 1 (the remainder dropped).
fn deflate_linear(w: &mut [f64], m: usize, x: f64) {
    let mut carry = w[m];
    w[m] = 0.0;
    for k in (0..m).rev() {
        let next = w[k] + x * carry;
        w[k] = carry;
        carry = next;
    }
}

/// w (degree m ≥ 2) divided by (t² + bt + c) in place => degree m − 2 (the remainder dropped).
fn deflate_quadratic(w: &mut [f64], m: usize, b: f64, c: f64) {
    // Quotient q_k (k = m−2 … 0): q_k = w_{k+2} − b q_{k+1} − c q_{k+2}.
    let mut q = [0.0f64; MAX_DEGREE + 1];
    for k in (0..=m - 2).rev() {
        q[k] = w[k + 2] - b * q[k + 1] - c * q[k + 2];
    }
    w[..=m].copy_from_slice(&q[..=m]);
}

/// The roots of w_0 + w_1 t + w_2 t² (w_2 ≠ 0), the real ones by the cancellation-free formula:
/// => (two reals, or one complex root with Im > 0).
fn quadratic(w0: f64, w1: f64, w2: f64) -> Result<(f64, f64), C> {
    let b = w1 / w2;
    let c = w0 / w2;
    let disc = 0.25 * b * b - c;
    if disc >= 0.0 {
        let q = -0.5 * b - disc.sqrt().copysign(b);
        if q == 0.0 {
            return Ok((0.0, 0.0));
        }
        Ok((q, c / q))
    } else {
        Err(C::new(-0.5 * b, (-disc).sqrt()))
    }
}

/// Real coefficients a and complex z => (p(z), p'(z), Σ|a_k||z|^k).
#[inline]
fn eval_complex(a: &[f64], z: C) -> (C, C, f64) {
    let n = a.len() - 1;
    let az = abs2(z).sqrt();
    let (mut b, mut d, mut size) = (C::new(a[n], 0.0), C::new(0.0, 0.0), a[n].abs());
    for &ak in a[..n].iter().rev() {
        d = z * d + b;
        b = z * b + ak;
        size = size * az + ak.abs();
    }
    (b, d, size)
}

/// Real coefficients a and real x => (p(x), p'(x), Σ|a_k||x|^k).
#[inline]
fn eval_real(a: &[f64], x: f64) -> (f64, f64, f64) {
    let n = a.len() - 1;
    let ax = x.abs();
    let (mut b, mut d, mut size) = (a[n], 0.0, a[n].abs());
    for &ak in a[..n].iter().rev() {
        d = d * x + b;
        b = b * x + ak;
        size = size * ax + ak.abs();
    }
    (b, d, size)
}

/// Every root of p, certified (module notes). a: coefficients a_0 … a_n in increasing powers.
/// => the roots, or None when the data are out of range, an iteration fails, or the
/// certificate does not hold (the caller then uses another method).
pub fn certified_roots(a: &[f64]) -> Option<Roots> {
    let r = approximate_roots(a)?;
    certify(a, &r).then_some(r)
}

/// Steps 1–2 of the module notes: a => the polished approximations of every root, not yet
/// certified; None when the data are out of range or an iteration fails.
fn approximate_roots(a: &[f64]) -> Option<Roots> {
    let n = a.len().checked_sub(1)?;
    if n == 0 || n > MAX_DEGREE || a[n] == 0.0 || !a.iter().all(|v| v.is_finite()) {
        return None;
    }
    let mut out = Roots {
        real: [0.0; MAX_DEGREE],
        n_real: 0,
        pairs: [C::new(0.0, 0.0); MAX_DEGREE / 2],
        n_pairs: 0,
    };
    // 1. Laguerre with deflation on the monic working copy.
    let mut w = [0.0f64; MAX_DEGREE + 1];
    let inv = 1.0 / a[n];
    for (wk, ak) in w.iter_mut().zip(a) {
        *wk = ak * inv;
    }
    w[n] = 1.0;
    let mut m = n;
    let mut start = 0.0;
    while m > 2 {
        let z = laguerre(&w[..=m], start)?;
        start = z.re;
        if z.im.abs() <= REAL_SNAP * abs2(z).sqrt() {
            out.real[out.n_real] = z.re;
            out.n_real += 1;
            deflate_linear(&mut w, m, z.re);
            m -= 1;
        } else {
            let z = if z.im > 0.0 { z } else { z.conj() };
            out.pairs[out.n_pairs] = z;
            out.n_pairs += 1;
            deflate_quadratic(&mut w, m, -2.0 * z.re, abs2(z));
            m -= 2;
        }
    }
    match m {
        2 => match quadratic(w[0], w[1], w[2]) {
            Ok((x, y)) => {
                out.real[out.n_real] = x;
                out.real[out.n_real + 1] = y;
                out.n_real += 2;
            }
            Err(z) => {
                out.pairs[out.n_pairs] = z;
                out.n_pairs += 1;
            }
        },
        1 => {
            out.real[out.n_real] = -w[0] / w[1];
            out.n_real += 1;
        }
        _ => {}
    }
    // 2. Polish on the original polynomial.
    for x in out.real[..out.n_real].iter_mut() {
        for _ in 0..POLISH_ITER {
            let (p, dp, _) = eval_real(a, *x);
            if p == 0.0 || dp == 0.0 {
                break;
            }
            let dx = p / dp;
            *x -= dx;
            if !(dx.abs() > POLISH_RTOL * x.abs()) {
                break;
            }
        }
    }
    for z in out.pairs[..out.n_pairs].iter_mut() {
        for _ in 0..POLISH_ITER {
            let (p, dp, _) = eval_complex(a, *z);
            let nd = abs2(dp);
            if abs2(p) == 0.0 || nd == 0.0 {
                break;
            }
            let dx = p * dp.conj() / nd;
            *z -= dx;
            if !(abs2(dx) > POLISH_RTOL * POLISH_RTOL * abs2(*z)) {
                break;
            }
        }
        if z.im < 0.0 {
            *z = z.conj();
        }
    }
    out.real[..out.n_real].sort_unstable_by(f64::total_cmp);
    Some(out)
}

/// The certificate of the module notes on the approximations `r` of the roots of a, in real
/// arithmetic: |Π_{j≠i}(z_i − z_j)| as a product of real distances (a pair w, w̄ contributes
/// |z_i − w|²|z_i − w̄|²), each pair's radius computed once (its conjugate's is the same).
fn certify(a: &[f64], r: &Roots) -> bool {
    let n = a.len() - 1;
    let (reals, pairs) = (&r.real[..r.n_real], &r.pairs[..r.n_pairs]);
    if reals.len() + 2 * pairs.len() != n {
        return false;
    }
    let gamma = 8.0 * n as f64 * f64::EPSILON;
    let scale = n as f64 / a[n].abs() * (1.0 + 1e-6);
    let mut rad_real = [0.0f64; MAX_DEGREE];
    for (i, &x) in reals.iter().enumerate() {
        let (p, _, size) = eval_real(a, x);
        let mut q = 1.0f64;
        for (j, &y) in reals.iter().enumerate() {
            if j != i {
                q *= x - y;
            }
        }
        for w in pairs {
            let d = x - w.re;
            q *= d * d + w.im * w.im;
        }
        let rad = scale * (p.abs() + gamma * size) / q.abs();
        if !(rad <= CERT_RTOL * (1.0 + x.abs())) {
            return false;
        }
        rad_real[i] = rad;
    }
    let mut rad_pair = [0.0f64; MAX_DEGREE / 2];
    for (i, &z) in pairs.iter().enumerate() {
        let (p, _, size) = eval_complex(a, z);
        // |q|² with q = Π over the reals, the other pairs (both members) and z̄.
        let mut q2 = 4.0 * z.im * z.im;
        for &y in reals {
            q2 *= abs2(z - y);
        }
        for (j, &w) in pairs.iter().enumerate() {
            if j != i {
                q2 *= abs2(z - w) * abs2(z - w.conj());
            }
        }
        let rad = scale * (abs2(p).sqrt() + gamma * size) / q2.sqrt();
        // Disjoint from its conjugate's disc.
        if !(rad.is_finite() && rad < z.im) {
            return false;
        }
        rad_pair[i] = rad;
    }
    // Pairwise disjoint: adjacent reals (for intervals on a line that suffices), each pair
    // against every real and every other pair (and their conjugates, by symmetry the same).
    for i in 1..reals.len() {
        if !(reals[i] - reals[i - 1] > rad_real[i] + rad_real[i - 1]) {
            return false;
        }
    }
    for (i, &z) in pairs.iter().enumerate() {
        for (&y, &ry) in reals.iter().zip(&rad_real) {
            let s = rad_pair[i] + ry;
            if !(abs2(z - y) > s * s) {
                return false;
            }
        }
        for (j, &w) in pairs.iter().enumerate().skip(i + 1) {
            let s = rad_pair[i] + rad_pair[j];
            if !(abs2(z - w) > s * s && abs2(z - w.conj()) > s * s) {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::super::test_polys::{from_roots, separated_real_roots, test_rng};
    use super::*;

    #[test]
    fn helpers() {
        for w in [
            C::new(3.0, 4.0),
            C::new(-3.0, 4.0),
            C::new(-3.0, -4.0),
            C::new(-2.0, 0.0),
        ] {
            let s = csqrt(w);
            assert!(abs2(s * s - w) < 1e-28, "{w} {s}");
            assert!(s.re >= 0.0);
        }
        // (t − 2)(t² + 2t + 5)(t + 1) deflated by t + 1 and by the pair −1 ± 2i.
        let mut w = [0.0; MAX_DEGREE + 1];
        let p = from_roots(1.0, &[2.0, -1.0], &[(-1.0, 2.0)]);
        w[..5].copy_from_slice(&p);
        deflate_linear(&mut w, 4, -1.0);
        deflate_quadratic(&mut w, 3, 2.0, 5.0);
        assert!(
            (w[0] + 2.0).abs() < 1e-14 && (w[1] - 1.0).abs() < 1e-14,
            "{w:?}"
        );
        assert_eq!(quadratic(2.0, -3.0, 1.0), Ok((2.0, 1.0)));
        assert_eq!(quadratic(5.0, 2.0, 1.0), Err(C::new(-1.0, 2.0)));
        // Out of range.
        assert!(certified_roots(&[1.0, 0.0]).is_none());
        assert!(certified_roots(&[1.0, f64::NAN, 1.0]).is_none());
        assert!(certified_roots(&[1.0; 18]).is_none());
    }

    /// Random degree-16 polynomials with known roots: well separated (real over four decades,
    /// pairs near and far from the axis), clusters (pairs of real roots 1e-9 … 1e-3 apart,
    /// double and triple roots, pairs with Im down to 1e-9). Whenever a certificate is
    /// given, its real roots are exactly the true ones (count, and each within 1e-8 relative)
    /// and its pairs the true pairs; well-separated cases must be certified.
    #[test]
    fn certified_roots_are_the_true_roots() {
        let mut rnd = test_rng(0x5851_f42d_4c95_7f2d);
        let (mut certified, mut separated, mut refused) = (0, 0, 0);
        for case in 0..3000 {
            let kind = case % 3;
            let n_real = 2 * (case % 9);
            let mut real = separated_real_roots(&mut rnd, n_real);
            let mut pairs: Vec<(f64, f64)> = (0..(16 - real.len()) / 2)
                .map(|_| ((rnd() - 0.5) * 20.0, 0.05 + 5.0 * rnd()))
                .collect();
            if kind == 1 && real.len() >= 2 {
                // A close real pair, a double or a triple root.
                let gap = 10f64.powf(-3.0 - 6.0 * rnd());
                let x = real[0];
                real[1] = x + gap * x.abs().max(1.0);
                if case % 4 == 0 {
                    real[1] = x;
                }
                if case % 5 == 0 && real.len() >= 4 {
                    real[2] = x;
                }
            }
            if kind == 2 && !pairs.is_empty() {
                // A pair close to the real axis.
                pairs[0].1 = 10f64.powf(-2.0 - 7.0 * rnd());
            }
            real.sort_by(f64::total_cmp);
            let p = from_roots(1.0 + rnd(), &real, &pairs);
            assert_eq!(p.len(), 17);
            let well = kind == 0;
            separated += well as usize;
            let Some(r) = certified_roots(&p) else {
                refused += well as usize;
                continue;
            };
            certified += 1;
            assert_eq!(r.n_real, real.len(), "case {case}: {r:?} vs {real:?}");
            for (got, want) in r.real[..r.n_real].iter().zip(&real) {
                assert!(
                    (got - want).abs() <= 1e-8 * want.abs().max(1.0),
                    "case {case}: {got} vs {want}"
                );
            }
            for z in &r.pairs[..r.n_pairs] {
                let d = pairs
                    .iter()
                    .map(|&(x, y)| (z.re - x).hypot(z.im - y))
                    .fold(f64::INFINITY, f64::min);
                assert!(d <= 1e-6 * (1.0 + z.norm()), "case {case}: pair {z}");
            }
        }
        eprintln!("{certified} of 3000 certified; {refused} of {separated} well separated refused");
        assert!(
            refused * 100 <= separated,
            "{refused} of {separated} refused"
        );
        assert!(
            certified > separated,
            "{certified} of 3000, {separated} separated"
        );
    }
}
