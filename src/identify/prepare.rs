//! From the measurement file to the states the estimator uses (docs/model.md §13):
//! `(robot, t, q, τ) => [(t_i, X_i, Ẋ_i, Ẍ_i, τ_i)]` over the samples kept.
//!
//! 1. **Poses** by forward kinematics, one assembly mode continued along the samples: the first
//!    sample takes the mode nearest the guess (`[identify] guess`, else the config trajectory's
//!    pose at t = 0), every later one Newton from the previous pose.
//! 2. **Rates and accelerations** by the zero-phase Savitzky–Golay filter of [`super::filter`]
//!    applied to each pose coordinate (stated window and order); the first and last m samples are
//!    dropped (no full window). X itself is the unfiltered forward-kinematics pose (no smoothing
//!    bias; encoder noise of σ_q moves it by about σ_q).
//! 3. **Velocity reversals**: near a reversal sgn v is ambiguous (a rate error of the size of v
//!    flips it) and a real joint follows a stiction law the model does not have. A sample is
//!    dropped when any joint's sliding-surface speed (|q̇_n|, r_R|ω_R,n|, r_S|ω_rel,n|) is below
//!    `reversal_fraction` (default [`REVERSAL_FRACTION`]) of that joint's RMS sliding speed over
//!    the data; joints with zero RMS speed (e.g. r = 0) are not considered. The count is reported.
//! 4. **Bad data** (exit 3 / 4, never a silent bad fit): fewer samples than the window or than
//!    [`MIN_USED`] after the edges and reversals (3, too short); legs that do not move
//!    ([`MIN_MOTION`]; 4, not exciting); a leg whose q̇ never changes sign (4: its Coulomb term
//!    cannot be told from a constant force).

use super::data::Measurements;
use super::filter::SavitzkyGolay;
use crate::friction::model::JointVelocities;
use crate::kinematics::forward::{forward_newton, mode_near};
use crate::kinematics::{inverse_kinematics, Pose, State};
use crate::model::Robot;
use crate::{Error, Result};
use nalgebra::Vector3;

/// Default fraction of a joint's RMS sliding speed below which a sample counts as "near a
/// velocity reversal" and is dropped.
pub const REVERSAL_FRACTION: f64 = 0.02;
/// Fewest samples the fit may use (after edges and reversals).
pub const MIN_USED: usize = 50;
/// The legs must move: the largest range of q_n over the data must exceed this, m.
pub const MIN_MOTION: f64 = 1e-6;

/// How the samples are prepared.
#[derive(Debug, Clone, PartialEq)]
pub struct Prepare {
    /// Savitzky–Golay window duration 2mΔt, s. Default [`super::filter::DEFAULT_WINDOW_S`].
    pub window_s: f64,
    /// Savitzky–Golay polynomial degree. Default [`super::filter::DEFAULT_ORDER`].
    pub order: usize,
    /// Reversal threshold as a fraction of each joint's RMS sliding speed. Default
    /// [`REVERSAL_FRACTION`].
    pub reversal_fraction: f64,
    /// Start of the assembly-mode continuation (task coordinates, m and rad); `None`: the
    /// config's `[identify] guess`, else the trajectory's pose at t = 0.
    pub guess: Option<Pose>,
}

impl Default for Prepare {
    fn default() -> Self {
        Prepare {
            window_s: super::filter::DEFAULT_WINDOW_S,
            order: super::filter::DEFAULT_ORDER,
            reversal_fraction: REVERSAL_FRACTION,
            guess: None,
        }
    }
}

/// The samples the estimator uses.
#[derive(Debug, Clone, PartialEq)]
pub struct Prepared {
    /// Times of the samples kept, s.
    pub t: Vec<f64>,
    /// Their states (X from forward kinematics, Ẋ, Ẍ from the filter).
    pub states: Vec<State>,
    /// Their measured drive forces, N.
    pub tau: Vec<Vector3<f64>>,
    /// Rows in the file.
    pub samples_total: usize,
    /// Dropped at the two ends (no full filter window): 2m.
    pub dropped_edges: usize,
    /// Dropped near a velocity reversal.
    pub dropped_reversal: usize,
    /// The filter used (`None`: exact states were given, [`select`]).
    pub filter: Option<SavitzkyGolay>,
    /// Warnings about the data that do not stop the fit (e.g. derivative noise, [`noise_warnings`]).
    pub warnings: Vec<String>,
    /// The reversal threshold of each joint (R1..R3, P1..P3, S1..S3), m/s at the sliding surface.
    pub reversal_speeds: [f64; 9],
}

/// `(robot, first q, guess) => the first pose` and then continued: forward kinematics along
/// the samples. Errors name the sample's time (exit 4).
pub fn poses_along(
    robot: &Robot,
    t: &[f64],
    q: &[Vector3<f64>],
    guess: Pose,
) -> Result<Vec<Vector3<f64>>> {
    let mut out = Vec::with_capacity(q.len());
    let mut prev = mode_near(robot, &q[0], guess)
        .map_err(|e| Error::Infeasible(format!("t = {} s (row 1): {e}", t[0])))?;
    out.push(prev.to_vector());
    for i in 1..q.len() {
        prev = forward_newton(robot, &q[i], prev)
            .map_err(|e| Error::Infeasible(format!("t = {} s (row {}): {e}", t[i], i + 1)))?;
        out.push(prev.to_vector());
    }
    Ok(out)
}

/// The guess for the first sample: `settings.guess`, else the config's `[identify] guess`,
/// else the trajectory's pose at t = 0.
fn first_guess(robot: &Robot, settings: &Prepare, file: &str) -> Result<Pose> {
    if let Some(g) = settings.guess {
        return Ok(g);
    }
    if let Some(g) = robot.identify.as_ref().and_then(|i| i.guess) {
        return Ok(Pose::new(g[0], g[1], g[2]));
    }
    let spec = robot.trajectory.as_ref().ok_or_else(|| {
        Error::config(
            file,
            "",
            "the config has no [trajectory] and no [identify] guess: the assembly mode to follow \
             is not defined",
        )
    })?;
    let s = crate::trajectory::samples(spec);
    let first = s.first().ok_or_else(|| {
        Error::config(
            file,
            "trajectory",
            "no samples: the assembly mode to follow is not defined",
        )
    })?;
    Ok(Pose::from_vector(&first.state.pos))
}

/// Sliding-surface speeds of the nine joints (R1..R3, P1..P3, S1..S3), m/s.
pub fn sliding_speeds(robot: &Robot, v: &JointVelocities) -> [f64; 9] {
    let (rr, rs) = (
        robot.friction.revolute_radius,
        robot.friction.spherical_radius,
    );
    std::array::from_fn(|j| match j / 3 {
        0 => rr * v.revolute[j % 3].abs(),
        1 => v.prismatic[j % 3].abs(),
        _ => rs * v.spherical[j % 3].norm(),
    })
}

/// `(robot, measurements, settings) => prepared samples` (module doc, steps 1–4).
pub fn prepare(robot: &Robot, meas: &Measurements, settings: &Prepare) -> Result<Prepared> {
    meas.validate()?;
    let n = meas.t.len();
    let file = meas.file.as_str();
    let dt = meas.dt();
    let filter = SavitzkyGolay::with_duration(settings.window_s, settings.order, dt, "--window")?;
    let m = filter.half_width;
    if n < 2 * m + 1 + MIN_USED {
        return Err(Error::config(
            file,
            "",
            format!(
                "too short: {n} samples; the filter window ({} samples, {:.4} s) drops {m} at each end \
                 and the fit needs at least {MIN_USED} more",
                2 * m + 1,
                2.0 * m as f64 * dt
            ),
        ));
    }
    let range = (0..3)
        .map(|c| {
            let (lo, hi) = meas
                .q
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |a, q| {
                    (a.0.min(q[c]), a.1.max(q[c]))
                });
            hi - lo
        })
        .fold(0.0, f64::max);
    if !(range > MIN_MOTION) {
        return Err(Error::Infeasible(format!(
            "{file}: not exciting: the legs do not move (largest range of q over the data \
             {range:.3e} m ≤ {MIN_MOTION:e} m); nothing can be identified"
        )));
    }
    let guess = first_guess(robot, settings, file)?;
    let poses = poses_along(robot, &meas.t, &meas.q, guess)?;
    let mut filtered: [Vec<[f64; 3]>; 3] = Default::default();
    for c in 0..3 {
        let f: Vec<f64> = poses.iter().map(|p| p[c]).collect();
        filtered[c] = filter.apply(&f);
    }
    let kept = filtered[0].len();
    let states: Vec<State> = (0..kept)
        .map(|k| State {
            pos: poses[k + m],
            vel: Vector3::from_fn(|c, _| filtered[c][k][1]),
            acc: Vector3::from_fn(|c, _| filtered[c][k][2]),
        })
        .collect();
    let mut out = select(
        robot,
        file,
        &meas.t[m..m + kept],
        &states,
        &meas.tau[m..m + kept],
        settings.reversal_fraction,
    )?;
    out.samples_total = n;
    out.dropped_edges = 2 * m;
    out.warnings = noise_warnings(file, &meas.q, &filter);
    out.filter = Some(filter);
    Ok(out)
}

/// A leg's derivative noise above this fraction of its RMS filtered rate or acceleration is
/// warned about ([`noise_warnings`]).
pub const NOISE_WARNING_FRACTION: f64 = 0.1;

/// `(q samples, filter) => warnings` when the encoder noise, carried through the filter, is a
/// large part of a leg's rate or acceleration. Per leg n: σ̂_q = RMS(q − q̂)/√(1 − ‖w₀‖²), q̂ the
/// filter's smoothed value (its residual has variance σ²(1 − ‖w₀‖²) for white noise σ, the
/// filter being a projection; motion faster than the window's polynomial follows counts as
/// noise too), then σ_q̇ = σ̂_q‖w₁‖₂ and σ_q̈ = σ̂_q‖w₂‖₂ against the RMS of the filtered q̇_n and
/// q̈_n: above [`NOISE_WARNING_FRACTION`] the warning states the filter and the numbers (noisy
/// accelerations bias the inertial forces, noisy rates the friction signs near reversals).
pub fn noise_warnings(file: &str, q: &[Vector3<f64>], filter: &SavitzkyGolay) -> Vec<String> {
    let m = filter.half_width;
    let h = filter.weights[0][m];
    let mut out = Vec::new();
    for leg in 0..3 {
        let f: Vec<f64> = q.iter().map(|v| v[leg]).collect();
        let sm = filter.apply(&f);
        if sm.is_empty() || !(h < 1.0) {
            continue;
        }
        let k = sm.len() as f64;
        let rms = |j: usize| (sm.iter().map(|s| s[j] * s[j]).sum::<f64>() / k).sqrt();
        let res = (sm
            .iter()
            .enumerate()
            .map(|(i, s)| (f[i + m] - s[0]).powi(2))
            .sum::<f64>()
            / k)
            .sqrt()
            / (1.0 - h).sqrt();
        for (j, what, unit) in [(1, "rate", "m/s"), (2, "acceleration", "m/s²")] {
            let noise = res * filter.noise_gain(j);
            let signal = rms(j);
            if noise > NOISE_WARNING_FRACTION * signal {
                out.push(format!(
                    "{file}: leg {}: the {what} noise after the Savitzky–Golay filter (order {}, \
                     window {} samples = {:.4} s) is about {noise:.3e} {unit}, {:.0} % of the RMS \
                     {what} {signal:.3e} {unit} (encoder noise σ_q ≈ {res:.3e} m from the fit's \
                     residual, or motion faster than the window follows); the estimates may be \
                     biased: use a longer --window, a higher --order for fast motion, or smoother data",
                    leg + 1,
                    filter.order,
                    2 * m + 1,
                    2.0 * m as f64 * filter.dt,
                    100.0 * noise / signal.max(f64::MIN_POSITIVE)
                ));
            }
        }
    }
    out
}

/// `(robot, t, states, τ) => prepared samples`: steps 3–4 of the module doc (velocity
/// reversals, "never reverses", too few samples) on states that are already known — the
/// filtered ones of [`prepare`], or exact ones (tests of the estimator alone). `file` names
/// the data in messages.
pub fn select(
    robot: &Robot,
    file: &str,
    t: &[f64],
    states: &[State],
    tau: &[Vector3<f64>],
    reversal_fraction: f64,
) -> Result<Prepared> {
    let kept = states.len();
    let mut speeds = Vec::with_capacity(kept);
    let mut qd = Vec::with_capacity(kept);
    for st in states {
        let kin = inverse_kinematics(robot, st);
        let v = JointVelocities::from_kinematics(&kin);
        speeds.push(sliding_speeds(robot, &v));
        qd.push(v.prismatic);
    }
    let rms: [f64; 9] = std::array::from_fn(|j| {
        (speeds.iter().map(|s| s[j] * s[j]).sum::<f64>() / kept as f64).sqrt()
    });
    let thresholds: [f64; 9] = std::array::from_fn(|j| reversal_fraction * rms[j]);
    for leg in 0..3 {
        let v = thresholds[3 + leg];
        let up = qd.iter().any(|q| q[leg] > v);
        let down = qd.iter().any(|q| q[leg] < -v);
        if !(up && down) {
            return Err(Error::Infeasible(format!(
                "{file}: leg {}: the velocity q̇{} never reverses (always {} over the {kept} filtered \
                 samples): its Coulomb friction cannot be told from a constant force; record a \
                 motion that moves every leg both ways (e.g. `rps3 excite`)",
                leg + 1,
                leg + 1,
                if up { "positive" } else { "negative" }
            )));
        }
    }
    let mut out = Prepared {
        t: Vec::new(),
        states: Vec::new(),
        tau: Vec::new(),
        samples_total: kept,
        dropped_edges: 0,
        dropped_reversal: 0,
        filter: None,
        warnings: Vec::new(),
        reversal_speeds: thresholds,
    };
    for k in 0..kept {
        let near = (0..9).any(|j| rms[j] > 0.0 && speeds[k][j] < thresholds[j]);
        if near {
            out.dropped_reversal += 1;
            continue;
        }
        out.t.push(t[k]);
        out.states.push(states[k]);
        out.tau.push(tau[k]);
    }
    if out.states.len() < MIN_USED {
        return Err(Error::config(
            file,
            "",
            format!(
                "too short: only {} samples left after the filter edges ({}) and the velocity \
                 reversals ({}); the fit needs at least {MIN_USED}",
                out.states.len(),
                out.dropped_edges,
                out.dropped_reversal
            ),
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::synthetic::{measurements, Noise};
    use crate::model::presets::preset;

    #[test]
    fn derivative_noise_is_warned_about_with_the_filter_stated() {
        let robot = preset("zhang2018-regular").unwrap();
        let filter = SavitzkyGolay::with_duration(0.16, 5, 1e-3, "--window").unwrap();
        let warn = |q_noise: f64| {
            let m = measurements(
                &robot,
                2.0,
                1000.0,
                &Noise {
                    tau: 0.0,
                    q: q_noise,
                    seed: 5,
                },
            )
            .unwrap();
            noise_warnings("m.csv", &m.q, &filter)
        };
        // 1 µm encoder noise: the filtered rates and accelerations are clean.
        assert!(warn(1e-6).is_empty(), "{:?}", warn(1e-6));
        // 0.1 mm (a rounded log): the acceleration noise dominates; the filter is named.
        let w = warn(1e-4);
        assert!(!w.is_empty());
        assert!(
            w[0].contains("Savitzky–Golay filter (order 5, window 161 samples"),
            "{w:?}"
        );
        assert!(w.iter().any(|m| m.contains("acceleration")), "{w:?}");
        // The noise estimate is close to the injected σ_q.
        let s: f64 = w[0]
            .split("σ_q ≈ ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!((s / 1e-4 - 1.0).abs() < 0.1, "{s}");
    }
}
