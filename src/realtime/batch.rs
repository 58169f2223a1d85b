//! A rayon batch over many samples: `[(X, Ẋ, Ẍ)] => [τ_ideal, τ, iterations, ok]`, one shared
//! [`Solver`] (it is `Sync`), results written in place, nothing allocated per sample.

use super::common::Output;
use super::solver::Solver;
use crate::kinematics::State;
use nalgebra::Vector3;
use rayon::prelude::*;

/// Compact per-sample result of a batch (drive forces only, to keep memory traffic low).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BatchOutput {
    /// Frictionless drive forces, N.
    pub tau_ideal: Vector3<f64>,
    /// Drive forces with friction (configured coupling), N.
    pub tau: Vector3<f64>,
    /// Fixed-point iterations.
    pub iterations: u32,
    /// False when the sample failed (singular, jamming, bad input); the forces are then 0.
    pub ok: bool,
}

/// Chunk length of the parallel split (samples per task).
pub const CHUNK: usize = 4096;

/// `(solver, states) => out` in parallel on the current rayon pool (`out[i]` for
/// `states[i]`; the shorter length wins). Returns the number of failed samples.
/// Run inside `ThreadPool::install` to choose the thread count.
pub fn solve_batch(solver: &Solver, states: &[State], out: &mut [BatchOutput]) -> usize {
    let n = states.len().min(out.len());
    out[..n]
        .par_chunks_mut(CHUNK)
        .zip(states[..n].par_chunks(CHUNK))
        .map(|(o, s)| solve_serial(solver, s, o))
        .sum()
}

/// `(solver, states) => out` on the calling thread; returns the number of failed samples.
pub fn solve_serial(solver: &Solver, states: &[State], out: &mut [BatchOutput]) -> usize {
    let mut full = Output::default();
    let mut failed = 0;
    for (s, o) in states.iter().zip(out.iter_mut()) {
        *o = match solver.solve(s, &mut full) {
            Ok(()) => BatchOutput {
                tau_ideal: full.tau_ideal,
                tau: full.tau,
                iterations: full.iterations as u32,
                ok: true,
            },
            Err(_) => {
                failed += 1;
                BatchOutput::default()
            }
        };
    }
    failed
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::presets::preset;

    #[test]
    fn parallel_equals_serial() {
        let robot = preset("zhang2018-regular").unwrap();
        let sv = Solver::new(&robot);
        let spec = robot.trajectory.as_ref().unwrap();
        let mut states: Vec<State> = crate::trajectory::samples(spec)
            .iter()
            .map(|s| s.state)
            .collect();
        states.push(State::at_rest(crate::Pose::new(f64::NAN, 0.5, 1.0)));
        let mut a = vec![BatchOutput::default(); states.len()];
        let mut b = a.clone();
        let fa = solve_batch(&sv, &states, &mut a);
        let fb = solve_serial(&sv, &states, &mut b);
        assert_eq!(a, b);
        assert_eq!((fa, fb), (1, 1));
        assert!(!a[states.len() - 1].ok && a[0].ok && a[0].tau != a[0].tau_ideal);
    }
}
