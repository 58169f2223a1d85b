//! `rps3 simulate`'s [`RunReport`]: `(robot, records, summary) => report description` — the
//! bodies from each sample's inverse kinematics, joint states and friction shares from the
//! friction law's joint velocities and loads, reactions from the friction solution; plots of
//! the drive forces, Δτ, friction, normals, energy audit and the type-II margin.

use super::{Event, FileLink, JointState, Line, Plot, RunReport, Scene, Section, JOINT_NAMES};
use crate::friction::model::JointVelocities;
use crate::kinematics::jq_condition_task;
use crate::model::Robot;
use crate::report::plot::LegForces;
use crate::report::summary::Summary;
use crate::simulate::{Record, Status};

/// Leg colours of the page (as in the SVG figures).
pub const LEG_CSS: [&str; 3] = ["#e66101", "#1b9e77", "#7570b3"];
/// A joint whose sliding speed is below this (m/s for P, rad/s for R and S) is drawn "at rest".
pub const AT_REST_SPEED: f64 = 1e-6;

fn v3(v: &nalgebra::Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn fmt_v(v: &nalgebra::Vector3<f64>, unit: &str) -> String {
    format!("({}, {}, {}) {unit}", v.x, v.y, v.z)
}

fn nan_if_none(v: Option<f64>) -> f64 {
    v.unwrap_or(f64::NAN)
}

/// `(robot, records, summary, exit code) => report of a simulate run`.
pub fn simulate_report(
    robot: &Robot,
    records: &[Record],
    summary: &Summary,
    exit_code: i32,
) -> RunReport {
    let g = &robot.geometry;
    let kins: Vec<_> = records
        .iter()
        .map(|r| r.solution.as_ref().map(|s| &s.kin))
        .collect();
    let mut scene = Scene::from_kinematics(
        std::array::from_fn(|n| v3(&g.base_joints[n])),
        std::array::from_fn(|n| v3(&g.revolute_axes[n])),
        &kins,
    );
    let lc = g.characteristic_length();
    let mut cond = Vec::with_capacity(records.len());
    for (i, r) in records.iter().enumerate() {
        scene.set_load(i, v3(&robot.load.force), v3(&robot.load.moment));
        let Some(sol) = &r.solution else {
            cond.push(f64::NAN);
            continue;
        };
        cond.push(jq_condition_task(&sol.kin.jq, lc, r.task).1);
        let jv = JointVelocities::from_kinematics(&sol.kin);
        let speeds: [f64; 9] = std::array::from_fn(|j| match j {
            0..=2 => jv.revolute[j].abs(),
            3..=5 => jv.prismatic[j - 3].abs(),
            _ => jv.spherical[j - 6].norm(),
        });
        match &sol.friction {
            Ok(f) => {
                let p = jv.joint_powers(&f.loads);
                let total: f64 = p.iter().map(|v| v.abs()).sum();
                let share =
                    std::array::from_fn(|j| if total > 0.0 { p[j].abs() / total } else { 0.0 });
                let state = std::array::from_fn(|j| {
                    if speeds[j] < AT_REST_SPEED {
                        JointState::AtRest
                    } else {
                        JointState::Sliding
                    }
                });
                let l = &f.reactions.legs;
                let reac = std::array::from_fn(|j| match j {
                    0..=2 => v3(&l[j].revolute_force),
                    3..=5 => v3(&l[j - 3].prismatic_force),
                    _ => v3(&l[j - 6].ball_force),
                });
                scene.set_joints(i, state, share, Some(reac));
            }
            Err(_) => scene.set_joints(i, [JointState::Failed; 9], [0.0; 9], None),
        }
    }

    let time: Vec<f64> = records.iter().map(|r| r.t).collect();
    let lf = LegForces::from_records(records);
    let mut drive = Vec::new();
    let mut diff = Vec::new();
    for n in 0..3 {
        drive.push(Line {
            label: format!("τ{} with friction", n + 1),
            color: LEG_CSS[n].into(),
            dash: vec![],
            values: lf.friction[n].clone(),
        });
        drive.push(Line {
            label: format!("τ0,{} without", n + 1),
            color: LEG_CSS[n].into(),
            dash: vec![6.0, 4.0],
            values: lf.ideal[n].clone(),
        });
        diff.push(Line {
            label: format!("Δτ{}", n + 1),
            color: LEG_CSS[n].into(),
            dash: vec![],
            values: lf.friction[n]
                .iter()
                .zip(&lf.ideal[n])
                .map(|(a, b)| a - b)
                .collect(),
        });
    }
    fn fric(r: &Record) -> Option<&crate::dynamics::solve::FrictionSolution> {
        r.solution.as_ref().and_then(|s| s.friction.as_ref().ok())
    }
    let prismatic: Vec<Line> = (0..3)
        .map(|n| Line {
            label: format!("P{}", n + 1),
            color: LEG_CSS[n].into(),
            dash: vec![],
            values: records
                .iter()
                .map(|r| nan_if_none(fric(r).map(|f| f.loads.prismatic[n])))
                .collect(),
        })
        .collect();
    let normals: Vec<Line> = (0..9)
        .map(|j| Line {
            label: format!("N_{}", JOINT_NAMES[j]),
            color: LEG_CSS[j % 3].into(),
            dash: match j / 3 {
                0 => vec![6.0, 4.0],
                1 => vec![],
                _ => vec![2.0, 3.0],
            },
            values: records
                .iter()
                .map(|r| nan_if_none(fric(r).map(|f| f.normals.to_array()[j])))
                .collect(),
        })
        .collect();
    let audit_line = |label: &str, color: &str, f: &dyn Fn(&crate::simulate::Audit) -> f64| Line {
        label: label.into(),
        color: color.into(),
        dash: vec![],
        values: records
            .iter()
            .map(|r| nan_if_none(r.audit.as_ref().map(f)))
            .collect(),
    };
    let plots = vec![
        Plot {
            title: "Drive forces".into(),
            unit: "N".into(),
            note: "τ > 0 pushes the rod out of its cylinder; dashed: without friction (τ0)".into(),
            lines: drive,
        },
        Plot {
            title: "Friction's share of the drive force, Δτ = τ − τ0".into(),
            unit: "N".into(),
            note: "the drive force friction adds, per leg".into(),
            lines: diff,
        },
        Plot {
            title: "Prismatic friction force".into(),
            unit: "N".into(),
            note: "friction force on the rod along the leg (opposes q̇)".into(),
            lines: prismatic,
        },
        Plot {
            title: "Joint normal forces".into(),
            unit: "N".into(),
            note: "colour: leg; dashed: revolute R_n, solid: prismatic P_n, dotted: spherical S_n".into(),
            lines: normals,
        },
        Plot {
            title: "Energy audit".into(),
            unit: "W".into(),
            note: "drive + load + friction − d(T+V)/dt = residual".into(),
            lines: vec![
                audit_line("drive", "#1f64b4", &|a| a.drive),
                audit_line("load", "#555555", &|a| a.load),
                audit_line("friction", "#be3c78", &|a| a.friction),
                audit_line("d(T+V)/dt", "#2ca02c", &|a| a.energy_rate),
                audit_line("residual", "#000000", &|a| a.residual),
            ],
        },
        Plot {
            title: "Type-II margin: cond J̃_q".into(),
            unit: "".into(),
            note: "condition number of the non-dimensional drive Jacobian (∞ at a parallel singularity)".into(),
            lines: vec![Line {
                label: "cond J̃_q".into(),
                color: "#333333".into(),
                dash: vec![],
                values: cond.clone(),
            }],
        },
    ];

    let mut summary_sections = model_sections(robot);
    if let Some(t) = &robot.trajectory {
        summary_sections.push(Section {
            title: "Trajectory".into(),
            rows: vec![
                ("duration".into(), format!("{} s", t.duration)),
                ("samples".into(), format!("{}", t.samples)),
            ],
        });
    }
    let finite_cond: Vec<f64> = cond.iter().cloned().filter(|c| c.is_finite()).collect();
    let cond_max = finite_cond.iter().cloned().fold(f64::NAN, f64::max);
    let cond_min = finite_cond.iter().cloned().fold(f64::NAN, f64::min);
    let mut diag = vec![
        Section {
            title: "Run".into(),
            rows: vec![
                ("samples".into(), summary.samples.to_string()),
                ("failed samples".into(), summary.failed.to_string()),
                (
                    "status counts".into(),
                    summary
                        .status_counts
                        .iter()
                        .map(|(k, v)| format!("{k}: {v}"))
                        .collect::<Vec<_>>()
                        .join(", "),
                ),
                ("exit code".into(), exit_code.to_string()),
            ],
        },
        Section {
            title: "Singularity margins".into(),
            rows: vec![
                (
                    "cond J̃_q (type II), range over the solved samples".into(),
                    format!("{cond_min:.3} – {cond_max:.3}"),
                ),
                (
                    "friction loop gain, largest".into(),
                    format!(
                        "{:.3} (plain substitution diverges above 1)",
                        summary.loop_gain_max
                    ),
                ),
            ],
        },
        Section {
            title: "Energy audit and cross-checks".into(),
            rows: vec![
                (
                    "audit residual, worst".into(),
                    format!(
                        "{:.3e} W ({:.2e} of the largest power term) at t = {} s",
                        summary.audit_worst_residual_w,
                        summary.audit_worst_relative,
                        summary.audit_worst_t
                    ),
                ),
                (
                    "Newton–Euler vs Lagrange, worst".into(),
                    format!("{:.2e} (relative)", summary.ne_vs_lagrange_worst),
                ),
                (
                    "viscous share of the dissipation".into(),
                    format!("{:.3e}", summary.viscous_share),
                ),
            ],
        },
        Section {
            title: "Friction fixed point".into(),
            rows: vec![
                (
                    "iterations".into(),
                    format!(
                        "{:.1} on average, {} at most",
                        summary.friction_iterations_mean, summary.friction_iterations_max
                    ),
                ),
                (
                    "methods".into(),
                    summary
                        .friction_methods
                        .iter()
                        .map(|(k, v)| format!("{k}: {v}"))
                        .collect::<Vec<_>>()
                        .join(", "),
                ),
            ],
        },
    ];
    diag.push(Section {
        title: "Friction effect per leg (Δ = τ − τ0)".into(),
        rows: summary
            .friction_effect
            .iter()
            .enumerate()
            .map(|(n, e)| {
                (
                    format!("leg {}", n + 1),
                    format!(
                        "peak {:.1} %, rms {:.1} %, mean pointwise {:.1} %, max pointwise {:.1} % ({} samples excluded)",
                        100.0 * e.peak,
                        100.0 * e.rms,
                        100.0 * e.mean_pointwise,
                        100.0 * e.max_pointwise,
                        e.excluded
                    ),
                )
            })
            .collect(),
    });

    let mut events: Vec<Event> = records
        .iter()
        .filter(|r| r.status != Status::Ok)
        .filter_map(|r| {
            Some(Event {
                t: r.t,
                joint: failure_joint(r),
                kind: "failure".into(),
                message: r.failure_message(robot.friction.reference_coulomb())?,
            })
        })
        .collect();
    events.extend(lf.switches.iter().map(|s| Event {
        t: s.t,
        joint: format!("{}{}", s.joint, s.leg + 1),
        kind: "switch".into(),
        message: format!(
            "Coulomb switch: the sliding velocity of {}{} changes sign",
            s.joint,
            s.leg + 1
        ),
    }));
    events.sort_by(|a, b| a.t.total_cmp(&b.t));

    RunReport {
        title: format!("{} — simulate", robot.name),
        command: "simulate".into(),
        tool_version: env!("CARGO_PKG_VERSION").into(),
        exit_code,
        time,
        scene,
        plots,
        summary: summary_sections,
        diagnostics: diag,
        events,
        config: crate::model::config::to_toml(robot),
        files: vec![
            FileLink {
                href: "timeseries.csv".into(),
                description: "every sample, full precision".into(),
            },
            FileLink {
                href: "summary.json".into(),
                description: "metrics and diagnostics".into(),
            },
            FileLink {
                href: "drive_forces.svg".into(),
                description: "figure: drive forces with and without friction".into(),
            },
        ],
    }
}

/// `robot => the model summary of every report`: geometry (joints, zero lengths, L_c), masses,
/// friction per class, load and gravity.
pub fn model_sections(robot: &Robot) -> Vec<Section> {
    let g = &robot.geometry;
    let lc = g.characteristic_length();
    let p = &robot.platform;
    let f = &robot.friction;
    vec![
        Section {
            title: "Geometry".into(),
            rows: (0..3)
                .flat_map(|n| {
                    [
                        (
                            format!("R{} (base joint)", n + 1),
                            fmt_v(&g.base_joints[n], "m"),
                        ),
                        (
                            format!("s{} (platform joint, platform frame)", n + 1),
                            fmt_v(&g.platform_joints[n], "m"),
                        ),
                    ]
                })
                .chain([
                    ("zero lengths L".into(), format!("{:?} m", g.zero_lengths)),
                    ("characteristic length L_c".into(), format!("{lc} m")),
                ])
                .collect(),
        },
        Section {
            title: "Masses".into(),
            rows: vec![
                ("platform mass".into(), format!("{} kg", p.mass)),
                ("platform COM (platform frame)".into(), fmt_v(&p.com, "m")),
                (
                    "cylinder (base) mass".into(),
                    format!("{} kg", robot.base.mass),
                ),
                ("rod mass".into(), format!("{} kg", robot.rod.mass)),
            ],
        },
        Section {
            title: "Friction".into(),
            rows: vec![
                ("prismatic μ_c, μ_s, f_v".into(), class_row(&f.prismatic)),
                ("revolute μ_c, μ_s, f_v".into(), class_row(&f.revolute)),
                ("spherical μ_c, μ_s, f_v".into(), class_row(&f.spherical)),
                ("revolute radius".into(), format!("{} m", f.revolute_radius)),
                (
                    "spherical radius".into(),
                    format!("{} m", f.spherical_radius),
                ),
                ("coupling".into(), f.coupling.as_str().into()),
            ],
        },
        Section {
            title: "Load (on the platform at O2, fixed frame)".into(),
            rows: vec![
                ("force".into(), fmt_v(&robot.load.force, "N")),
                ("moment".into(), fmt_v(&robot.load.moment, "N·m")),
                ("gravity".into(), fmt_v(&robot.gravity, "m/s²")),
            ],
        },
    ]
}

fn class_row(c: &crate::model::ClassFriction) -> String {
    format!(
        "{}, {}, {} N·s/m (at the sliding surface)",
        c.coulomb, c.stiction, c.viscous
    )
}

/// The joint (or leg) a failed sample names, "" when none.
fn failure_joint(r: &Record) -> String {
    use crate::friction::coupled::Failure;
    match &r.status {
        Status::Friction(Failure::NoFixedPoint { joint, .. })
        | Status::Friction(Failure::NotFound { joint, .. }) => {
            crate::dynamics::newton_euler::joint_name(*joint).to_string()
        }
        _ => String::new(),
    }
}
