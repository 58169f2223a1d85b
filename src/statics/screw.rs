//! Screws in Plücker form (paper §1 eq. 1; docs/model.md §4): twists, wrenches, the reciprocal
//! product, transport between reference points, and the reciprocal (null) space of a set of
//! screws by SVD.
//!
//! Conventions (fixed-frame components throughout, SI):
//! - A **twist** is `(ω; v)`: ω the angular velocity (rad/s) and v the velocity (m/s) of the
//!   body point instantaneously at the *reference point*. A rotation about a unit axis `a`
//!   through a point `p` has v = ω × (ref − p) = p' × ω with p' = p − ref, which is the
//!   paper's `(s; r × s)` of eq. (1).
//! - A **wrench** is `(f; m)`: f the force (N) and m its moment about the reference point
//!   (N·m). A force `f` on a line through `p` has m = (p − ref) × f.
//! - The **reciprocal product** of a wrench and a twist referred to the same point is their
//!   power f·v + m·ω (W); it does not depend on the reference point.
//!
//! In `statics` every screw is referred to O2 (the platform's geometric centre) unless stated.
//!
//! Non-dimensionalisation (docs/model.md §4): with the characteristic length L_c
//! ([`crate::model::Geometry::characteristic_length`]) a twist becomes (ω; v/L_c) and a
//! wrench (f; m/L_c), both in "per second" / newtons, so that ranks, singular values and
//! thresholds do not mix m and rad or N and N·m. The non-dimensional reciprocal product is the
//! power divided by L_c.

use nalgebra::{SMatrix, SVector, Vector3};

/// Relative rank threshold: a singular value σ_i counts as zero when σ_i ≤ `RANK_RTOL`·σ_max
/// (σ of the non-dimensional screw matrix, module doc). Structural rank deficiencies of the
/// 3-RPS family come out at σ/σ_max ≈ 1e-16; regular poses of the presets are above 1e-3.
pub const RANK_RTOL: f64 = 1e-9;

/// Iteration cap of the SVD (nalgebra `try_new`); a non-converging SVD gives `None`.
const SVD_MAX_ITER: usize = 1000;

/// A six-vector in Plücker coordinates, non-dimensional form (module doc).
pub type Screw6 = SVector<f64, 6>;

/// A twist (ω; v) referred to a stated point (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Twist {
    /// Angular velocity ω, rad/s.
    pub w: Vector3<f64>,
    /// Velocity of the body point at the reference point, m/s.
    pub v: Vector3<f64>,
}

/// A wrench (f; m) referred to a stated point (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wrench {
    /// Force f, N.
    pub f: Vector3<f64>,
    /// Moment about the reference point, N·m.
    pub m: Vector3<f64>,
}

impl Twist {
    /// `(axis, p, ref) => ξ`: unit-rate rotation about `axis` through point `p`, referred to
    /// `reference` (all m, fixed frame): ξ = (a; a × (ref − p)).
    pub fn rotation(axis: Vector3<f64>, point: Vector3<f64>, reference: Vector3<f64>) -> Self {
        Twist {
            w: axis,
            v: axis.cross(&(reference - point)),
        }
    }

    /// `dir => ξ`: translation with velocity `dir` (m/s): ξ = (0; dir), any reference.
    pub fn translation(dir: Vector3<f64>) -> Self {
        Twist {
            w: Vector3::zeros(),
            v: dir,
        }
    }

    /// `(ξ at from) => ξ at to`: v_to = v_from + ω × (to − from) (points in m).
    pub fn transport(&self, from: Vector3<f64>, to: Vector3<f64>) -> Self {
        Twist {
            w: self.w,
            v: self.v + self.w.cross(&(to - from)),
        }
    }

    /// `(ξ, L_c) => (ω; v/L_c)`: the non-dimensional six-vector (module doc).
    pub fn to_nd(&self, lc: f64) -> Screw6 {
        Screw6::new(
            self.w.x,
            self.w.y,
            self.w.z,
            self.v.x / lc,
            self.v.y / lc,
            self.v.z / lc,
        )
    }

    /// `((ω; v/L_c), L_c) => ξ`: inverse of [`Twist::to_nd`].
    pub fn from_nd(s: &Screw6, lc: f64) -> Self {
        Twist {
            w: Vector3::new(s[0], s[1], s[2]),
            v: Vector3::new(s[3], s[4], s[5]) * lc,
        }
    }

    /// Euclidean norm of the non-dimensional form, 1/s: √(|ω|² + |v/L_c|²).
    pub fn nd_norm(&self, lc: f64) -> f64 {
        self.to_nd(lc).norm()
    }

    /// The row r with r·[`Wrench::to_nd`] = (reciprocal product)/L_c: r = (v/L_c; ω).
    pub fn reciprocal_row(&self, lc: f64) -> Screw6 {
        Screw6::new(
            self.v.x / lc,
            self.v.y / lc,
            self.v.z / lc,
            self.w.x,
            self.w.y,
            self.w.z,
        )
    }

    /// `ξ (at ref) => (axis direction, point, pitch)`: the screw axis of a twist with ω ≠ 0:
    /// direction ω/|ω|, the axis point nearest the reference ref + ω × v/|ω|² (returned
    /// relative to the reference, m), pitch h = ω·v/|ω|² (m/rad). `None` for a pure translation
    /// (|ω| ≤ `RANK_RTOL`·|v|/L_c, or both zero).
    pub fn axis(&self, lc: f64) -> Option<(Vector3<f64>, Vector3<f64>, f64)> {
        let w2 = self.w.norm_squared();
        let wn = w2.sqrt();
        if wn == 0.0 || wn <= RANK_RTOL * self.v.norm() / lc {
            return None;
        }
        Some((
            self.w / wn,
            self.w.cross(&self.v) / w2,
            self.w.dot(&self.v) / w2,
        ))
    }
}

impl Wrench {
    /// `(dir, p, ref) => W`: force `dir` (N) on the line through `p`, referred to `reference`:
    /// W = (f; (p − ref) × f).
    pub fn force(dir: Vector3<f64>, point: Vector3<f64>, reference: Vector3<f64>) -> Self {
        Wrench {
            f: dir,
            m: (point - reference).cross(&dir),
        }
    }

    /// `m => W`: a pure couple (N·m), any reference.
    pub fn couple(m: Vector3<f64>) -> Self {
        Wrench {
            f: Vector3::zeros(),
            m,
        }
    }

    /// `(W at from) => W at to`: m_to = m_from + (from − to) × f (points in m).
    pub fn transport(&self, from: Vector3<f64>, to: Vector3<f64>) -> Self {
        Wrench {
            f: self.f,
            m: self.m + (from - to).cross(&self.f),
        }
    }

    /// `(W, L_c) => (f; m/L_c)`: the non-dimensional six-vector (module doc), N.
    pub fn to_nd(&self, lc: f64) -> Screw6 {
        Screw6::new(
            self.f.x,
            self.f.y,
            self.f.z,
            self.m.x / lc,
            self.m.y / lc,
            self.m.z / lc,
        )
    }

    /// `((f; m/L_c), L_c) => W`: inverse of [`Wrench::to_nd`].
    pub fn from_nd(s: &Screw6, lc: f64) -> Self {
        Wrench {
            f: Vector3::new(s[0], s[1], s[2]),
            m: Vector3::new(s[3], s[4], s[5]) * lc,
        }
    }

    /// Euclidean norm of the non-dimensional form, N: √(|f|² + |m/L_c|²).
    pub fn nd_norm(&self, lc: f64) -> f64 {
        self.to_nd(lc).norm()
    }

    /// The row r with r·[`Twist::to_nd`] = (reciprocal product)/L_c: r = (m/L_c; f).
    pub fn reciprocal_row(&self, lc: f64) -> Screw6 {
        Screw6::new(
            self.m.x / lc,
            self.m.y / lc,
            self.m.z / lc,
            self.f.x,
            self.f.y,
            self.f.z,
        )
    }

    /// Sum of two wrenches at the same reference point.
    pub fn add(&self, o: &Wrench) -> Wrench {
        Wrench {
            f: self.f + o.f,
            m: self.m + o.m,
        }
    }

    /// The wrench scaled by `k`.
    pub fn scale(&self, k: f64) -> Wrench {
        Wrench {
            f: self.f * k,
            m: self.m * k,
        }
    }
}

/// `(W, ξ) => f·v + m·ω`: the reciprocal product (power, W) of a wrench and a twist referred
/// to the same point. Zero means the wrench does no work on the twist.
pub fn reciprocal(w: &Wrench, t: &Twist) -> f64 {
    w.f.dot(&t.v) + w.m.dot(&t.w)
}

/// The null space of a set of at most six-dimensional rows, from an SVD: rank, singular values
/// and an orthonormal basis of {x : A x = 0}. Fixed size, no heap allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NullSpace {
    /// Rank of A: the number of singular values above `RANK_RTOL`·σ_max.
    pub rank: usize,
    /// The singular values of A, descending; only the first `min(rows, 6)` are meaningful (the
    /// rest are 0, from padding). Units of the rows.
    pub singular_values: [f64; 6],
    /// Number of meaningful singular values, min(rows, 6).
    pub count: usize,
    /// Orthonormal basis of the null space in its first `6 − rank` entries.
    basis: [Screw6; 6],
}

impl NullSpace {
    /// The basis vectors of the null space (6 − rank of them), unit Euclidean norm.
    pub fn basis(&self) -> &[Screw6] {
        &self.basis[..6 - self.rank]
    }

    /// Dimension of the null space, 6 − rank.
    pub fn dim(&self) -> usize {
        6 - self.rank
    }

    /// The meaningful singular values, descending.
    pub fn values(&self) -> &[f64] {
        &self.singular_values[..self.count]
    }

    /// σ_min/σ_max over the meaningful singular values (0 when σ_max = 0 or no rows).
    pub fn ratio(&self) -> f64 {
        let v = self.values();
        match (v.first(), v.last()) {
            (Some(&a), Some(&b)) if a > 0.0 => b / a,
            _ => 0.0,
        }
    }
}

/// `rows => NullSpace`: rank, singular values and null space of the matrix with the given rows
/// (each a six-vector). More than six rows are first reduced to a 6 × 6 R by QR (same singular
/// values and null space). Threshold: σ ≤ `RANK_RTOL`·σ_max is zero. `None` when a row is not
/// finite or the SVD does not converge.
pub fn null_space(rows: &[Screw6]) -> Option<NullSpace> {
    if rows.iter().any(|r| r.iter().any(|x| !x.is_finite())) {
        return None;
    }
    let mut a = SMatrix::<f64, 6, 6>::zeros();
    if rows.len() <= 6 {
        for (i, r) in rows.iter().enumerate() {
            a.set_row(i, &r.transpose());
        }
    } else {
        let mut d = nalgebra::DMatrix::<f64>::zeros(rows.len(), 6);
        for (i, r) in rows.iter().enumerate() {
            for j in 0..6 {
                d[(i, j)] = r[j];
            }
        }
        let r = d.qr().r();
        for i in 0..6 {
            for j in 0..6 {
                a[(i, j)] = r[(i, j)];
            }
        }
    }
    let count = rows.len().min(6);
    let svd = nalgebra::linalg::SVD::try_new(a, false, true, f64::EPSILON, SVD_MAX_ITER)?;
    let vt = svd.v_t?;
    let mut sv = [0.0; 6];
    for (i, s) in sv.iter_mut().enumerate() {
        *s = svd.singular_values[i];
    }
    let smax = sv[0];
    let rank = if smax == 0.0 {
        0
    } else {
        sv.iter().filter(|&&s| s > RANK_RTOL * smax).count()
    };
    let mut basis = [Screw6::zeros(); 6];
    for (k, b) in basis.iter_mut().enumerate().take(6 - rank) {
        *b = vt.row(rank + k).transpose();
    }
    Some(NullSpace {
        rank,
        singular_values: sv,
        count,
        basis,
    })
}

/// `(twists, L_c) => (wrenches, NullSpace)`: a basis of the wrenches reciprocal to every given
/// twist (each does no work on any of them), from the null space of the rows
/// [`Twist::reciprocal_row`]; basis vectors have unit non-dimensional norm. `None` on
/// non-finite input.
pub fn reciprocal_wrenches(twists: &[Twist], lc: f64) -> Option<(Vec<Wrench>, NullSpace)> {
    let rows: Vec<Screw6> = twists.iter().map(|t| t.reciprocal_row(lc)).collect();
    let ns = null_space(&rows)?;
    let w = ns.basis().iter().map(|b| Wrench::from_nd(b, lc)).collect();
    Some((w, ns))
}

/// `(wrenches, L_c) => (twists, NullSpace)`: a basis of the twists on which none of the given
/// wrenches does work (the freedoms they leave), from the null space of the rows
/// [`Wrench::reciprocal_row`]; basis vectors have unit non-dimensional norm. `None` on
/// non-finite input.
pub fn reciprocal_twists(wrenches: &[Wrench], lc: f64) -> Option<(Vec<Twist>, NullSpace)> {
    let rows: Vec<Screw6> = wrenches.iter().map(|w| w.reciprocal_row(lc)).collect();
    let ns = null_space(&rows)?;
    let t = ns.basis().iter().map(|b| Twist::from_nd(b, lc)).collect();
    Some((t, ns))
}

/// `(screws as nd six-vectors) => NullSpace` of their span: the rank and singular values of
/// the matrix whose rows are the given non-dimensional screws (e.g. [`Wrench::to_nd`]).
pub fn span(screws: &[Screw6]) -> Option<NullSpace> {
    null_space(screws)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }

    #[test]
    fn reciprocal_product_is_power_and_point_independent() {
        // Rotation about y through p; force along x at q: power = f · (ω × (q − p)).
        let p = v(0.3, -0.2, 0.5);
        let q = v(-0.1, 0.4, 0.9);
        let o = v(0.05, 0.07, -0.02);
        let o2 = v(1.0, -2.0, 0.5);
        let t = Twist::rotation(v(0.0, 1.0, 0.0), p, o);
        let w = Wrench::force(v(2.0, 0.0, -1.0), q, o);
        let direct = v(2.0, 0.0, -1.0).dot(&v(0.0, 1.0, 0.0).cross(&(q - p)));
        assert!((reciprocal(&w, &t) - direct).abs() < 1e-14);
        let t2 = t.transport(o, o2);
        let w2 = w.transport(o, o2);
        assert!((reciprocal(&w2, &t2) - direct).abs() < 1e-14);
        // Transport round trip.
        let back = t2.transport(o2, o);
        assert!((back.v - t.v).norm() < 1e-15);
        // Transported twist: velocity of the point at o2 equals ω × (o2 − p).
        assert!((t2.v - v(0.0, 1.0, 0.0).cross(&(o2 - p))).norm() < 1e-15);
        // nd rows give power / L_c.
        let lc = 0.17;
        assert!((t.reciprocal_row(lc).dot(&w.to_nd(lc)) - direct / lc).abs() < 1e-13);
        assert!((w.reciprocal_row(lc).dot(&t.to_nd(lc)) - direct / lc).abs() < 1e-13);
    }

    #[test]
    fn null_space_of_spherical_joint_is_forces_through_centre() {
        // Three rotations through c: reciprocal wrenches are forces through c (3-D).
        let c = v(0.2, 0.3, -0.4);
        let o = Vector3::zeros();
        let ts = [
            Twist::rotation(Vector3::x(), c, o),
            Twist::rotation(Vector3::y(), c, o),
            Twist::rotation(Vector3::z(), c, o),
        ];
        let (ws, ns) = reciprocal_wrenches(&ts, 0.5).unwrap();
        assert_eq!(ns.rank, 3);
        assert_eq!(ws.len(), 3);
        for w in &ws {
            // Moment about c vanishes.
            assert!(w.transport(o, c).m.norm() < 1e-12);
            for t in &ts {
                assert!(reciprocal(w, t).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn axis_of_a_screw() {
        let p = v(0.1, 0.2, 0.3);
        let a = v(1.0, 2.0, 2.0) / 3.0;
        let h = 0.05;
        let mut t = Twist::rotation(a, p, Vector3::zeros());
        t.v += h * a;
        let (dir, point, pitch) = t.axis(0.2).unwrap();
        assert!((dir - a).norm() < 1e-14);
        assert!((pitch - h).abs() < 1e-14);
        // point lies on the axis through p along a
        let off = point - p;
        assert!((off - a * a.dot(&off)).norm() < 1e-14);
        assert!(Twist::translation(Vector3::x()).axis(0.2).is_none());
    }

    #[test]
    fn rank_of_many_rows_via_qr() {
        // 8 rows spanning a 4-D space.
        let base: [Screw6; 4] = [
            Screw6::new(1.0, 0.0, 0.0, 0.0, 2.0, 0.0),
            Screw6::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
            Screw6::new(0.0, 0.0, 3.0, 1.0, 0.0, 0.0),
            Screw6::new(1.0, 1.0, 1.0, 1.0, 1.0, 1.0),
        ];
        let mut rows = base.to_vec();
        rows.push(base[0] + base[1]);
        rows.push(base[2] * 2.0 - base[3]);
        rows.push(base[1] - base[3] * 0.5);
        rows.push(base[0] * 3.0);
        let ns = null_space(&rows).unwrap();
        assert_eq!(ns.rank, 4);
        for b in ns.basis() {
            for r in &rows {
                assert!(r.dot(b).abs() < 1e-12);
            }
        }
        // Non-finite input is refused, not a panic or a hang.
        rows[0][0] = f64::NAN;
        assert!(null_space(&rows).is_none());
        assert!(null_space(&rows[..3]).is_none());
        // No rows: everything is free.
        assert_eq!(null_space(&[]).unwrap().dim(), 6);
    }
}
