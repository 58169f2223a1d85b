//! The inverse model with coupled friction on the affine data of one (X, Ẋ) (docs/model.md §7,
//! §11): `(affine data, Ẍ, friction law) => (τ, the normal-force fixed point)`.
//!
//! With τ = τ_b + A Ẍ + T f and z = z_b + Z_a Ẍ + Z_f f ([`super::forward_affine::Affine`]) and
//! the law's loads f = f_v + C N (viscous part, Coulomb load per newton of normal force), the
//! normal-force components are affine in the nine normals, z = z0 + Y N with
//! z0 = z_b + Z_a Ẍ + Z_f f_v and Y = Z_f C — the map the dense path builds with ten solves
//! ([`super::solve::friction_response`]) — and the fixed point N = |z(N)| per joint is the
//! reference's ([`LinearResponse::solve`], or one pass from the frictionless normals
//! z_b + Z_a Ẍ). Then τ = τ_b + A Ẍ + T f(N).

use super::forward_affine::{components, load_vector, Affine, LoadVector, NF};
use crate::dynamics::newton_euler::Normals;
use crate::friction::coupled::{
    Failure, FixedPoint, LinearResponse, Method, NormalVector, Response,
};
use crate::friction::model::FrictionLaw;
use crate::model::Coupling;
use nalgebra::{SMatrix, Vector3};

/// `law => C` (15 × 9): the Coulomb load per newton of normal force of each joint in the
/// [`LoadVector`] layout.
pub fn coulomb_matrix(law: &FrictionLaw) -> SMatrix<f64, NF, 9> {
    let c = load_vector(&law.per_normal);
    let mut m = SMatrix::<f64, NF, 9>::zeros();
    for j in 0..9 {
        let (o, len) = components(j);
        for i in 0..len {
            m[(o + i, j)] = c[o + i];
        }
    }
    m
}

/// `z(N) = z0 + Y N => the fixed point of` [`LinearResponse::solve`], cheaper: Newton from the
/// frictionless normals, accepted when an induced norm of ∂g/∂N (min of ‖M‖∞ and ‖D⁻¹ M D‖∞,
/// D = diag(N)) is below 1 — it bounds the spectral radius, so `solve` accepts the same Newton
/// point — with the loop gain then not computed (NaN); otherwise `solve` decides (its spectral
/// radius, continuation and fold detection).
pub fn coupled_fixed_point(resp: &LinearResponse) -> Result<FixedPoint, Failure> {
    coupled_fixed_point_from(resp, None)
}

/// [`coupled_fixed_point`] with Newton first started from `warm` (e.g. the previous time's
/// normals along a motion: fewer steps), accepted under the same induced-norm bound; a warm
/// start that fails or is not accepted falls back to [`coupled_fixed_point`]'s path.
pub fn coupled_fixed_point_from(
    resp: &LinearResponse,
    warm: Option<&NormalVector>,
) -> Result<FixedPoint, Failure> {
    let finite = resp.z0.as_slice().iter().all(|v| v.is_finite())
        && resp.y.as_slice().iter().all(|v| v.is_finite());
    if finite {
        let accept = |n0: &NormalVector| {
            let (n, k) = resp.newton(n0, 1.0)?;
            (gain_bound(&resp.map_jacobian(&n, 1.0), &n) < 1.0).then_some(FixedPoint {
                normals: n,
                iterations: k,
                loop_gain: f64::NAN,
                method: Method::Newton,
            })
        };
        let warm = warm.filter(|w| w.iter().all(|v| v.is_finite() && *v >= 0.0));
        if let Some(fp) = warm.and_then(accept).or_else(|| accept(&resp.start())) {
            return Ok(fp);
        }
    }
    resp.solve()
}

/// `(M, x) => min(‖M‖∞, ‖D⁻¹ M D‖∞)` with D = diag(x) (the weighted norm only when every
/// x_i > 0): an upper bound on the spectral radius of M (every induced norm bounds it).
pub fn gain_bound(m: &SMatrix<f64, 9, 9>, x: &NormalVector) -> f64 {
    let all_pos = x.iter().all(|&v| v > 0.0);
    let mut plain = 0.0_f64;
    let mut weighted = 0.0_f64;
    for i in 0..9 {
        let (mut s, mut w) = (0.0, 0.0);
        for j in 0..9 {
            s += m[(i, j)].abs();
            w += m[(i, j)].abs() * x[j];
        }
        plain = plain.max(s);
        if all_pos {
            weighted = weighted.max(w / x[i]);
        }
    }
    if all_pos {
        plain.min(weighted)
    } else {
        plain
    }
}

/// `(K (24 × 15), C (15 × 9)) => K C` from the non-zero entries of C alone (the Coulomb map
/// has at most 15 of 135; the forward solve's C + L is sparse too unless many joints stick):
/// column j = Σ_i K_i C_ij over C_ij ≠ 0, in ascending i (the dense product's terms and order,
/// without the zero ones).
pub fn mul_sparse(k: &SMatrix<f64, 24, NF>, c: &SMatrix<f64, NF, 9>) -> Response {
    let mut y = Response::zeros();
    mul_sparse_into(k, c, &mut y);
    y
}

/// [`mul_sparse`] written into `y` (overwritten): the same terms in the same order, over
/// contiguous column slices (column-major storage; nalgebra's element iterator and indexed
/// access cost ≈ 7 000 instructions here).
pub fn mul_sparse_into(k: &SMatrix<f64, 24, NF>, c: &SMatrix<f64, NF, 9>, y: &mut Response) {
    let ks = k.as_slice();
    let ys = y.as_mut_slice();
    ys.fill(0.0);
    for (j, yc) in ys.chunks_exact_mut(24).enumerate() {
        for (i, kc) in ks.chunks_exact(24).enumerate() {
            let cij = c[(i, j)];
            if cij != 0.0 {
                for (yr, kr) in yc.iter_mut().zip(kc) {
                    *yr += kr * cij;
                }
            }
        }
    }
}

/// `(affine data, Ẍ, law, coupling) => (τ (N), fixed point)` (module doc). Errors: the
/// friction problem has no solution (jamming) or none was found.
pub fn coupled_tau(
    af: &Affine,
    acc: &Vector3<f64>,
    law: &FrictionLaw,
    coupling: Coupling,
) -> Result<(Vector3<f64>, FixedPoint), Failure> {
    coupled_tau_from(af, acc, law, coupling, None)
}

/// [`coupled_tau`] with the coupled fixed point's Newton started from `warm` first
/// ([`coupled_fixed_point_from`]; ignored for one-pass).
pub fn coupled_tau_from(
    af: &Affine,
    acc: &Vector3<f64>,
    law: &FrictionLaw,
    coupling: Coupling,
    warm: Option<&NormalVector>,
) -> Result<(Vector3<f64>, FixedPoint), Failure> {
    let fv: LoadVector = load_vector(&law.viscous);
    let z_ideal = af.z_b + af.z_a * acc;
    // Y = Z_f C with C's ≤ 15 non-zeros (joint j's own components) used alone.
    let y: Response = mul_sparse(&af.z_f, &coulomb_matrix(law));
    let resp = LinearResponse {
        z0: z_ideal + af.z_f * fv,
        y,
    };
    let fp = match coupling {
        Coupling::OnePass => resp.one_pass(&z_ideal),
        Coupling::Coupled => coupled_fixed_point_from(&resp, warm)?,
    };
    let loads = law.loads(&Normals::from_array(&fp.normals.into()));
    Ok((af.tau(acc, &load_vector(&loads)), fp))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::solve::solve_sample;
    use crate::friction::coupled::spectral_radius;
    use crate::kinematics::TaskCoordinates;
    use crate::model::presets::preset;

    #[test]
    fn equals_the_dense_inverse_model() {
        // Coupled and one-pass τ and normals on the affine data = the dense sample's; the
        // bound's acceptance = the reference solve's.
        for coupling in [Coupling::Coupled, Coupling::OnePass] {
            let mut robot = preset("zhang2018-regular").unwrap();
            robot.friction.coupling = coupling;
            for t in [0.0, 0.3, 0.77] {
                let st = crate::trajectory::state_at(&robot, t).unwrap();
                let af = Affine::new(&robot, TaskCoordinates::PAPER, &st.pos, &st.vel, [0.0; 3])
                    .unwrap();
                let law = FrictionLaw::new(&robot.friction, &af.kin);
                let (tau, fp) = coupled_tau(&af, &st.acc, &law, coupling).unwrap();
                let d = solve_sample(&robot, &st).unwrap().friction.unwrap();
                let want = d.reactions.drive();
                assert!(
                    (tau - want).amax() <= 1e-9 * want.amax(),
                    "{coupling:?} t = {t}: {tau} vs {want}"
                );
                let n = NormalVector::from(d.normals.to_array());
                assert!((fp.normals - n).amax() <= 1e-9 * n.amax());
                // The bound accepted what the spectral radius accepts.
                if coupling == Coupling::Coupled {
                    let z0 = af.z_b + af.z_a * st.acc + af.z_f * load_vector(&law.viscous);
                    let resp = LinearResponse {
                        z0,
                        y: af.z_f * coulomb_matrix(&law),
                    };
                    let m = resp.map_jacobian(&fp.normals, 1.0);
                    let (b, rho) = (gain_bound(&m, &fp.normals), spectral_radius(&m));
                    assert!(rho <= b * (1.0 + 1e-12) && b < 1.0, "{rho} {b}");
                    // The reference solve on the dense product Z_f C: the same normals.
                    let full = resp.solve().unwrap().normals;
                    assert!((full - fp.normals).amax() <= 1e-12 * full.amax());
                }
            }
        }
    }

    #[test]
    fn warm_start_gives_the_cold_fixed_point() {
        // Newton from the previous time's normals (1 ms earlier), from a far-off start and
        // from a non-finite one: the cold solve's normals and τ to the fixed-point tolerance.
        let robot = preset("zhang2018-regular").unwrap();
        let at = |t: f64| {
            let st = crate::trajectory::state_at(&robot, t).unwrap();
            let af =
                Affine::new(&robot, TaskCoordinates::PAPER, &st.pos, &st.vel, [0.0; 3]).unwrap();
            let law = FrictionLaw::new(&robot.friction, &af.kin);
            (st, af, law)
        };
        for t in [0.05, 0.3, 0.77] {
            let (sp, afp, lawp) = at(t - 1e-3);
            let (_, prev) = coupled_tau(&afp, &sp.acc, &lawp, Coupling::Coupled).unwrap();
            let (st, af, law) = at(t);
            let (tau, cold) = coupled_tau(&af, &st.acc, &law, Coupling::Coupled).unwrap();
            let far = NormalVector::from_element(1e6);
            let nan = NormalVector::from_element(f64::NAN);
            for w in [&prev.normals, &far, &nan] {
                let (tw, fw) =
                    coupled_tau_from(&af, &st.acc, &law, Coupling::Coupled, Some(w)).unwrap();
                assert!((fw.normals - cold.normals).amax() <= 1e-11 * cold.normals.amax());
                assert!((tw - tau).amax() <= 1e-11 * tau.amax(), "{tw} vs {tau}");
            }
            let (_, fw) =
                coupled_tau_from(&af, &st.acc, &law, Coupling::Coupled, Some(&prev.normals))
                    .unwrap();
            assert!(
                fw.iterations <= cold.iterations,
                "{} > {}",
                fw.iterations,
                cold.iterations
            );
        }
    }

    #[test]
    fn sparse_product_equals_the_dense_product() {
        let k = SMatrix::<f64, 24, NF>::from_fn(|i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0);
        let mut c = SMatrix::<f64, NF, 9>::zeros();
        c[(0, 0)] = 0.3;
        c[(4, 4)] = -1.5;
        c[(9, 7)] = 0.25;
        c[(10, 7)] = -0.75;
        c[(14, 2)] = 2.0;
        assert_eq!(mul_sparse(&k, &c), k * c);
        let dense = SMatrix::<f64, NF, 9>::from_fn(|i, j| (i as f64 - 7.0) * (j as f64 + 0.5));
        assert!((mul_sparse(&k, &dense) - k * dense).amax() <= 1e-12 * (k * dense).amax());
    }
}
