//! `rps3 forward`'s [`RunReport`]: `(robot, run, exit code) => report description` — the bodies
//! from each row's kinematics (the state the integration reached), joints coloured by
//! stuck / sliding / at rest (the run's stuck flags; the page opens in that mode) or by their
//! share of the friction dissipation; plots of the motion (task coordinates, leg
//! displacements and rates), the applied drive forces beside the frictionless forces of the
//! same motion, the friction in every joint class, the stuck flags and the energy balance and
//! power audit; the stick/slip events with time and joint; the model, the `[forward]`
//! settings, the integrator's statistics and the energy audit (docs/model.md §11). At most
//! [`MAX_ROWS`] evenly spaced rows are drawn (the CSV keeps every row).

use super::simulate::{model_sections, AT_REST_SPEED, LEG_CSS};
use super::{Event, FileLink, JointState, Line, Plot, RunReport, Scene, Section, JOINT_NAMES};
use crate::dynamics::forward_job::{Row, Run};
use crate::dynamics::newton_euler::joint_name;
use crate::friction::model::JointVelocities;
use crate::kinematics::jq_condition_task;
use crate::model::forward::{DriveSpec, StartSpec, Stiction};
use crate::model::Robot;

/// Largest number of rows the page draws.
pub const MAX_ROWS: usize = 2001;

fn v3(v: &nalgebra::Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn friction(r: &Row) -> Option<&crate::dynamics::solve::FrictionSolution> {
    r.record
        .solution
        .as_ref()
        .and_then(|s| s.friction.as_ref().ok())
}

/// `(robot, run, exit code) => report of a forward run` (module doc).
pub fn forward_report(robot: &Robot, run: &Run, exit_code: i32) -> RunReport {
    let n_all = run.rows.len();
    let stride = n_all.div_ceil(MAX_ROWS).max(1);
    let mut idx: Vec<usize> = (0..n_all).step_by(stride).collect();
    if n_all > 0 && idx.last() != Some(&(n_all - 1)) {
        idx.push(n_all - 1);
    }
    let rows: Vec<&Row> = idx.iter().map(|&i| &run.rows[i]).collect();
    let time: Vec<f64> = rows.iter().map(|r| r.record.t).collect();
    let g = &robot.geometry;
    let lc = g.characteristic_length();
    let kins: Vec<_> = rows
        .iter()
        .map(|r| r.record.solution.as_ref().map(|s| &s.kin))
        .collect();
    let mut scene = Scene::from_kinematics(
        std::array::from_fn(|n| v3(&g.base_joints[n])),
        std::array::from_fn(|n| v3(&g.revolute_axes[n])),
        &kins,
    );
    let mut cond = Vec::with_capacity(rows.len());
    for (i, r) in rows.iter().enumerate() {
        scene.set_load(i, v3(&robot.load.force), v3(&robot.load.moment));
        let Some(sol) = &r.record.solution else {
            cond.push(f64::NAN);
            continue;
        };
        cond.push(jq_condition_task(&sol.kin.jq, lc, r.record.task).1);
        let jv = JointVelocities::from_kinematics(&sol.kin);
        let speed = |j: usize| match j {
            0..=2 => jv.revolute[j].abs(),
            3..=5 => jv.prismatic[j - 3].abs(),
            _ => jv.spherical[j - 6].norm(),
        };
        // The run's stuck flags are in the page's order R1..3, P1..3, S1..3.
        let state = std::array::from_fn(|j| {
            if r.stuck[j] {
                JointState::Stuck
            } else if speed(j) < AT_REST_SPEED {
                JointState::AtRest
            } else {
                JointState::Sliding
            }
        });
        match friction(r) {
            Some(f) => {
                let p = jv.joint_powers(&f.loads);
                let total: f64 = p.iter().map(|v| v.abs()).sum();
                let share =
                    std::array::from_fn(|j| if total > 0.0 { p[j].abs() / total } else { 0.0 });
                let l = &f.reactions.legs;
                let reac = std::array::from_fn(|j| match j {
                    0..=2 => v3(&l[j].revolute_force),
                    3..=5 => v3(&l[j - 3].prismatic_force),
                    _ => v3(&l[j - 6].ball_force),
                });
                scene.set_joints(i, state, share, Some(reac));
            }
            None => scene.set_joints(i, state, [0.0; 9], None),
        }
    }

    let plots = plots(robot, &rows);
    let mut summary = model_sections(robot);
    summary.push(settings_section(robot));
    let diagnostics = diagnostics(run, &rows, &cond, exit_code);

    let mut events: Vec<Event> = run
        .events
        .iter()
        .map(|e| {
            let j = joint_name(e.joint);
            Event {
                t: e.t,
                joint: j.to_string(),
                kind: e.kind.into(),
                message: match e.kind {
                    "stick" => format!("{j} sticks (sliding speed held at zero by friction)"),
                    "reverse" => format!("{j} reverses its sliding direction"),
                    _ => format!("{j} slips (breakaway)"),
                },
            }
        })
        .collect();
    if let Some((i, e)) = &run.failure {
        events.push(Event {
            t: e.t,
            joint: String::new(),
            kind: "failure".into(),
            message: format!(
                "{}the run stopped at t = {} s before row {i}: {}",
                if e.jamming { "jamming: " } else { "" },
                e.t,
                e.cause
            ),
        });
    }
    events.sort_by(|a, b| a.t.total_cmp(&b.t));

    RunReport {
        title: format!("{} — forward", robot.name),
        command: "forward".into(),
        tool_version: env!("CARGO_PKG_VERSION").into(),
        exit_code,
        time,
        scene,
        plots,
        summary,
        diagnostics,
        events,
        config: crate::model::config::to_toml(robot),
        files: vec![
            FileLink {
                href: "timeseries.csv".into(),
                description: "every output row, full precision (stuck flags, energy balance)"
                    .into(),
            },
            FileLink {
                href: "summary.json".into(),
                description: "stick/slip events, steps, energy drift, failure".into(),
            },
            FileLink {
                href: "forward.svg".into(),
                description: "figure: task coordinates, prismatic friction, stuck joints".into(),
            },
        ],
    }
}

/// The plots of the page (module doc).
fn plots(robot: &Robot, rows: &[&Row]) -> Vec<Plot> {
    let task = robot.task_coordinates();
    let series = |f: &dyn Fn(&Row) -> Option<f64>| -> Vec<f64> {
        rows.iter().map(|r| f(r).unwrap_or(f64::NAN)).collect()
    };
    let mut out = Vec::new();
    for (angles, unit, title) in [
        (false, "m", "Motion: task coordinates (lengths)"),
        (true, "rad", "Motion: task coordinates (angles)"),
    ] {
        let lines: Vec<Line> = (0..3)
            .filter(|&i| task.0[i].is_angle() == angles)
            .map(|i| Line {
                label: task.0[i].name().into(),
                color: LEG_CSS[i].into(),
                dash: vec![],
                values: series(&|r| Some(r.record.state.pos[i])),
            })
            .collect();
        if !lines.is_empty() {
            out.push(Plot {
                title: title.into(),
                unit: unit.into(),
                note: "the state the integration reached, in the robot's task coordinates".into(),
                lines,
            });
        }
    }
    let legs = |f: &dyn Fn(&crate::kinematics::Kinematics, usize) -> f64, what: &str| {
        (0..3)
            .map(|n| Line {
                label: format!("{what}{}", n + 1),
                color: LEG_CSS[n].into(),
                dash: vec![],
                values: series(&|r| r.record.solution.as_ref().map(|s| f(&s.kin, n))),
            })
            .collect::<Vec<_>>()
    };
    out.push(Plot {
        title: "Leg displacements q".into(),
        unit: "m".into(),
        note: "from the zero lengths, along the leg".into(),
        lines: legs(&|k, n| k.legs[n].q, "q"),
    });
    out.push(Plot {
        title: "Leg rates q̇".into(),
        unit: "m/s".into(),
        note: "zero while the prismatic joint sticks".into(),
        lines: legs(&|k, n| k.legs[n].qd, "q̇"),
    });
    let mut drive: Vec<Line> = (0..3)
        .map(|n| Line {
            label: format!("τ{} applied", n + 1),
            color: LEG_CSS[n].into(),
            dash: vec![],
            values: series(&|r| Some(r.tau[n])),
        })
        .collect();
    drive.extend((0..3).map(|n| Line {
        label: format!("τ0,{} frictionless", n + 1),
        color: LEG_CSS[n].into(),
        dash: vec![6.0, 4.0],
        values: series(&|r| r.record.solution.as_ref().map(|s| s.ideal.drive()[n])),
    }));
    out.push(Plot {
        title: "Drive forces".into(),
        unit: "N".into(),
        note: "applied (solid) and the frictionless forces that would produce the same motion \
               (dashed); τ > 0 pushes the rod out of its cylinder"
            .into(),
        lines: drive,
    });
    out.push(Plot {
        title: "Prismatic friction force".into(),
        unit: "N".into(),
        note: "friction on the rod along the leg; inside the cone while stuck".into(),
        lines: (0..3)
            .map(|n| Line {
                label: format!("P{}", n + 1),
                color: LEG_CSS[n].into(),
                dash: vec![],
                values: series(&|r| friction(r).map(|f| f.loads.prismatic[n])),
            })
            .collect(),
    });
    let mut torques: Vec<Line> = (0..3)
        .map(|n| Line {
            label: format!("R{}", n + 1),
            color: LEG_CSS[n].into(),
            dash: vec![6.0, 4.0],
            values: series(&|r| friction(r).map(|f| f.loads.revolute[n])),
        })
        .collect();
    torques.extend((0..3).map(|n| Line {
        label: format!("|S{}|", n + 1),
        color: LEG_CSS[n].into(),
        dash: vec![2.0, 3.0],
        values: series(&|r| friction(r).map(|f| f.loads.spherical[n].norm())),
    }));
    out.push(Plot {
        title: "Revolute and spherical friction torques".into(),
        unit: "N·m".into(),
        note: "dashed: revolute R_n about its axis; dotted: magnitude of the spherical S_n torque"
            .into(),
        lines: torques,
    });
    out.push(Plot {
        title: "Stuck joints".into(),
        unit: "".into(),
        note: "one line per joint, offset by 1.5 (R1 at 0 … S3 at 12): +1 while the joint's \
               sliding speed is held at zero by friction"
            .into(),
        lines: (0..9)
            .map(|j| Line {
                label: JOINT_NAMES[j].into(),
                color: LEG_CSS[j % 3].into(),
                dash: match j / 3 {
                    0 => vec![6.0, 4.0],
                    1 => vec![],
                    _ => vec![2.0, 3.0],
                },
                values: series(&|r| Some(j as f64 * 1.5 + if r.stuck[j] { 1.0 } else { 0.0 })),
            })
            .collect(),
    });
    out.push(Plot {
        title: "Energy balance".into(),
        unit: "J".into(),
        note: "T + V, the work W of drive, load and friction since t = 0, and the balance \
               T + V − W − (T₀ + V₀) (zero up to the integration error)"
            .into(),
        lines: vec![
            Line {
                label: "T + V".into(),
                color: "#2ca02c".into(),
                dash: vec![],
                values: series(&|r| Some(r.energy)),
            },
            Line {
                label: "W".into(),
                color: "#1f64b4".into(),
                dash: vec![6.0, 4.0],
                values: series(&|r| Some(r.work)),
            },
            Line {
                label: "balance".into(),
                color: "#000000".into(),
                dash: vec![],
                values: series(&|r| Some(r.balance)),
            },
        ],
    });
    let audit = |label: &str, color: &str, f: &dyn Fn(&crate::simulate::Audit) -> f64| Line {
        label: label.into(),
        color: color.into(),
        dash: vec![],
        values: series(&|r| r.record.audit.as_ref().map(f)),
    };
    out.push(Plot {
        title: "Power audit".into(),
        unit: "W".into(),
        note: "drive + load + friction − d(T+V)/dt = residual, per row".into(),
        lines: vec![
            audit("drive", "#1f64b4", &|a| a.drive),
            audit("load", "#555555", &|a| a.load),
            audit("friction", "#be3c78", &|a| a.friction),
            audit("d(T+V)/dt", "#2ca02c", &|a| a.energy_rate),
            audit("residual", "#000000", &|a| a.residual),
        ],
    });
    out
}

/// The `[forward]` settings (defaults when the table is absent, as `rps3 forward` refuses
/// that case before any run).
fn settings_section(robot: &Robot) -> Section {
    let Some(f) = &robot.forward else {
        return Section {
            title: "Forward dynamics".into(),
            rows: vec![("[forward]".into(), "absent".into())],
        };
    };
    let names = robot.task_coordinates().0.map(|c| c.name());
    Section {
        title: "Forward dynamics ([forward])".into(),
        rows: vec![
            ("duration".into(), format!("{} s", f.duration)),
            ("output rows".into(), f.samples.to_string()),
            (
                "drive".into(),
                match &f.drive {
                    DriveSpec::Inverse => {
                        "inverse: τ(t) of the inverse model with coupled friction along \
                         [trajectory] (round trip)"
                            .into()
                    }
                    DriveSpec::Constant(t) => {
                        format!("constant: ({}, {}, {}) N", t[0], t[1], t[2])
                    }
                    DriveSpec::File { path, t, .. } => {
                        format!("file {path:?} ({} rows, linear in t)", t.len())
                    }
                },
            ),
            (
                "start".into(),
                match &f.start {
                    StartSpec::Trajectory => "the trajectory's state at t = 0".into(),
                    StartSpec::State { pos, vel } => format!(
                        "{} = ({}, {}, {}), rates ({}, {}, {})",
                        names.join(", "),
                        pos[0],
                        pos[1],
                        pos[2],
                        vel[0],
                        vel[1],
                        vel[2]
                    ),
                },
            ),
            (
                "stiction".into(),
                match f.stiction {
                    Stiction::Exact => "exact (set-valued, event-driven stick/slip)".into(),
                    Stiction::Regularized {
                        transition_velocity,
                    } => format!("regularized, v_s = {transition_velocity} m/s"),
                },
            ),
            (
                "tolerances".into(),
                format!("rtol {:e}, atol {:e}", f.rtol, f.atol),
            ),
        ],
    }
}

/// Integrator statistics, energy audit, singularity margin and stick/slip counts.
fn diagnostics(run: &Run, rows: &[&Row], cond: &[f64], exit_code: i32) -> Vec<Section> {
    let simulated = run.rows.last().map_or(0.0, |r| r.record.t);
    let mut run_rows = vec![
        (
            "rows".into(),
            format!("{} of {} requested", run.rows.len(), run.samples),
        ),
        ("simulated time".into(), format!("{simulated} s")),
        (
            "steps".into(),
            format!(
                "{} accepted, {} rejected; {} evaluations",
                run.steps, run.rejected, run.evaluations
            ),
        ),
        (
            "wall time".into(),
            format!(
                "{:.3} s ({:.3}× real time)",
                run.wall_s,
                if run.wall_s > 0.0 {
                    simulated / run.wall_s
                } else {
                    0.0
                }
            ),
        ),
        ("exit code".into(), exit_code.to_string()),
    ];
    if let Some((i, e)) = &run.failure {
        run_rows.push((
            "failure".into(),
            format!("at t = {} s (row {i} not reached): {}", e.t, e.cause),
        ));
    }
    let worst_audit = run
        .rows
        .iter()
        .filter_map(|r| r.record.audit.as_ref().map(|a| a.relative))
        .fold(0.0f64, f64::max);
    let worst_balance = run
        .rows
        .iter()
        .map(|r| r.balance.abs())
        .fold(0.0f64, f64::max);
    let worst_residual = run.rows.iter().map(|r| r.tau_residual).fold(0.0, f64::max);
    let finite: Vec<f64> = cond.iter().cloned().filter(|c| c.is_finite()).collect();
    let (cmin, cmax) = (
        finite.iter().cloned().fold(f64::NAN, f64::min),
        finite.iter().cloned().fold(f64::NAN, f64::max),
    );
    let mut counts = [0usize; 3];
    for e in &run.events {
        counts[match e.kind {
            "stick" => 0,
            "reverse" => 2,
            _ => 1,
        }] += 1;
    }
    let stuck_share: Vec<String> = (0..9)
        .filter_map(|j| {
            let k = run.rows.iter().filter(|r| r.stuck[j]).count();
            (k > 0).then(|| {
                format!(
                    "{} {:.0} %",
                    JOINT_NAMES[j],
                    100.0 * k as f64 / run.rows.len() as f64
                )
            })
        })
        .collect();
    vec![
        Section {
            title: "Run".into(),
            rows: run_rows,
        },
        Section {
            title: "Energy audit".into(),
            rows: vec![
                (
                    "energy drift (relative)".into(),
                    format!("{:.3e}", run.energy_drift),
                ),
                (
                    "energy balance T + V − W − (T₀ + V₀), worst".into(),
                    format!("{worst_balance:.3e} J"),
                ),
                (
                    "power audit residual, worst (relative)".into(),
                    format!("{worst_audit:.3e}"),
                ),
                (
                    "max |τ_NE − τ_applied| of the reaction solves".into(),
                    format!("{worst_residual:.3e} N"),
                ),
            ],
        },
        Section {
            title: "Stick and slip".into(),
            rows: vec![
                (
                    "events".into(),
                    format!(
                        "{} stick, {} slip, {} reverse",
                        counts[0], counts[1], counts[2]
                    ),
                ),
                (
                    "rows stuck per joint".into(),
                    if stuck_share.is_empty() {
                        "none".into()
                    } else {
                        stuck_share.join(", ")
                    },
                ),
            ],
        },
        Section {
            title: "Singularity margin".into(),
            rows: vec![(
                format!("cond J̃_q (type II) over the {} drawn rows", rows.len()),
                format!("{cmin:.3} – {cmax:.3}"),
            )],
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::forward_run::{SimError, SwitchEvent};
    use crate::model::config::{parse_config, to_toml};
    use crate::model::presets::preset;

    /// A short round trip of the regular preset (exact stiction).
    fn short_run() -> (Robot, Run) {
        let text = format!(
            "{}\n[forward]\nduration = 0.02\nsamples = 11\ndrive = \"inverse\"\n",
            to_toml(&preset("zhang2018-regular").unwrap())
        );
        let robot = parse_config(&text, "f.toml", std::path::Path::new(".")).unwrap();
        let run = crate::dynamics::forward_job::run(&robot, &|| {}).unwrap();
        assert!(run.failure.is_none(), "{:?}", run.failure);
        (robot, run)
    }

    /// Stuck flags colour the joints (page order R, P, S as the run's), stick/slip events keep
    /// their time and joint, a failure is listed with exit 4; the page carries the forward
    /// plots and stays far below 10 MB.
    #[test]
    fn joints_events_and_plots_follow_the_run() {
        let (robot, mut run) = short_run();
        let rep = forward_report(&robot, &run, 0);
        assert_eq!(rep.time.len(), 11);
        assert_eq!(rep.command, "forward");
        for w in [
            "Motion",
            "Drive forces",
            "Prismatic friction",
            "Stuck joints",
            "Energy balance",
        ] {
            assert!(rep.plots.iter().any(|p| p.title.contains(w)), "{w}");
        }
        // The applied drive forces are the run's.
        let d = rep
            .plots
            .iter()
            .find(|p| p.title == "Drive forces")
            .unwrap();
        assert_eq!(d.lines[1].values[5], run.rows[5].tau[1]);

        run.rows[4].stuck[4] = true;
        run.events.push(SwitchEvent {
            t: run.rows[4].record.t,
            joint: 4,
            kind: "stick",
        });
        run.failure = Some((
            11,
            SimError {
                t: 0.02,
                cause: "friction jamming: no consistent stick/slip mode for joints P1".into(),
                jamming: true,
            },
        ));
        let rep = forward_report(&robot, &run, 4);
        assert_eq!(rep.scene.joint_state[4][4], JointState::Stuck);
        assert_ne!(rep.scene.joint_state[3][4], JointState::Stuck);
        let stuck = rep
            .plots
            .iter()
            .find(|p| p.title == "Stuck joints")
            .unwrap();
        assert_eq!(stuck.lines[4].values[4], 4.0 * 1.5 + 1.0);
        assert_eq!(stuck.lines[4].values[3], 4.0 * 1.5);
        let e = rep.events.iter().find(|e| e.kind == "stick").unwrap();
        assert_eq!((e.joint.as_str(), e.t), ("P2", run.rows[4].record.t));
        let f = rep.events.iter().find(|e| e.kind == "failure").unwrap();
        assert!(f.message.contains("jamming"), "{}", f.message);
        let html = super::super::render(&rep).unwrap();
        assert!(html.contains("\"command\":\"forward\"") && html.contains("\"exit_code\":4"));
        assert!(html.len() < 10_000_000, "{}", html.len());
    }
}
