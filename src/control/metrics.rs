//! Tracking metrics of a run (docs/model.md §12), over exactly the rows of the run
//! (t_k = k/f_c, k = 0…K): per leg RMS_n = √(Σ_k e_n,k² / (K + 1)) and max_k |e_n,k| of the
//! tracking error e = q_ref − q (m), RMS effort √(Σ τ_n,k² / (K + 1)) (N); the platform's RMS
//! position error (|ΔO2|, m) and orientation error (rotation angle, rad); the improvement of a
//! law over another, 1 − RMS_with/RMS_without per leg.

use super::row::Row;
use serde::Serialize;

/// The metrics of one run.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Metrics {
    /// RMS tracking error per leg, m.
    pub rms_error: [f64; 3],
    /// Largest |tracking error| per leg, m.
    pub max_error: [f64; 3],
    /// RMS commanded drive force per leg, N.
    pub rms_effort: [f64; 3],
    /// RMS |O2 − O2_ref|, m.
    pub platform_rms_position_error: f64,
    /// RMS rotation angle between the platform and its reference, rad.
    pub platform_rms_orientation_error: f64,
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v {
        s += x * x;
        n += 1;
    }
    if n == 0 {
        0.0
    } else {
        (s / n as f64).sqrt()
    }
}

/// `rows => metrics` (module doc).
pub fn metrics(rows: &[Row]) -> Metrics {
    let per_leg = |f: &dyn Fn(&Row) -> f64| rms(rows.iter().map(f));
    Metrics {
        rms_error: std::array::from_fn(|n| per_leg(&|r| r.e[n])),
        max_error: std::array::from_fn(|n| rows.iter().map(|r| r.e[n].abs()).fold(0.0, f64::max)),
        rms_effort: std::array::from_fn(|n| per_leg(&|r| r.tau[n])),
        platform_rms_position_error: per_leg(&|r| r.position_error),
        platform_rms_orientation_error: per_leg(&|r| r.orientation_error),
    }
}

/// `(with, without) => 1 − RMS_with/RMS_without` per leg (NaN where RMS_without = 0).
pub fn improvement(with: &Metrics, without: &Metrics) -> [f64; 3] {
    std::array::from_fn(|n| {
        if without.rms_error[n] > 0.0 {
            1.0 - with.rms_error[n] / without.rms_error[n]
        } else {
            f64::NAN
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn rms_and_max_by_hand() {
        let rows: Vec<Row> = [1.0, -2.0, 2.0]
            .iter()
            .map(|&e| Row {
                e: Vector3::new(e, 0.0, -e),
                tau: Vector3::new(3.0, 4.0, 0.0),
                position_error: e.abs(),
                ..Row::default()
            })
            .collect();
        let m = metrics(&rows);
        assert!((m.rms_error[0] - 3f64.sqrt()).abs() < 1e-15);
        assert_eq!(m.max_error, [2.0, 0.0, 2.0]);
        assert_eq!(m.rms_effort, [3.0, 4.0, 0.0]);
        assert!((m.platform_rms_position_error - 3f64.sqrt()).abs() < 1e-15);
        let half = Metrics {
            rms_error: [m.rms_error[0] / 2.0, 0.0, m.rms_error[2] * 2.0],
            ..m
        };
        let imp = improvement(&half, &m);
        assert!((imp[0] - 0.5).abs() < 1e-15 && imp[1].is_nan() && (imp[2] + 1.0).abs() < 1e-15);
    }
}
