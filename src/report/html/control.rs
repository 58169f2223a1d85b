//! `rps3 control`'s [`RunReport`]: `(model robot, session, exit code) => report description`
//! — the plant's bodies from each row's state (inverse kinematics), joint states from the stuck
//! flags and the joint speeds, friction shares from the plant's friction loads; plots of the
//! tracking error per leg for every law run, the commanded and feedforward forces and the
//! plant's prismatic friction of the configured law; the gains, the per-law metrics and the
//! controller's cost; stick/slip transitions and failures as events. At most [`MAX_ROWS`]
//! evenly spaced rows are drawn (the CSV keeps every row).

use super::simulate::{AT_REST_SPEED, LEG_CSS};
use super::{Event, FileLink, JointState, Line, Plot, RunReport, Scene, Section, JOINT_NAMES};
use crate::control::{improvement, Session};
use crate::friction::model::JointVelocities;
use crate::kinematics::{inverse_kinematics, State};
use crate::model::{Feedforward, Robot};

/// Largest number of rows the page draws.
pub const MAX_ROWS: usize = 2001;

/// One colour per law, [`Feedforward::ALL`] order (as `tracking_error.svg`).
const LAW_CSS: [&str; 5] = ["#5a5a5a", "#e66101", "#7570b3", "#1f64b4", "#1b9e77"];

fn v3(v: &nalgebra::Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn um3(v: [f64; 3]) -> String {
    format!("{:.3}, {:.3}, {:.3} µm", v[0] * 1e6, v[1] * 1e6, v[2] * 1e6)
}

/// `(model robot, session, exit code) => report of a control run` (module doc).
pub fn control_report(model: &Robot, s: &Session, exit_code: i32) -> RunReport {
    let main = s.main();
    let n_all = main.rows.len();
    let stride = n_all.div_ceil(MAX_ROWS).max(1);
    let idx: Vec<usize> = (0..n_all).step_by(stride).collect();
    let time: Vec<f64> = idx.iter().map(|&i| main.rows[i].t).collect();
    let plant_robot = model.plant_robot();
    let g = &model.geometry;
    let kins: Vec<_> = idx
        .iter()
        .map(|&i| {
            let r = &main.rows[i];
            inverse_kinematics(
                model,
                &State {
                    pos: r.pos,
                    vel: r.vel,
                    acc: r.acc,
                },
            )
        })
        .collect();
    let refs: Vec<Option<&crate::kinematics::Kinematics>> = kins.iter().map(Some).collect();
    let mut scene = Scene::from_kinematics(
        std::array::from_fn(|n| v3(&g.base_joints[n])),
        std::array::from_fn(|n| v3(&g.revolute_axes[n])),
        &refs,
    );
    for (j, &i) in idx.iter().enumerate() {
        let r = &main.rows[i];
        scene.set_load(j, v3(&plant_robot.load.force), v3(&plant_robot.load.moment));
        let jv = JointVelocities::from_kinematics(&kins[j]);
        let p = jv.joint_powers(&r.loads);
        let total: f64 = p.iter().map(|v| v.abs()).sum();
        let share = std::array::from_fn(|k| if total > 0.0 { p[k].abs() / total } else { 0.0 });
        // Stuck flags are P1..3, R1..3, S1..3; the page's order is R, P, S.
        let stuck = |k: usize| match k {
            0..=2 => r.stuck[3 + k],
            3..=5 => r.stuck[k - 3],
            _ => r.stuck[k],
        };
        let speed = |k: usize| match k {
            0..=2 => jv.revolute[k].abs(),
            3..=5 => jv.prismatic[k - 3].abs(),
            _ => jv.spherical[k - 6].norm(),
        };
        let state = std::array::from_fn(|k| {
            if stuck(k) {
                JointState::Stuck
            } else if speed(k) < AT_REST_SPEED {
                JointState::AtRest
            } else {
                JointState::Sliding
            }
        });
        scene.set_joints(j, state, share, None);
    }

    let mut plots = Vec::new();
    for n in 0..3 {
        let lines = s
            .runs
            .iter()
            .map(|run| {
                let c = Feedforward::ALL
                    .iter()
                    .position(|f| *f == run.law)
                    .unwrap_or(0);
                Line {
                    label: run.law.as_str().into(),
                    color: LAW_CSS[c % LAW_CSS.len()].into(),
                    dash: vec![],
                    values: idx
                        .iter()
                        .map(|&i| run.rows.get(i).map_or(f64::NAN, |w| w.e[n] * 1e6))
                        .collect(),
                }
            })
            .collect();
        plots.push(Plot {
            title: format!("leg {}: tracking error e = q_ref − q", n + 1),
            unit: "µm".into(),
            note: "every law run, from the same start on the same plant".into(),
            lines,
        });
    }
    let leg_lines = |f: &dyn Fn(&crate::control::Row, usize) -> f64, dash: Vec<f64>, what: &str| {
        (0..3)
            .map(|n| Line {
                label: format!("{what} {}", n + 1),
                color: LEG_CSS[n].into(),
                dash: dash.clone(),
                values: idx.iter().map(|&i| f(&main.rows[i], n)).collect(),
            })
            .collect::<Vec<_>>()
    };
    let mut force_lines = leg_lines(&|r, n| r.tau[n], vec![], "τ_cmd");
    force_lines.extend(leg_lines(&|r, n| r.tau_ff[n], vec![6.0, 4.0], "τ_ff"));
    plots.push(Plot {
        title: format!("drive forces ({})", main.law.as_str()),
        unit: "N".into(),
        note: "commanded (solid) and its feedforward part (dashed); positive pushes the rod out"
            .into(),
        lines: force_lines,
    });
    plots.push(Plot {
        title: "plant: prismatic friction".into(),
        unit: "N".into(),
        note: "friction force on the rod along u_n (left limit at each period)".into(),
        lines: leg_lines(&|r, n| r.loads.prismatic[n], vec![], "P"),
    });

    let gn = &s.settings.gains;
    let summary = vec![
        Section {
            title: "Controller".into(),
            rows: vec![
                ("feedforward".into(), s.law.as_str().into()),
                ("rate".into(), format!("{} Hz", s.settings.rate)),
                (
                    "K_p".into(),
                    format!("{:.4e}, {:.4e}, {:.4e} N/m", gn.kp[0], gn.kp[1], gn.kp[2]),
                ),
                (
                    "K_d".into(),
                    format!("{:.4e}, {:.4e}, {:.4e} N·s/m", gn.kd[0], gn.kd[1], gn.kd[2]),
                ),
                ("gains".into(), gn.source.clone()),
                (
                    "discrete loop spectral radius".into(),
                    format!("{:.6} (worst at t = {} s)", gn.spectral_radius, gn.worst_t),
                ),
                ("encoder noise σ".into(), format!("{} m", s.settings.noise)),
                ("velocity estimate".into(), "backward difference".into()),
            ],
        },
        Section {
            title: "Plant".into(),
            rows: vec![
                ("model".into(), s.plant.clone()),
                (
                    "differs from the controller's model".into(),
                    if s.mismatch { "yes ([plant])" } else { "no" }.into(),
                ),
                (
                    "prismatic μ_c (plant / model)".into(),
                    format!(
                        "{} / {}",
                        plant_robot.friction.prismatic.coulomb, model.friction.prismatic.coulomb
                    ),
                ),
                (
                    "platform mass (plant / model)".into(),
                    format!("{} / {} kg", plant_robot.platform.mass, model.platform.mass),
                ),
            ],
        },
    ];
    let ideal = s.run(Feedforward::Ideal);
    let diagnostics = s
        .runs
        .iter()
        .map(|run| {
            let m = &run.metrics;
            let mut rows = vec![
                ("RMS error per leg".into(), um3(m.rms_error)),
                ("max error per leg".into(), um3(m.max_error)),
                (
                    "RMS effort per leg".into(),
                    format!(
                        "{:.2}, {:.2}, {:.2} N",
                        m.rms_effort[0], m.rms_effort[1], m.rms_effort[2]
                    ),
                ),
                (
                    "platform RMS position / orientation error".into(),
                    format!(
                        "{:.3} µm / {:.3} µrad",
                        m.platform_rms_position_error * 1e6,
                        m.platform_rms_orientation_error * 1e6
                    ),
                ),
                (
                    "controller cost per period (mean / max)".into(),
                    format!("{:.0} / {:.0} ns", run.period_ns_mean, run.period_ns_max),
                ),
            ];
            if let Some(i) = ideal.filter(|i| i.failure.is_none() && run.failure.is_none()) {
                let v = improvement(m, &i.metrics);
                rows.push((
                    "improvement over ideal per leg".into(),
                    format!(
                        "{:.1}, {:.1}, {:.1} %",
                        v[0] * 100.0,
                        v[1] * 100.0,
                        v[2] * 100.0
                    ),
                ));
            }
            if let Some(f) = &run.failure {
                rows.push(("failure".into(), f.clone()));
            }
            Section {
                title: format!("law {}", run.law.as_str()),
                rows,
            }
        })
        .collect();

    let mut events: Vec<Event> = Vec::new();
    for w in main.rows.windows(2) {
        for k in 0..9 {
            if w[0].stuck[k] != w[1].stuck[k] {
                // Stuck flags are P1..3, R1..3, S1..3.
                let name = format!("{}{}", ["P", "R", "S"][k / 3], k % 3 + 1);
                let stick = w[1].stuck[k];
                events.push(Event {
                    t: w[1].t,
                    joint: name.clone(),
                    kind: if stick { "stick" } else { "slip" }.into(),
                    message: format!(
                        "{name} {} (plant, law {})",
                        if stick { "sticks" } else { "slips" },
                        main.law.as_str()
                    ),
                });
            }
        }
    }
    for run in &s.runs {
        if let Some(f) = &run.failure {
            events.push(Event {
                t: run.rows.last().map_or(0.0, |r| r.t),
                joint: String::new(),
                kind: "failure".into(),
                message: format!("{}: {f}", run.law.as_str()),
            });
        }
    }
    events.sort_by(|a, b| a.t.total_cmp(&b.t));
    debug_assert_eq!(JOINT_NAMES.len(), 9);

    RunReport {
        title: format!("{} — control", model.name),
        command: "control".into(),
        tool_version: env!("CARGO_PKG_VERSION").into(),
        exit_code,
        time,
        scene,
        plots,
        summary,
        diagnostics,
        events,
        config: crate::model::config::to_toml(model),
        files: vec![
            FileLink {
                href: "timeseries.csv".into(),
                description: "every controller period of the configured law, full precision".into(),
            },
            FileLink {
                href: "summary.json".into(),
                description: "metrics per law, gains, controller cost".into(),
            },
            FileLink {
                href: "tracking_error.svg".into(),
                description: "figure: tracking error per leg for every law".into(),
            },
        ],
    }
}
