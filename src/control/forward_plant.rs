//! The forward-dynamics plant (docs/model.md §11–12): `rps3 control` with friction.
//! `(X, Ẋ, τ held over a period) => state at the period's end, friction loads, stuck joints`,
//! by [`crate::dynamics::forward_run::Simulator`] with a constant drive per period (zero-order
//! hold): at each new τ the stuck joints whose cone it exceeds are decided again, then the
//! integrator (error-controlled, stick/slip events) runs to the period's end.

use super::plant::{Plant, PlantFailure, PlantSample};
use crate::dynamics::forward_drive::Drive;
use crate::dynamics::forward_run::{Settings, SimError, Simulator, Stiction};
use crate::kinematics::TaskCoordinates;
use crate::model::Robot;
use nalgebra::Vector3;

/// The forward-dynamics plant (module doc).
pub struct ForwardPlant {
    robot: Robot,
    task: TaskCoordinates,
    settings: Settings,
    guess: [f64; 3],
    sim: Option<Simulator>,
}

fn failure(e: SimError) -> PlantFailure {
    PlantFailure {
        t: e.t,
        cause: e.cause,
        jamming: e.jamming,
    }
}

impl ForwardPlant {
    /// `(robot, settings) => plant` in the paper's task coordinates (x, z, θ).
    pub fn new(robot: &Robot, settings: Settings) -> Self {
        Self::with_task(robot, TaskCoordinates::PAPER, settings, [0.0; 3])
    }

    /// `(robot, task coordinates, settings, guess of the parasitic coordinates) => plant` for
    /// any revolute axes (docs/model.md §10).
    pub fn with_task(
        robot: &Robot,
        task: TaskCoordinates,
        settings: Settings,
        guess: [f64; 3],
    ) -> Self {
        ForwardPlant {
            robot: robot.clone(),
            task,
            settings,
            guess,
            sim: None,
        }
    }

    /// The simulator of the current run (events, step statistics), after [`Plant::start`].
    pub fn simulator(&self) -> Option<&Simulator> {
        self.sim.as_ref()
    }

    fn sample(sim: &Simulator) -> PlantSample {
        let y = sim.y();
        let st = sim.stuck();
        PlantSample {
            t: sim.t(),
            pos: y.fixed_rows::<3>(0).into_owned(),
            vel: y.fixed_rows::<3>(3).into_owned(),
            acc: sim.current().fw.acc,
            loads: sim.current().fw.friction_loads(),
            // PlantSample order P1..3, R1..3, S1..3; the simulator's R1..3, P1..3, S1..3.
            stuck: std::array::from_fn(|k| match k / 3 {
                0 => st[3 + k % 3],
                1 => st[k % 3],
                _ => st[k],
            }),
        }
    }
}

impl Plant for ForwardPlant {
    fn describe(&self) -> String {
        let s = match self.settings.stiction {
            Stiction::Exact => "exact stiction".to_string(),
            Stiction::Regularized {
                transition_velocity,
            } => format!("regularized stiction, v_s = {transition_velocity:e} m/s"),
        };
        format!(
            "forward dynamics with coupled friction, {s}, rtol {:e}",
            self.settings.tol.rtol
        )
    }

    fn start(
        &mut self,
        t0: f64,
        pos: &Vector3<f64>,
        vel: &Vector3<f64>,
        tau: &Vector3<f64>,
    ) -> Result<PlantSample, PlantFailure> {
        let drive = Drive::Constant(*tau);
        let sim = Simulator::new(
            &self.robot,
            self.task,
            self.settings,
            t0,
            pos,
            vel,
            &drive,
            self.guess,
        )
        .map_err(failure)?;
        let s = Self::sample(&sim);
        self.sim = Some(sim);
        Ok(s)
    }

    fn step(&mut self, tau: &Vector3<f64>, t_next: f64) -> Result<PlantSample, PlantFailure> {
        let sim = self.sim.as_mut().ok_or_else(|| PlantFailure {
            t: t_next,
            cause: "the plant was stepped before start".into(),
            jamming: false,
        })?;
        if !(t_next >= sim.t() && t_next.is_finite()) {
            return Err(PlantFailure {
                t: sim.t(),
                cause: format!("cannot step to t = {t_next} s"),
                jamming: false,
            });
        }
        let drive = Drive::Constant(*tau);
        sim.hold(&drive).map_err(failure)?;
        sim.advance_to(t_next, &drive).map_err(failure)?;
        Ok(Self::sample(sim))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::RigidPlant;
    use crate::model::presets::preset;

    /// With μ = 0 the forward plant equals the rigid plant (RK4, 1e-4 s steps) over ten 1 ms
    /// periods under changing τ.
    #[test]
    fn frictionless_forward_plant_equals_the_rigid_plant() {
        let mut robot = preset("zhang2018-regular").unwrap();
        robot.friction = robot.friction.scaled(0.0);
        let st = crate::trajectory::state_at(&robot, 0.2).unwrap();
        let mut rigid = RigidPlant::new(&robot);
        let mut fwd = ForwardPlant::new(
            &robot,
            Settings {
                tol: crate::integrate::Tolerances {
                    rtol: 1e-11,
                    atol: 1e-13,
                },
                ..Settings::default()
            },
        );
        let tau0 = Vector3::new(-480.0, 470.0, 120.0);
        rigid.start(0.2, &st.pos, &st.vel, &tau0).unwrap();
        fwd.start(0.2, &st.pos, &st.vel, &tau0).unwrap();
        for k in 1..=10 {
            let tau = tau0 + Vector3::new(3.0, -2.0, 1.0) * k as f64;
            let t = 0.2 + 1e-3 * k as f64;
            let a = rigid.step(&tau, t).unwrap();
            let b = fwd.step(&tau, t).unwrap();
            assert!((a.pos - b.pos).amax() < 1e-11, "{}", a.pos - b.pos);
            assert!((a.vel - b.vel).amax() < 1e-9, "{}", a.vel - b.vel);
            assert!(b.stuck.iter().all(|s| !s));
        }
    }
}
