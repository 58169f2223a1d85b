//! Test polynomials for the root finders of the forward kinematics (`roots.rs`, `laguerre.rs`,
//! `general.rs`): a deterministic generator, random well-separated real roots and the
//! coefficients of a polynomial from its roots. Test builds only.

/// A small deterministic generator for the tests (xorshift64): seed => uniform values in
/// [0, 1).
pub(crate) fn test_rng(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `n` random real roots over four decades of magnitude, sorted, the close ones (within
/// 1e-3 relative, 1e-5 absolute) dropped and then one more if needed to leave an even count.
pub(crate) fn separated_real_roots(rnd: &mut impl FnMut() -> f64, n: usize) -> Vec<f64> {
    let mut real: Vec<f64> = (0..n)
        .map(|_| (rnd() - 0.5) * 10f64.powf(3.0 * rnd() - 1.0))
        .collect();
    real.sort_by(f64::total_cmp);
    real.dedup_by(|a, b| (*a - *b).abs() < 1e-3 * a.abs().max(b.abs()).max(1e-2));
    if real.len() % 2 == 1 {
        real.pop();
    }
    real
}

/// Coefficients of lead · Π (t − r_k) · Π (t² − 2x t + x² + y²) in increasing powers.
pub(crate) fn from_roots(lead: f64, real: &[f64], pairs: &[(f64, f64)]) -> Vec<f64> {
    let mut p = vec![lead];
    for &r in real {
        let mut next = vec![0.0; p.len() + 1];
        for (k, &a) in p.iter().enumerate() {
            next[k + 1] += a;
            next[k] -= r * a;
        }
        p = next;
    }
    for &(x, y) in pairs {
        let mut next = vec![0.0; p.len() + 2];
        for (k, &a) in p.iter().enumerate() {
            next[k] += a * (x * x + y * y);
            next[k + 1] -= 2.0 * x * a;
            next[k + 2] += a;
        }
        p = next;
    }
    p
}
