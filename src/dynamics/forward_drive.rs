//! Drive inputs of forward dynamics (docs/model.md §11, docs/interface.md `[forward] drive`):
//! `(t, segment) => τ(t)` (N) with the times where τ may jump or kink ("breaks"); the
//! integrator steps exactly to every break and evaluates each segment with its own one-sided
//! values.
//!
//! - [`Drive::Constant`]: τ fixed.
//! - [`Drive::Table`]: linear in t between the rows of a table (t, τ₁, τ₂, τ₃); held constant
//!   outside it; every row is a break.
//! - [`Drive::Inverse`]: the inverse model with coupled friction along a reference motion,
//!   evaluated at any t (the round trip): the Newton–Euler reactions' affine data
//!   ([`super::forward_affine::Affine`], structured, the dense build near singularities) and the
//!   coupled fixed point ([`super::forward_inverse`]), with the friction directions of the
//!   segment. Its breaks
//!   are the reference's sliding-speed reversals (each joint's speed sampled on a grid, sign
//!   changes refined by bisection to round-off), where the Coulomb terms flip.

use super::forward_affine::{joint_velocity_vector, kinematics_at, Affine};
use super::forward_inverse::coupled_tau_from;
use super::solve::SampleError;
use crate::friction::coupled::NormalVector;
use crate::friction::model::FrictionLaw;
use crate::friction::stiction::part;
use crate::kinematics::{State, TaskCoordinates};
use crate::model::Robot;
use crate::model::SignModel;
use crate::realtime::Solver;
use nalgebra::Vector3;
use std::sync::Mutex;

/// A reference motion `t => (X, Ẋ, Ẍ)` in the task coordinates.
pub type Reference = Box<dyn Fn(f64) -> State + Send + Sync>;

/// The inverse-model drive (module doc).
pub struct InverseDrive {
    robot: Robot,
    task: TaskCoordinates,
    reference: Reference,
    breaks: Vec<f64>,
    /// Per segment (between breaks), the friction directions (layout of the joint velocities,
    /// [`crate::dynamics::forward_affine::LoadVector`]) at the segment's midpoint.
    directions: Vec<crate::dynamics::forward_affine::LoadVector>,
    /// The real-time solver of the fast path ([`InverseDrive::tau`]): the paper's family with
    /// the planar fast path and the exact sign model; None elsewhere.
    fast: Option<Solver>,
    memo: Mutex<Memo>,
}

/// What [`InverseDrive::tau`] carries from one call to the next: the parasitic guess and the
/// normals of the last evaluation (the next parasitic solve's and Newton's starts), the last
/// value with its (t, segment) — the integrator asks for the same time several times per
/// step (its last two stages and the refreshed evaluation at the new point) — and the affine
/// record, rebuilt in place at each new t ([`Affine::update`]: no ≈ 7.5 KB record zeroed and
/// copied per call).
#[derive(Debug, Clone)]
struct Memo {
    guess: [f64; 3],
    normals: Option<NormalVector>,
    last: Option<(f64, usize, Vector3<f64>)>,
    af: Option<Affine>,
    /// The time (bits) the affine record is at (None: not at any, e.g. after a failed build).
    af_t: Option<u64>,
    /// The real-time solver's output record, reused (no ≈ 1.5 KB record initialised per call).
    out: crate::realtime::Output,
    /// Values computed by the fast path and by the reference path (statistics).
    served: (usize, usize),
}

/// Ball-joint sliding speed (m/s at the surface) below which the inverse drive takes the
/// segment's one-sided friction direction instead of ω̂_rel (a reversal through zero).
pub const BALL_REVERSAL_SPEED: f64 = 1e-9;

/// Grid points per second for the reversal scan of [`InverseDrive`] (at least 200 per run).
pub const REVERSAL_SCAN_RATE: f64 = 2000.0;

impl InverseDrive {
    /// `(robot, task, reference, duration, guess of the parasitic coordinates) => drive`. Errors
    /// (the reference leaves the workspace) name the time.
    pub fn new(
        robot: &Robot,
        task: TaskCoordinates,
        reference: Reference,
        duration: f64,
        guess: [f64; 3],
    ) -> Result<Self, String> {
        let n = ((duration * REVERSAL_SCAN_RATE).ceil() as usize).max(200);
        let mut g = guess;
        let speeds = |t: f64, g: &mut [f64; 3]| -> Result<_, String> {
            let (kin, p) = kinematics_at(robot, task, &reference(t), *g)
                .map_err(|e| format!("reference at t = {t} s: {e}"))?;
            *g = p;
            Ok(joint_velocity_vector(&kin))
        };
        let grid: Vec<f64> = (0..=n).map(|i| duration * i as f64 / n as f64).collect();
        let mut vs = Vec::with_capacity(n + 1);
        for &t in &grid {
            vs.push(speeds(t, &mut g)?);
        }
        // Scalar speed of joint j along a reference direction (ball joints: the direction at
        // the interval's start).
        let mut breaks = Vec::new();
        for i in 0..n {
            for j in 0..9 {
                let (a, b) = (part(&vs[i], j), part(&vs[i + 1], j));
                let d = if a.norm() > 0.0 { a } else { b };
                let (ga, gb) = (a.dot(&d), b.dot(&d));
                if ga > 0.0 && gb < 0.0 {
                    let (mut lo, mut hi) = (grid[i], grid[i + 1]);
                    let mut gg = g;
                    for _ in 0..200 {
                        let m = 0.5 * (lo + hi);
                        if m <= lo || m >= hi {
                            break;
                        }
                        if part(&speeds(m, &mut gg)?, j).dot(&d) > 0.0 {
                            lo = m;
                        } else {
                            hi = m;
                        }
                    }
                    breaks.push(0.5 * (lo + hi));
                }
            }
        }
        breaks.sort_by(|a, b| a.total_cmp(b));
        breaks.dedup_by(|a, b| (*a - *b).abs() <= 1e-15 * duration.max(1.0));
        let mut edges = vec![0.0];
        edges.extend(&breaks);
        edges.push(duration.max(*edges.last().unwrap_or(&0.0)) + 1.0);
        let mut directions = Vec::with_capacity(edges.len() - 1);
        for w in edges.windows(2) {
            directions.push(speeds((0.5 * (w[0] + w[1])).min(duration), &mut g)?);
        }
        let solver = Solver::new(robot);
        let exact_sign = matches!(robot.friction.sign, SignModel::Exact { .. });
        let fast =
            (robot.is_paper_family() && solver.has_fast_path() && exact_sign).then_some(solver);
        Ok(InverseDrive {
            robot: robot.clone(),
            task,
            reference,
            breaks,
            directions,
            fast,
            memo: Mutex::new(Memo {
                guess,
                normals: None,
                last: None,
                af: None,
                af_t: None,
                out: crate::realtime::Output::default(),
                served: (0, 0),
            }),
        })
    }

    /// `(t, segment) => τ(t)`: the inverse model at the reference state with the segment's
    /// friction directions (coupled fixed point, or one-pass as the robot's config says); a
    /// repeated (t, segment) returns the value computed before. Where every joint slides at
    /// the reference state in its segment's direction (surface speed above
    /// [`BALL_REVERSAL_SPEED`] and the sign model's zero band), the friction law at the actual
    /// velocities is the segment's, and the real-time solver computes τ
    /// ([`InverseDrive::tau_fast`], ≈ 5× cheaper); elsewhere — at and next to a reversal, other
    /// geometries, a sample the solver refuses — [`InverseDrive::tau_reference`] does.
    pub fn tau(&self, t: f64, seg: usize) -> Result<Vector3<f64>, String> {
        let mut guard = self
            .memo
            .lock()
            .map_err(|_| "poisoned drive state".to_string())?;
        let memo = &mut *guard;
        if let Some((t0, s0, tau)) = memo.last {
            if t0.to_bits() == t.to_bits() && s0 == seg {
                return Ok(tau);
            }
        }
        let st = (self.reference)(t);
        let tau = match self.tau_fast(&st, seg, memo) {
            Some(tau) => {
                memo.served.0 += 1;
                tau
            }
            None => {
                memo.served.1 += 1;
                self.reference_at(t, &st, seg, memo)?
            }
        };
        memo.last = Some((t, seg, tau));
        Ok(tau)
    }

    /// The reference's sliding-speed reversals, s (ascending): the drive's breaks.
    pub fn breaks(&self) -> &[f64] {
        &self.breaks
    }

    /// `=> (values of` [`InverseDrive::tau`] `computed by the fast path, by the reference
    /// path)` so far.
    pub fn served(&self) -> (usize, usize) {
        self.memo.lock().map(|m| m.served).unwrap_or((0, 0))
    }

    /// [`InverseDrive::tau`] without the fast path and the memo of the last value: the
    /// inverse model on the affine data with the segment's directions (the reference the fast
    /// path is tested against).
    pub fn tau_reference(&self, t: f64, seg: usize) -> Result<Vector3<f64>, String> {
        let mut guard = self
            .memo
            .lock()
            .map_err(|_| "poisoned drive state".to_string())?;
        let st = (self.reference)(t);
        self.reference_at(t, &st, seg, &mut guard)
    }

    /// `(reference state, segment) => τ` by the real-time solver (coupled friction at the
    /// actual velocities), when its friction law is the segment's (every joint's surface speed
    /// above [`BALL_REVERSAL_SPEED`] and the sign model's zero band, revolute and prismatic
    /// signs the segment's; a ball joint's direction is ω̂_rel in both); None otherwise or when
    /// the solver refuses the sample. The normals continue the reference path's warm start.
    fn tau_fast(&self, st: &State, seg: usize, memo: &mut Memo) -> Option<Vector3<f64>> {
        let solver = self.fast.as_ref()?;
        let dirs = &self.directions[seg.min(self.directions.len() - 1)];
        let p = &self.robot.friction;
        let band = match p.sign {
            SignModel::Exact { zero_velocity } => zero_velocity.max(BALL_REVERSAL_SPEED),
            SignModel::Tanh { .. } => return None,
        };
        // `(revolute ω·ŷ (rad/s), prismatic q̇ (m/s), ball |ω_rel| (rad/s)) =>` every joint
        // slides in the segment's direction, above the band at its sliding surface.
        let slides = |rev: &[f64; 3], pri: &[f64; 3], ball: &[f64; 3]| {
            let along = |speed: f64, d: f64| speed.abs() > band && speed.signum() == d.signum();
            (0..3).all(|n| {
                along(p.revolute_radius * rev[n], dirs[n])
                    && along(pri[n], dirs[3 + n])
                    && p.spherical_radius * ball[n] > band
            })
        };
        let out = &mut memo.out;
        // The planar fast path reads the speeds from its own sample (every revolute axis of the
        // paper's family is ŷ, so is every relative rotation); where it does not serve, the
        // real-time path's lean kinematics give them and the solver decides.
        let gate = |sp: &crate::realtime::planar::SlidingSpeeds| {
            slides(&sp.revolute, &sp.prismatic, &sp.spherical.map(f64::abs))
        };
        match solver.solve_planar_if(st, out, gate) {
            Some(true) => {}
            Some(false) => return None,
            None => {
                let kin = crate::realtime::kin::lean_kinematics(&self.robot, st);
                let y = crate::kinematics::axis();
                let legs = &kin.legs;
                let rev = std::array::from_fn(|n| legs[n].base.omega.dot(&y));
                let pri = std::array::from_fn(|n| legs[n].qd);
                let ball =
                    std::array::from_fn(|n| (kin.platform.omega - legs[n].base.omega).norm());
                if !slides(&rev, &pri, &ball) {
                    return None;
                }
                solver.solve(st, out).ok()?;
            }
        }
        memo.normals = Some(NormalVector::from(out.normals.to_array()));
        Some(out.tau)
    }

    /// `(t, reference state, segment, memo) => τ` on the affine data (module doc), its Newton
    /// started from the memo's normals; the memo's guess and normals continue from it.
    fn reference_at(
        &self,
        t: f64,
        st: &State,
        seg: usize,
        memo: &mut Memo,
    ) -> Result<Vector3<f64>, String> {
        let guess = memo.guess;
        // Both one-sided values at a break are asked for at the same t: the affine data at the
        // reference state (which do not depend on the segment) are built once.
        let at = Some(t.to_bits());
        let built = match memo.af.as_mut() {
            Some(_) if memo.af_t == at => Ok(()),
            Some(af) => af.update(&self.robot, self.task, &st.pos, &st.vel, guess),
            None => Affine::new(&self.robot, self.task, &st.pos, &st.vel, guess)
                .map(|af| memo.af = Some(af)),
        };
        memo.af_t = built.is_ok().then_some(t.to_bits());
        // A failed build leaves partial data; the next call rebuilds every entry.
        built.map_err(|e| match e {
            SampleError::Singular(_) => {
                format!("inverse drive at t = {t} s: singular reaction system")
            }
            e => format!("inverse drive at t = {t} s: {e}"),
        })?;
        let af = memo
            .af
            .as_ref()
            .ok_or_else(|| format!("inverse drive at t = {t} s: no affine data"))?;
        let kin = &af.kin;
        let mut law = FrictionLaw::new(&self.robot.friction, kin);
        // Coulomb directions of this segment: the law at the velocities oriented like the
        // segment's midpoint (continuous ball-joint directions, fixed signs elsewhere).
        let dirs = &self.directions[seg.min(self.directions.len() - 1)];
        let v = af.v;
        let mut vel = law.velocities;
        for n in 0..3 {
            let s = |x: f64| if x != 0.0 { x.signum() } else { 0.0 };
            vel.revolute[n] = s(dirs[n]) * v[n].abs().max(1.0);
            vel.prismatic[n] = s(dirs[3 + n]) * v[3 + n].abs().max(1.0);
            let w = part(&v, 6 + n);
            let d = part(dirs, 6 + n);
            // The actual direction ω̂_rel (continuous) unless the sliding speed is at round-off,
            // at a reversal: then the segment's one-sided direction.
            let rs = self.robot.friction.spherical_radius;
            vel.spherical[n] = if rs * w.norm() > BALL_REVERSAL_SPEED {
                w / w.norm()
            } else {
                d / d.norm().max(f64::MIN_POSITIVE)
            };
        }
        let coulomb = FrictionLaw::from_velocities(&self.robot.friction, vel);
        law.per_normal = coulomb.per_normal;
        // The coupled (or one-pass) inverse model on the affine data (the dense path's z0, Y and
        // fixed point, docs/model.md §7).
        let (tau, fp) = coupled_tau_from(
            af,
            &st.acc,
            &law,
            self.robot.friction.coupling,
            memo.normals.as_ref(),
        )
        .map_err(|e| format!("inverse drive at t = {t} s: no friction solution ({e:?})"))?;
        memo.guess = af.parasitic;
        memo.normals = Some(fp.normals);
        Ok(tau)
    }
}

/// The drive input.
pub enum Drive {
    /// τ constant, N.
    Constant(Vector3<f64>),
    /// Linear in t between rows (times strictly increasing, s; forces N).
    Table {
        /// Row times, s.
        t: Vec<f64>,
        /// Row forces, N.
        tau: Vec<Vector3<f64>>,
    },
    /// The inverse model along a reference motion (round trip).
    Inverse(Box<InverseDrive>),
}

impl Drive {
    /// The break times (s, ascending).
    pub fn breaks(&self) -> &[f64] {
        match self {
            Drive::Constant(_) => &[],
            Drive::Table { t, .. } => t,
            Drive::Inverse(d) => d.breaks(),
        }
    }

    /// `(t, segment) => τ(t)`, N. `segment` k means t ∈ \[breaks\[k−1\], breaks\[k\]\] (one-sided
    /// values of that piece at its ends).
    pub fn tau(&self, t: f64, seg: usize) -> Result<Vector3<f64>, String> {
        match self {
            Drive::Constant(tau) => Ok(*tau),
            Drive::Table { t: ts, tau } => {
                if seg == 0 {
                    return Ok(tau[0]);
                }
                if seg >= ts.len() {
                    return Ok(tau[ts.len() - 1]);
                }
                let (t0, t1) = (ts[seg - 1], ts[seg]);
                let s = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
                Ok(tau[seg - 1] * (1.0 - s) + tau[seg] * s)
            }
            Drive::Inverse(d) => d.tau(t, seg),
        }
    }

    /// `t => the segment index` for a time strictly inside a segment (the number of breaks ≤ t).
    pub fn segment_of(&self, t: f64) -> usize {
        self.breaks().partition_point(|&b| b <= t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_linear_and_one_sided_at_rows() {
        let d = Drive::Table {
            t: vec![0.0, 1.0, 2.0],
            tau: vec![
                Vector3::new(0.0, 0.0, 0.0),
                Vector3::new(10.0, 0.0, 0.0),
                Vector3::new(10.0, 5.0, 0.0),
            ],
        };
        assert_eq!(d.segment_of(0.5), 1);
        assert_eq!(d.tau(0.5, 1).unwrap().x, 5.0);
        assert_eq!(d.tau(1.0, 1).unwrap(), Vector3::new(10.0, 0.0, 0.0));
        assert_eq!(d.tau(1.0, 2).unwrap(), Vector3::new(10.0, 0.0, 0.0));
        assert_eq!(d.tau(1.5, 2).unwrap().y, 2.5);
        assert_eq!(d.tau(3.0, 3).unwrap(), Vector3::new(10.0, 5.0, 0.0));
    }
}
