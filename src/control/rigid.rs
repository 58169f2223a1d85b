//! A frictionless rigid-body plant: `(X, Ẋ, τ) => Ẍ` from the ideal inverse model, integrated
//! by classical Runge–Kutta over each held period. The reference plant of the controller tests
//! that need no friction, and a cross-check of the forward-dynamics plant at μ = 0.
//!
//! The ideal drive forces are affine in Ẍ (docs/model.md §5–6, paper eq. 21):
//! τ_ideal(X, Ẋ, Ẍ) = A(X) Ẍ + b(X, Ẋ), A = J_q⁻ᵀ M(X). Four solves of the model evaluator
//! ([`super::model_eval`], friction off: real-time for the paper's family)
//! give b and the columns of A, then Ẍ = A⁻¹ (τ − b). RK4 with steps h ≤ [`MAX_STEP`]: local
//! error O(h⁵), the state at the period's end to ≈ 1e-12 relative on the presets.

use super::model_eval::ModelEval;
use super::plant::{Plant, PlantFailure, PlantSample};
use crate::kinematics::State;
use crate::model::Robot;
use nalgebra::{Matrix3, Vector3};

/// Largest RK4 step, s.
pub const MAX_STEP: f64 = 1e-4;

/// The frictionless rigid-body plant (see the module doc).
#[derive(Debug, Clone)]
pub struct RigidPlant {
    model: ModelEval,
    t: f64,
    pos: Vector3<f64>,
    vel: Vector3<f64>,
    acc: Vector3<f64>,
}

impl RigidPlant {
    /// `robot => plant` (its friction is ignored; gravity and the load act).
    pub fn new(robot: &Robot) -> Self {
        RigidPlant {
            model: ModelEval::new(robot, false),
            t: 0.0,
            pos: Vector3::zeros(),
            vel: Vector3::zeros(),
            acc: Vector3::zeros(),
        }
    }

    /// `(t, X, Ẋ, τ) => Ẍ = A⁻¹(τ − b)` (module doc).
    pub fn acceleration(
        &mut self,
        t: f64,
        pos: &Vector3<f64>,
        vel: &Vector3<f64>,
        tau: &Vector3<f64>,
    ) -> Result<Vector3<f64>, PlantFailure> {
        let fail = |cause: String| PlantFailure {
            t,
            cause,
            jamming: false,
        };
        let model = &mut self.model;
        let mut at = |acc: Vector3<f64>| -> Result<Vector3<f64>, PlantFailure> {
            let st = State {
                pos: *pos,
                vel: *vel,
                acc,
            };
            model.tau(&st).map_err(fail)
        };
        let b = at(Vector3::zeros())?;
        let mut a = Matrix3::zeros();
        for i in 0..3 {
            let col = at(Vector3::ith(i, 1.0))? - b;
            a.set_column(i, &col);
        }
        let acc = a
            .lu()
            .solve(&(tau - b))
            .ok_or_else(|| fail("the ideal mass map A(X) is singular".into()))?;
        if acc.iter().all(|v| v.is_finite()) {
            Ok(acc)
        } else {
            Err(fail("non-finite acceleration".into()))
        }
    }

    fn sample(&self) -> PlantSample {
        PlantSample {
            t: self.t,
            pos: self.pos,
            vel: self.vel,
            acc: self.acc,
            ..PlantSample::default()
        }
    }
}

impl Plant for RigidPlant {
    fn describe(&self) -> String {
        "frictionless rigid body (RK4)".into()
    }

    fn start(
        &mut self,
        t0: f64,
        pos: &Vector3<f64>,
        vel: &Vector3<f64>,
        tau: &Vector3<f64>,
    ) -> Result<PlantSample, PlantFailure> {
        self.t = t0;
        self.pos = *pos;
        self.vel = *vel;
        self.acc = self.acceleration(t0, pos, vel, tau)?;
        Ok(self.sample())
    }

    fn step(&mut self, tau: &Vector3<f64>, t_next: f64) -> Result<PlantSample, PlantFailure> {
        let span = t_next - self.t;
        if !(span >= 0.0 && span.is_finite()) {
            return Err(PlantFailure {
                t: self.t,
                cause: format!("cannot step to t = {t_next} s"),
                jamming: false,
            });
        }
        let n = (span / MAX_STEP).ceil().max(1.0) as usize;
        let h = span / n as f64;
        for i in 0..n {
            let t = self.t + i as f64 * h;
            let (x, v) = (self.pos, self.vel);
            let k1 = self.acceleration(t, &x, &v, tau)?;
            let (x2, v2) = (x + v * (h / 2.0), v + k1 * (h / 2.0));
            let k2 = self.acceleration(t + h / 2.0, &x2, &v2, tau)?;
            let (x3, v3) = (x + v2 * (h / 2.0), v + k2 * (h / 2.0));
            let k3 = self.acceleration(t + h / 2.0, &x3, &v3, tau)?;
            let (x4, v4) = (x + v3 * h, v + k3 * h);
            let k4 = self.acceleration(t + h, &x4, &v4, tau)?;
            self.pos = x + (v + v2 * 2.0 + v3 * 2.0 + v4) * (h / 6.0);
            self.vel = v + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
        self.t = t_next;
        let (x, v) = (self.pos, self.vel);
        self.acc = self.acceleration(t_next, &x, &v, tau)?;
        Ok(self.sample())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::presets::preset;
    use crate::realtime::{Options, Output, Solver};

    /// τ = τ_ideal of a smooth motion held constant is not that motion, but the acceleration
    /// map must invert the inverse model exactly: A⁻¹(τ_ideal(X, Ẋ, Ẍ) − b) = Ẍ.
    #[test]
    fn acceleration_inverts_the_inverse_model() {
        let robot = preset("zhang2018-regular").unwrap();
        let mut p = RigidPlant::new(&robot);
        let st = crate::trajectory::state_at(&robot, 0.3).unwrap();
        let acc = Vector3::new(0.3, -0.7, 0.4);
        let mut out = Output::default();
        let s = Solver::with_options(
            &robot,
            Options {
                friction: false,
                reactions: false,
            },
        );
        s.solve(&State { acc, ..st }, &mut out).unwrap();
        let back = p
            .acceleration(0.3, &st.pos, &st.vel, &out.tau_ideal)
            .unwrap();
        assert!((back - acc).amax() < 1e-9, "{back} vs {acc}");
    }

    /// Driven by the inverse model's τ(t) sampled finely, the plant follows the trajectory; the
    /// error at the end of one 1 ms period with τ held falls as h² (ZOH) — here checked as the
    /// one-step consistency: with τ from the midpoint the state after 1 ms is within 1e-9 m.
    #[test]
    fn one_period_matches_the_trajectory() {
        let robot = preset("zhang2018-regular").unwrap();
        let mut p = RigidPlant::new(&robot);
        let s = Solver::with_options(
            &robot,
            Options {
                friction: false,
                reactions: false,
            },
        );
        let (t0, dt) = (0.2, 1e-3);
        let st0 = crate::trajectory::state_at(&robot, t0).unwrap();
        let mid = crate::trajectory::state_at(&robot, t0 + dt / 2.0).unwrap();
        let mut out = Output::default();
        s.solve(&mid, &mut out).unwrap();
        p.start(t0, &st0.pos, &st0.vel, &out.tau_ideal).unwrap();
        let end = p.step(&out.tau_ideal, t0 + dt).unwrap();
        let want = crate::trajectory::state_at(&robot, t0 + dt).unwrap();
        // Midpoint-held τ: position error O(dt³ τ̇ / m) ≈ 1e-10 m here.
        assert!((end.pos - want.pos).amax() < 1e-9, "{}", end.pos - want.pos);
        assert!((end.vel - want.vel).amax() < 1e-6, "{}", end.vel - want.vel);
        assert!(p.step(&out.tau_ideal, t0).is_err(), "stepping back");
    }
}
