//! Gains of the joint PD law (docs/model.md §12): defaults from the joint-space mass matrix for
//! a stated bandwidth and damping, and the discrete closed-loop stability check at the
//! controller rate.
//!
//! **Joint-space model.** The ideal drive forces are affine in Ẍ: τ = A(X)Ẍ + b(X, Ẋ) with
//! A = J_q⁻ᵀ M(X) (paper eq. 21). With q̈ = J_q Ẍ + J̇_q Ẋ, the joint-space mass matrix is
//! M_q = A J_q⁻¹ (symmetric positive definite), and the stiffness of the static forces
//! (gravity, load) K_q = ∂τ(X, 0, 0)/∂X · J_q⁻¹ (central differences). Linearised about a
//! reference pose: M_q δq̈ + K_q δq = δτ.
//!
//! **Default gains** (`kp`, `kd` omitted): per leg K_p,n = ω² m_n, K_d,n = 2ζω m_n with
//! ω = 2π f_bw and m_n = max over the checked poses of 1/(M_q⁻¹)_nn, the apparent mass at leg n
//! when the other legs move freely: each leg's loop alone has bandwidth ≥ f_bw and damping ζ.
//! With E = diag(m), the coupled modes have ω_i² = ω² ν_i, ν_i the eigenvalues of
//! E^{1/2} M_q⁻¹ E^{1/2} (unit diagonal, so 0 < ν_i < 3): no mode is faster than √3·f_bw, which
//! keeps the default loop stable at f_c ≥ 20 f_bw. (M_q,nn instead of 1/(M_q⁻¹)_nn would not:
//! on `zhang2018-regular` M_q has eigenvalues ≈ 3, 6 and 120 kg with diagonal ≈ 18–65 kg, and
//! a mode at ≈ 5 f_bw made the 1 kHz loop unstable.)
//!
//! **Stability.** On each checked pose the exact zero-order-hold discretisation of
//! ẏ = F y + G τ, y = (δq, δq̇), F = [[0, I], [−M_q⁻¹K_q, 0]], G = [0; M_q⁻¹] over T = 1/f_c
//! (Φ = e^{FT}, Γ = ∫₀ᵀ e^{Fs} ds G, by one exponential of the augmented matrix), closed by
//! τ_k = −K_p δq_k − K_d (δq_k − δq_{k−1})/T (the backward-difference velocity estimate), gives a
//! 9 × 9 matrix; the loop is stable when its spectral radius is < 1. The poses: every
//! [`CHECK_POSES`]-th part of the trajectory (both ends included).

use super::model_eval::ModelEval;
use crate::kinematics::State;
use crate::model::Robot;
use nalgebra::{DMatrix, Matrix3, Vector3};

/// Number of reference poses (uniform in time, both ends) at which the mass matrix is taken
/// and the stability checked.
pub const CHECK_POSES: usize = 21;

/// Relative step of the central differences of K_q (times L_c for lengths, times 1 for angles).
const FD_REL: f64 = 1e-6;

/// The joint-space linear model at one pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointModel {
    /// Time of the pose on the reference, s.
    pub t: f64,
    /// M_q, kg.
    pub mass: Matrix3<f64>,
    /// K_q, N/m.
    pub stiffness: Matrix3<f64>,
}

/// The gains in use and how they were chosen.
#[derive(Debug, Clone, PartialEq)]
pub struct Gains {
    /// K_p per leg, N/m.
    pub kp: [f64; 3],
    /// K_d per leg, N·s/m.
    pub kd: [f64; 3],
    /// "config" or "default: ω = 2π·f_bw, ζ, from max M_q,nn = (..) kg".
    pub source: String,
    /// The largest spectral radius of the discrete closed loop over the checked poses (< 1).
    pub spectral_radius: f64,
    /// The time of the pose where it was largest, s.
    pub worst_t: f64,
}

/// `(evaluator with friction off, X) => (A, b)` with τ_ideal = A Ẍ + b at rest (Ẋ = 0).
fn affine(eval: &mut ModelEval, pos: &Vector3<f64>) -> Option<(Matrix3<f64>, Vector3<f64>)> {
    let mut at = |acc: Vector3<f64>| {
        let st = State {
            pos: *pos,
            vel: Vector3::zeros(),
            acc,
        };
        eval.tau(&st).ok()
    };
    let b = at(Vector3::zeros())?;
    let mut a = Matrix3::zeros();
    for i in 0..3 {
        a.set_column(i, &(at(Vector3::ith(i, 1.0))? - b));
    }
    Some((a, b))
}

/// `(robot, X, t) => M_q, K_q` (module doc), or `None` where the inverse model has no solution
/// or J_q is singular. X in the robot's task coordinates (docs/model.md §10).
pub fn joint_model(robot: &Robot, pos: &Vector3<f64>, t: f64) -> Option<JointModel> {
    let mut eval = ModelEval::new(robot, false);
    let (a, _) = affine(&mut eval, pos)?;
    let jq = eval
        .kinematics(&State {
            pos: *pos,
            vel: Vector3::zeros(),
            acc: Vector3::zeros(),
        })
        .ok()?
        .jq;
    let jinv = jq.try_inverse()?;
    let mass = a * jinv;
    let mass = (mass + mass.transpose()) * 0.5;
    let lc = robot.geometry.characteristic_length();
    let task = eval.task();
    let mut db = Matrix3::zeros();
    for i in 0..3 {
        let h = FD_REL * if task.0[i].is_angle() { 1.0 } else { lc };
        let mut p = *pos;
        p[i] += h;
        let (_, bp) = affine(&mut eval, &p)?;
        p[i] -= 2.0 * h;
        let (_, bm) = affine(&mut eval, &p)?;
        db.set_column(i, &((bp - bm) / (2.0 * h)));
    }
    let m = JointModel {
        t,
        mass,
        stiffness: db * jinv,
    };
    (m.mass
        .iter()
        .chain(m.stiffness.iter())
        .all(|v| v.is_finite()))
    .then_some(m)
}

/// `robot with a harmonic trajectory => joint models at the` [`CHECK_POSES`] poses; a pose
/// without a model is an error naming its time.
pub fn joint_models(robot: &Robot) -> Result<Vec<JointModel>, String> {
    let duration = robot.trajectory.as_ref().map_or(0.0, |t| t.duration);
    (0..CHECK_POSES)
        .map(|i| {
            let t = duration * i as f64 / (CHECK_POSES - 1) as f64;
            let st = crate::trajectory::state_at(robot, t)
                .ok_or_else(|| "the control reference needs a harmonic [trajectory]".to_string())?;
            joint_model(robot, &st.pos, t).ok_or_else(|| {
                format!(
                    "no joint-space model at t = {t} s (singular or unreachable reference pose)"
                )
            })
        })
        .collect()
}

/// `(model, kp, kd, rate) => spectral radius` of the discrete closed loop (module doc).
pub fn spectral_radius(m: &JointModel, kp: &[f64; 3], kd: &[f64; 3], rate: f64) -> f64 {
    let Some(w) = m.mass.try_inverse() else {
        return f64::INFINITY;
    };
    let t = 1.0 / rate;
    // Augmented [[F, G], [0, 0]] (9 × 9): exp(·T) = [[Φ, Γ], [0, I]].
    let mut aug = DMatrix::<f64>::zeros(9, 9);
    for i in 0..3 {
        aug[(i, 3 + i)] = 1.0;
        for j in 0..3 {
            aug[(3 + i, j)] = -(w * m.stiffness)[(i, j)];
            aug[(3 + i, 6 + j)] = w[(i, j)];
        }
    }
    let e = (aug * t).exp();
    let phi = e.view((0, 0), (6, 6)).into_owned();
    let gam = e.view((0, 6), (6, 3)).into_owned();
    // τ = −(Kp + Kd/T) δq_k + (Kd/T) δq_{k−1}.
    let mut kq = DMatrix::<f64>::zeros(3, 6);
    let mut kprev = DMatrix::<f64>::zeros(3, 3);
    for n in 0..3 {
        kq[(n, n)] = -(kp[n] + kd[n] / t);
        kprev[(n, n)] = kd[n] / t;
    }
    let mut cl = DMatrix::<f64>::zeros(9, 9);
    cl.view_mut((0, 0), (6, 6)).copy_from(&(&phi + &gam * &kq));
    cl.view_mut((0, 6), (6, 3)).copy_from(&(&gam * &kprev));
    for i in 0..3 {
        cl[(6 + i, i)] = 1.0;
    }
    if !cl.iter().all(|v| v.is_finite()) {
        return f64::INFINITY;
    }
    gelfand_radius(cl)
}

/// Number of squarings in [`gelfand_radius`]: ρ from ‖A^k‖^{1/k} with k = 2^SQUARINGS.
const SQUARINGS: usize = 50;

/// `A => ρ(A)` by Gelfand's formula ρ = lim ‖A^k‖^{1/k}, k = 2^[`SQUARINGS`] by repeated
/// squaring with the scale carried in a logarithm (no overflow). A fixed number of steps: no
/// eigenvalue iteration that may fail to converge (nalgebra's Schur took minutes on the
/// repeated complex eigenvalues of a decoupled loop). The estimate converges as
/// (C·k^{d−1})^{1/k} for a Jordan block of size d: relative error ≈ 1e-13 here.
pub fn gelfand_radius(mut b: DMatrix<f64>) -> f64 {
    let mut log_scale = 0.0f64;
    for _ in 0..SQUARINGS {
        let c = b.norm();
        if c == 0.0 {
            return 0.0;
        }
        if !c.is_finite() {
            return f64::INFINITY;
        }
        b /= c;
        log_scale = 2.0 * (log_scale + c.ln());
        b = &b * &b;
    }
    let c = b.norm();
    if c == 0.0 {
        return 0.0;
    }
    ((log_scale + c.ln()) / (1u64 << SQUARINGS) as f64).exp()
}

/// `(robot, [control] spec) => gains` (module doc): the configured or default gains, checked
/// for discrete stability at every checked pose. Errors (a config error at `control.kp` for the
/// caller to attach to the file, exit 3): no model on the reference, or an unstable loop, with
/// the spectral radius, the time of the pose and the gains.
pub fn choose(robot: &Robot, spec: &crate::model::ControlSpec) -> Result<Gains, (String, String)> {
    let models = joint_models(robot).map_err(|e| ("trajectory".to_string(), e))?;
    let omega = 2.0 * std::f64::consts::PI * spec.bandwidth;
    let mut mmax = [0.0f64; 3];
    for m in &models {
        let w = m.mass.try_inverse().ok_or_else(|| {
            (
                "trajectory".to_string(),
                format!("M_q singular at t = {} s", m.t),
            )
        })?;
        for n in 0..3 {
            mmax[n] = mmax[n].max(1.0 / w[(n, n)]);
        }
    }
    let kp = spec.kp.unwrap_or(mmax.map(|m| omega * omega * m));
    let kd = spec
        .kd
        .unwrap_or(mmax.map(|m| 2.0 * spec.damping * omega * m));
    let source = match (spec.kp.is_some(), spec.kd.is_some()) {
        (true, true) => "config".to_string(),
        _ => format!(
            "{}: ω = 2π·{} Hz, ζ = {}, apparent leg masses max 1/(M_q⁻¹)_nn = ({:.4}, {:.4}, {:.4}) kg",
            if spec.kp.is_some() || spec.kd.is_some() {
                "partly default"
            } else {
                "default"
            },
            spec.bandwidth,
            spec.damping,
            mmax[0],
            mmax[1],
            mmax[2]
        ),
    };
    let (mut worst, mut worst_t) = (0.0f64, 0.0);
    for m in &models {
        let r = spectral_radius(m, &kp, &kd, spec.rate);
        if !(r <= worst) {
            worst = r;
            worst_t = m.t;
        }
    }
    let key = if spec.kp.is_some() {
        "control.kp"
    } else if spec.kd.is_some() {
        "control.kd"
    } else {
        "control.bandwidth"
    };
    if !(worst < 1.0) {
        return Err((
            key.to_string(),
            format!(
                "the PD loop at {} Hz is unstable on the linearised joint-space model (docs/model.md \
                 §12): spectral radius {worst:.6} ≥ 1 at the reference pose of t = {worst_t} s with \
                 kp = [{:.4e}, {:.4e}, {:.4e}] N/m, kd = [{:.4e}, {:.4e}, {:.4e}] N·s/m; lower the \
                 gains or raise the rate",
                spec.rate, kp[0], kp[1], kp[2], kd[0], kd[1], kd[2]
            ),
        ));
    }
    Ok(Gains {
        kp,
        kd,
        source,
        spectral_radius: worst,
        worst_t,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::presets::preset;
    use crate::model::ControlSpec;

    /// M_q is symmetric positive definite and reproduces the kinetic energy: ½ q̇ᵀ M_q q̇ =
    /// ½ Ẋᵀ (J_qᵀ M_q J_q) Ẋ, and A = M_q J_q is the Ẍ-part of τ.
    #[test]
    fn joint_mass_matrix_is_spd_and_consistent() {
        let robot = preset("zhang2018-regular").unwrap();
        let st = crate::trajectory::state_at(&robot, 0.1).unwrap();
        let m = joint_model(&robot, &st.pos, 0.1).unwrap();
        assert!((m.mass - m.mass.transpose()).amax() < 1e-9 * m.mass.amax());
        let eig = m.mass.symmetric_eigenvalues();
        assert!(eig.min() > 0.0, "{eig}");
        // M_X = J_qᵀ M_q J_q is the task-space mass matrix: ½ẊᵀM_XẊ = T at the pose.
        let jq = crate::kinematics::inverse_kinematics(
            &robot,
            &State::at_rest(crate::kinematics::Pose::from_vector(&st.pos)),
        )
        .jq;
        let mx = jq.transpose() * m.mass * jq;
        let xd = Vector3::new(0.01, -0.02, 0.05);
        let kin = crate::kinematics::inverse_kinematics(
            &robot,
            &State {
                pos: st.pos,
                vel: xd,
                acc: Vector3::zeros(),
            },
        );
        let t = crate::dynamics::energy::kinetic_energy(&robot, &kin);
        let t2 = 0.5 * (xd.transpose() * mx * xd)[0];
        assert!((t - t2).abs() < 1e-9 * t.abs(), "{t} vs {t2}");
    }

    /// Default gains meet the stated bandwidth on the leg with the largest M_q,nn; the
    /// discrete loop's radius approaches the continuous e^{−ζωT} root magnitude for high rates.
    #[test]
    fn default_gains_are_stable_and_documented() {
        let mut robot = preset("zhang2018-regular").unwrap();
        robot.control = Some(ControlSpec::default());
        let g = choose(&robot, robot.control.as_ref().unwrap()).unwrap();
        assert!(g.source.starts_with("default"), "{}", g.source);
        assert!(g.spectral_radius < 1.0);
        let w = 2.0 * std::f64::consts::PI * 20.0;
        for n in 0..3 {
            let m = g.kp[n] / (w * w);
            assert!((g.kd[n] - 2.0 * 0.7 * w * m).abs() < 1e-9 * g.kd[n]);
        }
        // Continuous limit: the slowest root of a decoupled loop is e^{−ζωT} at most in
        // magnitude; with coupling and stiffness the radius stays close to it.
        let r_cont = (-0.7 * w / 1000.0f64).exp();
        assert!(
            g.spectral_radius > r_cont - 0.05 && g.spectral_radius < 1.0,
            "{} vs {r_cont}",
            g.spectral_radius
        );
    }

    /// A stiff PD at a low rate is unstable and is refused with the radius and the pose.
    #[test]
    fn unstable_gains_are_refused() {
        let mut robot = preset("zhang2018-regular").unwrap();
        let spec = ControlSpec {
            rate: 100.0,
            kp: Some([2e6; 3]),
            kd: Some([2e4; 3]),
            ..ControlSpec::default()
        };
        robot.control = Some(spec.clone());
        let (key, msg) = choose(&robot, &spec).unwrap_err();
        assert_eq!(key, "control.kp");
        assert!(
            msg.contains("unstable") && msg.contains("spectral radius"),
            "{msg}"
        );
        // The same gains at 10 kHz are fine.
        let ok = ControlSpec {
            rate: 10_000.0,
            ..spec
        };
        assert!(choose(&robot, &ok).is_ok());
    }

    /// The discretisation against a closed form: no stiffness, K_d = 0, M = m I. Exact ZOH of
    /// the double integrator with τ_k = −k q_k gives z² − (2 − a/2) z + (1 + a/2) = 0 with
    /// a = kT²/m: complex roots of modulus √(1 + a/2) > 1 (P alone is unstable under a hold);
    /// the derivative term makes it stable.
    #[test]
    fn pure_p_loop_under_a_hold_matches_the_closed_form() {
        let m = JointModel {
            t: 0.0,
            mass: Matrix3::identity() * 10.0,
            stiffness: Matrix3::zeros(),
        };
        let r = spectral_radius(&m, &[1e6; 3], &[0.0; 3], 1000.0); // a = kT²/m = 0.1
        assert!((r - 1.05f64.sqrt()).abs() < 1e-9, "{r}");
        let r = spectral_radius(&m, &[1e6; 3], &[1e3; 3], 1000.0);
        assert!(r < 1.0, "{r}");
    }

    /// Gelfand's formula against known spectra: diagonal, a rotation (complex pair), a Jordan
    /// block, nilpotent.
    #[test]
    fn gelfand_radius_matches_known_spectra() {
        let d = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![0.5, -0.9, 0.2]));
        assert!((gelfand_radius(d) - 0.9).abs() < 1e-12);
        let (c, s) = (0.3f64.cos() * 1.1, 0.3f64.sin() * 1.1);
        let rot = DMatrix::from_row_slice(2, 2, &[c, -s, s, c]);
        assert!((gelfand_radius(rot) - 1.1).abs() < 1e-12);
        let jordan = DMatrix::from_row_slice(2, 2, &[0.7, 5.0, 0.0, 0.7]);
        assert!((gelfand_radius(jordan) - 0.7).abs() < 1e-9);
        let nil = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        assert_eq!(gelfand_radius(nil), 0.0);
    }
}
