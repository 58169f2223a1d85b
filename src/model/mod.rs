//! Robot description: the constants of a 3-RPS robot (geometry, bodies, friction, load,
//! trajectory). Pinocchio's `Model`: nothing here changes while a trajectory is evaluated.
//!
//! Frames and conventions are those of `docs/model.md` §1: fixed frame O1 with z up, every
//! revolute axis parallel to the fixed y axis, platform frame O2 at the platform's
//! geometric centre, generalised coordinates X = (x, z, θ) with O2 = (x, y0, z) and the
//! platform rotation R_y(π/2 − θ). All quantities are SI.

pub mod config;
pub mod control;
pub mod forward;
pub mod identify;
pub mod presets;

pub use control::{ControlSpec, Feedforward, PlantSpec};

use crate::kinematics::TaskCoordinates;
use nalgebra::{Matrix3, Vector3};

/// Tolerance on leg planarity, relative to the robot's characteristic length (docs/model.md §1):
/// the three legs must satisfy R_n,y − s_n,y = O2_y within `PLANARITY_TOL · L_c`.
pub const PLANARITY_TOL: f64 = 1e-6;

/// Fixed geometry of the three legs.
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    /// Revolute joint centres R_n in the fixed frame, m.
    pub base_joints: [Vector3<f64>; 3],
    /// Revolute axes a_n, unit vectors in the fixed frame (docs/model.md §10). Leg n moves in
    /// the plane through R_n normal to a_n. Default: all ŷ (the paper's layout, Part I).
    pub revolute_axes: [Vector3<f64>; 3],
    /// Spherical joint centres s_n in the platform frame, m.
    pub platform_joints: [Vector3<f64>; 3],
    /// Leg length ρ_n (revolute axis to ball centre) at zero drive input, m: q_n = ρ_n − L_n.
    pub zero_lengths: [f64; 3],
    /// Optional stroke limits on the drive input q_n, m: `[q_min, q_max]`, same for every leg.
    /// Default: none (only ρ_n > 0 is required).
    pub stroke: Option<[f64; 2]>,
}

impl Geometry {
    /// The paper's axes: every revolute axis along the fixed y (the default of `revolute_axes`).
    pub fn parallel_y_axes() -> [Vector3<f64>; 3] {
        [Vector3::y(); 3]
    }

    /// True when every revolute axis is exactly +ŷ (the paper's family, Part I): the layout the
    /// planar formulas of Part I serve.
    pub fn axes_are_y(&self) -> bool {
        self.revolute_axes.iter().all(|a| *a == Vector3::y())
    }

    /// R_n,y − s_n,y for each leg, m: the y of O2 that puts leg n in a plane y = const
    /// (docs/model.md §1). All three are equal on a valid geometry.
    pub fn leg_plane_offsets(&self) -> [f64; 3] {
        std::array::from_fn(|n| self.base_joints[n].y - self.platform_joints[n].y)
    }

    /// The common y coordinate of O2 that keeps every leg in a plane y = const, m
    /// (docs/model.md §1: O2_y = R_n,y − s_n,y). Uses leg 1; [`Geometry::planarity_error`] checks the others.
    pub fn platform_y(&self) -> f64 {
        self.base_joints[0].y - self.platform_joints[0].y
    }

    /// Largest difference of R_n,y − s_n,y ([`Geometry::leg_plane_offsets`]) between legs, m.
    pub fn planarity_error(&self) -> f64 {
        let y = self.leg_plane_offsets();
        let max = y.iter().copied().fold(f64::MIN, f64::max);
        let min = y.iter().copied().fold(f64::MAX, f64::min);
        max - min
    }

    /// Characteristic length L_c, m: the platform's circumradius (largest |s_n|).
    /// Used to non-dimensionalise Jacobians, wrenches and singular values (docs/model.md §4).
    pub fn characteristic_length(&self) -> f64 {
        self.platform_joints
            .iter()
            .map(|s| s.norm())
            .fold(0.0, f64::max)
    }
}

/// The moving platform as a rigid body.
#[derive(Debug, Clone, PartialEq)]
pub struct PlatformBody {
    /// Mass m_d, kg.
    pub mass: f64,
    /// Inertia tensor about the COM in the platform frame, kg·m².
    pub inertia: Matrix3<f64>,
    /// COM in the platform frame, m. Default: the origin O2.
    pub com: Vector3<f64>,
}

/// One of the two bodies of a leg (the base cylinder or the rod), same for all three legs.
/// Its body frame is z = u_n (along the leg, up), y = ŷ, x = ŷ × u_n (docs/model.md §1).
#[derive(Debug, Clone, PartialEq)]
pub struct LegBody {
    /// Mass, kg.
    pub mass: f64,
    /// Distance along the leg of the COM, m: from the revolute axis for the base (p),
    /// from the ball centre for the rod (m).
    pub com_offset: f64,
    /// Inertia tensor about the COM in the leg body frame, kg·m².
    pub inertia: Matrix3<f64>,
}

/// How the friction normal forces and the friction forces are made consistent (docs/model.md §7).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Coupling {
    /// The paper's procedure: normals from the frictionless reactions.
    OnePass,
    /// Normals and friction solved together to a fixed point (default).
    Coupled,
}

impl Coupling {
    /// The config-file spelling.
    pub fn as_str(&self) -> &'static str {
        match self {
            Coupling::OnePass => "one-pass",
            Coupling::Coupled => "coupled",
        }
    }
}

/// The sign function used by the Coulomb term.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SignModel {
    /// sgn(v) with sgn(0) = 0, where |v| ≤ `zero_velocity` (m/s at the sliding surface) counts as 0.
    Exact { zero_velocity: f64 },
    /// tanh(v / v_s) with the stiction transition velocity v_s, m/s at the sliding surface.
    Tanh { transition_velocity: f64 },
}

impl SignModel {
    /// The sign of a sliding-surface speed `v` (m/s) under this model, in [−1, 1].
    pub fn sign(&self, v: f64) -> f64 {
        match *self {
            SignModel::Exact { zero_velocity } => {
                if v.abs() <= zero_velocity {
                    0.0
                } else {
                    v.signum()
                }
            }
            SignModel::Tanh {
                transition_velocity,
            } => (v / transition_velocity).tanh(),
        }
    }
}

/// Default threshold below which a sliding speed counts as zero, m/s (docs/model.md §7).
pub const ZERO_VELOCITY: f64 = 1e-12;

/// The friction coefficients of one joint class (prismatic, revolute or spherical),
/// the same for the three joints of that class (docs/model.md §7, §11).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClassFriction {
    /// Kinetic Coulomb coefficient μ_c, dimensionless. Config `coulomb`; default: the top-level
    /// `[friction] coulomb`, itself default 0.
    pub coulomb: f64,
    /// Static coefficient μ_s ≥ μ_c, dimensionless, used by forward dynamics only. Config
    /// `static`; default: the top-level `[friction] static` if given, else this class's μ_c.
    pub stiction: f64,
    /// Viscous coefficient f_v, N·s/m at the sliding surface. Config `viscous`; default: the
    /// top-level `[friction] viscous`, itself default 0.
    pub viscous: f64,
}

impl ClassFriction {
    /// μ_c = μ_s = `coulomb`, f_v = `viscous`.
    pub fn new(coulomb: f64, viscous: f64) -> Self {
        ClassFriction {
            coulomb,
            stiction: coulomb,
            viscous,
        }
    }
}

/// The three joint classes of a leg, in the order of the per-class friction tables.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointClass {
    /// The actuated prismatic joints P_n.
    Prismatic,
    /// The base revolute joints R_n.
    Revolute,
    /// The platform ball joints S_n.
    Spherical,
}

impl JointClass {
    /// All three, in config order.
    pub const ALL: [JointClass; 3] = [
        JointClass::Prismatic,
        JointClass::Revolute,
        JointClass::Spherical,
    ];

    /// The config-file spelling (`[friction.<name>]`).
    pub fn as_str(&self) -> &'static str {
        match self {
            JointClass::Prismatic => "prismatic",
            JointClass::Revolute => "revolute",
            JointClass::Spherical => "spherical",
        }
    }
}

/// "Coulomb + viscous" friction parameters of the nine joints (paper §5, docs/model.md §7),
/// per joint class. A Part I config (top-level `coulomb`, `viscous` only) gives all three
/// classes the same coefficients.
#[derive(Debug, Clone, PartialEq)]
pub struct Friction {
    /// The prismatic joints P_n: f = −(f_v q̇ + μ_c N_P sgn q̇).
    pub prismatic: ClassFriction,
    /// The revolute joints R_n: torque −r_R (f_v r_R ω + μ_c N_R sgn ω).
    pub revolute: ClassFriction,
    /// The ball joints S_n: torque −r_S (f_v r_S ω_rel + μ_c N_S ω_rel/|ω_rel|).
    pub spherical: ClassFriction,
    /// Contact radius of the revolute pins r_R, m. Default 0.
    pub revolute_radius: f64,
    /// Contact radius of the balls r_S, m. Default 0.
    pub spherical_radius: f64,
    /// Coupling between normals and friction. Default [`Coupling::Coupled`].
    pub coupling: Coupling,
    /// Sign model of the Coulomb term. Default exact with 1e-12 m/s.
    pub sign: SignModel,
}

impl Friction {
    /// No friction at all.
    pub fn none() -> Self {
        Self::uniform(0.0, 0.0, 0.0, 0.0)
    }

    /// The same μ_c (= μ_s) and f_v in all nine joints (the paper's model), radii r_R, r_S in m,
    /// coupled, exact sign with [`ZERO_VELOCITY`].
    pub fn uniform(
        coulomb: f64,
        viscous: f64,
        revolute_radius: f64,
        spherical_radius: f64,
    ) -> Self {
        let c = ClassFriction::new(coulomb, viscous);
        Friction {
            prismatic: c,
            revolute: c,
            spherical: c,
            revolute_radius,
            spherical_radius,
            coupling: Coupling::Coupled,
            sign: SignModel::Exact {
                zero_velocity: ZERO_VELOCITY,
            },
        }
    }

    /// The coefficients of one class.
    pub fn class(&self, c: JointClass) -> &ClassFriction {
        match c {
            JointClass::Prismatic => &self.prismatic,
            JointClass::Revolute => &self.revolute,
            JointClass::Spherical => &self.spherical,
        }
    }

    /// Mutable access to the coefficients of one class.
    pub fn class_mut(&mut self, c: JointClass) -> &mut ClassFriction {
        match c {
            JointClass::Prismatic => &mut self.prismatic,
            JointClass::Revolute => &mut self.revolute,
            JointClass::Spherical => &mut self.spherical,
        }
    }

    /// True when the three classes have the same coefficients (a Part I config).
    pub fn is_uniform(&self) -> bool {
        self.prismatic == self.revolute && self.prismatic == self.spherical
    }

    /// The reference Coulomb coefficient, dimensionless: the largest μ_c of the three classes
    /// (= the paper's single μ_c for a uniform config). The continuation in μ scales every
    /// class by one factor s ∈ [0, 1]; a fold at s* is reported as μ* = s*·(this).
    pub fn reference_coulomb(&self) -> f64 {
        self.prismatic
            .coulomb
            .max(self.revolute.coulomb)
            .max(self.spherical.coulomb)
    }

    /// Every class's μ_c (and μ_s) and f_v multiplied by `s` (s = 0: frictionless).
    pub fn scaled(&self, s: f64) -> Self {
        let mut f = self.clone();
        for c in JointClass::ALL {
            let k = f.class_mut(c);
            k.coulomb *= s;
            k.stiction *= s;
            k.viscous *= s;
        }
        f
    }
}

/// External wrench on the platform, applied at O2, fixed-frame components.
#[derive(Debug, Clone, PartialEq)]
pub struct Load {
    /// Force, N.
    pub force: Vector3<f64>,
    /// Moment, N·m.
    pub moment: Vector3<f64>,
}

/// One coordinate of a harmonic trajectory: offset + amplitude·sin(2π·frequency·t + phase).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Harmonic {
    /// Offset, m or rad. Default 0.
    pub offset: f64,
    /// Amplitude, m or rad. Default 0.
    pub amplitude: f64,
    /// Frequency, Hz. Default 1.
    pub frequency: f64,
    /// Phase, rad. Default 0.
    pub phase: f64,
}

impl Harmonic {
    /// A constant coordinate.
    pub fn constant(offset: f64) -> Self {
        Harmonic {
            offset,
            amplitude: 0.0,
            frequency: 1.0,
            phase: 0.0,
        }
    }

    /// Value, first and second time derivative at time `t` (s), exact.
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let w = 2.0 * std::f64::consts::PI * self.frequency;
        let a = w * t + self.phase;
        (
            self.offset + self.amplitude * a.sin(),
            self.amplitude * w * a.cos(),
            -self.amplitude * w * w * a.sin(),
        )
    }
}

/// Where the trajectory's poses come from.
#[derive(Debug, Clone, PartialEq)]
pub enum TrajectorySource {
    /// The three task coordinates each harmonic (in the order of [`TrajectorySpec::task`],
    /// canonical x, y, z, roll, pitch (or θ), yaw), with exact derivatives.
    Harmonic {
        /// One harmonic per task coordinate, m or rad.
        coords: [Harmonic; 3],
    },
    /// Poses read from a CSV file (columns t and the three task coordinates in s, m, rad),
    /// already loaded. Derivatives by [`crate::trajectory`]'s stated method.
    Samples {
        /// Path as written in the config (for messages and for writing the config back).
        path: String,
        /// Sample times, s (strictly increasing).
        t: Vec<f64>,
        /// The task coordinates at each time (order of [`TrajectorySpec::task`]), m or rad.
        poses: Vec<Vector3<f64>>,
    },
}

/// The trajectory to run: a source, the sampling, the task coordinates it is written in and
/// the start of the parasitic solve (docs/model.md §10).
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectorySpec {
    /// Duration, s. Samples at t_i = i·duration/(samples − 1).
    pub duration: f64,
    /// Number of samples (≥ 2), both ends included.
    pub samples: usize,
    /// The poses.
    pub source: TrajectorySource,
    /// The three task coordinates the poses are written in (Part I: x, z, θ).
    pub task: TaskCoordinates,
    /// Start of the parasitic solve at t = 0: the parasitic coordinates in the order of
    /// [`TaskCoordinates::parasitic_indices`] (m, rad). Config `guess`; default 0 each.
    pub guess: [f64; 3],
}

impl TrajectorySpec {
    /// A harmonic trajectory in the paper's task coordinates (x, z, θ), guess 0.
    pub fn paper(duration: f64, samples: usize, x: Harmonic, z: Harmonic, theta: Harmonic) -> Self {
        TrajectorySpec {
            duration,
            samples,
            source: TrajectorySource::Harmonic {
                coords: [x, z, theta],
            },
            task: TaskCoordinates::PAPER,
            guess: [0.0; 3],
        }
    }
}

/// A complete robot: everything the tool needs, constant along a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    /// Name, free text.
    pub name: String,
    /// Gravity vector, m/s², fixed frame. Default (0, 0, −9.80665).
    pub gravity: Vector3<f64>,
    /// Leg geometry.
    pub geometry: Geometry,
    /// Moving platform.
    pub platform: PlatformBody,
    /// The legs' base cylinders (same for every leg).
    pub base: LegBody,
    /// The legs' telescopic rods (same for every leg).
    pub rod: LegBody,
    /// Friction in all nine joints.
    pub friction: Friction,
    /// External load on the platform.
    pub load: Load,
    /// Trajectory, if the config has one.
    pub trajectory: Option<TrajectorySpec>,
    /// Closed-loop settings (`[control]`, docs/model.md §12), if the config has them.
    pub control: Option<ControlSpec>,
    /// Where the simulated robot differs from this model (`[plant]`), if the config says.
    pub plant: Option<PlantSpec>,
    /// Forward-dynamics settings (`[forward]`, docs/model.md §11), if the config has them.
    pub forward: Option<forward::ForwardSpec>,
    /// Identification settings (`[identify]`, docs/model.md §13), if the config has them.
    pub identify: Option<identify::IdentifySpec>,
}

impl Robot {
    /// The three task coordinates the robot is driven in (docs/model.md §10), canonical order
    /// x, y, z, roll, pitch (or θ), yaw restricted to the three chosen: the trajectory's if the
    /// config has one, else (x, z, θ) for the paper's family (every axis ŷ) and (z, roll, pitch)
    /// otherwise. Every (X, Ẋ, Ẍ) the library takes for this robot is in these coordinates.
    pub fn task_coordinates(&self) -> TaskCoordinates {
        match &self.trajectory {
            Some(t) => t.task,
            None if self.geometry.axes_are_y() => TaskCoordinates::PAPER,
            None => TaskCoordinates::HEAVE_ROLL_PITCH,
        }
    }

    /// The names of [`Robot::task_coordinates`] in order, e.g. `["x", "z", "theta"]`.
    pub fn task_coordinate_names(&self) -> [&'static str; 3] {
        self.task_coordinates().0.map(|c| c.name())
    }

    /// True for the paper's family as Part I models it: every revolute axis exactly ŷ and task
    /// coordinates (x, z, θ). These robots take the closed-form Part I paths (kinematics,
    /// Lagrange, planar real-time solve); every other robot takes the general paths of
    /// docs/model.md §10.
    pub fn is_paper_family(&self) -> bool {
        self.geometry.axes_are_y() && self.task_coordinates().is_paper()
    }

    /// The start of the parasitic solve at t = 0 ([`TrajectorySpec::guess`]; 0 without a
    /// trajectory), in the order of [`TaskCoordinates::parasitic_indices`].
    pub fn parasitic_guess(&self) -> [f64; 3] {
        self.trajectory.as_ref().map_or([0.0; 3], |t| t.guess)
    }
}

#[cfg(test)]
mod tests {
    use super::presets::preset;

    #[test]
    fn plane_offsets_and_planarity_error() {
        let mut g = preset("zhang2018-regular").unwrap().geometry;
        let y0 = g.leg_plane_offsets();
        assert_eq!(y0[0], g.platform_y());
        // Planar up to the rounding of the preset's joint coordinates.
        assert!(g.planarity_error() < 1e-15, "{}", g.planarity_error());
        g.platform_joints[2].y -= 1e-3;
        let y = g.leg_plane_offsets();
        assert_eq!((y[0], y[1]), (y0[0], y0[1]));
        assert!((y[2] - y0[2] - 1e-3).abs() < 1e-15);
        assert!((g.planarity_error() - 1e-3).abs() < 1e-15);
    }
}
