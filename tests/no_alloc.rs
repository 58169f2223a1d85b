//! The real-time per-sample call allocates nothing on the heap: a counting global
//! allocator counts allocations made on this thread while `Solver::solve` runs, over a whole
//! trajectory with coupled friction and reactions (planar fast path), the same without
//! reactions, a robot that only the general path serves, the one-pass coupling, error samples
//! (singular robot, non-finite input), the general path of a tangent-axes robot and the hard samples of the near-singular robot (fallback
//! to the reference continuation, jamming). The forward-dynamics plant's period (a zero-order
//! hold and the integrator's steps to the period's end, docs/model.md §11–12) allocates nothing
//! either, frictionless and with friction on the exact-stiction plant (periods without a
//! stick/slip event: an event is recorded in a growing list and re-decides the modes).

use rps3::model::presets::preset;
use rps3::model::Coupling;
use rps3::realtime::{Options, Output, Solver};
use rps3::State;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

// Both the switch and the count are per thread: the tests of this file run on parallel
// threads, and one test's allocations must not show up in another's count.
thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn bump() {
    if COUNTING.with(|c| c.get()) {
        ALLOCS.with(|a| a.set(a.get() + 1));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump();
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump();
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made on this thread while `f` runs.
fn count<F: FnOnce()>(f: F) -> usize {
    let before = ALLOCS.with(|a| a.get());
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCS.with(|a| a.get()) - before
}

fn states(robot: &rps3::Robot, n: usize) -> Vec<State> {
    let mut spec = robot.trajectory.clone().unwrap();
    spec.samples = n;
    rps3::trajectory::samples(&spec)
        .iter()
        .map(|s| s.state)
        .collect()
}

#[test]
fn solve_allocates_nothing() {
    // The counter itself works.
    assert!(count(|| drop(std::hint::black_box(vec![1u8; 16]))) >= 1);

    let all = Options {
        friction: true,
        reactions: true,
    };
    let mut out = Output::default();
    let mut ok = 0;
    let mut err = 0;
    let mut run = |sv: &Solver, sts: &[State]| {
        let n = count(|| {
            for s in sts {
                match sv.solve(s, &mut out) {
                    Ok(()) => ok += 1,
                    Err(_) => err += 1,
                }
            }
        });
        assert_eq!(n, 0, "{} allocations on {}", n, sv.robot().name);
    };
    // Regular robot: coupled friction with reactions, ideal only, one-pass.
    let robot = preset("zhang2018-regular").unwrap();
    let sts = states(&robot, 2001);
    run(&Solver::with_options(&robot, all), &sts);
    // The controller's call (coupled friction, reactions off): the planar fast path.
    run(&Solver::new(&robot), &sts);
    run(
        &Solver::with_options(
            &robot,
            Options {
                friction: false,
                reactions: false,
            },
        ),
        &sts,
    );
    let mut one = robot.clone();
    one.friction.coupling = Coupling::OnePass;
    run(&Solver::new(&one), &sts);
    // Legs planar only to the config tolerance: the general path on every sample.
    let mut tilted = robot.clone();
    tilted.geometry.platform_joints[2].y += 1e-7;
    let gen = Solver::with_options(&tilted, all);
    assert!(!gen.has_fast_path());
    run(&gen, &sts);
    // Singular robot (every sample an error) and bad input.
    let sing = preset("zhang2018").unwrap();
    run(&Solver::new(&sing), &states(&sing, 101));
    let mut bad = sts[3];
    bad.acc.x = f64::NAN;
    run(&Solver::new(&robot), &[bad]);
    // Near-singular robot: spectral acceptance, reference continuation, jamming (t = 0).
    let near = preset("zhang2018-near-singular").unwrap();
    run(&Solver::with_options(&near, all), &states(&near, 101));
    run(&Solver::new(&near), &states(&near, 101));
    // A general robot (revolute axes tangent to the base circle, task z, roll, pitch): the
    // general structured path (parasitic solve, 6 × 6 platform system), coupled and one-pass,
    // with reactions, and a singular parametrisation (error samples).
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let tangent = rps3::model::config::load_config(&dir.join("tangent_3rps.toml")).unwrap();
    let tsts = states(&tangent, 2001);
    run(&Solver::with_options(&tangent, all), &tsts);
    run(&Solver::new(&tangent), &tsts);
    // τ_ideal alone: the general path's ideal route.
    run(
        &Solver::with_options(
            &tangent,
            Options {
                friction: false,
                reactions: false,
            },
        ),
        &tsts,
    );
    let mut tone = tangent.clone();
    tone.friction.coupling = Coupling::OnePass;
    run(&Solver::new(&tone), &tsts);
    let mut sing_par = tangent.clone();
    let spec = sing_par.trajectory.as_mut().unwrap();
    use rps3::kinematics::{Coordinate, TaskCoordinates};
    spec.task = TaskCoordinates::new([Coordinate::X, Coordinate::Y, Coordinate::Yaw]).unwrap();
    run(
        &Solver::new(&sing_par),
        &[State::at_rest(rps3::Pose::new(0.0, 0.0, 0.0)); 10],
    );
    assert!(ok > 10000 && err > 100, "ok {ok}, err {err}");
    // The reference inverse kinematics (used by the dense path) is fixed-size too.
    let n = count(|| {
        for s in &sts {
            std::hint::black_box(rps3::kinematics::inverse_kinematics(&robot, s));
        }
    });
    assert_eq!(n, 0, "inverse_kinematics allocated {n} times");
}

#[test]
fn solve_with_a_per_sample_wrench_allocates_nothing() {
    // The controller's call with the load changing every sample (fast and general paths).
    let robot = preset("zhang2018-regular").unwrap();
    let sts = states(&robot, 2001);
    let mut tilted = robot.clone();
    tilted.geometry.platform_joints[2].y += 1e-7;
    let mut out = Output::default();
    for sv in [Solver::new(&robot), Solver::new(&tilted)] {
        let mut ok = 0;
        let n = count(|| {
            for (i, s) in sts.iter().enumerate() {
                let k = i as f64 / sts.len() as f64;
                let load = rps3::model::Load {
                    force: robot.load.force * (1.0 + k),
                    moment: robot.load.moment * (1.0 - k),
                };
                ok += sv.solve_with_load(s, &load, &mut out).is_ok() as usize;
            }
        });
        assert_eq!(n, 0, "{n} allocations");
        assert_eq!(ok, sts.len());
    }
}

/// `(robot, periods) => (periods stepped, periods with events)` of a PD-driven run of the
/// exact-stiction forward plant at 1 kHz around the reference's coupled feedforward,
/// asserting that every period without a stick/slip event allocates nothing.
fn forward_plant_periods(robot: &rps3::Robot, periods: usize) -> (usize, usize) {
    use rps3::control::{ForwardPlant, Plant};
    use rps3::dynamics::forward_run::Settings;
    let solver = Solver::new(robot);
    let mut out = Output::default();
    let reference = |t: f64, out: &mut Output| {
        let st = rps3::trajectory::state_at(robot, t).unwrap();
        solver.solve(&st, out).unwrap();
        let k = rps3::kinematics::inverse_kinematics(robot, &st);
        (out.tau, k)
    };
    let (ff0, _) = reference(0.0, &mut out);
    let st0 = rps3::trajectory::state_at(robot, 0.0).unwrap();
    let mut plant = ForwardPlant::new(robot, Settings::default());
    let mut sample = plant.start(0.0, &st0.pos, &st0.vel, &ff0).unwrap();
    let (kp, kd) = (1.1e5, 1.2e3);
    let mut with_events = 0;
    for k in 0..periods {
        let t = k as f64 * 1e-3;
        let (ff, want) = reference(t, &mut out);
        let st = State {
            pos: sample.pos,
            vel: sample.vel,
            acc: nalgebra::Vector3::zeros(),
        };
        let have = rps3::kinematics::inverse_kinematics(robot, &st);
        let tau = ff
            + nalgebra::Vector3::from_fn(|n, _| {
                kp * (want.legs[n].q - have.legs[n].q) + kd * (want.legs[n].qd - have.legs[n].qd)
            });
        let events = plant.simulator().unwrap().events.len();
        let mut next = None;
        let n = count(|| next = Some(plant.step(&tau, (k + 1) as f64 * 1e-3)));
        sample = next.unwrap().unwrap();
        if plant.simulator().unwrap().events.len() == events {
            assert_eq!(n, 0, "period {k} (t = {t} s) allocated {n} times");
        } else {
            with_events += 1;
        }
    }
    (periods, with_events)
}

#[test]
fn forward_plant_period_allocates_nothing() {
    let mut robot = preset("zhang2018-regular").unwrap();
    let (_, ev) = forward_plant_periods(&robot, 300);
    assert!(ev < 100, "{ev} of 300 periods with events");
    robot.friction = rps3::model::Friction::none();
    let (_, ev) = forward_plant_periods(&robot, 300);
    assert_eq!(ev, 0);
}
