//! `timeseries.csv` (docs/interface.md): required columns first, then normals, friction per joint,
//! reactions (fixed frame, action of the lower body on the upper; prismatic moment about the
//! rod's COM), energy audit, solver data and the per-sample status. Empty cells where a value
//! does not exist (failed samples).

use crate::simulate::Record;
use std::io::Write;

/// The column names, in order.
pub fn header() -> Vec<String> {
    let mut h: Vec<String> = "t,x,z,theta,q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3,tau_ideal_1,tau_ideal_2,tau_ideal_3,tau_1,tau_2,tau_3"
        .split(',')
        .map(String::from)
        .collect();
    h.push("status".into());
    for k in ["R", "P", "S"] {
        for n in 1..=3 {
            h.push(format!("N_{k}{n}"));
        }
    }
    h.extend(friction_columns());
    for n in 1..=3 {
        for (name, comps) in [
            ("F_R", &["x", "y", "z"][..]),
            ("M_R", &["x", "z"][..]),
            ("F_P", &["x", "y", "z"][..]),
            ("M_P", &["x", "y", "z"][..]),
            ("F_S", &["x", "y", "z"][..]),
        ] {
            for c in comps {
                h.push(format!("{name}{n}_{c}"));
            }
        }
    }
    for c in [
        "power_drive",
        "power_load",
        "power_friction",
        "power_viscous",
        "energy_rate",
        "audit_residual",
        "audit_relative",
        "ne_vs_lagrange",
        "friction_iterations",
        "loop_gain",
        "friction_method",
        "realtime_vs_dense",
    ] {
        h.push(c.into());
    }
    // The platform's full state in the fixed frame (docs/interface.md "Output columns added";
    // x, z, theta are the required columns above).
    for c in FULL_STATE_COLUMNS {
        h.push(c.into());
    }
    h
}

/// The full-state columns beyond the required x, z, theta: O2's y, the ZYX angles, the
/// velocity and acceleration of O2 and the platform's angular velocity and acceleration.
pub const FULL_STATE_COLUMNS: [&str; 16] = [
    "y", "roll", "pitch", "yaw", "vx", "vy", "vz", "wx", "wy", "wz", "ax", "ay", "az", "alpha_x",
    "alpha_y", "alpha_z",
];

/// Where the cells of a row go: a vector of strings ([`row`]) or one CSV line ([`fn@line`]).
trait Cells {
    fn num(&mut self, v: f64);
    fn text(&mut self, s: &str);
    fn blank(&mut self, k: usize) {
        for _ in 0..k {
            self.text("");
        }
    }
    fn nums(&mut self, vs: impl IntoIterator<Item = f64>) {
        for v in vs {
            self.num(v);
        }
    }
}

impl Cells for Vec<String> {
    fn num(&mut self, v: f64) {
        self.push(super::float_text::text(v));
    }
    fn text(&mut self, s: &str) {
        self.push(s.to_string());
    }
}

/// One CSV line under construction; `finite` is false once a non-finite number was written.
struct Line {
    s: String,
    first: bool,
    finite: bool,
}

impl Line {
    fn sep(&mut self) {
        if !self.first {
            self.s.push(',');
        }
        self.first = false;
    }
}

impl Cells for Line {
    fn num(&mut self, v: f64) {
        self.sep();
        self.finite &= v.is_finite();
        super::float_text::push(&mut self.s, v);
    }
    fn text(&mut self, t: &str) {
        self.sep();
        self.s.push_str(t);
    }
}

/// One record => its cells in the order of [`header`] (numbers as Rust's `Display` writes
/// them, [`super::float_text`]).
fn cells(r: &Record, out: &mut impl Cells) {
    out.num(r.t);
    for v in r.x_z_theta() {
        match v {
            Some(v) => out.num(v),
            None => out.text(""),
        }
    }
    match &r.solution {
        Some(s) => {
            out.nums(s.kin.legs.iter().map(|l| l.q));
            out.nums(s.kin.legs.iter().map(|l| l.qd));
            out.nums(s.kin.legs.iter().map(|l| l.qdd));
            out.nums(s.ideal.drive().iter().copied());
        }
        None => out.blank(12),
    }
    let fr = r.solution.as_ref().and_then(|s| s.friction.as_ref().ok());
    match fr {
        Some(f) => out.nums(f.reactions.drive().iter().copied()),
        None => out.blank(3),
    }
    out.text(r.status.tag());
    match fr {
        Some(f) => {
            out.nums(f.normals.to_array());
            friction_cells(&f.loads, out);
            for l in &f.reactions.legs {
                let rf = l.revolute_force;
                out.nums([rf.x, rf.y, rf.z, l.revolute_moment.x, l.revolute_moment.z]);
                out.nums(l.prismatic_force.iter().copied());
                out.nums(l.prismatic_moment.iter().copied());
                out.nums(l.ball_force.iter().copied());
            }
        }
        None => out.blank(9 + 3 + 3 + 9 + 3 * 14),
    }
    match &r.audit {
        Some(a) => out.nums([
            a.drive,
            a.load,
            a.friction,
            a.viscous,
            a.energy_rate,
            a.residual,
            a.relative,
        ]),
        None => out.blank(7),
    }
    match r.ne_vs_lagrange {
        Some(v) => out.num(v),
        None => out.text(""),
    }
    match fr {
        Some(f) => {
            let mut it = String::new();
            use std::fmt::Write as _;
            let _ = write!(it, "{}", f.fixed_point.iterations);
            out.text(&it);
            out.num(f.fixed_point.loop_gain);
            out.text(f.fixed_point.method.as_str());
        }
        None => out.blank(3),
    }
    match r.realtime_vs_dense {
        Some(v) => out.num(v),
        None => out.text(""),
    }
    match &r.solution {
        Some(s) => {
            let (pose, v, w, a, al) = s.kin.platform_state();
            out.nums([pose.position.y, pose.roll, pose.pitch, pose.yaw]);
            out.nums(
                v.iter()
                    .chain(w.iter())
                    .chain(a.iter())
                    .chain(al.iter())
                    .copied(),
            );
        }
        None => out.blank(FULL_STATE_COLUMNS.len()),
    }
}

/// The friction columns shared by every `timeseries.csv` (simulate, forward, control):
/// `friction_R1..3_torque` (N·m about the axis), `friction_P1..3_force` (N along the leg),
/// `friction_S1..3_torque_{x,y,z}` (N·m).
pub fn friction_columns() -> Vec<String> {
    let mut h = Vec::with_capacity(15);
    for n in 1..=3 {
        h.push(format!("friction_R{n}_torque"));
    }
    for n in 1..=3 {
        h.push(format!("friction_P{n}_force"));
    }
    for n in 1..=3 {
        for c in ["x", "y", "z"] {
            h.push(format!("friction_S{n}_torque_{c}"));
        }
    }
    h
}

/// `(friction loads, cells) => cells` extended in [`friction_columns`] order.
pub fn push_friction_cells(out: &mut Vec<String>, l: &crate::friction::FrictionLoads) {
    friction_cells(l, out);
}

/// `(friction loads, cells) => cells` in [`friction_columns`] order, for either sink.
fn friction_cells(l: &crate::friction::FrictionLoads, out: &mut impl Cells) {
    out.nums(l.revolute.iter().copied());
    out.nums(l.prismatic.iter().copied());
    for t in &l.spherical {
        out.nums(t.iter().copied());
    }
}

/// One record => one row (same length as [`header`]).
pub fn row(r: &Record) -> Vec<String> {
    let mut out = Vec::with_capacity(128);
    cells(r, &mut out);
    out
}

/// The final guard before a row is written: `(sample index, line) => Ok` when every cell is
/// empty, a tag or a finite number; else [`crate::Error::Infeasible`] (exit 4) naming the
/// sample, its time and the column (docs/interface.md: non-finite results are errors).
pub fn check_finite(i: usize, line: &str) -> crate::Result<()> {
    check_finite_in("timeseries.csv", &header(), i, line)
}

/// [`check_finite`] for any CSV file: `(file name for the message, its header, sample index,
/// line) => Ok`, or the error naming the file, the sample, its time (the first cell) and the
/// column. Shared by every `timeseries.csv` writer (`simulate`, `forward`, `control`).
pub fn check_finite_in(file: &str, header: &[String], i: usize, line: &str) -> crate::Result<()> {
    for (k, cell) in line.trim_end_matches('\n').split(',').enumerate() {
        if matches!(cell, "NaN" | "inf" | "-inf") {
            let col = header.get(k).map(String::as_str).unwrap_or("?");
            let t = line.split(',').next().unwrap_or("?");
            return Err(crate::Error::Infeasible(format!(
                "{file}: sample {i} (t = {t} s), column {col}: the result is not finite \
                 ({cell}); the run is refused and the file not written (a numerical overflow or \
                 a singular configuration the checks did not catch)"
            )));
        }
    }
    Ok(())
}

/// One record => one CSV line (with its newline), as [`fn@write`] writes it. No field needs
/// quoting (numbers and status tags).
pub fn line(r: &Record) -> String {
    line_checked(r).0
}

/// One record => (its CSV line with the newline, whether every number in it is finite):
/// [`fn@line`] without a second pass over the text for [`check_finite`].
pub fn line_checked(r: &Record) -> (String, bool) {
    let mut l = Line {
        s: String::with_capacity(2048),
        first: true,
        finite: true,
    };
    cells(r, &mut l);
    l.s.push('\n');
    (l.s, l.finite)
}

/// `(sample index, record) => its CSV line` with the newline, or [`check_finite`]'s error
/// when a number in it is not finite: the line a streamed `timeseries.csv` writes
/// ([`crate::simulate::stream`]'s `line_of`).
pub fn checked_line(i: usize, r: &Record) -> crate::Result<String> {
    let (line, finite) = line_checked(r);
    if !finite {
        check_finite(i, &line)?;
    }
    Ok(line)
}

/// Write all records as CSV to `w`.
pub fn write<W: Write>(w: W, records: &[Record]) -> csv::Result<()> {
    let mut wr = csv::Writer::from_writer(w);
    wr.write_record(header())?;
    for (i, r) in records.iter().enumerate() {
        let cells = row(r);
        if let Err(e) = check_finite(i, &cells.join(",")) {
            return Err(std::io::Error::other(e.to_string()).into());
        }
        wr.write_record(cells)?;
    }
    wr.flush()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::presets::preset;

    #[test]
    fn a_non_finite_cell_is_refused_naming_sample_and_column() {
        let mut robot = preset("zhang2018-regular").unwrap();
        robot.trajectory.as_mut().unwrap().samples = 3;
        let recs = crate::simulate::run(&robot, &|| {}).unwrap();
        let good = line(&recs[1]);
        check_finite(1, &good).unwrap();
        let mut cells: Vec<String> = good.trim_end().split(',').map(String::from).collect();
        let k = header().iter().position(|h| h == "tau_2").unwrap();
        cells[k] = format!("{}", f64::NAN);
        let e = check_finite(1, &cells.join(",")).unwrap_err();
        assert_eq!(e.exit_code(), 4);
        let m = e.to_string();
        assert!(m.contains("sample 1") && m.contains("column tau_2"), "{m}");
        cells[k] = format!("{}", f64::NEG_INFINITY);
        assert!(check_finite(1, &cells.join(",")).is_err());
    }

    #[test]
    fn rows_match_header_and_parse_back() {
        let mut robot = preset("zhang2018-regular").unwrap();
        robot.trajectory.as_mut().unwrap().samples = 5;
        let recs = crate::simulate::run(&robot, &|| {}).unwrap();
        let mut buf = Vec::new();
        write(&mut buf, &recs).unwrap();
        let mut rd = csv::Reader::from_reader(buf.as_slice());
        let h = rd.headers().unwrap().clone();
        assert_eq!(h.len(), header().len());
        assert!(h.iter().take(19).eq(
            "t,x,z,theta,q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3,tau_ideal_1,tau_ideal_2,tau_ideal_3,tau_1,tau_2,tau_3".split(',')
        ));
        let rows: Vec<_> = rd.records().map(|r| r.unwrap()).collect();
        assert_eq!(rows.len(), 5);
        // τ_1 round-trips exactly through the text.
        let tau1: f64 = rows[2][16].parse().unwrap();
        assert_eq!(tau1, recs[2].tau().unwrap()[0]);
        // Singular samples: status and blanks, same width.
        let bad = crate::simulate::run(
            &{
                let mut r = preset("zhang2018").unwrap();
                r.trajectory.as_mut().unwrap().samples = 2;
                r
            },
            &|| {},
        )
        .unwrap();
        let row0 = row(&bad[0]);
        assert_eq!(row0.len(), header().len());
        assert_eq!(row0[19], "singular");
        assert!(row0[13].is_empty());
    }

    #[test]
    fn friction_method_spelled_as_in_summary() {
        // One-pass coupling: the CSV column and summary.json's friction_methods both say
        // "one-pass" (the config's spelling), not two spellings of one method.
        let mut robot = preset("zhang2018-regular").unwrap();
        robot.trajectory.as_mut().unwrap().samples = 3;
        robot.friction.coupling = crate::model::Coupling::OnePass;
        let recs = crate::simulate::run(&robot, &|| {}).unwrap();
        let col = header()
            .iter()
            .position(|h| h == "friction_method")
            .unwrap();
        let s = crate::report::summary::Summary::new(&robot, &recs);
        for r in &recs {
            assert_eq!(row(r)[col], "one-pass");
        }
        assert_eq!(s.friction_methods.get("one-pass"), Some(&3));
    }

    #[test]
    fn full_state_columns_of_the_paper_family() {
        // y = O2_y of the planar legs, roll = yaw = 0, pitch = π/2 − θ; v_O2 = (ẋ, 0, ż),
        // ω = (0, −θ̇, 0), a_O2 = (ẍ, 0, z̈), α = (0, −θ̈, 0), and all of them numbers.
        let mut robot = preset("zhang2018-regular").unwrap();
        robot.trajectory.as_mut().unwrap().samples = 7;
        let recs = crate::simulate::run(&robot, &|| {}).unwrap();
        let h = header();
        let col = |name: &str| h.iter().position(|c| c == name).unwrap();
        assert_eq!(h.iter().filter(|c| *c == "y").count(), 1);
        for r in &recs {
            let row = row(r);
            let get = |name: &str| -> f64 { row[col(name)].parse().unwrap() };
            let (p, v, a) = (r.state.pos, r.state.vel, r.state.acc);
            let want = [
                ("y", robot.geometry.platform_y()),
                ("roll", 0.0),
                ("pitch", std::f64::consts::FRAC_PI_2 - p[2]),
                ("yaw", 0.0),
                ("vx", v[0]),
                ("vy", 0.0),
                ("vz", v[1]),
                ("wx", 0.0),
                ("wy", -v[2]),
                ("wz", 0.0),
                ("ax", a[0]),
                ("ay", 0.0),
                ("az", a[1]),
                ("alpha_x", 0.0),
                ("alpha_y", -a[2]),
                ("alpha_z", 0.0),
            ];
            for (name, w) in want {
                assert!(
                    (get(name) - w).abs() < 1e-12,
                    "{name}: {} vs {w}",
                    get(name)
                );
            }
        }
    }
}
