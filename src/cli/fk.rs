//! `rps3 fk --config FILE --q Q1,Q2,Q3 [--json]`: every real assembly mode for the drive inputs
//! q (m, displacements from the zero lengths), from
//! [`rps3::kinematics::forward::general::fk_all`] (docs/model.md §10, docs/interface.md).
//!
//! Output: a table on stdout, or with `--json` one object
//! `{"modes": [{"position", "rotation", "residual", "coordinates", "label", "leg_angles",
//! "joints"}], "q", "leg_lengths"}`. Exit 4 with a message when no real assembly exists or q is
//! unreachable (a leg length ρ = q + L ≤ 0, outside the stroke).

use nalgebra::Vector3;
use rps3::kinematics::forward::general::{fk_all, leg_lengths_of, AssemblyMode};
use rps3::{Error, Result};

/// "q1,q2,q3" (m) => q. Errors ([`Error::Config`] naming `--q`): not three finite numbers.
pub fn parse_q(s: &str) -> Result<Vector3<f64>> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let bad = |reason: String| Error::config("command line", "--q", reason);
    if parts.len() != 3 {
        return Err(bad(format!(
            "expected three comma-separated drive inputs q1,q2,q3 (m), found {} in {s:?}",
            parts.len()
        )));
    }
    let mut q = Vector3::zeros();
    for (n, p) in parts.iter().enumerate() {
        q[n] = match p.parse::<f64>() {
            Ok(v) if v.is_finite() => v,
            _ => return Err(bad(format!("q{}: not a finite number: {p:?}", n + 1))),
        };
    }
    Ok(q)
}

/// clap value parser for `--q`: keeps the text, rejects what [`parse_q`] rejects (exit 2).
pub fn q_value(s: &str) -> std::result::Result<String, String> {
    match parse_q(s) {
        Ok(_) => Ok(s.to_string()),
        Err(Error::Config { reason, .. }) => Err(reason),
        Err(e) => Err(e.to_string()),
    }
}

/// modes => the `--json` object (docs/interface.md: `modes[].position`, `rotation` (rows),
/// `residual`; beside them `coordinates` {x, y, z, roll, pitch, yaw} (m, rad), `label`,
/// `leg_angles` (rad), `joints` (S_n, m)).
pub fn to_json(q: &Vector3<f64>, rho: &[f64; 3], modes: &[AssemblyMode]) -> String {
    let list: Vec<serde_json::Value> = modes
        .iter()
        .map(|m| {
            let r = &m.rotation;
            let c = m.pose.to_array();
            serde_json::json!({
                "position": [c[0], c[1], c[2]],
                "rotation": (0..3).map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]]).collect::<Vec<_>>(),
                "residual": m.residual,
                "coordinates": {
                    "x": c[0], "y": c[1], "z": c[2], "roll": c[3], "pitch": c[4], "yaw": c[5]
                },
                "label": m.label.to_string(),
                "leg_angles": m.leg_angles,
                "joints": m.joints.iter().map(|s| [s.x, s.y, s.z]).collect::<Vec<_>>(),
            })
        })
        .collect();
    let v = serde_json::json!({
        "q": [q[0], q[1], q[2]],
        "leg_lengths": rho,
        "modes": list,
    });
    format!("{v}\n")
}

/// modes => the table for people (angles in degrees).
pub fn to_table(name: &str, q: &Vector3<f64>, rho: &[f64; 3], modes: &[AssemblyMode]) -> String {
    let mut s = format!(
        "rps3 fk: robot `{name}`, q = ({:.6}, {:.6}, {:.6}) m, ρ = ({:.6}, {:.6}, {:.6}) m: {} real \
         assembly mode{}\n",
        q[0],
        q[1],
        q[2],
        rho[0],
        rho[1],
        rho[2],
        modes.len(),
        if modes.len() == 1 { "" } else { "s" }
    );
    s += &format!(
        "  {:>2} {:>11} {:>11} {:>11} {:>10} {:>10} {:>10} {:>10}  label\n",
        "#", "x [m]", "y [m]", "z [m]", "roll [°]", "pitch [°]", "yaw [°]", "resid [m]"
    );
    for (i, m) in modes.iter().enumerate() {
        let c = m.pose.to_array();
        s += &format!(
            "  {:>2} {:>11.6} {:>11.6} {:>11.6} {:>10.4} {:>10.4} {:>10.4} {:>10.1e}  {}\n",
            i + 1,
            c[0],
            c[1],
            c[2],
            c[3].to_degrees(),
            c[4].to_degrees(),
            c[5].to_degrees(),
            m.residual,
            m.label
        );
    }
    s +=
        "  label: side of the base plane / platform z axis / per leg u|d (above|below its joint's \
          base-parallel plane) and +|- (along|against a_n × n_b) / sign of det ∂F/∂φ\n";
    s
}

/// Runs `rps3 fk`: args => 0, or exit 4 (no real assembly, unreachable q), 3 (config).
pub fn run(args: &super::FkArgs) -> Result<i32> {
    let robot = rps3::model::config::load_robot(&args.config)?;
    let q = parse_q(&args.q)?;
    let rho = leg_lengths_of(&robot, &q)?;
    let modes = fk_all(&robot, &q)?;
    if modes.is_empty() {
        return Err(Error::Infeasible(format!(
            "forward kinematics: q = ({}, {}, {}) m (leg lengths ρ = ({:.6}, {:.6}, {:.6}) m): no \
             real assembly mode exists (the platform triangle does not fit the three leg circles)",
            q[0], q[1], q[2], rho[0], rho[1], rho[2]
        )));
    }
    if args.json {
        super::print(&to_json(&q, &rho, &modes))?;
    } else {
        super::print(&to_table(&robot.name, &q, &rho, &modes))?;
    }
    Ok(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn q_parsing() {
        assert_eq!(
            parse_q(" 0.01,-0.02, 0").unwrap(),
            Vector3::new(0.01, -0.02, 0.0)
        );
        for bad in ["", "1,2", "1,2,3,4", "a,2,3", "1,nan,3", "1,2,inf"] {
            assert!(matches!(parse_q(bad), Err(Error::Config { .. })), "{bad}");
        }
    }
}
