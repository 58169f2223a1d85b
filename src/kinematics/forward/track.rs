//! FK continuation (docs/model.md §10): follow one assembly mode along a sequence of leg
//! lengths ρ(k), by Newton from the previous pose, refusing branch jumps.
//!
//! The unknowns are the leg angles φ_n of [`super::general`] (the in-plane frames e1_n, e2_n do
//! not depend on ρ, so φ carries over from sample to sample); the equations are the three
//! platform distances F(φ; ρ) = 0 of that module. One step ρ_a → ρ_b:
//! * predictor: the tangent φ_b⁰ = φ_a − J⁻¹ (∂F/∂ρ)(ρ_b − ρ_a), J = ∂F/∂φ, with
//!   ∂F_ij/∂ρ_i = 2 (S_i − S_j)·c_i, ∂F_ij/∂ρ_j = −2 (S_i − S_j)·c_j (c_n: leg n's unit direction);
//! * corrector: Newton on F(φ; ρ_b) = 0 from φ_b⁰, at most [`CORRECTOR_ITER`] iterations.
//!
//! The step is accepted only if Newton converges (|F|∞ ≤ 1e-13 of M's size), contracts from its
//! first iteration (|δ₂| ≤ ½|δ₁|: the predictor lies in the quadratic basin of the solution it
//! reaches), the total correction is at most [`MAX_CORRECTION`] of the predicted step (plus
//! 1e-9 rad), and det J keeps its sign (a sign change means the path crossed the locus where
//! two modes meet: the mode ceases to exist beyond it). Otherwise the step is halved, at most
//! [`MAX_HALVINGS`] times; then the sample is reported as lost (or singular) with its index.

use super::general::{AssemblyMode, Circles, LegData};
use crate::error::{Error, Result};
use nalgebra::{Matrix3, Vector3};

/// Newton corrector: at most this many iterations per (sub)step.
pub const CORRECTOR_ITER: usize = 12;
/// Largest accepted corrector displacement, as a fraction of the predictor's step.
pub const MAX_CORRECTION: f64 = 0.25;
/// A (sub)step is halved at most this many times (2^MAX_HALVINGS substeps at most).
pub const MAX_HALVINGS: usize = 14;

/// Why one (sub)step was refused.
enum Refusal {
    /// det J changed sign (or vanished): a singularity of the forward problem on the way.
    Singular,
    /// Newton did not converge or contract, or moved too far from the predictor.
    Lost(f64),
}

/// Size of the entries of the M matrices (for the convergence test).
fn m_size(c: &Circles) -> f64 {
    c.m.iter()
        .map(|m| m.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// (circles at ρ, φ) => ∂F/∂ρ (scaled units: ρ in L).
fn d_rho(c: &Circles, phi: &[f64; 3]) -> Matrix3<f64> {
    let p = c.points(phi);
    let dir: [Vector3<f64>; 3] = std::array::from_fn(|n| {
        let (s, co) = phi[n].sin_cos();
        co * c.e1[n] + s * c.e2[n]
    });
    let mut d = Matrix3::zeros();
    for (k, &(i, j)) in super::general::PAIRS.iter().enumerate() {
        let diff = p[i] - p[j];
        d[(k, i)] = 2.0 * diff.dot(&dir[i]);
        d[(k, j)] = -2.0 * diff.dot(&dir[j]);
    }
    d
}

/// One substep φ_a (at circles `ca`) → φ_b (at circles `cb`), module notes.
fn substep(ca: &Circles, cb: &Circles, phi_a: &[f64; 3]) -> std::result::Result<[f64; 3], Refusal> {
    let (_, ja) = ca.equations(phi_a);
    let det_a = ja.determinant();
    let drho = Vector3::from_fn(|n, _| cb.rho[n] - ca.rho[n]);
    let rhs = d_rho(ca, phi_a) * drho;
    let Some(pred) = ja.lu().solve(&(-rhs)) else {
        return Err(Refusal::Singular);
    };
    if !pred.iter().all(|v| v.is_finite()) {
        return Err(Refusal::Singular);
    }
    let mut phi = [phi_a[0] + pred[0], phi_a[1] + pred[1], phi_a[2] + pred[2]];
    let phi0 = phi;
    let size = m_size(cb);
    let mut prev_step = f64::INFINITY;
    let mut converged = false;
    let mut last = f64::INFINITY;
    for it in 0..CORRECTOR_ITER {
        let (f, j) = cb.equations(&phi);
        last = f.amax();
        if !last.is_finite() {
            return Err(Refusal::Lost(last));
        }
        if last <= 1e-13 * size {
            converged = true;
            break;
        }
        let Some(d) = j.lu().solve(&(-f)) else {
            return Err(Refusal::Singular);
        };
        let step = d.amax();
        if it > 0 && step > 0.5 * prev_step && prev_step > 1e-10 {
            return Err(Refusal::Lost(last));
        }
        prev_step = step;
        for n in 0..3 {
            phi[n] += d[n];
        }
    }
    if !converged {
        return Err(Refusal::Lost(last));
    }
    let moved = (0..3).map(|n| (phi[n] - phi0[n]).abs()).fold(0.0, f64::max);
    if moved > MAX_CORRECTION * pred.amax() + 1e-9 {
        return Err(Refusal::Lost(last));
    }
    let (_, jb) = cb.equations(&phi);
    let det_b = jb.determinant();
    if !(det_a * det_b > 0.0) {
        return Err(Refusal::Singular);
    }
    Ok(phi)
}

/// (legs, φ at ρ_a, ρ_a, ρ_b) => φ at ρ_b on the same mode: substeps of the module notes,
/// halving up to [`MAX_HALVINGS`] times. Errors: a leg length ≤ 0 on the way, a singularity,
/// or the mode lost (the message does not name a sample; [`follow`] adds it).
pub fn step(
    legs: &LegData,
    phi_a: &[f64; 3],
    rho_a: &[f64; 3],
    rho_b: &[f64; 3],
) -> std::result::Result<[f64; 3], String> {
    let lerp =
        |s: f64| -> [f64; 3] { std::array::from_fn(|n| rho_a[n] + s * (rho_b[n] - rho_a[n])) };
    let circles = |s: f64| legs.circles(&lerp(s)).map_err(|e| e.to_string());
    // Work through [0, 1] with a stack of intervals, halving a refused one.
    let mut phi = *phi_a;
    let mut s = 0.0f64;
    let mut h = 1.0f64;
    let mut ca = circles(0.0)?;
    let mut depth = 0usize;
    while s < 1.0 {
        let t = (s + h).min(1.0);
        let cb = circles(t)?;
        match substep(&ca, &cb, &phi) {
            Ok(p) => {
                phi = p;
                s = t;
                ca = cb;
                // Let the step grow back after two successes at this size.
                if depth > 0 {
                    h *= 2.0;
                    depth -= 1;
                }
            }
            Err(why) => {
                if depth >= MAX_HALVINGS {
                    // How close to singular the last accepted point is: |det J| over the
                    // product of J's row norms (1 for orthogonal rows, 0 when singular).
                    let (_, j) = ca.equations(&phi);
                    let rows: f64 = (0..3).map(|k| j.row(k).norm()).product();
                    let sing = j.determinant().abs() / rows;
                    return Err(match why {
                        Refusal::Singular => format!(
                            "the mode reaches a singularity of the forward kinematics (det ∂F/∂φ \
                             changes sign: two assembly modes meet) at {s:.6} of the step \
                             (|det J|/Π|rows| = {sing:.3e})"
                        ),
                        Refusal::Lost(r) => format!(
                            "the mode ends at {s:.6} of the step: Newton does not converge or \
                             contract from the predictor after {MAX_HALVINGS} halvings (|F| = \
                             {r:.3e} L², |det J|/Π|rows| = {sing:.3e} at the last point: near 0 \
                             when two modes meet there and leave the real space)"
                        ),
                    });
                }
                h *= 0.5;
                depth += 1;
            }
        }
    }
    Ok(phi.map(|p| {
        let w = p.rem_euclid(2.0 * std::f64::consts::PI);
        if w > std::f64::consts::PI {
            w - 2.0 * std::f64::consts::PI
        } else {
            w
        }
    }))
}

/// (legs, the mode at ρ(0), ρ(0..K)) => the same mode at every sample (the first re-polished),
/// each with its pose, residual and label (docs/model.md §10, module notes). `start` must solve
/// the problem at `rhos[0]` (its `leg_angles` are used).
///
/// Errors ([`Error::Infeasible`], naming the sample k): a leg length ≤ 0, a singularity between
/// samples k − 1 and k, the mode lost, or a pose whose residual exceeds
/// [`super::general::ACCEPT_TOL`].
pub fn follow(
    legs: &LegData,
    start: &AssemblyMode,
    rhos: &[[f64; 3]],
) -> Result<Vec<AssemblyMode>> {
    let mut out = Vec::with_capacity(rhos.len());
    let Some(first) = rhos.first() else {
        return Ok(out);
    };
    let c0 = legs
        .circles(first)
        .map_err(|e| Error::Infeasible(format!("FK continuation: sample 0: {e}")))?;
    let (phi0, _) = c0.polish(start.leg_angles);
    let m0 = c0
        .mode(legs, first, phi0)
        .filter(|m| m.residual <= super::general::ACCEPT_TOL)
        .ok_or_else(|| {
            Error::Infeasible(
                "FK continuation: sample 0: the start mode does not solve the first sample".into(),
            )
        })?;
    let mut phi = m0.leg_angles;
    out.push(m0);
    for k in 1..rhos.len() {
        phi = step(legs, &phi, &rhos[k - 1], &rhos[k]).map_err(|e| {
            Error::Infeasible(format!(
                "FK continuation: between samples {} and {k}: {e}",
                k - 1
            ))
        })?;
        let c = legs
            .circles(&rhos[k])
            .map_err(|e| Error::Infeasible(format!("FK continuation: sample {k}: {e}")))?;
        let m = c
            .mode(legs, &rhos[k], phi)
            .filter(|m| m.residual <= super::general::ACCEPT_TOL)
            .ok_or_else(|| {
                Error::Infeasible(format!(
                    "FK continuation: sample {k}: the continued pose does not meet the tolerance"
                ))
            })?;
        out.push(m);
    }
    Ok(out)
}

/// (robot, the mode at q(0), q(0..K)) => the same mode at every sample: [`follow`] on
/// [`LegData::from_robot`] with ρ_n = q_n + L_n after the shared checks
/// ([`super::general::leg_lengths_of`], errors name the sample and the leg).
pub fn follow_q(
    robot: &crate::model::Robot,
    start: &AssemblyMode,
    qs: &[Vector3<f64>],
) -> Result<Vec<AssemblyMode>> {
    let rhos = qs
        .iter()
        .enumerate()
        .map(|(k, q)| {
            super::general::leg_lengths_of(robot, q)
                .map_err(|e| Error::Infeasible(format!("FK continuation: sample {k}: {e}")))
        })
        .collect::<Result<Vec<[f64; 3]>>>()?;
    follow(&LegData::from_robot(robot), start, &rhos)
}
