//! Energies and their rates from the body kinematics (paper §3.1–3.2, docs/model.md §5, §7).
//!
//! Everything here is f64 and reads the per-body [`BodyMotion`]s of a [`Kinematics`]
//! (src/kinematics/inverse.rs). The rates dT/dt and dV/dt are computed from the body
//! accelerations, not from Lagrange's equations, so that the energy audit of docs/model.md §7
//! (Σ τ q̇ + load power + friction power = d(T + V)/dt) checks something.
//! The generic (dual-number) energies used by Lagrange's equations are in
//! [`crate::dynamics::lagrange`]; they are written independently and tested against these.

use crate::kinematics::{BodyMotion, Kinematics};
use crate::model::Robot;
use nalgebra::Matrix3;

/// One body's motion with its mass (kg) and inertia about its COM in its body frame (kg·m²).
fn bodies<'a>(
    robot: &'a Robot,
    kin: &'a Kinematics,
) -> [(&'a BodyMotion, f64, &'a Matrix3<f64>); 7] {
    let (p, b, r) = (&robot.platform, &robot.base, &robot.rod);
    [
        (&kin.platform, p.mass, &p.inertia),
        (&kin.legs[0].base, b.mass, &b.inertia),
        (&kin.legs[1].base, b.mass, &b.inertia),
        (&kin.legs[2].base, b.mass, &b.inertia),
        (&kin.legs[0].rod, r.mass, &r.inertia),
        (&kin.legs[1].rod, r.mass, &r.inertia),
        (&kin.legs[2].rod, r.mass, &r.inertia),
    ]
}

/// Inertia in the fixed frame: (R, I_body) => I_w = R I Rᵀ, kg·m².
pub fn world_inertia(rot: &Matrix3<f64>, inertia: &Matrix3<f64>) -> Matrix3<f64> {
    rot * inertia * rot.transpose()
}

/// Kinetic energy from the body kinematics: kin => T = Σ_7 bodies ½ m |v_G|² + ½ ωᵀ I_w ω, J
/// (docs/model.md §5; I_w = R I Rᵀ with R = [`BodyMotion::rot`]).
pub fn kinetic_energy(robot: &Robot, kin: &Kinematics) -> f64 {
    bodies(robot, kin)
        .iter()
        .map(|(b, m, i)| {
            let iw = world_inertia(&b.rot, i);
            0.5 * m * b.vel.norm_squared() + 0.5 * b.omega.dot(&(iw * b.omega))
        })
        .sum()
}

/// Potential energy: kin => V = Σ_7 bodies −m g·c_G, J (g = robot.gravity; zero at the
/// origin O1, i.e. the plane of the revolute axes for the paper's base, paper eqs 18–20).
pub fn potential_energy(robot: &Robot, kin: &Kinematics) -> f64 {
    bodies(robot, kin)
        .iter()
        .map(|(b, m, _)| -m * robot.gravity.dot(&b.pos))
        .sum()
}

/// Rate of the kinetic energy from the body kinematics (docs/model.md §7), W:
/// kin => dT/dt = Σ_7 bodies m v·a + ω·(I_w α + ω × I_w ω).
pub fn kinetic_energy_rate(robot: &Robot, kin: &Kinematics) -> f64 {
    bodies(robot, kin)
        .iter()
        .map(|(b, m, i)| {
            let iw = world_inertia(&b.rot, i);
            let iw_w = iw * b.omega;
            m * b.vel.dot(&b.acc) + b.omega.dot(&(iw * b.alpha + b.omega.cross(&iw_w)))
        })
        .sum()
}

/// Rate of the potential energy, W: kin => dV/dt = Σ_7 bodies −m g·v_G.
pub fn potential_energy_rate(robot: &Robot, kin: &Kinematics) -> f64 {
    bodies(robot, kin)
        .iter()
        .map(|(b, m, _)| -m * robot.gravity.dot(&b.vel))
        .sum()
}

/// The paper's kinetic energy as printed, eqs (8), (16), (17), J — for a report showing how
/// it differs from the correct [`kinetic_energy`] (docs/model.md §5). Not used by the dynamics.
///
/// kin => T_paper = E_d + Σ E_n1 + Σ E_n2 with
/// - (8) platform: E_d = ½ m_d (ẋ² + ż²) + ½ J'_d θ̇², J'_d = J_d + m_d (x² + z²)
///   (ẋ, ż, x, z of O2; J_d = platform I_yy);
/// - (16) rods: E_n1 = ½ m_n1 (Ẋ_G² + Ż_G²) + ½ J'_n1 φ̇_n², J'_n1 = J_n1 + m_n1 l_n1²,
///   l_n1 = √(X_G² + Z_G²) the distance of the rod COM G_n1 from the fixed axis O1y1
///   (J_n1 = rod I_yy);
/// - (17) bases: E_n2 = ½ J'_n2 φ̇_n², J'_n2 = J_n2 + m_n2 l_n2², l_n2 = √(X_G² + Z_G²) the
///   distance of the base COM G_n2 from O1y1 (J_n2 = base I_yy) — for bases 2 and 3 this is
///   not their own revolute axis R_n.
///
/// The m·l² terms double-count the translational energy already in ½ m v² (platform, rods)
/// and use the wrong axis for bases 2, 3; only the yy inertia components enter.
pub fn paper_kinetic_energy(robot: &Robot, kin: &Kinematics) -> f64 {
    let st = &kin.state;
    let (x, z, xd, zd, thd) = (st.pos[0], st.pos[1], st.vel[0], st.vel[1], st.vel[2]);
    let pl = &robot.platform;
    let jd = pl.inertia[(1, 1)] + pl.mass * (x * x + z * z);
    let mut t = 0.5 * pl.mass * (xd * xd + zd * zd) + 0.5 * jd * thd * thd;
    let (base, rod) = (&robot.base, &robot.rod);
    for leg in &kin.legs {
        let (g, v) = (&leg.rod.pos, &leg.rod.vel);
        let j1 = rod.inertia[(1, 1)] + rod.mass * (g.x * g.x + g.z * g.z);
        t += 0.5 * rod.mass * (v.x * v.x + v.z * v.z) + 0.5 * j1 * leg.phid * leg.phid;
        let gb = &leg.base.pos;
        let j2 = base.inertia[(1, 1)] + base.mass * (gb.x * gb.x + gb.z * gb.z);
        t += 0.5 * j2 * leg.phid * leg.phid;
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{inverse_kinematics, State};
    use crate::model::presets::preset;
    use nalgebra::Vector3;

    use crate::kinematics::smooth_test_state as state;

    #[test]
    fn energy_rates_match_finite_differences() {
        // Full, non-diagonal inertias and an offset platform COM exercise every term.
        let robot = crate::dynamics::full_robot();
        let h = 1e-5;
        for &t in &[0.0, 0.4, 1.3, 2.9] {
            let k = inverse_kinematics(&robot, &state(t));
            let te = |t: f64| kinetic_energy(&robot, &inverse_kinematics(&robot, &state(t)));
            let ve = |t: f64| potential_energy(&robot, &inverse_kinematics(&robot, &state(t)));
            let dt_fd = (te(t + h) - te(t - h)) / (2.0 * h);
            let dv_fd = (ve(t + h) - ve(t - h)) / (2.0 * h);
            let dt = kinetic_energy_rate(&robot, &k);
            let dv = potential_energy_rate(&robot, &k);
            assert!(
                dt.abs() > 1e-4 && dv.abs() > 1e-2,
                "rates too small to test: {dt} {dv}"
            );
            println!(
                "t = {t}: dT/dt rel err {:.1e}, dV/dt rel err {:.1e}",
                (dt - dt_fd).abs() / dt.abs(),
                (dv - dv_fd).abs() / dv.abs()
            );
            assert!(
                (dt - dt_fd).abs() <= 1e-7 * dt.abs(),
                "dT/dt {dt} vs {dt_fd}"
            );
            assert!(
                (dv - dv_fd).abs() <= 1e-7 * dv.abs(),
                "dV/dt {dv} vs {dv_fd}"
            );
        }
    }

    #[test]
    fn kinetic_energy_of_a_pure_translation() {
        // θ̇ = 0 with only ż: every leg body moves; T must be ≥ ½ m_d ż² and V must equal the
        // weighted COM heights.
        let robot = preset("zhang2018-regular").unwrap();
        let s = State {
            pos: Vector3::new(0.0, 0.5, 1.1),
            vel: Vector3::new(0.0, 0.1, 0.0),
            acc: Vector3::zeros(),
        };
        let k = inverse_kinematics(&robot, &s);
        let t = kinetic_energy(&robot, &k);
        assert!(t > 0.5 * robot.platform.mass * 0.01);
        let g = robot.gravity.norm();
        let mut v = robot.platform.mass * k.platform.pos.z;
        for l in &k.legs {
            v += robot.base.mass * l.base.pos.z + robot.rod.mass * l.rod.pos.z;
        }
        assert!((potential_energy(&robot, &k) - g * v).abs() < 1e-12 * g * v);
    }

    #[test]
    fn paper_kinetic_energy_differs_by_the_double_counted_terms() {
        // With diagonal inertias and legs in planes, the paper's T exceeds the correct T by
        // exactly ½ m_d (x² + z²) θ̇² + Σ ½ m_n1 l_n1² φ̇² + (base terms with the O1y1 axis
        // instead of R_n): reconstruct that difference independently.
        let robot = preset("zhang2018-regular").unwrap();
        let k = inverse_kinematics(&robot, &state(0.7));
        let (pos, vel) = (k.state.pos, k.state.vel);
        let mut diff =
            0.5 * robot.platform.mass * (pos[0].powi(2) + pos[1].powi(2)) * vel[2].powi(2);
        for l in &k.legs {
            let w2 = l.phid * l.phid;
            diff += 0.5 * robot.rod.mass * (l.rod.pos.x.powi(2) + l.rod.pos.z.powi(2)) * w2;
            // Base: correct ½ m |v|² = ½ m p² φ̇² about R_n; paper uses m l_n2² φ̇² about O1y1.
            let p = robot.base.com_offset;
            diff +=
                0.5 * robot.base.mass * (l.base.pos.x.powi(2) + l.base.pos.z.powi(2) - p * p) * w2;
        }
        let tp = paper_kinetic_energy(&robot, &k);
        let tc = kinetic_energy(&robot, &k);
        assert!(diff.abs() > 1e-6);
        assert!(
            (tp - tc - diff).abs() < 1e-12 * tp.abs(),
            "{tp} {tc} {diff}"
        );
    }
}
