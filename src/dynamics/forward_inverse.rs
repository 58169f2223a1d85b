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
use crate::friction::coupled::{Failure, FixedPoint, LinearResponse, Response};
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

/// `(affine data, Ẍ, law, coupling) => (τ (N), fixed point)` (module doc). Errors: the
/// friction problem has no solution (jamming) or none was found.
pub fn coupled_tau(
    af: &Affine,
    acc: &Vector3<f64>,
    law: &FrictionLaw,
    coupling: Coupling,
) -> Result<(Vector3<f64>, FixedPoint), Failure> {
    let fv: LoadVector = load_vector(&law.viscous);
    let z_ideal = af.z_b + af.z_a * acc;
    let y: Response = af.z_f * coulomb_matrix(law);
    let resp = LinearResponse {
        z0: z_ideal + af.z_f * fv,
        y,
    };
    let fp = match coupling {
        Coupling::OnePass => resp.one_pass(&z_ideal),
        Coupling::Coupled => resp.solve()?,
    };
    let loads = law.loads(&Normals::from_array(&fp.normals.into()));
    Ok((af.tau(acc, &load_vector(&loads)), fp))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::solve::solve_sample;
    use crate::kinematics::TaskCoordinates;
    use crate::model::presets::preset;

    #[test]
    fn equals_the_dense_inverse_model() {
        // Coupled and one-pass τ and normals on the affine data = the dense sample's.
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
                let n = crate::friction::coupled::NormalVector::from(d.normals.to_array());
                assert!((fp.normals - n).amax() <= 1e-9 * n.amax());
            }
        }
    }
}
