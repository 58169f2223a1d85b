//! Trajectory sampling (docs/interface.md `[trajectory]`): `TrajectorySpec => [(t, X, Ẋ, Ẍ)]`.
//!
//! - **Harmonic** coordinates (`offset + amplitude·sin(2π·frequency·t + phase)`) are sampled at
//!   t_i = i·duration/(samples − 1), i = 0 … samples − 1 (both ends included), with exact
//!   derivatives from [`Harmonic::eval`].
//! - **Poses from a CSV file** keep the file's times and positions; velocities and
//!   accelerations are the first and second derivatives, at each sample, of the polynomial
//!   through the [`STENCIL`] = 5 nearest samples (centred, i − 2 … i + 2, and shifted to the
//!   first / last five at the ends; all samples if there are fewer). Weights by Fornberg's
//!   algorithm, so any (non-uniform) grid works. Truncation error, for step h and
//!   derivatives f⁽ᵏ⁾ of the true motion: interior of a uniform grid Ẋ: h⁴/30·|f⁽⁵⁾|,
//!   Ẍ: h⁴/90·|f⁽⁶⁾|; end samples Ẋ: h⁴/5·|f⁽⁵⁾|, Ẍ: (5/6)·h³·|f⁽⁵⁾|; non-uniform grids are
//!   third order in Ẍ. Rounding in the file adds about ε_file·|X|/h² to Ẍ, so write poses
//!   with full precision (a 5-point stencil amplifies noise ≈ 1.3× more than a 3-point one).

use crate::kinematics::parasitic::{solve as solve_parasitic, ParasiticError};
use crate::kinematics::State;
use crate::model::{Harmonic, Robot, TrajectorySource, TrajectorySpec};
use nalgebra::Vector3;

/// Number of samples in the finite-difference stencil for CSV poses.
pub const STENCIL: usize = 5;

/// One trajectory sample: time and state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// X (the robot's three task coordinates; Part I: x, z, θ) with Ẋ, Ẍ (m or rad; per s;
    /// per s²).
    pub state: State,
}

/// The exact state of three harmonic task coordinates at time `t` (s) => (X, Ẋ, Ẍ).
pub fn harmonic_state(coords: &[Harmonic; 3], t: f64) -> State {
    let (a, b, c) = (coords[0].eval(t), coords[1].eval(t), coords[2].eval(t));
    State {
        pos: Vector3::new(a.0, b.0, c.0),
        vel: Vector3::new(a.1, b.1, c.1),
        acc: Vector3::new(a.2, b.2, c.2),
    }
}

/// The exact state at any time `t` (s) of a robot's harmonic trajectory; `None` when the robot
/// has no trajectory or its poses come from a file.
pub fn state_at(robot: &Robot, t: f64) -> Option<State> {
    match &robot.trajectory.as_ref()?.source {
        TrajectorySource::Harmonic { coords } => Some(harmonic_state(coords, t)),
        TrajectorySource::Samples { .. } => None,
    }
}

/// The number of samples [`samples`] returns for `spec`, without computing them.
pub fn sample_count(spec: &TrajectorySpec) -> usize {
    match &spec.source {
        TrajectorySource::Harmonic { .. } => spec.samples,
        TrajectorySource::Samples { t, poses, .. } => t.len().min(poses.len()),
    }
}

/// The samples of a trajectory. spec => [(t_i, X_i, Ẋ_i, Ẍ_i)].
/// Harmonic: t_i = i·duration/(samples − 1), exact derivatives (a single sample at t = 0 if
/// `samples` = 1, none if 0). CSV poses: the stored times, derivatives by [`differentiate`]
/// (`duration`/`samples` are not consulted; if `t` and `poses` differ in length the shorter wins).
pub fn samples(spec: &TrajectorySpec) -> Vec<Sample> {
    match &spec.source {
        TrajectorySource::Harmonic { coords } => {
            let n = spec.samples;
            (0..n)
                .map(|i| {
                    let t = if n > 1 {
                        // i·duration/(n−1), exactly `duration` at the last sample.
                        if i == n - 1 {
                            spec.duration
                        } else {
                            i as f64 * spec.duration / (n - 1) as f64
                        }
                    } else {
                        0.0
                    };
                    Sample {
                        t,
                        state: harmonic_state(coords, t),
                    }
                })
                .collect()
        }
        TrajectorySource::Samples { t, poses, .. } => {
            let n = t.len().min(poses.len());
            let t = &t[..n];
            let mut vel = vec![Vector3::zeros(); n];
            let mut acc = vec![Vector3::zeros(); n];
            for c in 0..3 {
                let f: Vec<f64> = poses[..n].iter().map(|p| p[c]).collect();
                let (d1, d2) = differentiate(t, &f);
                for i in 0..n {
                    vel[i][c] = d1[i];
                    acc[i][c] = d2[i];
                }
            }
            (0..n)
                .map(|i| Sample {
                    t: t[i],
                    state: State {
                        pos: poses[i],
                        vel: vel[i],
                        acc: acc[i],
                    },
                })
                .collect()
        }
    }
}

/// The parasitic continuation along a run of samples (docs/model.md §10): `(robot, samples,
/// start guess) => (per sample: its parasitic coordinates or why not, the guess to continue
/// with)`. Each sample's Newton solve starts from the previous solution extrapolated by its rate
/// (p_par + ṗ_par·Δt); a failed sample keeps the last good guess for the next one. Sequential
/// (the solve is continued), about a microsecond per sample. The coordinates are in the order
/// of [`crate::kinematics::TaskCoordinates::parasitic_indices`] (m, rad).
pub fn parasitic_path(
    robot: &Robot,
    samples: &[Sample],
    start: [f64; 3],
) -> (Vec<Result<[f64; 3], ParasiticError>>, [f64; 3]) {
    let task = robot.task_coordinates();
    let par = task.parasitic_indices();
    let mut guess = start;
    let mut prev: Option<(f64, [f64; 3], [f64; 3])> = None;
    let out = samples
        .iter()
        .map(|s| {
            let g = match prev {
                Some((t0, p, v)) => std::array::from_fn(|j| p[j] + v[j] * (s.t - t0)),
                None => guess,
            };
            // Extrapolation first, the last solution if it fails.
            let sol = solve_parasitic(&robot.geometry, task, &s.state, g).or_else(|e| match prev {
                Some(_) => solve_parasitic(&robot.geometry, task, &s.state, guess),
                None => Err(e),
            });
            match sol {
                Ok(sol) => {
                    let p = par.map(|k| sol.full.pos[k]);
                    let v = par.map(|k| sol.full.vel[k]);
                    guess = p;
                    prev = Some((s.t, p, v));
                    Ok(p)
                }
                Err(e) => Err(e),
            }
        })
        .collect();
    (out, guess)
}

/// `(robot, samples, start) => (the start of each sample's parasitic solve, the guess to
/// continue with)`: the solutions of [`parasitic_path`], a failed sample getting the last good
/// guess (its own solve then fails again, with the cause). The paper's family needs none
/// (zeros).
pub fn parasitic_starts(
    robot: &Robot,
    samples: &[Sample],
    start: [f64; 3],
) -> (Vec<[f64; 3]>, [f64; 3]) {
    if robot.is_paper_family() {
        return (vec![[0.0; 3]; samples.len()], start);
    }
    let (path, next) = parasitic_path(robot, samples, start);
    let mut last = start;
    let g = path
        .into_iter()
        .map(|r| {
            if let Ok(p) = r {
                last = p;
            }
            last
        })
        .collect();
    (g, next)
}

/// First and second derivatives of samples f(t_i) on a strictly increasing grid, from the
/// interpolating polynomial through the [`STENCIL`] nearest samples (module doc).
/// (t, f) => (ḟ, f̈). With fewer than 2 samples the derivatives are zero; lengths follow the
/// shorter input.
pub fn differentiate(t: &[f64], f: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = t.len().min(f.len());
    let w = STENCIL.min(n);
    let mut d1 = vec![0.0; n];
    let mut d2 = vec![0.0; n];
    if n < 2 {
        return (d1, d2);
    }
    for i in 0..n {
        let start = i.saturating_sub(w / 2).min(n - w);
        let c = fd_weights(&t[start..start + w], t[i]);
        for (j, fj) in f[start..start + w].iter().enumerate() {
            d1[i] += c[1][j] * fj;
            d2[i] += c[2][j] * fj;
        }
    }
    (d1, d2)
}

/// Finite-difference weights (Fornberg 1988) at `x0` for the derivatives of order 0, 1, 2 of
/// the polynomial through the nodes `x` (distinct; at most [`STENCIL`] are used):
/// f⁽ᵏ⁾(x0) ≈ Σ_j `w[k][j]`·f(x_j). x => w. Exact for polynomials of degree < len(x).
pub fn fd_weights(x: &[f64], x0: f64) -> [[f64; STENCIL]; 3] {
    let x = &x[..x.len().min(STENCIL)];
    let n = x.len();
    let mut c = [[0.0; STENCIL]; 3];
    if n == 0 {
        return c;
    }
    c[0][0] = 1.0;
    let mut c1 = 1.0;
    let mut c4 = x[0] - x0;
    for i in 1..n {
        let mn = i.min(2);
        let mut c2 = 1.0;
        let c5 = c4;
        c4 = x[i] - x0;
        for j in 0..i {
            let c3 = x[i] - x[j];
            c2 *= c3;
            if j == i - 1 {
                for k in (1..=mn).rev() {
                    c[k][i] = c1 * (k as f64 * c[k - 1][i - 1] - c5 * c[k][i - 1]) / c2;
                }
                c[0][i] = -c1 * c5 * c[0][i - 1] / c2;
            }
            for k in (1..=mn).rev() {
                c[k][j] = (c4 * c[k][j] - k as f64 * c[k - 1][j]) / c3;
            }
            c[0][j] = c4 * c[0][j] / c3;
        }
        c1 = c2;
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::config::read_poses_csv;
    use crate::model::presets::preset;
    use crate::model::Harmonic;
    use std::f64::consts::PI;

    #[test]
    fn harmonic_samples_are_exact() {
        let spec = preset("zhang2018").unwrap().trajectory.unwrap();
        let s = samples(&spec);
        assert_eq!(s.len(), 1001);
        assert_eq!(s[0].t, 0.0);
        assert_eq!(s[1000].t, 1.0);
        assert!((s[300].t - 0.3).abs() < 1e-15);
        // Paper eq. (29): x = 5 sin 2πt mm, z = 505 + 10 cos 2πt mm, θ = 90°.
        for smp in [&s[0], &s[137], &s[500], &s[1000]] {
            let t = smp.t;
            let w = 2.0 * PI;
            let want_pos = Vector3::new(
                0.005 * (w * t).sin(),
                0.505 + 0.01 * (w * t).cos(),
                PI / 2.0,
            );
            let want_vel = Vector3::new(0.005 * w * (w * t).cos(), -0.01 * w * (w * t).sin(), 0.0);
            let want_acc = Vector3::new(
                -0.005 * w * w * (w * t).sin(),
                -0.01 * w * w * (w * t).cos(),
                0.0,
            );
            assert!((smp.state.pos - want_pos).amax() < 1e-15);
            assert!((smp.state.vel - want_vel).amax() < 1e-14);
            assert!((smp.state.acc - want_acc).amax() < 1e-13);
        }
    }

    #[test]
    fn harmonic_edge_counts() {
        let mut spec = preset("zhang2018").unwrap().trajectory.unwrap();
        spec.samples = 1;
        assert_eq!(samples(&spec).len(), 1);
        assert_eq!(samples(&spec)[0].t, 0.0);
        spec.samples = 0;
        assert!(samples(&spec).is_empty());
    }

    #[test]
    fn weights_exact_on_quartics() {
        // Non-uniform nodes; p(t) = Σ a_k t^k of degree 4 must be differentiated exactly.
        let a = [0.3, -1.2, 0.7, 2.1, -0.4];
        let p = |t: f64| a.iter().rev().fold(0.0, |acc, c| acc * t + c);
        let dp = |t: f64| a[1] + 2.0 * a[2] * t + 3.0 * a[3] * t * t + 4.0 * a[4] * t.powi(3);
        let ddp = |t: f64| 2.0 * a[2] + 6.0 * a[3] * t + 12.0 * a[4] * t * t;
        let x = [0.1, 0.25, 0.32, 0.5, 0.71];
        for x0 in [0.1, 0.32, 0.71, 0.4] {
            let w = fd_weights(&x, x0);
            let f: Vec<f64> = x.iter().map(|&t| p(t)).collect();
            let e0: f64 = (0..5).map(|j| w[0][j] * f[j]).sum();
            let e1: f64 = (0..5).map(|j| w[1][j] * f[j]).sum();
            let e2: f64 = (0..5).map(|j| w[2][j] * f[j]).sum();
            assert!((e0 - p(x0)).abs() < 1e-12, "{e0} {}", p(x0));
            assert!((e1 - dp(x0)).abs() < 1e-10, "{e1} {}", dp(x0));
            assert!((e2 - ddp(x0)).abs() < 1e-8, "{e2} {}", ddp(x0));
        }
        // Classical central weights on a unit grid: (1, −8, 0, 8, −1)/12 and (−1, 16, −30, 16, −1)/12.
        let w = fd_weights(&[-2.0, -1.0, 0.0, 1.0, 2.0], 0.0);
        let want1 = [1.0, -8.0, 0.0, 8.0, -1.0].map(|v| v / 12.0);
        let want2 = [-1.0, 16.0, -30.0, 16.0, -1.0].map(|v| v / 12.0);
        for j in 0..5 {
            assert!((w[1][j] - want1[j]).abs() < 1e-15);
            assert!((w[2][j] - want2[j]).abs() < 1e-14);
        }
    }

    /// Max errors (velocity, acceleration) at the end samples and in the interior for a
    /// harmonic sampled on `t`, differentiated by [`differentiate`].
    fn errors(h: &Harmonic, t: &[f64]) -> (f64, f64, f64, f64) {
        let f: Vec<f64> = t.iter().map(|&t| h.eval(t).0).collect();
        let (d1, d2) = differentiate(t, &f);
        let (mut ve, mut ae, mut vi, mut ai) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let n = t.len();
        for i in 0..n {
            let (_, v, a) = h.eval(t[i]);
            let (dv, da) = ((d1[i] - v).abs(), (d2[i] - a).abs());
            if i < 2 || i + 2 >= n {
                ve = ve.max(dv);
                ae = ae.max(da);
            } else {
                vi = vi.max(dv);
                ai = ai.max(da);
            }
        }
        (ve, ae, vi, ai)
    }

    #[test]
    fn differentiate_meets_truncation_bounds_and_order() {
        // Phase 0.3 so that no derivative vanishes at the end samples (the paper's cos would
        // zero f⁽⁵⁾ at t = 0 and 1 and hide the end stencils' leading error term).
        let h = Harmonic {
            offset: 0.505,
            amplitude: 0.010,
            frequency: 1.0,
            phase: 0.3,
        };
        let w = 2.0 * PI;
        let m5 = h.amplitude * w.powi(5);
        let m6 = h.amplitude * w.powi(6);
        let grid = |n: usize| -> Vec<f64> { (0..n).map(|i| i as f64 / (n - 1) as f64).collect() };
        let mut prev: Option<(f64, f64)> = None;
        for n in [51, 101, 201] {
            let step = 1.0 / (n - 1) as f64;
            let t = grid(n);
            let (ve, ae, vi, ai) = errors(&h, &t);
            let round = 1e-15 / (step * step);
            assert!(
                vi <= step.powi(4) / 30.0 * m5 * 1.01 + round,
                "n={n} vi={vi}"
            );
            assert!(
                ai <= step.powi(4) / 90.0 * m6 * 1.01 + round,
                "n={n} ai={ai}"
            );
            assert!(
                ve <= step.powi(4) / 5.0 * m5 * 1.01 + round,
                "n={n} ve={ve}"
            );
            assert!(
                ae <= 5.0 / 6.0 * step.powi(3) * m5 * 1.01 + round,
                "n={n} ae={ae}"
            );
            if let Some((pae, pai)) = prev {
                // Halving h: ends third order in Ẍ (×8), interior fourth order (×16).
                assert!(pae / ae > 6.5 && pae / ae < 9.5, "end order: {}", pae / ae);
                assert!(
                    pai / ai > 13.0 && pai / ai < 19.0,
                    "interior order: {}",
                    pai / ai
                );
            }
            prev = Some((ae, ai));
        }
    }

    #[test]
    fn differentiate_non_uniform_grid() {
        let h = Harmonic {
            offset: 0.0,
            amplitude: 0.005,
            frequency: 1.0,
            phase: 0.3,
        };
        let jitter = |n: usize| -> Vec<f64> {
            let s = 1.0 / (n - 1) as f64;
            (0..n)
                .map(|i| {
                    i as f64 * s
                        + if i > 0 && i + 1 < n {
                            0.3 * s * (i as f64 * 1.7).sin()
                        } else {
                            0.0
                        }
                })
                .collect()
        };
        let (_, ae1, _, ai1) = errors(&h, &jitter(101));
        let (_, ae2, _, ai2) = errors(&h, &jitter(201));
        // Third order in Ẍ on a non-uniform grid: within twice the uniform end-stencil bound
        // (5/6)·h³·Aω⁵ (steps vary by ±30 %), and falling ≈ ×8 when h halves.
        let m5 = h.amplitude * (2.0 * PI).powi(5);
        assert!(
            ae1.max(ai1) < 2.0 * 5.0 / 6.0 * 0.01f64.powi(3) * m5,
            "{ae1} {ai1}"
        );
        assert!(
            ae1.max(ai1) / ae2.max(ai2) > 5.0,
            "{} {}",
            ae1.max(ai1),
            ae2.max(ai2)
        );
    }

    #[test]
    fn csv_poses_from_harmonic() {
        // The paper's harmonic, sampled to a CSV at h = 1 ms with full precision, read back.
        let spec = preset("zhang2018-regular").unwrap().trajectory.unwrap();
        let exact = samples(&spec);
        let mut text = String::from("t,x,z,theta\n");
        for s in &exact {
            text += &format!(
                "{:?},{:?},{:?},{:?}\n",
                s.t, s.state.pos[0], s.state.pos[1], s.state.pos[2]
            );
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.csv");
        std::fs::write(&path, text).unwrap();
        let (t, poses) = read_poses_csv(&path).unwrap();
        let csv_spec = TrajectorySpec {
            duration: 1.0,
            samples: t.len(),
            source: TrajectorySource::Samples {
                path: "p.csv".into(),
                t,
                poses,
            },
            task: crate::kinematics::TaskCoordinates::PAPER,
            guess: [0.0; 3],
        };
        let got = samples(&csv_spec);
        assert_eq!(got.len(), exact.len());
        // Bounds: ends (5/6)h³·Aω⁵ ≈ 8.2e-8 m/s² for z (A = 10 mm), rounding ≈ 5e-10.
        let m5 = 0.010 * (2.0 * PI).powi(5);
        let step: f64 = 1e-3;
        for (g, e) in got.iter().zip(&exact) {
            assert_eq!(g.t, e.t);
            assert_eq!(g.state.pos, e.state.pos);
            assert!((g.state.vel - e.state.vel).amax() < step.powi(4) / 5.0 * m5 + 1e-11);
            assert!((g.state.acc - e.state.acc).amax() < 5.0 / 6.0 * step.powi(3) * m5 + 1e-9);
        }
    }

    #[test]
    fn csv_example_in_tests_data() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
        let r = crate::model::config::load_config(&dir.join("csv_trajectory.toml")).unwrap();
        let spec = r.trajectory.unwrap();
        let s = samples(&spec);
        assert_eq!(s.len(), spec.samples);
        // The file holds the zhang2018-regular harmonic at h = 10 ms, 9 significant digits.
        let exact = samples(&preset("zhang2018-regular").unwrap().trajectory.unwrap());
        for smp in &s {
            let i = (smp.t * 1000.0).round() as usize;
            let e = &exact[i];
            assert!((smp.t - e.t).abs() < 1e-12);
            assert!((smp.state.pos - e.state.pos).amax() < 1e-8);
            assert!((smp.state.vel - e.state.vel).amax() < 1e-5);
            assert!((smp.state.acc - e.state.acc).amax() < 1e-3);
        }
    }
}
