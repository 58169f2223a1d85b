//! The full 6-coordinate platform pose and the choice of three task coordinates
//! (docs/model.md §10).
//!
//! Pose p = (x, y, z, roll, pitch, yaw): O2 = (x, y, z) in the fixed frame (m) and the
//! platform rotation R = R_z(yaw)·R_y(pitch)·R_x(roll) (rad). The paper's θ is π/2 − pitch.
//! Angular velocity ω = E(p)·(roll̇, pitcḣ, yaẇ) with the columns of E the rotation axes
//! e_roll = R_z R_y x̂, e_pitch = R_z ŷ, e_yaw = ẑ (so ∂R/∂p_k = \[e_k\]× R).

use nalgebra::{Matrix3, Vector3};
use std::f64::consts::FRAC_PI_2;
use std::ops::{Add, Mul, Neg, Sub};

/// The six pose coordinates, in canonical order, plus θ = π/2 − pitch (the paper's angle).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Coordinate {
    /// O2_x, m.
    X,
    /// O2_y, m.
    Y,
    /// O2_z, m.
    Z,
    /// Rotation about the fixed x axis (applied first), rad.
    Roll,
    /// Rotation about y (second), rad.
    Pitch,
    /// Rotation about the fixed z axis (last), rad.
    Yaw,
    /// θ = π/2 − pitch, rad (the paper's angle of the platform normal from the x axis).
    Theta,
}

impl Coordinate {
    /// Every name, canonical order (θ last: it stands for pitch).
    pub const ALL: [Coordinate; 7] = [
        Coordinate::X,
        Coordinate::Y,
        Coordinate::Z,
        Coordinate::Roll,
        Coordinate::Pitch,
        Coordinate::Yaw,
        Coordinate::Theta,
    ];

    /// The config / command-line name.
    pub fn name(&self) -> &'static str {
        match self {
            Coordinate::X => "x",
            Coordinate::Y => "y",
            Coordinate::Z => "z",
            Coordinate::Roll => "roll",
            Coordinate::Pitch => "pitch",
            Coordinate::Yaw => "yaw",
            Coordinate::Theta => "theta",
        }
    }

    /// From a name (`x`, `y`, `z`, `roll`, `pitch`, `yaw`, `theta`).
    pub fn from_name(s: &str) -> Option<Coordinate> {
        Coordinate::ALL.into_iter().find(|c| c.name() == s)
    }

    /// True for the angles (rad), false for the positions (m).
    pub fn is_angle(&self) -> bool {
        !matches!(self, Coordinate::X | Coordinate::Y | Coordinate::Z)
    }

    /// `(index k into p = (x, y, z, roll, pitch, yaw), sign s, offset o)` with p_k = o + s·c.
    pub fn map(&self) -> (usize, f64, f64) {
        match self {
            Coordinate::X => (0, 1.0, 0.0),
            Coordinate::Y => (1, 1.0, 0.0),
            Coordinate::Z => (2, 1.0, 0.0),
            Coordinate::Roll => (3, 1.0, 0.0),
            Coordinate::Pitch => (4, 1.0, 0.0),
            Coordinate::Yaw => (5, 1.0, 0.0),
            Coordinate::Theta => (4, -1.0, FRAC_PI_2),
        }
    }
}

/// The three task coordinates a trajectory (and `State`) is written in, in canonical order
/// x, y, z, roll, pitch (or θ), yaw. The other three pose coordinates are parasitic: solved
/// from the leg-plane constraints (`kinematics::parasitic`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TaskCoordinates(pub [Coordinate; 3]);

impl TaskCoordinates {
    /// The paper's (x, z, θ) (Part I).
    pub const PAPER: TaskCoordinates =
        TaskCoordinates([Coordinate::X, Coordinate::Z, Coordinate::Theta]);
    /// (z, roll, pitch): the usual choice for the tangent (Lee–Shah / Tsai) layout.
    pub const HEAVE_ROLL_PITCH: TaskCoordinates =
        TaskCoordinates([Coordinate::Z, Coordinate::Roll, Coordinate::Pitch]);

    /// Three distinct coordinates (θ and pitch count as the same), sorted into canonical order;
    /// the reason if not.
    pub fn new(mut c: [Coordinate; 3]) -> Result<Self, String> {
        c.sort_by_key(|k| k.map().0);
        for i in 0..2 {
            if c[i].map().0 == c[i + 1].map().0 {
                return Err(format!(
                    "task coordinates must be three different ones of x, y, z, roll, pitch (or theta), yaw; \
                     found {} twice",
                    if c[i].map().0 == 4 { "pitch/theta".to_string() } else { c[i].name().to_string() }
                ));
            }
        }
        Ok(TaskCoordinates(c))
    }

    /// Indices into p of the three task coordinates.
    pub fn task_indices(&self) -> [usize; 3] {
        self.0.map(|c| c.map().0)
    }

    /// Indices into p of the three parasitic coordinates, ascending.
    pub fn parasitic_indices(&self) -> [usize; 3] {
        let t = self.task_indices();
        let mut out = [0; 3];
        let mut i = 0;
        for k in 0..6 {
            if !t.contains(&k) {
                out[i] = k;
                i += 1;
            }
        }
        out
    }

    /// The names, e.g. `x,z,theta`.
    pub fn names(&self) -> String {
        self.0.map(|c| c.name()).join(",")
    }

    /// True when the coordinates are the paper's (x, z, θ).
    pub fn is_paper(&self) -> bool {
        *self == Self::PAPER
    }
}

/// R_x(a), R_y(a), R_z(a).
fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}
fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// `(roll, pitch, yaw) => R = R_z(yaw)·R_y(pitch)·R_x(roll)` (docs/model.md §10).
pub fn rotation(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    rot_z(yaw) * super::rot_y(pitch) * rot_x(roll)
}

/// `(roll, pitch, yaw) => E` with ω = E·(roll̇, pitcḣ, yaẇ): columns e_roll = R_z R_y x̂,
/// e_pitch = R_z ŷ, e_yaw = ẑ (fixed frame).
pub fn euler_rate_matrix(pitch: f64, yaw: f64) -> Matrix3<f64> {
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    euler_rate_from_sin_cos([0.0, sp, sy], [1.0, cp, cy], 0.0, 1.0)
}

/// `(sin, cos) of (roll, pitch, yaw) => R = R_z(yaw)·R_y(pitch)·R_x(roll)`, over any number
/// type (f64, or the dual numbers of the Lagrange derivatives): the one place of the formula.
#[inline(always)]
pub fn rotation_from_sin_cos<T>(s: [T; 3], c: [T; 3]) -> Matrix3<T>
where
    T: nalgebra::Scalar
        + Copy
        + Mul<Output = T>
        + Add<Output = T>
        + Sub<Output = T>
        + Neg<Output = T>,
{
    let ([sr, sp, sy], [cr, cp, cy]) = (s, c);
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// `(sin, cos) of (roll, pitch, yaw) => E` with ω = E·(roll̇, pitcḣ, yaẇ), over any number type
/// (`zero`, `one` of that type; roll does not enter).
pub fn euler_rate_from_sin_cos<T>(s: [T; 3], c: [T; 3], zero: T, one: T) -> Matrix3<T>
where
    T: nalgebra::Scalar + Copy + Mul<Output = T> + Neg<Output = T>,
{
    let ([_, sp, sy], [_, cp, cy]) = (s, c);
    Matrix3::new(cy * cp, -sy, zero, sy * cp, cy, zero, -sp, zero, one)
}

/// `(angles, rates, accelerations) => (ω, α)`, rad/s and rad/s²:
/// ω = E ȧ, α = E ä + Ė ȧ with Ė ȧ = yaẇ ẑ × (pitcḣ e_pitch) + (yaẇ ẑ + pitcḣ e_pitch) × (roll̇ e_roll).
pub fn angular_motion(
    pitch: f64,
    yaw: f64,
    rates: &Vector3<f64>,
    accs: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    angular_motion_with(&euler_rate_matrix(pitch, yaw), rates, accs)
}

/// [`angular_motion`] with the rate matrix E already formed: α = E ä + Ė ȧ
/// ([`angular_rate_terms`]).
#[inline]
pub fn angular_motion_with(
    e: &Matrix3<f64>,
    rates: &Vector3<f64>,
    accs: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let (omega, edot) = angular_rate_terms(e, rates);
    (omega, e * accs + edot)
}

/// `(E, angle rates ȧ) => (ω, Ė ȧ)`, rad/s and rad/s²: ω = E ȧ and the rate part of the angular
/// acceleration, Ė ȧ = yaẇ ẑ × (pitcḣ e_pitch) + (yaẇ ẑ + pitcḣ e_pitch) × (roll̇ e_roll)
/// (α = E ä + Ė ȧ, [`angular_motion`]), for a caller that has no ä yet.
#[inline(always)]
pub fn angular_rate_terms(e: &Matrix3<f64>, rates: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let (e_r, e_p, e_y) = (
        e.column(0).into_owned(),
        e.column(1).into_owned(),
        e.column(2).into_owned(),
    );
    let omega = e * rates;
    let w2 = e_y * rates[2] + e_p * rates[1];
    let edot = (e_y * rates[2]).cross(&(e_p * rates[1])) + w2.cross(&(e_r * rates[0]));
    (omega, edot)
}

/// Largest angle change (rad) that [`AngleTrig::update`] applies by the addition theorem
/// (the Taylor remainders δ⁷/5040 and δ⁸/40320 are below 10⁻²⁴ there).
pub const ANGLE_STEP_SERIES_MAX: f64 = 1e-3;

/// The sines and cosines of (roll, pitch, yaw), kept with the angles (rad) they belong to, so
/// that a Newton loop over some of them recomputes only the ones it changed; the rotation R and
/// the rate matrix E from them (the same formulas as [`rotation`], [`euler_rate_matrix`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AngleTrig {
    /// (roll, pitch, yaw), rad.
    pub angle: [f64; 3],
    /// Their sines.
    pub sin: [f64; 3],
    /// Their cosines.
    pub cos: [f64; 3],
}

impl AngleTrig {
    /// `p = (x, y, z, roll, pitch, yaw) => sines and cosines of the angles`.
    pub fn new(p: &[f64; 6]) -> Self {
        let angle = [p[3], p[4], p[5]];
        let sc = angle.map(f64::sin_cos);
        AngleTrig {
            angle,
            sin: sc.map(|v| v.0),
            cos: sc.map(|v| v.1),
        }
    }

    /// `p => self` for the angles of p, recomputing only those that changed. A change δ with
    /// |δ| ≤ [`ANGLE_STEP_SERIES_MAX`] (a Newton correction) goes through the addition theorem
    /// with sin δ, cos δ from their Taylor series (truncation below 10⁻²⁴ there), else sin_cos.
    #[inline]
    pub fn update(&mut self, p: &[f64; 6]) {
        for i in 0..3 {
            if p[3 + i] != self.angle[i] {
                let d = p[3 + i] - self.angle[i];
                self.angle[i] = p[3 + i];
                if d.abs() <= ANGLE_STEP_SERIES_MAX {
                    let d2 = d * d;
                    let sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0));
                    let cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0));
                    let (s, c) = (self.sin[i], self.cos[i]);
                    self.sin[i] = s * cd + c * sd;
                    self.cos[i] = c * cd - s * sd;
                } else {
                    (self.sin[i], self.cos[i]) = p[3 + i].sin_cos();
                }
            }
        }
    }

    /// R = R_z(yaw)·R_y(pitch)·R_x(roll), platform → fixed.
    #[inline]
    pub fn rotation(&self) -> Matrix3<f64> {
        rotation_from_sin_cos(self.sin, self.cos)
    }

    /// E with ω = E·(roll̇, pitcḣ, yaẇ) ([`euler_rate_matrix`]).
    #[inline]
    pub fn rate_matrix(&self) -> Matrix3<f64> {
        euler_rate_from_sin_cos(self.sin, self.cos, 0.0, 1.0)
    }
}

/// A full platform pose: O2 in the fixed frame and the ZYX angles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FullPose {
    /// O2 = (x, y, z), m, fixed frame.
    pub position: Vector3<f64>,
    /// Roll, rad.
    pub roll: f64,
    /// Pitch, rad (θ = π/2 − pitch).
    pub pitch: f64,
    /// Yaw, rad.
    pub yaw: f64,
}

impl FullPose {
    /// From p = (x, y, z, roll, pitch, yaw), m and rad.
    pub fn from_array(p: [f64; 6]) -> Self {
        FullPose {
            position: Vector3::new(p[0], p[1], p[2]),
            roll: p[3],
            pitch: p[4],
            yaw: p[5],
        }
    }

    /// As p = (x, y, z, roll, pitch, yaw).
    pub fn to_array(&self) -> [f64; 6] {
        [
            self.position.x,
            self.position.y,
            self.position.z,
            self.roll,
            self.pitch,
            self.yaw,
        ]
    }

    /// The platform rotation R = R_z(yaw)·R_y(pitch)·R_x(roll), platform → fixed.
    pub fn rotation(&self) -> Matrix3<f64> {
        rotation(self.roll, self.pitch, self.yaw)
    }

    /// θ = π/2 − pitch, rad.
    pub fn theta(&self) -> f64 {
        FRAC_PI_2 - self.pitch
    }

    /// `(O2, R) => pose` with the ZYX angles of R: pitch = −asin R₃₁ ∈ [−π/2, π/2],
    /// roll = atan2(R₃₂, R₃₃), yaw = atan2(R₂₁, R₁₁) (the branch with cos pitch ≥ 0; at
    /// pitch = ±π/2 roll and yaw are not separable and yaw is returned as 0).
    pub fn from_rotation(position: Vector3<f64>, r: &Matrix3<f64>) -> Self {
        let pitch = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
        let (roll, yaw) = if r[(2, 1)].hypot(r[(2, 2)]) < 1e-12 {
            // Gimbal lock: R = R_z(yaw) R_y(±π/2) R_x(roll) depends on roll ∓ yaw only.
            ((r[(0, 1)] * pitch.signum()).atan2(r[(1, 1)]), 0.0)
        } else {
            (r[(2, 1)].atan2(r[(2, 2)]), r[(1, 0)].atan2(r[(0, 0)]))
        };
        FullPose {
            position,
            roll,
            pitch,
            yaw,
        }
    }

    /// The value of one coordinate (θ = π/2 − pitch).
    pub fn get(&self, c: Coordinate) -> f64 {
        let (k, s, o) = c.map();
        (self.to_array()[k] - o) * s
    }
}

/// A full pose with its rates and accelerations: p, ṗ, p̈ (m, rad and their time derivatives).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FullState {
    /// p = (x, y, z, roll, pitch, yaw).
    pub pos: [f64; 6],
    /// ṗ, m/s and rad/s.
    pub vel: [f64; 6],
    /// p̈, m/s² and rad/s².
    pub acc: [f64; 6],
}

impl FullState {
    /// The pose.
    pub fn pose(&self) -> FullPose {
        FullPose::from_array(self.pos)
    }

    /// O2's velocity (m/s) and acceleration (m/s²), fixed frame.
    pub fn linear(&self) -> (Vector3<f64>, Vector3<f64>) {
        (
            Vector3::new(self.vel[0], self.vel[1], self.vel[2]),
            Vector3::new(self.acc[0], self.acc[1], self.acc[2]),
        )
    }

    /// The platform's angular velocity ω (rad/s) and acceleration α (rad/s²), fixed frame.
    pub fn angular(&self) -> (Vector3<f64>, Vector3<f64>) {
        angular_motion(
            self.pos[4],
            self.pos[5],
            &Vector3::new(self.vel[3], self.vel[4], self.vel[5]),
            &Vector3::new(self.acc[3], self.acc[4], self.acc[5]),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angle_trig_equals_the_matrix_products() {
        let mut p = [0.1, -0.2, 0.5, 0.3, -1.1, 2.4];
        let mut t = AngleTrig::new(&p);
        for k in 0..4 {
            let r = rotation(p[3], p[4], p[5]);
            assert!((t.rotation() - r).amax() < 1e-15, "{k}");
            assert!((t.rate_matrix() - euler_rate_matrix(p[4], p[5])).amax() < 1e-15);
            p[3 + k % 3] += 0.37;
            t.update(&p);
        }
        // Small steps (a Newton loop's corrections) by the addition theorem, chained: still
        // the directly computed sines and cosines to round-off.
        for k in 0..30 {
            p[3 + k % 3] += [1e-3, -7e-4, 3e-9][k % 3];
            t.update(&p);
            for i in 0..3 {
                let (s, c) = p[3 + i].sin_cos();
                assert!(
                    (t.sin[i] - s).abs() < 1e-15 && (t.cos[i] - c).abs() < 1e-15,
                    "{k}"
                );
            }
        }
        assert!((t.rotation() - rotation(p[3], p[4], p[5])).amax() < 1e-15);
    }

    #[test]
    fn paper_rotation_is_pitch() {
        for th in [0.3, 1.2, FRAC_PI_2, 2.0] {
            let p = FullPose::from_array([0.0, 0.1, 0.5, 0.0, FRAC_PI_2 - th, 0.0]);
            assert!((p.rotation() - super::super::platform_rotation(th)).norm() < 1e-15);
            assert!((p.theta() - th).abs() < 1e-15);
            assert!((p.get(Coordinate::Theta) - th).abs() < 1e-15);
        }
    }

    #[test]
    fn rotation_is_zyx_and_orthonormal() {
        let r = rotation(0.3, -0.4, 1.1);
        assert!((r * r.transpose() - Matrix3::identity()).norm() < 1e-15);
        assert!((r.determinant() - 1.0).abs() < 1e-15);
        // R x̂ for pure roll keeps x̂; pure yaw turns x̂ about ẑ.
        assert!((rotation(0.7, 0.0, 0.0) * Vector3::x() - Vector3::x()).norm() < 1e-15);
        let y = rotation(0.0, 0.0, 0.5) * Vector3::x();
        assert!((y - Vector3::new(0.5f64.cos(), 0.5f64.sin(), 0.0)).norm() < 1e-15);
    }

    #[test]
    fn angular_motion_matches_finite_differences() {
        // a(t) = smooth angles; ω from Ṙ Rᵀ and α from the difference of ω.
        let ang = |t: f64| Vector3::new(0.3 * t.sin(), -0.2 + 0.4 * t.cos(), 0.5 * (1.3 * t).sin());
        let rate = |t: f64| Vector3::new(0.3 * t.cos(), -0.4 * t.sin(), 0.65 * (1.3 * t).cos());
        let acc = |t: f64| Vector3::new(-0.3 * t.sin(), -0.4 * t.cos(), -0.845 * (1.3 * t).sin());
        let h = 1e-5;
        for t in [0.0, 0.7, 2.1] {
            let r = |t: f64| {
                let a = ang(t);
                rotation(a[0], a[1], a[2])
            };
            let (w, al) = angular_motion(ang(t)[1], ang(t)[2], &rate(t), &acc(t));
            let rd = (r(t + h) - r(t - h)) / (2.0 * h);
            let s = rd * r(t).transpose();
            let wfd = Vector3::new(s[(2, 1)], s[(0, 2)], s[(1, 0)]);
            assert!((wfd - w).norm() < 1e-9, "{wfd} {w}");
            let wt = |t: f64| angular_motion(ang(t)[1], ang(t)[2], &rate(t), &acc(t)).0;
            let afd = (wt(t + h) - wt(t - h)) / (2.0 * h);
            assert!((afd - al).norm() < 1e-8, "{afd} {al}");
        }
    }

    #[test]
    fn zyx_angles_round_trip() {
        for (r, p, y) in [
            (0.3, -0.4, 1.1),
            (-2.5, 1.2, -3.0),
            (0.0, 0.25, 0.0),
            (3.0, -1.5, 0.2),
        ] {
            let pose = FullPose::from_rotation(Vector3::new(1.0, 2.0, 3.0), &rotation(r, p, y));
            assert!((pose.roll - r).abs() < 1e-12 && (pose.pitch - p).abs() < 1e-12);
            assert!((pose.yaw - y).abs() < 1e-12, "{pose:?}");
        }
        // Gimbal lock: the rotation is reproduced although the angles are not unique.
        let r = rotation(0.4, FRAC_PI_2, 0.0);
        let pose = FullPose::from_rotation(Vector3::zeros(), &r);
        assert!((pose.rotation() - r).amax() < 1e-12, "{pose:?}");
    }

    #[test]
    fn task_coordinates() {
        use Coordinate::*;
        let t = TaskCoordinates::new([Theta, X, Z]).unwrap();
        assert_eq!(t, TaskCoordinates::PAPER);
        assert_eq!(t.parasitic_indices(), [1, 3, 5]);
        assert_eq!(t.names(), "x,z,theta");
        assert!(TaskCoordinates::new([Pitch, Theta, Z]).is_err());
        assert!(TaskCoordinates::new([Z, Z, X]).is_err());
        assert_eq!(
            TaskCoordinates::HEAVE_ROLL_PITCH.parasitic_indices(),
            [0, 1, 5]
        );
        for c in Coordinate::ALL {
            assert_eq!(Coordinate::from_name(c.name()), Some(c));
        }
    }
}
