//! `Robot => commented config text` ([`to_toml`]), read back by [`super::parse_config`] to an
//! equal `Robot` (floats written with round-trip formatting).

use super::super::presets::{preset, PRESETS};
use super::value::fmt_f64;
use crate::model::*;
use nalgebra::{Matrix3, Vector3};
use std::fmt::Write as _;
use toml::Value;

/// `[a, b, c]`.
fn fmt_vec3(v: &Vector3<f64>) -> String {
    format!("[{}, {}, {}]", fmt_f64(v[0]), fmt_f64(v[1]), fmt_f64(v[2]))
}

/// `[[..], [..], [..]]`.
fn fmt_points(p: &[Vector3<f64>; 3]) -> String {
    format!(
        "[{}, {}, {}]",
        fmt_vec3(&p[0]),
        fmt_vec3(&p[1]),
        fmt_vec3(&p[2])
    )
}

/// Principal values if diagonal, else the 3×3 array.
fn fmt_inertia(m: &Matrix3<f64>) -> String {
    let off = [(0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)];
    if off.iter().all(|&(i, j)| m[(i, j)] == 0.0) {
        fmt_vec3(&m.diagonal())
    } else {
        let rows: [Vector3<f64>; 3] =
            std::array::from_fn(|i| Vector3::new(m[(i, 0)], m[(i, 1)], m[(i, 2)]));
        fmt_points(&rows)
    }
}

/// A TOML basic string with escapes.
fn fmt_str(s: &str) -> String {
    Value::String(s.to_string()).to_string()
}

/// `{ offset = .., amplitude = .., frequency = .., phase = .. }`.
fn fmt_harmonic(h: &Harmonic) -> String {
    format!(
        "{{ offset = {}, amplitude = {}, frequency = {}, phase = {} }}",
        fmt_f64(h.offset),
        fmt_f64(h.amplitude),
        fmt_f64(h.frequency),
        fmt_f64(h.phase)
    )
}

/// Robot => a commented config file that [`parse_config`](super::parse_config) reads back to an equal `Robot`
/// (floats written with round-trip formatting). For a built-in robot the header comment states
/// its changes from the paper (from [`PRESETS`]); a robot that carries a preset's name but
/// differs from it is marked as modified.
pub fn to_toml(robot: &Robot) -> String {
    let mut s = String::new();
    let w = &mut s;
    let _ = writeln!(
        w,
        "# rps3 robot config (SI units: m, kg, s, N, rad). See docs/interface.md."
    );
    if let Some((name, desc)) = PRESETS.iter().find(|(n, _)| *n == robot.name) {
        if preset(name).as_ref() == Some(robot) {
            let _ = writeln!(w, "# Built-in robot `{name}`: {desc}.");
        } else {
            let _ = writeln!(
                w,
                "# Based on built-in robot `{name}` ({desc}), with further modifications."
            );
        }
        if name.starts_with("zhang2018") {
            let _ = writeln!(
                w,
                "# Source: Zhang, Jin, Gong, Liu 2018, Trans. CSAM 49(9):374-381, §6. Readings (docs/model.md §8):\n\
                 #   z of trajectory (29) measured from z0 = L1 = 0.505 m; the five load numbers read as a\n\
                 #   wrench at O2 in fixed-frame components; the paper's zero-input leg lengths are kept\n\
                 #   although inconsistent with its side lengths (they only offset q_n); the stroke is rps3's\n\
                 #   (the paper gives none): 0.6 m for legs of about 0.5 m, holding every pose it uses."
            );
        }
    }
    let _ = writeln!(w, "name = {}", fmt_str(&robot.name));
    let _ = writeln!(
        w,
        "gravity = {}   # m/s², fixed frame",
        fmt_vec3(&robot.gravity)
    );
    let g = &robot.geometry;
    if g.axes_are_y() {
        let _ = writeln!(
            w,
            "\n[geometry]   # every revolute axis is the fixed y axis"
        );
    } else {
        let _ = writeln!(w, "\n[geometry]");
    }
    let _ = writeln!(
        w,
        "base_joints = {}   # R_n, fixed frame, m",
        fmt_points(&g.base_joints)
    );
    if !g.axes_are_y() {
        let _ = writeln!(
            w,
            "revolute_axes = {}   # a_n, unit vectors, fixed frame",
            fmt_points(&g.revolute_axes)
        );
    }
    let _ = writeln!(
        w,
        "platform_joints = {}   # s_n, platform frame, m",
        fmt_points(&g.platform_joints)
    );
    let _ = writeln!(
        w,
        "zero_lengths = [{}, {}, {}]   # leg length at q = 0, m",
        fmt_f64(g.zero_lengths[0]),
        fmt_f64(g.zero_lengths[1]),
        fmt_f64(g.zero_lengths[2])
    );
    if let Some([lo, hi]) = g.stroke {
        let _ = writeln!(
            w,
            "stroke = [{}, {}]   # [q_min, q_max], m",
            fmt_f64(lo),
            fmt_f64(hi)
        );
    }
    let p = &robot.platform;
    let _ = writeln!(w, "\n[platform]");
    let _ = writeln!(w, "mass = {}   # kg", fmt_f64(p.mass));
    let _ = writeln!(
        w,
        "inertia = {}   # kg·m² about the COM, platform frame (principal values or 3x3)",
        fmt_inertia(&p.inertia)
    );
    let _ = writeln!(w, "com = {}   # platform frame, m", fmt_vec3(&p.com));
    for (title, body, key, what) in [
        (
            "base",
            &robot.base,
            "com_from_revolute",
            "the legs' cylinders",
        ),
        (
            "rod",
            &robot.rod,
            "com_from_spherical",
            "the legs' telescopic rods",
        ),
    ] {
        let _ = writeln!(w, "\n[{title}]   # {what}");
        let _ = writeln!(w, "mass = {}   # kg", fmt_f64(body.mass));
        let _ = writeln!(
            w,
            "{key} = {}   # m, along the leg",
            fmt_f64(body.com_offset)
        );
        let _ = writeln!(
            w,
            "inertia = {}   # kg·m² about the COM, leg frame (z along the leg, y = fixed y)",
            fmt_inertia(&body.inertia)
        );
    }
    let f = &robot.friction;
    // The prismatic class's coefficients are written as the defaults of all nine joints; a
    // class that differs gets its own table after the top-level keys.
    let top = f.prismatic;
    if f.is_uniform() {
        let _ = writeln!(
            w,
            "\n[friction]   # the same in all nine joints (paper §5, docs/model.md §7)"
        );
    } else {
        let _ = writeln!(
            w,
            "\n[friction]   # defaults of all nine joints; per-class tables below (docs/model.md §7)"
        );
    }
    let _ = writeln!(w, "coulomb = {}   # μ_c", fmt_f64(top.coulomb));
    if top.stiction != top.coulomb {
        let _ = writeln!(
            w,
            "static = {}   # μ_s (forward dynamics)",
            fmt_f64(top.stiction)
        );
    }
    let _ = writeln!(
        w,
        "viscous = {}   # N·s/m at the sliding surface",
        fmt_f64(top.viscous)
    );
    let _ = writeln!(w, "revolute_radius = {}   # m", fmt_f64(f.revolute_radius));
    let _ = writeln!(
        w,
        "spherical_radius = {}   # m",
        fmt_f64(f.spherical_radius)
    );
    let _ = writeln!(
        w,
        "coupling = {}   # \"coupled\" (fixed point) or \"one-pass\" (the paper's)",
        fmt_str(f.coupling.as_str())
    );
    match f.sign {
        SignModel::Exact { zero_velocity } => {
            let _ = writeln!(w, "sign = \"exact\"   # sgn(v), sgn(0) = 0; or \"tanh\"");
            let _ = writeln!(
                w,
                "zero_velocity = {}   # m/s at the sliding surface counted as zero",
                fmt_f64(zero_velocity)
            );
        }
        SignModel::Tanh {
            transition_velocity,
        } => {
            let _ = writeln!(
                w,
                "sign = \"tanh\"   # tanh(v / transition_velocity); or \"exact\""
            );
            let _ = writeln!(
                w,
                "transition_velocity = {}   # m/s",
                fmt_f64(transition_velocity)
            );
        }
    }
    for class in [JointClass::Revolute, JointClass::Spherical] {
        let c = f.class(class);
        if *c != top {
            let _ = writeln!(w, "\n[friction.{}]", class.as_str());
            let _ = writeln!(w, "coulomb = {}   # μ_c", fmt_f64(c.coulomb));
            let _ = writeln!(w, "static = {}   # μ_s", fmt_f64(c.stiction));
            let _ = writeln!(
                w,
                "viscous = {}   # N·s/m at the sliding surface",
                fmt_f64(c.viscous)
            );
        }
    }
    let _ = writeln!(
        w,
        "\n[load]   # on the platform at O2, fixed-frame components"
    );
    let _ = writeln!(w, "force = {}   # N", fmt_vec3(&robot.load.force));
    let _ = writeln!(w, "moment = {}   # N·m", fmt_vec3(&robot.load.moment));
    if let Some(tr) = &robot.trajectory {
        match &tr.source {
            TrajectorySource::Harmonic { coords } => {
                let _ = writeln!(
                    w,
                    "\n[trajectory]   # each coordinate: offset + amplitude·sin(2π·frequency·t + phase)"
                );
                let _ = writeln!(
                    w,
                    "duration = {}   # s; samples at t_i = i·duration/(samples − 1)",
                    fmt_f64(tr.duration)
                );
                let _ = writeln!(w, "samples = {}", tr.samples);
                for (k, c) in tr.task.0.iter().enumerate() {
                    let unit = if c.is_angle() { "rad" } else { "m" };
                    let _ = writeln!(
                        w,
                        "{} = {}   # {unit}, Hz, rad",
                        c.name(),
                        fmt_harmonic(&coords[k])
                    );
                }
                write_guess(w, tr);
            }
            TrajectorySource::Samples { path, .. } => {
                let _ = writeln!(
                    w,
                    "\n[trajectory]   # poses from a CSV file (t,{} in s and m or rad)",
                    tr.task.names()
                );
                let _ = writeln!(
                    w,
                    "file = {}   # relative to this file's directory; derivatives: see `rps3 simulate --help`",
                    fmt_str(path)
                );
                write_guess(w, tr);
            }
        }
    }
    if let Some(c) = &robot.control {
        super::control::write_control(w, c);
    }
    if let Some(p) = &robot.plant {
        super::control::write_plant(w, p);
    }
    if let Some(f) = &robot.forward {
        super::forward::write_forward(w, f, robot.task_coordinates());
    }
    if let Some(i) = &robot.identify {
        super::identify::write_identify(w, i, robot.task_coordinates());
    }
    s
}

/// `guess = { … }` of a trajectory when any parasitic start is not 0 (m, rad).
fn write_guess(w: &mut String, tr: &crate::model::TrajectorySpec) {
    if tr.guess.iter().all(|&g| g == 0.0) {
        return;
    }
    let names = tr
        .task
        .parasitic_indices()
        .map(|k| crate::kinematics::Coordinate::ALL[k].name());
    let items: Vec<String> = (0..3)
        .map(|j| format!("{} = {}", names[j], fmt_f64(tr.guess[j])))
        .collect();
    let _ = writeln!(
        w,
        "guess = {{ {} }}   # start of the parasitic solve at t = 0",
        items.join(", ")
    );
}
