//! Forward kinematics of any 3-RPS (docs/model.md §10): every real assembly mode, checked by
//! substitution, against an independent random-restart Newton solve, by IK → FK round trips on
//! random general robots, against the planar solver of Part I, and the FK continuation.

use nalgebra::{Matrix3, Matrix6, Rotation3, Unit, UnitQuaternion, Vector3, Vector6};
use rps3::kinematics::forward::general::{
    fk_all, leg_lengths_of, solve, AssemblyMode, FkError, LegData,
};
use rps3::kinematics::forward::{assembly_modes, track};
use rps3::kinematics::{drive_inputs_of_pose, leg_lengths, platform_rotation, FullPose, Pose};
use rps3::model::presets::preset;
use std::f64::consts::PI;

/// xorshift64*: a small deterministic generator for the tests.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
    fn unit(&mut self) -> Vector3<f64> {
        loop {
            let v = Vector3::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            );
            let n = v.norm();
            if n > 0.1 && n <= 1.0 {
                return v / n;
            }
        }
    }
    fn rotation(&mut self, max_angle: f64) -> Matrix3<f64> {
        let axis = Unit::new_normalize(self.unit());
        *Rotation3::from_axis_angle(&axis, self.range(-max_angle, max_angle)).matrix()
    }
}

/// The textbook tangent layout: base circumradius `rb`, platform circumradius `rp`, joints at
/// 0°, 120°, 240°, each revolute axis tangent to the base circle.
fn tangent(rb: f64, rp: f64) -> LegData {
    let ang = |k: usize| 2.0 * PI * k as f64 / 3.0;
    LegData {
        base: std::array::from_fn(|k| Vector3::new(rb * ang(k).cos(), rb * ang(k).sin(), 0.0)),
        axes: std::array::from_fn(|k| Vector3::new(-ang(k).sin(), ang(k).cos(), 0.0)),
        platform: std::array::from_fn(|k| Vector3::new(rp * ang(k).cos(), rp * ang(k).sin(), 0.0)),
    }
}

/// Independent substitution: (legs, ρ, O2, R) => largest violation of leg length, leg plane,
/// platform distance (m), and of RᵀR = I, det R = 1.
fn substitute(legs: &LegData, rho: &[f64; 3], o: &Vector3<f64>, r: &Matrix3<f64>) -> f64 {
    let mut e = (r.transpose() * r - Matrix3::identity()).amax();
    e = e.max((r.determinant() - 1.0).abs());
    let s: Vec<Vector3<f64>> = (0..3).map(|n| o + r * legs.platform[n]).collect();
    for n in 0..3 {
        let d = s[n] - legs.base[n];
        e = e.max((d.norm() - rho[n]).abs());
        e = e.max(d.dot(&legs.axes[n].normalize()).abs());
        let m = (n + 1) % 3;
        let want = (legs.platform[n] - legs.platform[m]).norm();
        e = e.max(((s[n] - s[m]).norm() - want).abs());
    }
    e
}

/// A random general robot with a random pose that it can reach: base and platform joints
/// jittered around 0°/120°/240° (non-equilateral, not coplanar with z = 0), a pose near
/// O2 = (0, 0, 0.45) tilted up to 0.5 rad, and each revolute axis a random direction normal to
/// its leg (so that the pose meets the leg-plane constraint). => (legs, ρ, O2, R).
fn random_robot(rng: &mut Rng) -> (LegData, [f64; 3], Vector3<f64>, Matrix3<f64>) {
    let rb = rng.range(0.2, 0.4);
    let rp = rng.range(0.08, 0.2);
    let base: [Vector3<f64>; 3] = std::array::from_fn(|k| {
        let a = 2.0 * PI * k as f64 / 3.0 + rng.range(-0.3, 0.3);
        let r = rb * rng.range(0.8, 1.2);
        Vector3::new(r * a.cos(), r * a.sin(), rng.range(-0.03, 0.03))
    });
    let platform: [Vector3<f64>; 3] = std::array::from_fn(|k| {
        let a = 2.0 * PI * k as f64 / 3.0 + rng.range(-0.3, 0.3);
        let r = rp * rng.range(0.8, 1.2);
        Vector3::new(r * a.cos(), r * a.sin(), rng.range(-0.03, 0.03))
    });
    let o = Vector3::new(
        rng.range(-0.05, 0.05),
        rng.range(-0.05, 0.05),
        rng.range(0.3, 0.6),
    );
    let r = rng.rotation(0.5);
    let mut axes = [Vector3::zeros(); 3];
    let mut rho = [0.0; 3];
    for n in 0..3 {
        let d = o + r * platform[n] - base[n];
        rho[n] = d.norm();
        axes[n] = d.cross(&rng.unit()).normalize();
    }
    (
        LegData {
            base,
            axes,
            platform,
        },
        rho,
        o,
        r,
    )
}

/// Does `modes` hold the pose (O2, R) to `tol` (m; and in the rotation entries)?
fn holds(modes: &[AssemblyMode], o: &Vector3<f64>, r: &Matrix3<f64>, tol: f64) -> bool {
    modes
        .iter()
        .any(|m| (m.pose.position - o).amax() <= tol && (m.rotation - r).amax() <= tol)
}

/// The independent method: Newton on the six pose unknowns (O2 and a rotation increment ω,
/// R ← exp([ω]×) R) for g = (|S_n − R_n|² − ρ_n², (S_n − R_n)·a_n) with S_n = O2 + R s_n, from
/// `starts` random poses. => the distinct converged poses (|g|∞ ≤ 1e-13).
fn random_restarts(
    legs: &LegData,
    rho: &[f64; 3],
    starts: usize,
    rng: &mut Rng,
) -> Vec<(Vector3<f64>, Matrix3<f64>)> {
    let a: Vec<Vector3<f64>> = legs.axes.iter().map(|a| a.normalize()).collect();
    let g_of = |o: &Vector3<f64>, r: &Matrix3<f64>| -> (Vector6<f64>, Matrix6<f64>) {
        let mut g = Vector6::zeros();
        let mut j = Matrix6::zeros();
        for n in 0..3 {
            let p = r * legs.platform[n];
            let d = o + p - legs.base[n];
            g[n] = d.norm_squared() - rho[n] * rho[n];
            g[3 + n] = d.dot(&a[n]);
            let w1 = 2.0 * p.cross(&d);
            let w2 = p.cross(&a[n]);
            for k in 0..3 {
                j[(n, k)] = 2.0 * d[k];
                j[(n, 3 + k)] = w1[k];
                j[(3 + n, k)] = a[n][k];
                j[(3 + n, 3 + k)] = w2[k];
            }
        }
        (g, j)
    };
    let mut found: Vec<(Vector3<f64>, Matrix3<f64>)> = Vec::new();
    for _ in 0..starts {
        let mut o = Vector3::new(
            rng.range(-0.4, 0.4),
            rng.range(-0.4, 0.4),
            rng.range(-0.8, 0.8),
        );
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        ));
        let mut r = *q.to_rotation_matrix().matrix();
        let mut ok = false;
        for _ in 0..60 {
            let (g, j) = g_of(&o, &r);
            if g.amax() <= 1e-13 {
                ok = true;
                break;
            }
            let Some(mut d) = j.lu().solve(&(-g)) else {
                break;
            };
            let big = d.amax();
            if !big.is_finite() {
                break;
            }
            if big > 0.3 {
                d *= 0.3 / big;
            }
            o += Vector3::new(d[0], d[1], d[2]);
            r = Rotation3::new(Vector3::new(d[3], d[4], d[5])).matrix() * r;
        }
        if ok
            && !found
                .iter()
                .any(|(fo, fr)| (fo - o).amax() <= 1e-7 && (fr - r).amax() <= 1e-7)
        {
            found.push((o, r));
        }
    }
    found
}

/// A smooth path of leg lengths for the tangent robot `tangent(0.3, 0.12)`: 12 real modes at
/// t = 0, 16 (all solutions real) for t ≈ 0.05 … 0.175, 12 again from t ≈ 0.2 on.
fn path(t: f64) -> [f64; 3] {
    [
        0.45 + 0.04 * (2.0 * PI * t).sin(),
        0.47 + 0.03 * (2.0 * PI * t).cos() - 0.03,
        0.50 - 0.05 * (PI * t).sin(),
    ]
}

/// A tangent-layout robot with all 16 solutions real (the Bézout bound: none can be missing),
/// 8 above and 8 below the base plane; each substituted back meets every constraint to 1e-10 m,
/// and the modes are distinct. At ρ = (0.45, 0.47, 0.5) the same robot has 12.
#[test]
fn many_real_modes_substitute_back() {
    let legs = tangent(0.3, 0.12);
    assert_eq!(solve(&legs, &[0.45, 0.47, 0.5]).unwrap().0.len(), 12);
    let rho = path(0.1);
    let (modes, diag) = solve(&legs, &rho).unwrap();
    assert_eq!(modes.len(), 16, "{} modes", modes.len());
    assert!(diag.alias < 1e-12, "{diag:?}");
    let above = modes.iter().filter(|m| m.pose.position.z > 0.0).count();
    assert_eq!(
        above * 2,
        modes.len(),
        "mirror symmetry about the base plane"
    );
    for m in &modes {
        let e = substitute(&legs, &rho, &m.pose.position, &m.rotation);
        assert!(e <= 1e-10, "{e:e} {}", m.label);
        assert!(m.residual <= 1e-10);
        // The six coordinates describe the same pose.
        assert!((m.pose.rotation() - m.rotation).amax() < 1e-12);
    }
    for (i, a) in modes.iter().enumerate() {
        for b in &modes[i + 1..] {
            assert!(
                (a.pose.position - b.pose.position).amax() + (a.rotation - b.rotation).amax()
                    > 1e-6
            );
        }
    }
}

/// Random restarts of an independent Newton solve (pose unknowns, not leg angles) never find a
/// real solution the solver missed, on the 12-mode robot and on random general robots.
#[test]
fn random_restarts_find_nothing_new() {
    let mut rng = Rng(0x5eed_1234_abcd_0001);
    let mut cases = vec![(tangent(0.3, 0.12), [0.45, 0.47, 0.5])];
    for _ in 0..4 {
        let (legs, rho, _, _) = random_robot(&mut rng);
        cases.push((legs, rho));
    }
    for (k, (legs, rho)) in cases.iter().enumerate() {
        let (modes, _) = solve(legs, rho).unwrap();
        let found = random_restarts(legs, rho, 3000, &mut rng);
        for (o, r) in &found {
            assert!(
                holds(&modes, o, r, 1e-8),
                "case {k}: restart found O2 = {o:?} not among the {} modes",
                modes.len()
            );
        }
        // The restarts are not idle: they find most of the modes.
        assert!(
            2 * found.len() >= modes.len(),
            "case {k}: restarts found {} of {}",
            found.len(),
            modes.len()
        );
    }
}

/// IK → FK round trip on random general robots: the pose the robot was built at is among the
/// modes to 1e-10, and every mode substitutes back to 1e-10 m.
#[test]
fn ik_fk_round_trip_random_general_robots() {
    let mut rng = Rng(0x0123_4567_89ab_cdef);
    let mut counts = [0usize; 17];
    for case in 0..300 {
        let (legs, rho, o, r) = random_robot(&mut rng);
        let (modes, _) = solve(&legs, &rho).unwrap();
        assert!(
            holds(&modes, &o, &r, 1e-10),
            "case {case}: the built pose is not among the {} modes",
            modes.len()
        );
        for m in &modes {
            assert!(substitute(&legs, &rho, &m.pose.position, &m.rotation) <= 1e-10);
        }
        assert!(modes.len() <= 16);
        counts[modes.len()] += 1;
    }
    eprintln!("mode counts over 300 random robots (index = count): {counts:?}");
}

/// IK → FK through the robot types: a random general robot as a `Robot` (geometry with
/// `revolute_axes`), the inverse kinematics of the full pose (`drive_inputs_of_pose`), then
/// `fk_all` on those drive inputs: the pose is among the modes to 1e-10.
#[test]
fn ik_fk_round_trip_through_robot() {
    let mut rng = Rng(0xfeed_beef_0000_0042);
    let mut robot = preset("zhang2018-regular").unwrap();
    for case in 0..50 {
        let (legs, rho, o, r) = random_robot(&mut rng);
        let g = &mut robot.geometry;
        g.base_joints = legs.base;
        g.revolute_axes = legs.axes;
        g.platform_joints = legs.platform;
        g.zero_lengths = [rho[0] - 0.01, rho[1] + 0.02, rho[2]];
        g.stroke = None;
        let rpy = rps3::kinematics::rpy::rpy_from_rotation(&r);
        let pose = FullPose {
            position: o,
            roll: rpy[0],
            pitch: rpy[1],
            yaw: rpy[2],
        };
        let q = Vector3::from(drive_inputs_of_pose(&robot.geometry, &pose));
        let modes = fk_all(&robot, &q).unwrap();
        assert!(holds(&modes, &o, &r, 1e-10), "case {case}");
        let hit = modes
            .iter()
            .find(|m| (m.pose.position - o).amax() <= 1e-10)
            .unwrap();
        for (a, b) in hit.pose.to_array()[3..].iter().zip(rpy) {
            assert!((a - b).abs() <= 1e-9, "case {case}");
        }
    }
}

/// The paper's parallel layout (all a_n = ŷ): `fk_all` gives today's planar solver's modes
/// (same poses), plus, when the platform joints do not project onto a line, the mirror
/// assemblies R ŷ ≠ ŷ that the planar coordinates (x, z, θ) cannot express. On the regular
/// variant the general elimination (`solve`, which knows nothing of the planar case) finds the
/// same set; on the paper's constraint-singular robot its roots are multiple (spread by
/// round-off) and lie at the planar modes.
#[test]
fn planar_special_case_same_modes() {
    for name in ["zhang2018-regular", "zhang2018"] {
        let robot = preset(name).unwrap();
        let y0 = robot.geometry.platform_y();
        let l = robot.geometry.zero_lengths;
        for pose in [
            Pose::new(0.01, 0.52, 65f64.to_radians()),
            Pose::new(-0.02, 0.55, 80f64.to_radians()),
            Pose::new(0.0, 0.5, 90f64.to_radians()),
            Pose::new(0.03, 0.48, 100f64.to_radians()),
        ] {
            let rho = leg_lengths(&robot, pose);
            let q = Vector3::new(rho[0] - l[0], rho[1] - l[1], rho[2] - l[2]);
            let planar = assembly_modes(&robot, &q);
            let general = fk_all(&robot, &q).unwrap();
            assert!(!planar.is_empty());
            for p in &planar {
                let o = Vector3::new(p.x, y0, p.z);
                assert!(
                    holds(&general, &o, &platform_rotation(p.theta), 1e-12),
                    "{name}: planar mode {p:?} missing from the general modes"
                );
            }
            let in_plane: Vec<&AssemblyMode> = general
                .iter()
                .filter(|m| (m.rotation * Vector3::y() - Vector3::y()).amax() <= 1e-9)
                .collect();
            assert_eq!(in_plane.len(), planar.len(), "{name} {pose:?}");
            let mirrors = general.len() - in_plane.len();
            for m in &general {
                assert!(m.residual <= 1e-10);
            }
            let legs = LegData::from_robot(&robot);
            let rho_arr = leg_lengths_of(&robot, &q).unwrap();
            let (elim, _) = solve(&legs, &rho_arr).unwrap();
            if name == "zhang2018" {
                // Collinear projections: the mirror is the same assembly; ≤ 4 modes.
                assert_eq!(mirrors, 0);
                assert!(general.len() <= 4);
                // Multiple roots: the round-off spread grows with the multiplicity (~1e-6 at
                // generic poses, ~2e-4 at the symmetric pose θ = 90°).
                for m in &elim {
                    assert!(
                        holds(&general, &m.pose.position, &m.rotation, 1e-3),
                        "{pose:?}"
                    );
                }
            } else {
                assert!(mirrors <= 6);
                // 1e-8: at the symmetric pose θ = 90° two modes nearly meet (a near-double
                // root: both methods are accurate to ~1e-9 there).
                assert_eq!(elim.len(), general.len(), "{pose:?}");
                for m in &elim {
                    assert!(
                        holds(&general, &m.pose.position, &m.rotation, 1e-8),
                        "{pose:?}"
                    );
                }
            }
        }
    }
}

/// Degenerate and inconsistent input: results, never panics.
#[test]
fn degenerate_input_is_a_result() {
    let legs = tangent(0.3, 0.12);
    // Legs far too short: the platform triangle does not fit: no real assembly.
    assert!(solve(&legs, &[0.05, 0.05, 0.05]).unwrap().0.is_empty());
    // Non-positive or non-finite leg lengths are type I.
    for bad in [[0.0, 0.4, 0.4], [0.4, -0.1, 0.4], [0.4, 0.4, f64::NAN]] {
        let e = solve(&legs, &bad).unwrap_err();
        assert!(e.to_string().contains("leg"), "{e}");
    }
    let mut z = legs;
    z.axes[1] = Vector3::zeros();
    assert!(solve(&z, &[0.4; 3])
        .unwrap_err()
        .to_string()
        .contains("leg 2"));
    let mut c = legs;
    c.platform[2] = 2.0 * c.platform[1] - c.platform[0];
    assert!(solve(&c, &[0.4; 3]).is_err());
    let mut nan = legs;
    nan.base[0].x = f64::INFINITY;
    assert!(solve(&nan, &[0.4; 3]).is_err());
    // Robot adapter: q through the shared checks, names the leg.
    let robot = preset("zhang2018-regular").unwrap();
    let e = leg_lengths_of(&robot, &Vector3::new(0.0, -0.9, 0.0)).unwrap_err();
    assert!(e.to_string().contains("leg 2"), "{e}");
    assert!(fk_all(&robot, &Vector3::new(f64::NAN, 0.0, 0.0)).is_err());
    // Legs 3000 times the robot's size: the distance equations cancel to ~1e-6 of their terms;
    // either valid modes or a "degenerate" result, never a panic or a wrong pose.
    match solve(&legs, &[1e3, 1e3, 1e3]) {
        Ok((m, _)) => assert!(m.iter().all(|m| m.residual <= 1e-10)),
        Err(e) => assert!(matches!(e, FkError::Degenerate(_)), "{e}"),
    }
}

/// The continuation follows every mode of the tangent robot along a smooth path in ρ
/// (t ∈ [0.25, 1] of [`path`]: 12 modes throughout) without a branch jump: at every sample the
/// tracked pose is one of the full solver's modes, the nearest one to the previous tracked pose,
/// its label keeps its Jacobian sign, and tracking 4× finer gives the same poses.
#[test]
fn continuation_follows_without_branch_jumps() {
    let legs = tangent(0.3, 0.12);
    let at = |k: usize, n: usize| path(0.25 + 0.75 * k as f64 / (n - 1) as f64);
    let n = 31;
    let rhos: Vec<[f64; 3]> = (0..n).map(|k| at(k, n)).collect();
    let nf = 4 * (n - 1) + 1;
    let fine: Vec<[f64; 3]> = (0..nf).map(|k| at(k, nf)).collect();
    let start = solve(&legs, &rhos[0]).unwrap().0;
    assert_eq!(start.len(), 12);
    let all: Vec<Vec<AssemblyMode>> = rhos.iter().map(|r| solve(&legs, r).unwrap().0).collect();
    for m0 in &start {
        let tr = track::follow(&legs, m0, &rhos).unwrap();
        let trf = track::follow(&legs, m0, &fine).unwrap();
        assert_eq!(tr.len(), n);
        for k in 0..n {
            let m = &tr[k];
            assert!(m.residual <= 1e-10);
            assert!(
                holds(&all[k], &m.pose.position, &m.rotation, 1e-9),
                "{} sample {k}",
                m0.label
            );
            if k > 0 {
                let prev = &tr[k - 1];
                let dist = |a: &AssemblyMode| {
                    (a.pose.position - prev.pose.position).amax()
                        + (a.rotation - prev.rotation).amax()
                };
                let nearest = all[k].iter().map(dist).fold(f64::INFINITY, f64::min);
                assert!(
                    nearest >= dist(m) - 1e-9,
                    "{} jumped at sample {k}",
                    m0.label
                );
                assert_eq!(m.label.jacobian_sign, prev.label.jacobian_sign);
            }
            let f = &trf[4 * k];
            assert!((f.pose.position - m.pose.position).amax() <= 1e-9);
            assert!((f.rotation - m.rotation).amax() <= 1e-9);
        }
    }
}

/// Where modes appear and vanish (t ∈ [0, 0.3] of [`path`]: 12 → 16 → 12 modes), a mode that
/// the continuation cannot carry on is reported between two samples across which the number of
/// real modes drops (two modes met and left the real space); every other one is tracked.
#[test]
fn continuation_stops_where_modes_merge() {
    let legs = tangent(0.3, 0.12);
    let n = 13;
    let rhos: Vec<[f64; 3]> = (0..n)
        .map(|k| path(0.3 * k as f64 / (n - 1) as f64))
        .collect();
    let counts: Vec<usize> = rhos
        .iter()
        .map(|r| solve(&legs, r).unwrap().0.len())
        .collect();
    assert!(counts.contains(&16), "{counts:?}");
    let mut stopped = 0;
    for m0 in &solve(&legs, &rhos[0]).unwrap().0 {
        match track::follow(&legs, m0, &rhos) {
            Ok(tr) => assert_eq!(tr.len(), n),
            Err(e) => {
                let msg = e.to_string();
                let k: usize = msg
                    .split("between samples ")
                    .nth(1)
                    .and_then(|t| t.split(' ').next())
                    .and_then(|t| t.parse().ok())
                    .unwrap_or_else(|| panic!("no sample in {msg}"));
                assert!(counts[k + 1] < counts[k], "{msg}: counts {counts:?}");
                stopped += 1;
            }
        }
    }
    eprintln!("modes along the path: {counts:?}; {stopped} of the first 12 stop");
}

/// Shrinking the legs until the platform no longer fits: the continuation reports where the
/// mode ends (a singularity or a lost mode, naming the samples) instead of jumping or panicking.
#[test]
fn continuation_reports_the_end_of_a_mode() {
    let legs = tangent(0.3, 0.12);
    let rhos: Vec<[f64; 3]> = (0..60)
        .map(|k| {
            let s = 1.0 - 0.8 * k as f64 / 59.0;
            [0.45 * s, 0.47 * s, 0.5 * s]
        })
        .collect();
    let (modes, _) = solve(&legs, &rhos[0]).unwrap();
    let top = modes.last().unwrap();
    let e = track::follow(&legs, top, &rhos).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("between samples"), "{msg}");
    assert!(solve(&legs, rhos.last().unwrap()).unwrap().0.is_empty());
}

/// `track::follow_q` through a `Robot` (the paper's regular variant): the tracked mode is one
/// of `fk_all`'s modes at every sample; a q outside the leg's reach names the sample.
#[test]
fn continuation_through_robot() {
    let robot = preset("zhang2018-regular").unwrap();
    let qs: Vec<Vector3<f64>> = (0..21)
        .map(|k| {
            let t = k as f64 / 20.0;
            Vector3::new(0.01 * (2.0 * PI * t).sin(), -0.01 * t, 0.005 * t)
        })
        .collect();
    let start = fk_all(&robot, &qs[0]).unwrap();
    let top = start.last().unwrap();
    let tr = track::follow_q(&robot, top, &qs).unwrap();
    for (k, m) in tr.iter().enumerate() {
        let all = fk_all(&robot, &qs[k]).unwrap();
        assert!(
            holds(&all, &m.pose.position, &m.rotation, 1e-9),
            "sample {k}"
        );
    }
    let mut bad = qs.clone();
    bad[7] = Vector3::new(0.0, -5.0, 0.0);
    let e = track::follow_q(&robot, top, &bad).unwrap_err().to_string();
    assert!(e.contains("sample 7") && e.contains("leg 2"), "{e}");
}
