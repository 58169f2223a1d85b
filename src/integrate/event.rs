//! Event location on exact steps: `(g(h) = switching function after a step of length h from the
//! last accepted point, bracket [0, h₁] with a sign change) => h*` by the Illinois variant of
//! regula falsi (superlinear, never leaves the bracket).
//!
//! Each g(h) re-takes the integrator step from the step's start with length h, so the located
//! state has the integrator's own accuracy (no interpolation). The returned h* is the end of
//! the final bracket on the far side of the crossing (g(h*) has the new sign or is zero), with
//! the bracket narrower than `tol` (s).

/// Largest number of g evaluations (each one integrator step).
pub const MAX_ITER: usize = 60;

/// `(g, h₁, g(0), g(h₁), tol) => h*` (module doc). `g0` and `g1` must have opposite signs (or
/// g1 = 0). Errors of `g` (the step left the domain) are returned.
pub fn locate<E>(
    mut g: impl FnMut(f64) -> Result<f64, E>,
    h1: f64,
    g0: f64,
    g1: f64,
    tol: f64,
) -> Result<f64, E> {
    let (mut a, mut fa) = (0.0, g0);
    let (mut b, mut fb) = (h1, g1);
    if fb == 0.0 {
        return Ok(b);
    }
    let mut side = 0i8;
    for _ in 0..MAX_ITER {
        if b - a <= tol {
            break;
        }
        let mut c = (a * fb - b * fa) / (fb - fa);
        // Keep the trial strictly inside, away from the ends by a little.
        let lo = a + 0.01 * (b - a).min(tol.max(1e-300));
        if !(c > a && c < b && c.is_finite()) {
            c = 0.5 * (a + b);
        }
        let c = c.max(lo).min(b);
        let fc = g(c)?;
        if fc == 0.0 {
            return Ok(c);
        }
        if (fc > 0.0) == (fb > 0.0) {
            // c replaces b (same side as b).
            b = c;
            fb = fc;
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        } else {
            a = c;
            fa = fc;
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        }
        // Safeguard: if regula falsi stalls on one side, bisect.
        if b - a > 0.5 * h1 && side != 0 && (b - a) > 1e3 * tol {
            let m = 0.5 * (a + b);
            let fm = g(m)?;
            if fm == 0.0 {
                return Ok(m);
            }
            if (fm > 0.0) == (fb > 0.0) {
                b = m;
                fb = fm;
            } else {
                a = m;
                fa = fm;
            }
        }
    }
    Ok(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_a_root_to_the_tolerance_on_the_far_side() {
        // g(h) = cos(h) − 0.5 crosses at π/3 from + to −.
        let mut calls = 0;
        let h = locate(
            |h: f64| -> Result<f64, ()> {
                calls += 1;
                Ok(h.cos() - 0.5)
            },
            2.0,
            0.5,
            2f64.cos() - 0.5,
            1e-14,
        )
        .unwrap();
        let r = std::f64::consts::FRAC_PI_3;
        assert!(h >= r - 1e-15 && h - r <= 1e-14, "{h} vs {r}");
        assert!(h.cos() - 0.5 <= 0.0);
        assert!(calls < 30, "{calls}");
    }
}
