//! The regularized (smooth) Coulomb law for forward dynamics (docs/model.md §11), ADAMS-style:
//! `(sliding surface speed s = r|v|, v_s, μ_s, μ_c) => μ(s)`:
//!
//! - s ≤ v_s: μ = μ_s·s/v_s (linear through zero: no true sticking, a creep instead);
//! - v_s < s < 1.5 v_s: a cubic smooth step from μ_s down to μ_c, μ = μ_s + (μ_c − μ_s)·x²(3 − 2x)
//!   with x = (s − v_s)/(0.5 v_s);
//! - s ≥ 1.5 v_s: μ = μ_c.
//!
//! The Coulomb load of joint j per newton of normal force is −r_j μ(s) v̂ (v̂ = v/|v|; zero at
//! v = 0). It is continuous in v, so the motion needs no switching, but stiff for small v_s:
//! the integrator's error control takes the steps it needs.

use super::stiction::part;
use crate::dynamics::forward::{Mode, Modes};
use crate::dynamics::forward_affine::LoadVector;
use crate::model::{Friction, JointClass};

/// `(s, v_s, μ_s, μ_c) => μ(s)` (module doc); s and v_s in m/s at the sliding surface.
pub fn coefficient(s: f64, vs: f64, mu_s: f64, mu_c: f64) -> f64 {
    if s <= vs {
        mu_s * s / vs
    } else if s < 1.5 * vs {
        let x = (s - vs) / (0.5 * vs);
        mu_s + (mu_c - mu_s) * x * x * (3.0 - 2.0 * x)
    } else {
        mu_c
    }
}

/// `(friction, v_s, joint velocities) => solver modes`: every joint sliding with the smooth law.
pub fn modes(p: &Friction, vs: f64, v: &LoadVector) -> Modes {
    std::array::from_fn(|j| {
        let (class, r) = match j / 3 {
            0 => (JointClass::Revolute, p.revolute_radius),
            1 => (JointClass::Prismatic, 1.0),
            _ => (JointClass::Spherical, p.spherical_radius),
        };
        let c = p.class(class);
        let w = part(v, j);
        let nw = w.norm();
        if nw == 0.0 || r == 0.0 {
            return Mode::FREE;
        }
        let mu = coefficient(r * nw, vs, c.stiction, c.coulomb);
        Mode::Slide {
            per_normal: -(r * mu / nw) * w,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_law_is_continuous_and_has_its_three_parts() {
        let (vs, ms, mc) = (1e-3, 0.15, 0.1);
        assert_eq!(coefficient(0.0, vs, ms, mc), 0.0);
        assert!((coefficient(0.5e-3, vs, ms, mc) - 0.075).abs() < 1e-15);
        assert!((coefficient(vs, vs, ms, mc) - ms).abs() < 1e-15);
        assert!((coefficient(1.5 * vs, vs, ms, mc) - mc).abs() < 1e-15);
        assert_eq!(coefficient(1.0, vs, ms, mc), mc);
        // Continuity at both joins.
        for s0 in [vs, 1.5 * vs] {
            let (a, b) = (
                coefficient(s0 * (1.0 - 1e-9), vs, ms, mc),
                coefficient(s0 * (1.0 + 1e-9), vs, ms, mc),
            );
            assert!((a - b).abs() < 1e-6, "{a} {b}");
        }
    }
}
