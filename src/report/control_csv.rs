//! `timeseries.csv` of `rps3 control` (docs/interface.md): one row per controller period,
//! t_k = k/f_c. Columns: `t`, the plant's pose `x,z,theta` (O2's x and z, θ = π/2 − pitch), the
//! true leg displacements `q1..3` and rates `qd1..3`,
//! `q_ref_1..3`, `qd_ref_1..3`, the encoder readings `q_meas_1..3`, the velocity estimate
//! `qd_est_1..3`, `e_1..3` (q_ref − q, m), `tau_ff_1..3` (feedforward), `tau_cmd_1..3`
//! (commanded), `tau_1..3` (applied over the next period: the same values under the zero-order
//! hold), the plant's friction (`friction_R{n}_torque` N·m about the axis,
//! `friction_P{n}_force` N along u_n, `friction_S{n}_torque_{x,y,z}` N·m), the stuck flags
//! `stuck_P1..3,stuck_R1..3,stuck_S1..3` (0/1) and the platform errors `position_error` (m),
//! `orientation_error` (rad), then the platform's full state in the fixed frame
//! ([`FULL_STATE_COLUMNS`], as `simulate`; accelerations are the left limits at t_k, under
//! τ_{k−1}). Numbers in shortest round-trip form. The friction and full-state column names
//! (and the friction cells) are simulate's ([`crate::report::timeseries`]), not restated here.

use crate::control::Row;
use crate::report::timeseries::{
    check_finite_in, friction_columns, push_friction_cells, FULL_STATE_COLUMNS,
};
use std::io::Write;

/// The column names, in order.
pub fn header() -> Vec<String> {
    let mut h: Vec<String> = ["t", "x", "z", "theta"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for (p, sep) in [
        ("q", ""),
        ("qd", ""),
        ("q_ref", "_"),
        ("qd_ref", "_"),
        ("q_meas", "_"),
        ("qd_est", "_"),
        ("e", "_"),
        ("tau_ff", "_"),
        ("tau_cmd", "_"),
        ("tau", "_"),
    ] {
        for n in 1..=3 {
            h.push(format!("{p}{sep}{n}"));
        }
    }
    h.extend(friction_columns());
    for k in ["P", "R", "S"] {
        for n in 1..=3 {
            h.push(format!("stuck_{k}{n}"));
        }
    }
    h.push("position_error".into());
    h.push("orientation_error".into());
    h.extend(FULL_STATE_COLUMNS.iter().map(|c| c.to_string()));
    h
}

/// One row => its cells (same length as [`header`]).
pub fn cells(r: &Row) -> Vec<String> {
    let mut out = vec![format!("{}", r.t)];
    let push3 = |out: &mut Vec<String>, v: &nalgebra::Vector3<f64>| {
        out.extend(v.iter().map(|x| format!("{x}")));
    };
    let p = &r.platform;
    for v in [p.pose.position.x, p.pose.position.z, p.pose.theta()] {
        out.push(format!("{v}"));
    }
    for v in [
        &r.q, &r.qd, &r.q_ref, &r.qd_ref, &r.q_meas, &r.qd_est, &r.e, &r.tau_ff, &r.tau, &r.tau,
    ] {
        push3(&mut out, v);
    }
    push_friction_cells(&mut out, &r.loads);
    out.extend(
        r.stuck
            .iter()
            .map(|&s| if s { "1" } else { "0" }.to_string()),
    );
    out.push(format!("{}", r.position_error));
    out.push(format!("{}", r.orientation_error));
    for v in [p.pose.position.y, p.pose.roll, p.pose.pitch, p.pose.yaw] {
        out.push(format!("{v}"));
    }
    for v in [&p.v, &p.omega, &p.a, &p.alpha] {
        push3(&mut out, v);
    }
    out
}

/// `(file named in the message, rows) => Ok` when every cell of every row is finite; else the
/// first non-finite cell as [`crate::Error::Infeasible`] (exit 4) naming the file, the sample,
/// its time and the column, by the guard of simulate's `timeseries.csv`
/// ([`crate::report::timeseries::check_finite_in`]). Called before anything is written.
pub fn check_finite(file: &str, rows: &[Row]) -> crate::Result<()> {
    let h = header();
    for (i, r) in rows.iter().enumerate() {
        check_finite_in(file, &h, i, &cells(r).join(","))?;
    }
    Ok(())
}

/// `rows => CSV` on `w`, header first; a non-finite cell stops the writing with an error
/// ([`check_finite`]'s message).
pub fn write<W: Write>(w: W, rows: &[Row]) -> std::io::Result<()> {
    let mut c = csv::Writer::from_writer(w);
    let h = header();
    c.write_record(&h)?;
    for (i, r) in rows.iter().enumerate() {
        let cells = cells(r);
        check_finite_in("timeseries.csv", &h, i, &cells.join(","))
            .map_err(|e| std::io::Error::other(e.to_string()))?;
        c.write_record(cells)?;
    }
    c.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A NaN or an infinity anywhere in a row is refused, naming the sample and the column.
    #[test]
    fn a_non_finite_cell_is_refused_naming_sample_and_column() {
        let mut rows = vec![Row::default(); 3];
        for (k, r) in rows.iter_mut().enumerate() {
            r.t = k as f64 * 1e-3;
        }
        check_finite("timeseries.csv", &rows).unwrap();
        rows[2].loads.prismatic[1] = f64::NAN;
        let e = check_finite("timeseries.csv", &rows).unwrap_err();
        assert_eq!(e.exit_code(), 4);
        let m = e.to_string();
        assert!(
            m.contains("sample 2")
                && m.contains("t = 0.002 s")
                && m.contains("column friction_P2_force"),
            "{m}"
        );
        assert!(write(Vec::new(), &rows).is_err());
        rows[2].loads.prismatic[1] = 0.0;
        rows[1].platform.alpha.z = f64::NEG_INFINITY;
        let m = check_finite("law `coupled`", &rows)
            .unwrap_err()
            .to_string();
        assert!(
            m.contains("law `coupled`: sample 1") && m.contains("column alpha_z"),
            "{m}"
        );
    }

    #[test]
    fn header_and_row_agree_and_carry_the_interface_names() {
        let h = header();
        assert_eq!(h.len(), cells(&Row::default()).len());
        for name in [
            "t",
            "q1",
            "q_ref_1",
            "e_3",
            "tau_cmd_2",
            "tau_1",
            "stuck_P1",
            "stuck_R3",
            "stuck_S2",
            "friction_P1_force",
            "alpha_z",
            "vy",
        ] {
            assert!(h.iter().any(|c| c == name), "{name}");
        }
        let mut uniq = h.clone();
        uniq.sort();
        uniq.dedup();
        assert_eq!(uniq.len(), h.len(), "duplicate column");
    }
}
