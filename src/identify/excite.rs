//! Excitation design for identification (docs/model.md §13, `rps3 excite`):
//! `(nominal robot, settings) => a Fourier trajectory (`super::fourier`) with a low condition
//! number of the scaled coupled identification Jacobian, within the strokes and a singularity
//! margin`, with the optimiser's record.
//!
//! - **Trajectory**: X_k(t) = c_k + Σ_{l=1..N} (a_kl sin lω₀t + b_kl cos lω₀t) in the task
//!   coordinates of the config's `[trajectory]` (x, z, θ for the paper's family), centre c = the config trajectory's centre (the offsets of a harmonic
//!   `[trajectory]`, the mean pose of a pose file). Decision variables φ: a_kl = φ·h_k/l and
//!   b_kl likewise, h_k the coordinate's excursion scale (for a length the half stroke range h,
//!   for an angle h/L_c), so that every harmonic reaches similar speeds.
//! - **Objective**: log₁₀ cond(J·diag(s)) over one period sampled at `grid` points (the motion
//!   is periodic: more periods scale JᵀJ, not its cond), J = ∂τ/∂θ of the coupled model at the
//!   nominal parameters by central differences (as `identify`'s [`super::lm::jacobian`], step
//!   1e-4 in φ = θ/s), the same scaled Jacobian whose cond `identify` reports.
//! - **Constraints** (penalties, every penalised value > 10³ > any feasible objective): every
//!   q_n within its stroke [q_min + m, q_max − m] (m = `stroke_margin`·(q_max − q_min)), and
//!   cond(J̃_q) ≤ `max_jq_cond` (type-II singularity margin, [`crate::kinematics::jq_condition_task`])
//!   at every grid sample. Without a configured `[geometry] stroke`, each leg gets
//!   q_n,centre ± [`DEFAULT_EXCURSION`]·L_c (stated in `excitation.json`). A sample where the
//!   model has no drive forces (unreachable, singular, jamming) makes the point infeasible.
//! - **Filter bias** (the identification's derivative filter must handle the motion): the rates
//!   and accelerations `identify` uses come through its Savitzky–Golay filter (`window_s`,
//!   `order`, at the output rate), whose response to harmonic l is the gain g_k(lω₀) of
//!   [`super::filter::SavitzkyGolay::gains`]; so the filtered states of the series are known
//!   exactly ([`Fourier::scaled`]). δτ = τ(filtered states) − τ(exact states) at the nominal
//!   parameters is the force error the filter leaves, and only its part in the span of J can
//!   move the estimates: the least-squares bias of parameter k is δθ_k = −[J⁺δτ]_k, and
//!   |δθ_k| ≤ ‖P_J δτ‖·√((JᵀJ)⁻¹_kk) (Cauchy–Schwarz; P_J the orthogonal projector on J's
//!   columns). With ρ_f = ‖P_J δτ‖/√(3·grid) (N, RMS per force sample) and n samples of force
//!   noise σ_τ, the filter's bias of every parameter — of any subset fitted with the others
//!   held — is at most ρ_f·√(3n)/σ_τ of its std. The design requires ρ_f ≤ `max_filter_bias`
//!   (default [`MAX_FILTER_BIAS`] = 1 mN: ≤ 0.35 std at σ_τ = 0.5 N over 10 s at 1 kHz) as a
//!   penalty; a motion larger or faster than the window handles is shrunk instead.
//! - **Optimiser**: Nelder–Mead ([`super::nelder_mead`]) from a fixed start (every coordinate
//!   moving in every harmonic, shrunk by halves until feasible), with an evaluation budget.

use super::estimate::model_forces;
use super::filter::{SavitzkyGolay, DEFAULT_ORDER, DEFAULT_WINDOW_S};
use super::fourier::Fourier;
use super::lm;
use super::nelder_mead;
use super::params::{with_values, Param, ParamSet};
use crate::kinematics::{inverse_kinematics, jq_condition_task, State, TaskCoordinates};
use crate::model::{Robot, TrajectorySource};
use crate::{Error, Result};
use nalgebra::{DMatrix, DVector, Vector3};

/// Without `[geometry] stroke`: each leg may move ± this × L_c around its centre q (m/m).
pub const DEFAULT_EXCURSION: f64 = 0.1;
/// Penalised (infeasible) objective values start here; feasible ones are log₁₀ cond < this.
pub const INFEASIBLE: f64 = 1e3;
/// Lowest output rate, Hz (docs/interface.md: excitation.csv at ≥ 1 kHz).
pub const MIN_RATE: f64 = 1000.0;
/// Default largest RMS force error (N) that the identification filter's bias may leave in the
/// span of the Jacobian, ρ_f (module doc).
pub const MAX_FILTER_BIAS: f64 = 1e-3;

/// What to design.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Harmonics N (1 … 10).
    pub harmonics: usize,
    /// Base frequency f₀, Hz.
    pub base_frequency: f64,
    /// Periods written to excitation.csv.
    pub periods: usize,
    /// Output rate, Hz (≥ [`MIN_RATE`]).
    pub rate: f64,
    /// Samples per period in the objective.
    pub grid: usize,
    /// Nelder–Mead evaluation budget.
    pub evaluations: usize,
    /// Free fraction of the stroke range kept at each end (0 … 0.45).
    pub stroke_margin: f64,
    /// Largest admissible cond(J̃_q) along the motion (singularity margin).
    pub max_jq_cond: f64,
    /// The parameters whose Jacobian is conditioned.
    pub params: ParamSet,
    /// The Savitzky–Golay window `identify` will use (`--window`), s.
    pub window_s: f64,
    /// Its polynomial order (`--order`).
    pub order: usize,
    /// Largest ρ_f, N (module doc; ∞: no filter-bias constraint).
    pub max_filter_bias: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            harmonics: 3,
            base_frequency: 0.5,
            periods: 5,
            rate: MIN_RATE,
            grid: 100,
            evaluations: 400,
            stroke_margin: 0.05,
            max_jq_cond: 100.0,
            params: ParamSet::Friction,
            window_s: DEFAULT_WINDOW_S,
            order: DEFAULT_ORDER,
            max_filter_bias: MAX_FILTER_BIAS,
        }
    }
}

/// The margins a trajectory reaches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margins {
    /// Smallest distance of any q_n from its stroke limits over the samples, m.
    pub stroke_distance: f64,
    /// That distance as a fraction of the stroke range.
    pub stroke_fraction: f64,
    /// Largest cond(J̃_q) over the samples.
    pub max_jq_cond: f64,
}

/// The designed excitation.
#[derive(Debug, Clone, PartialEq)]
pub struct Excitation {
    /// The trajectory.
    pub trajectory: Fourier,
    /// The task coordinates it is written in (those of the config's `[trajectory]`).
    pub task: TaskCoordinates,
    /// The settings used.
    pub settings: Settings,
    /// Stroke limits used per leg [q_min, q_max], m.
    pub stroke: [[f64; 2]; 3],
    /// True when the limits come from `[geometry] stroke` (else [`DEFAULT_EXCURSION`]).
    pub stroke_configured: bool,
    /// cond of the scaled coupled Jacobian at the nominal parameters, on the result.
    pub cond: f64,
    /// The same at the optimiser's (feasible) start.
    pub cond_start: f64,
    /// The same on the config's own `[trajectory]` (≤ `grid`·periods samples of it), when it
    /// has one and the model solves along it.
    pub cond_config: Option<f64>,
    /// Margins reached on the output samples (one period at the output rate).
    pub margins: Margins,
    /// ρ_f of the identification filter on the objective's grid, N (module doc).
    pub filter_bias: f64,
    /// The optimiser's record: (evaluations, best cond).
    pub record: Vec<(usize, f64)>,
    /// Nelder–Mead evaluations.
    pub evaluations: usize,
    /// The parameters conditioned.
    pub params: Vec<Param>,
}

/// `(nominal, params, states) => the scaled coupled Jacobian J·diag(s)` (module doc), `None`
/// when the model fails at a sample.
pub fn scaled_jacobian(
    nominal: &Robot,
    params: &[Param],
    states: &[State],
) -> Option<DMatrix<f64>> {
    let scale: Vec<f64> = params.iter().map(|p| p.plausible(nominal)).collect();
    let phi0: Vec<f64> = params
        .iter()
        .zip(&scale)
        .map(|(p, s)| p.get(nominal) / s)
        .collect();
    let model = |phi: &[f64]| -> Option<DVector<f64>> {
        let v: Vec<f64> = phi.iter().zip(&scale).map(|(a, s)| a * s).collect();
        model_forces(&with_values(nominal, params, &v), states).ok()
    };
    lm::jacobian(&model, &phi0, lm::Options::default().step)
}

/// `(nominal, params, states) => cond of the scaled coupled Jacobian` (module doc), `None` when
/// the model fails at a sample.
pub fn jacobian_cond(nominal: &Robot, params: &[Param], states: &[State]) -> Option<f64> {
    let j = scaled_jacobian(nominal, params, states)?;
    let (_, cond) = lm::covariance(&j, 1.0);
    cond.is_finite().then_some(cond)
}

/// `(nominal, J over the exact states, exact states, the same filtered) => ρ_f = ‖P_J δτ‖/√(3n)`,
/// N (module doc), δτ = τ(filtered) − τ(exact) at the nominal parameters; `None` when the model
/// fails at a sample.
pub fn filter_bias_force(
    nominal: &Robot,
    j: &DMatrix<f64>,
    exact: &[State],
    filtered: &[State],
) -> Option<f64> {
    let d = model_forces(nominal, filtered).ok()? - model_forces(nominal, exact).ok()?;
    let svd = j.clone().svd(true, false);
    let u = svd.u.as_ref()?;
    let tol = 1e-12 * svd.singular_values.max();
    let projected: f64 = (0..svd.singular_values.len())
        .filter(|&i| svd.singular_values[i] > tol)
        .map(|i| u.column(i).dot(&d).powi(2))
        .sum();
    let rho = (projected / d.len() as f64).sqrt();
    rho.is_finite().then_some(rho)
}

/// The centre of the config's trajectory (module doc); errors name the missing `[trajectory]`.
fn centre(robot: &Robot) -> Result<Vector3<f64>> {
    let need = || {
        Error::config(
            &robot.name,
            "trajectory",
            "excite needs a [trajectory]: its centre pose is the centre of the excitation",
        )
    };
    match &robot.trajectory.as_ref().ok_or_else(need)?.source {
        TrajectorySource::Harmonic { coords } => Ok(Vector3::new(
            coords[0].offset,
            coords[1].offset,
            coords[2].offset,
        )),
        TrajectorySource::Samples { poses, .. } if !poses.is_empty() => {
            Ok(poses.iter().fold(Vector3::zeros(), |s, p| s + p) / poses.len() as f64)
        }
        TrajectorySource::Samples { .. } => Err(need()),
    }
}

/// Check the settings: a bad option value is an input error naming the option (exit 3, as
/// `--pose`).
fn check_settings(s: &Settings) -> Result<()> {
    let bad = |what: String| {
        let (key, reason) = what.split_once(' ').unwrap_or((&what, ""));
        Err(Error::config("command line", key, reason.to_string()))
    };
    if !(1..=10).contains(&s.harmonics) {
        return bad(format!("--harmonics {}: give 1 … 10", s.harmonics));
    }
    if !(s.base_frequency > 0.0 && s.base_frequency <= 100.0) {
        return bad(format!(
            "--base-frequency {}: give a frequency in (0, 100] Hz",
            s.base_frequency
        ));
    }
    if !(1..=1000).contains(&s.periods) {
        return bad(format!("--periods {}: give 1 … 1000", s.periods));
    }
    if !(s.rate >= MIN_RATE && s.rate <= 1e6) {
        return bad(format!(
            "--rate {}: give {MIN_RATE} … 1e6 Hz (the excitation is written at ≥ 1 kHz)",
            s.rate
        ));
    }
    if (s.periods as f64 / s.base_frequency) * s.rate > 1e7 {
        return bad(format!(
            "{} periods of {} s at {} Hz: more than 10^7 samples",
            s.periods,
            1.0 / s.base_frequency,
            s.rate
        ));
    }
    if !(8..=100_000).contains(&s.grid) {
        return bad(format!("--grid {}: give 8 … 100000", s.grid));
    }
    if !(1..=1_000_000).contains(&s.evaluations) {
        return bad(format!("--evaluations {}: give 1 … 10^6", s.evaluations));
    }
    if !(s.stroke_margin >= 0.0 && s.stroke_margin <= 0.45) {
        return bad(format!(
            "--stroke-margin {}: give a fraction in [0, 0.45]",
            s.stroke_margin
        ));
    }
    if !(s.max_jq_cond > 1.0 && s.max_jq_cond.is_finite()) {
        return bad(format!(
            "--max-jq-cond {}: give a finite number > 1",
            s.max_jq_cond
        ));
    }
    if s.order < 2 {
        return bad(format!(
            "--order {}: give a polynomial order ≥ 2 (as identify's --order)",
            s.order
        ));
    }
    if !(s.max_filter_bias > 0.0) {
        return bad(format!(
            "--max-filter-bias {}: give a force > 0 N (inf: no filter-bias constraint)",
            s.max_filter_bias
        ));
    }
    Ok(())
}

/// The designer's fixed data.
struct Problem<'a> {
    robot: &'a Robot,
    settings: &'a Settings,
    params: Vec<Param>,
    centre: Vector3<f64>,
    scale: [f64; 3],
    stroke: [[f64; 2]; 3],
    lc: f64,
    task: TaskCoordinates,
    /// The identification filter at the output rate.
    filter: SavitzkyGolay,
}

impl Problem<'_> {
    /// φ (6N: per coordinate N sine then N cosine) => trajectory.
    fn trajectory(&self, phi: &[f64]) -> Fourier {
        let n = self.settings.harmonics;
        let coef = |k: usize, off: usize| -> Vec<f64> {
            (0..n)
                .map(|l| phi[k * 2 * n + off + l] * self.scale[k] / (l + 1) as f64)
                .collect()
        };
        Fourier {
            centre: self.centre,
            base_frequency: self.settings.base_frequency,
            sine: [coef(0, 0), coef(1, 0), coef(2, 0)],
            cosine: [coef(0, n), coef(1, n), coef(2, n)],
        }
    }

    /// `samples => (margins, penalty ≥ 0)`: stroke and singularity violations (module doc).
    fn margins(&self, states: &[State]) -> (Margins, f64) {
        let mut dist = f64::INFINITY;
        let mut frac = f64::INFINITY;
        let mut jq_max: f64 = 0.0;
        let mut penalty = 0.0;
        for st in states {
            let kin = inverse_kinematics(self.robot, st);
            for n in 0..3 {
                let [lo, hi] = self.stroke[n];
                let range = hi - lo;
                let q = kin.legs[n].q;
                let d = (q - lo).min(hi - q);
                if !d.is_finite() {
                    penalty += 1.0;
                    continue;
                }
                dist = dist.min(d);
                frac = frac.min(d / range);
                let need = self.settings.stroke_margin * range;
                if d < need {
                    penalty += (need - d) / range;
                }
            }
            let (_, c) = jq_condition_task(&kin.jq, self.lc, self.task);
            jq_max = jq_max.max(c);
            if !(c <= self.settings.max_jq_cond) {
                penalty += if c.is_finite() {
                    (c / self.settings.max_jq_cond).log10()
                } else {
                    1.0
                };
            }
        }
        (
            Margins {
                stroke_distance: dist,
                stroke_fraction: frac,
                max_jq_cond: jq_max,
            },
            penalty,
        )
    }

    /// One period at `n` uniform samples.
    fn period_states(&self, f: &Fourier, n: usize) -> Vec<State> {
        (0..n)
            .map(|i| f.state_at(i as f64 * f.period() / n as f64))
            .collect()
    }

    /// `(series, its samples) => the same samples with the rates and accelerations the
    /// identification filter gives` (module doc; positions exact, as `identify` keeps them).
    fn filtered_states(&self, f: &Fourier, exact: &[State]) -> Vec<State> {
        let rate = f.scaled(&|w| self.filter.gains(w)[0]);
        let acc = f.scaled(&|w| self.filter.gains(w)[1]);
        let n = exact.len();
        exact
            .iter()
            .enumerate()
            .map(|(i, st)| {
                let t = i as f64 * f.period() / n as f64;
                State {
                    pos: st.pos,
                    vel: rate.state_at(t).vel,
                    acc: acc.state_at(t).acc,
                }
            })
            .collect()
    }

    /// φ => (objective, cond, ρ_f): log₁₀ cond on the grid, or a penalised value ≥
    /// [`INFEASIBLE`] (margins, a failed model, ρ_f above `max_filter_bias`).
    fn objective(&self, phi: &[f64]) -> (f64, f64, f64) {
        let failed = (INFEASIBLE, f64::INFINITY, f64::INFINITY);
        let f = self.trajectory(phi);
        let states = self.period_states(&f, self.settings.grid);
        let (_, penalty) = self.margins(&states);
        if penalty > 0.0 {
            return (INFEASIBLE * (1.0 + penalty), f64::INFINITY, f64::INFINITY);
        }
        let Some(j) = scaled_jacobian(self.robot, &self.params, &states) else {
            return failed;
        };
        let (_, cond) = lm::covariance(&j, 1.0);
        let filtered = self.filtered_states(&f, &states);
        let Some(rho) = filter_bias_force(self.robot, &j, &states, &filtered) else {
            return failed;
        };
        if !cond.is_finite() {
            return failed;
        }
        let limit = self.settings.max_filter_bias;
        if rho > limit {
            return (INFEASIBLE * (1.0 + (rho / limit).log10()), cond, rho);
        }
        (cond.log10(), cond, rho)
    }
}

/// `(nominal robot, settings) => excitation` (module doc). Errors: a bad setting or no
/// `[trajectory]` (exit 3), no feasible start (exit 4, naming the margins).
pub fn design(robot: &Robot, settings: &Settings) -> Result<Excitation> {
    check_settings(settings)?;
    let c = centre(robot)?;
    let lc = {
        let l = robot.geometry.characteristic_length();
        if l > 0.0 && l.is_finite() {
            l
        } else {
            1.0
        }
    };
    let task = robot.task_coordinates();
    let filter = SavitzkyGolay::with_duration(
        settings.window_s,
        settings.order,
        1.0 / settings.rate,
        "--window",
    )?;
    let at_centre = inverse_kinematics(
        robot,
        &State {
            pos: c,
            vel: Vector3::zeros(),
            acc: Vector3::zeros(),
        },
    );
    let (stroke, configured) = match robot.geometry.stroke {
        Some(s) => ([s; 3], true),
        None => (
            std::array::from_fn(|n| {
                let q = at_centre.legs[n].q;
                [q - DEFAULT_EXCURSION * lc, q + DEFAULT_EXCURSION * lc]
            }),
            false,
        ),
    };
    let h = stroke
        .iter()
        .map(|[lo, hi]| 0.5 * (hi - lo))
        .fold(f64::INFINITY, f64::min);
    if !(h > 0.0 && h.is_finite()) {
        return Err(Error::Infeasible(format!(
            "excite: the stroke {stroke:?} m leaves no room to move"
        )));
    }
    let p = Problem {
        robot,
        settings,
        params: settings.params.params(),
        centre: c,
        scale: std::array::from_fn(|k| if task.0[k].is_angle() { h / lc } else { h }),
        stroke,
        lc,
        task,
        filter,
    };
    let n = settings.harmonics;
    // The fixed start: every coordinate in every harmonic, a different phase pattern per
    // coordinate, shrunk by halves until feasible.
    let mut phi0: Vec<f64> = (0..3 * 2 * n)
        .map(|i| {
            let (k, j) = (i / (2 * n), i % (2 * n));
            if (j + k) % 2 == 0 {
                0.3
            } else {
                -0.15
            }
        })
        .collect();
    let mut start = p.objective(&phi0);
    let mut halvings = 0;
    while start.0 >= INFEASIBLE && halvings < 30 {
        phi0.iter_mut().for_each(|v| *v *= 0.5);
        start = p.objective(&phi0);
        halvings += 1;
    }
    if start.0 >= INFEASIBLE {
        let f = p.trajectory(&phi0);
        let (m, _) = p.margins(&p.period_states(&f, settings.grid));
        return Err(Error::Infeasible(format!(
            "excite: no feasible start around the centre pose {:?}: stroke distance {:.3e} m \
             (required {:.1} % of the range), cond(J̃_q) {:.3e} (limit {}), the filter bias \
             {:.3e} N (limit {} N), or the model has no drive forces there",
            c.as_slice(),
            m.stroke_distance,
            100.0 * settings.stroke_margin,
            m.max_jq_cond,
            settings.max_jq_cond,
            start.2,
            settings.max_filter_bias
        )));
    }
    let mut f = |phi: &[f64]| p.objective(phi).0;
    let out = nelder_mead::minimize(&mut f, &phi0, 0.2, settings.evaluations, 1e-6);
    let record: Vec<(usize, f64)> = out
        .record
        .iter()
        .map(|s| (s.evaluations, 10f64.powf(s.best)))
        .collect();
    // The simplex starts at φ₀, so the best point is never worse than the start.
    let best = out.x.clone();
    let traj = p.trajectory(&best);
    let per_period = (settings.rate * traj.period()).round().max(1.0) as usize;
    let (margins, _) = p.margins(&p.period_states(&traj, per_period));
    let (_, cond, filter_bias) = p.objective(&best);
    let cond_config = robot.trajectory.as_ref().and_then(|spec| {
        let all = crate::trajectory::samples(spec);
        let stride = (all.len() / (settings.grid * settings.periods).max(1)).max(1);
        let states: Vec<State> = all.iter().step_by(stride).map(|s| s.state).collect();
        jacobian_cond(robot, &p.params, &states)
    });
    Ok(Excitation {
        trajectory: traj,
        task,
        settings: settings.clone(),
        stroke,
        stroke_configured: configured,
        cond,
        cond_start: start.1,
        cond_config,
        margins,
        filter_bias,
        record,
        evaluations: out.evaluations,
        params: p.params.clone(),
    })
}

impl Excitation {
    /// The output samples: t_i = i/rate, i = 0 … round(periods·T·rate), s.
    pub fn times(&self) -> Vec<f64> {
        let n = (self.settings.periods as f64 * self.trajectory.period() * self.settings.rate)
            .round() as usize;
        (0..=n).map(|i| i as f64 / self.settings.rate).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::presets::preset;

    #[test]
    fn bad_settings_are_input_errors_naming_the_option() {
        let r = preset("zhang2018-regular").unwrap();
        for s in [
            Settings {
                harmonics: 0,
                ..Settings::default()
            },
            Settings {
                rate: 500.0,
                ..Settings::default()
            },
            Settings {
                base_frequency: f64::NAN,
                ..Settings::default()
            },
        ] {
            let e = design(&r, &s).unwrap_err();
            assert_eq!(e.exit_code(), 3, "{e}");
            assert!(e.to_string().contains("key `--"), "{e}");
        }
    }

    #[test]
    fn the_design_improves_cond_and_keeps_its_margins() {
        let r = preset("zhang2018-regular").unwrap();
        let s = Settings {
            harmonics: 2,
            grid: 40,
            evaluations: 60,
            ..Settings::default()
        };
        let e = design(&r, &s).unwrap();
        assert!(e.cond <= e.cond_start, "{} {}", e.cond, e.cond_start);
        assert!(e.cond.is_finite());
        // Margins on the fine output grid: within a grid's interpolation of the coarse one.
        assert!(e.margins.stroke_fraction > 0.0, "{:?}", e.margins);
        assert!(
            e.margins.max_jq_cond < 1.5 * s.max_jq_cond,
            "{:?}",
            e.margins
        );
        // The record is monotone and ends at the result.
        assert!(e
            .record
            .windows(2)
            .all(|w| w[1].1 <= w[0].1 * (1.0 + 1e-12)));
        let last = e.record.last().unwrap().1;
        assert!((last - e.cond).abs() <= 1e-9 * e.cond, "{last} {}", e.cond);
        let t = e.times();
        assert_eq!(t.len(), (5.0 * 2.0 * 1000.0) as usize + 1);
    }
}
