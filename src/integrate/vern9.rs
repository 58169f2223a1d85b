//! Verner's "most efficient" 9(8) pair (J. H. Verner, *Numerically optimal Runge–Kutta pairs
//! with interpolants*, Numer. Algorithms 53 (2010) 383–396; the coefficients of his table
//! RKV98.IIa.Efficient.000000349.081209, <https://www.sfu.ca/~jverner/>), one step:
//! `(f, t, y, f(t, y), h) => (y(t + h) to 9th order, scaled error estimate, f(t + h, y_new))`.
//!
//! Sixteen stages (the last two at t + h; the 16th enters only the 8th-order solution) and one
//! more evaluation at the new point (its derivative starts the next step): 16 evaluations per
//! step. The error estimate is the difference of the embedded 8th-order solution, measured as in
//! [`super::dopri5`]: ‖e‖ = √(mean_i (e_i / (atol + rtol·max(|y_i|, |y_new,i|)))²), accepted
//! when ≤ 1; local extrapolation (the 9th-order solution is kept). Step-size control:
//! h_new = h·min(5, max(0.2, 0.9·‖e‖^(−1/9))), no increase right after a rejection. Order 9
//! (local error O(h¹⁰)).

// The coefficients as published (40 digits; the compiler rounds them to f64).
#![allow(clippy::excessive_precision)]

use super::dopri5::{error_scale, finite_or_reject, next_step, Rhs, Step, Tolerances};
use nalgebra::SVector;

/// Right-hand-side evaluations per step.
pub const EVALUATIONS: usize = 16;

/// The Verner 9(8) stepper with its statistics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vern9 {
    /// Tolerances.
    pub tol: Tolerances,
    /// Right-hand-side evaluations.
    pub evaluations: usize,
}

/// Stage times c_i.
const C: [f64; 16] = [
    0.0,
    0.0346200000000000,
    0.09702435063878044594828361677100617517633,
    0.1455365259581706689224254251565092627645,
    0.561000000000000,
    0.2290079115904850126662751771814700052182,
    0.5449920884095149873337248228185299947818,
    0.645000000000000,
    0.4837500000000000000000000000000000000000,
    0.0675700000000000,
    0.250000000000000,
    0.6590650618730998549405331618649220295334,
    0.820600000000000,
    0.901200000000000,
    1.00000000000000,
    1.00000000000000,
];

/// Stage coefficients a_ij, the non-zero ones of row i as (j, a_ij) (j < i).
const A: [&[(usize, f64)]; 16] = [
    &[],
    &[(0, 0.0346200000000000)],
    &[
        (0, -0.0389335438857287327017042687229284478532),
        (1, 0.1359578945245091786499878854939346230295),
    ],
    &[
        (0, 0.03638413148954266723060635628912731569111),
        (2, 0.1091523944686280016918190688673819470733),
    ],
    &[
        (0, 2.025763914393969636805657604282571047511),
        (2, -7.638023836496292020387602153091964592952),
        (3, 6.173259922102322383581944548809393545442),
    ],
    &[
        (0, 0.05112275589406060872792270881648288397197),
        (3, 0.1770823794555021537929910813839068684087),
        (4, 0.00080277624092225014536138698108025283759),
    ],
    &[
        (0, 0.1316006357975216279279871693164256985334),
        (3, -0.2957276252669636417685183174672273730699),
        (4, 0.0878137803564295237421124704053886667082),
        (5, 0.6213052975225274774321435005639430026100),
    ],
    &[
        (0, 0.07166666666666666666666666666666666666667),
        (5, 0.3305533578915319409260346730051472207728),
        (6, 0.2427799754418013924072986603281861125606),
    ],
    &[
        (0, 0.07180664062500000000000000000000000000000),
        (5, 0.3294380283228177160744825466257672816401),
        (6, 0.1165190029271822839255174533742327183599),
        (7, -0.03401367187500000000000000000000000000000),
    ],
    &[
        (0, 0.04836757646340646986611287718844085773549),
        (5, 0.03928989925676163974333190042057047002852),
        (6, 0.1054740945890344608263649267140088017604),
        (7, -0.02143865284648312665982642293830533996214),
        (8, -0.1041229174627194437759832813847147895623),
    ],
    &[
        (0, -0.02664561487201478635337289243849737340534),
        (5, 0.03333333333333333333333333333333333333333),
        (6, -0.1631072244872467239162704487554706387141),
        (7, 0.03396081684127761199487954930015522928244),
        (8, 0.1572319413814626097110769806810024118077),
        (9, 0.2152267478031879552303534778794770376960),
    ],
    &[
        (0, 0.03689009248708622334786359863227633989718),
        (5, -0.1465181576725542928653609891758501156785),
        (6, 0.2242577768172024345345469822625833796001),
        (7, 0.02294405717066072637090897902753790803034),
        (8, -0.0035850052905728761357394424889330334334),
        (9, 0.08669223316444385506869203619044453906053),
        (10, 0.4383840651968337846196219974168630120572),
    ],
    &[
        (0, -0.4866012215113340846662212357570395295088),
        (5, -6.304602650282852990657772792012007122988),
        (6, -0.281245618289472564778284183790118418111),
        (7, -2.679019236219849057687906597489223155566),
        (8, 0.518815663924157511565311164615012522024),
        (9, 1.365353187603341710683633635235238678626),
        (10, 5.885091088503946585721274891680604830712),
        (11, 2.802808786272062889819965117517532194812),
    ],
    &[
        (0, 0.4185367457753471441471025246471931649633),
        (5, 6.724547581906459363100870806514855026676),
        (6, -0.425444280164611790606983409697113064616),
        (7, 3.343279153001265577811816947557982637749),
        (8, 0.617081663117537759528421117507709784737),
        (9, -0.929966123939932833937749523988800852013),
        (10, -6.099948804751010722472962837945508844846),
        (11, -3.002206187889399044804158084895173690015),
        (12, 0.2553202529443445472336424602988558373637),
    ],
    &[
        (0, -0.779374086122884664644623040843840506343),
        (5, -13.93734253810777678786523664804936051203),
        (6, 1.252048853379357320949735183924200895136),
        (7, -14.69150040801686878191527989293072091588),
        (8, -0.494705058533141685655191992136962873577),
        (9, 2.242974909146236657906984549543692874755),
        (10, 13.36789380382864375813864978592679139881),
        (11, 14.39665048665068644512236935340272139005),
        (12, -0.7975813331776800379127866056663258667437),
        (13, 0.4409353709534277758753793068298041158235),
    ],
    &[
        (0, 2.058051337466886442151242368989994043993),
        (5, 22.35793772796803295519317565842520212899),
        (6, 0.90949810997556332745009198137971890783),
        (7, 35.89110098240264104710550686568482456493),
        (8, -3.442515027624453437985000403608480262211),
        (9, -4.865481358036368826566013387928704014496),
        (10, -18.90980381354342625688427480879773032857),
        (11, -34.26354448030451782929251177395134170515),
        (12, 1.264756521695642578827783499806516664686),
    ],
];

/// 9th-order weights b_i, the non-zero ones as (i, b_i).
const B: [(usize, f64); 9] = [
    (0, 0.01461197685842315252051541915018784713459),
    (7, -0.3915211862331339089410228267288242030810),
    (8, 0.2310932500289506415909675644868993669908),
    (9, 0.1274766769992852382560589467488989175618),
    (10, 0.2246434176204157731566981937082069688984),
    (11, 0.5684352689748512932705226972873692126743),
    (12, 0.05825871557215827200814768021863420902155),
    (13, 0.1364317403482215641609022744494239843327),
    (14, 0.03057013983082797397721005067920369646664),
];

/// Error weights: the embedded 8th-order weights minus b, the non-zero ones as (i, d_i).
const D: [(usize, f64); 10] = [
    (0, 0.005357988290444578334669665030800840430050),
    (7, 2.583020491182463963471769926039661727945),
    (8, -0.1425225315468662612826303441690357783613),
    (9, -0.01342065351268867600756328623975571429440),
    (10, 0.02867296291409493339975957974875822883630),
    (11, -2.624999655215792304429522291883350513167),
    (12, 0.2825509643291537215078618092038201722614),
    (13, -0.1364317403482215641609022744494239843327),
    (14, -0.03057013983082797397721005067920369646664),
    (15, 0.04834231373823958314376726739772871714902),
];

impl From<Tolerances> for Vern9 {
    fn from(tol: Tolerances) -> Self {
        Vern9 {
            tol,
            evaluations: 0,
        }
    }
}

/// `(y, stage derivatives k, sparse weights (j, w_j), h) => y + h Σ_j w_j k_j`: a stage's input,
/// the new solution or (from y = 0) the error estimate.
#[inline]
fn sparse<const N: usize>(
    y: &SVector<f64, N>,
    ks: &[SVector<f64, N>; 16],
    w: &[(usize, f64)],
    h: f64,
) -> SVector<f64, N> {
    let mut s = *y;
    for &(j, a) in w {
        s += ks[j] * (h * a);
    }
    s
}

impl Vern9 {
    /// A stepper with tolerances `tol` and no evaluations counted.
    pub fn new(tol: Tolerances) -> Self {
        Self::from(tol)
    }

    /// `(f, t, y = y(t), k₁ = f(t, y), h) => step` (module doc); an error of `f` (the state left
    /// the domain) is returned, and the step counts as not taken.
    pub fn step<const N: usize, E>(
        &mut self,
        f: &mut impl Rhs<N, E>,
        t: f64,
        y: &SVector<f64, N>,
        k1: &SVector<f64, N>,
        h: f64,
    ) -> Result<Step<N>, E> {
        let mut ks: [SVector<f64, N>; 16] = [*k1; 16];
        self.evaluations += EVALUATIONS;
        for i in 1..16 {
            let yi = sparse(y, &ks, A[i], h);
            ks[i] = f(t + C[i] * h, &yi)?;
        }
        let y_new = sparse(y, &ks, &B, h);
        let dy = f(t + h, &y_new)?;
        let e = sparse(&SVector::zeros(), &ks, &D, h);
        let mut sum = 0.0;
        for i in 0..N {
            sum += (e[i] / error_scale(&self.tol, y, &y_new, i)).powi(2);
        }
        Ok(Step {
            y: y_new,
            dy,
            err: finite_or_reject((sum / N as f64).sqrt()),
        })
    }

    /// `(h, error norm, rejected just before) => next step length` (module doc).
    pub fn next_h(h: f64, err: f64, after_reject: bool) -> f64 {
        next_step(h, err, after_reject, 1.0 / 9.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::Dop853;
    use nalgebra::Vector2;

    /// The tableau is consistent and has the published orders: Σ_j a_ij = c_i, the quadrature
    /// conditions Σ b_i c_i^k = 1/(k + 1) for k ≤ 8 (order 9) and Σ b̂_i c_i^k for k ≤ 7 (the
    /// embedded order 8, b̂ = b + d), the first tree conditions Σ b_i (A c^k)_i = 1/((k + 1)(k + 2))
    /// for k ≤ 7, and a 9th-order quadrature error at k = 9 (a typo in any coefficient breaks
    /// one of these or the order test below).
    #[test]
    fn tableau_is_consistent_and_of_order_nine() {
        let dense = |w: &[(usize, f64)]| {
            let mut v = [0.0; 16];
            for &(j, x) in w {
                v[j] += x;
            }
            v
        };
        let b = dense(&B);
        let d = dense(&D);
        let bh: Vec<f64> = (0..16).map(|i| b[i] + d[i]).collect();
        for i in 0..16 {
            let s: f64 = A[i].iter().map(|x| x.1).sum();
            assert!((s - C[i]).abs() < 1e-13, "row {i}: {s} vs {}", C[i]);
        }
        let quad = |w: &[f64], k: i32| -> f64 {
            (0..16).map(|i| w[i] * C[i].powi(k)).sum::<f64>() - 1.0 / (k + 1) as f64
        };
        for k in 0..=8 {
            assert!(quad(&b, k).abs() < 1e-13, "b, k = {k}: {:e}", quad(&b, k));
        }
        for k in 0..=7 {
            assert!(quad(&bh, k).abs() < 1e-13, "b̂, k = {k}: {:e}", quad(&bh, k));
        }
        assert!(quad(&b, 9).abs() > 1e-7, "order above 9?");
        assert!(quad(&bh, 8).abs() > 1e-7, "embedded order above 8?");
        for k in 0..=7 {
            let ack: Vec<f64> = (0..16)
                .map(|i| A[i].iter().map(|&(j, a)| a * C[j].powi(k)).sum())
                .collect();
            let s: f64 = (0..16).map(|i| b[i] * ack[i]).sum::<f64>();
            let want = 1.0 / ((k + 1) * (k + 2)) as f64;
            assert!((s - want).abs() < 1e-13, "b·A c^{k}: {:e}", s - want);
        }
        assert!(d.iter().sum::<f64>().abs() < 1e-13);
    }

    /// Ninth order on a nonlinear problem, y' = −y², y(0) = 1, y = 1/(1 + t): halving h divides
    /// the one-step error by ≈ 2¹⁰ (DOP853, order 8, by ≈ 2⁹), and the error estimate, that of
    /// the embedded 8th-order solution, by ≈ 2⁹.
    #[test]
    fn ninth_order_with_an_eighth_order_estimate() {
        let mut g = |_t: f64, y: &Vector2<f64>| -> Result<Vector2<f64>, ()> {
            Ok(Vector2::new(-y[0] * y[0], 0.0))
        };
        let tol = Tolerances {
            rtol: 1e-10,
            atol: 1e-12,
        };
        let mut rk = Vern9::new(tol);
        let y0 = Vector2::new(1.0, 0.0);
        let k0 = g(0.0, &y0).unwrap();
        let mut e = |h: f64, rk: &mut Vern9| {
            let s = rk.step(&mut g, 0.0, &y0, &k0, h).unwrap();
            ((s.y[0] - 1.0 / (1.0 + h)).abs(), s.err)
        };
        let (e1, est1) = e(0.2, &mut rk);
        let (e2, est2) = e(0.1, &mut rk);
        let (ratio, est_ratio) = (e1 / e2, est1 / est2);
        eprintln!("vern9 one-step error ratio {ratio}, estimate ratio {est_ratio}");
        assert!(ratio > 700.0 && ratio < 1500.0, "{ratio}");
        assert!(est_ratio > 350.0 && est_ratio < 700.0, "{est_ratio}");
        assert_eq!(rk.evaluations, 32);
    }

    /// `(one step (t, y, f(t, y), h) => step, step rule, f, y₀) => (y₀ component at t = 10 s,
    /// accepted steps)`: an adaptive run from h = 0.01 s.
    fn adaptive(
        step: &mut OneStep,
        next: fn(f64, f64, bool) -> f64,
        f: Rhs,
        y0: Vector2<f64>,
    ) -> (f64, usize) {
        let (mut t, mut y, mut k) = (0.0, y0, f(0.0, &y0).unwrap());
        let (mut h, mut rejected, mut steps) = (1e-2f64, false, 0);
        while t < 10.0 {
            let hh = h.min(10.0 - t);
            let s = step(t, &y, &k, hh);
            rejected = if s.err <= 1.0 {
                (t, y, k, steps) = (t + hh, s.y, s.dy, steps + 1);
                h = next(hh, s.err, rejected);
                false
            } else {
                h = next(hh, s.err, true);
                true
            };
        }
        (y[0], steps)
    }

    type Rhs = fn(f64, &Vector2<f64>) -> Result<Vector2<f64>, ()>;
    /// One step `(t, y, f(t, y), h) => step` of a stepper under test.
    type OneStep<'a> = dyn FnMut(f64, &Vector2<f64>, &Vector2<f64>, f64) -> Step<2> + 'a;

    /// Adaptive runs of y'' = −y and of y' = −y² agree with the exact solutions and with DOP853 to
    /// the tolerance, in fewer steps.
    #[test]
    fn adaptive_runs_agree_with_dop853_and_the_exact_solution() {
        let tol = Tolerances {
            rtol: 1e-10,
            atol: 1e-12,
        };
        let osc: Rhs = |_t, y| Ok(Vector2::new(y[1], -y[0]));
        let quad: Rhs = |_t, y| Ok(Vector2::new(-y[0] * y[0], 0.0));
        for (f, y0, exact) in [
            (osc, Vector2::new(1.0, 0.0), 10f64.cos()),
            (quad, Vector2::new(1.0, 0.0), 1.0 / 11.0),
        ] {
            let (mut v9, mut d8) = (Vern9::new(tol), Dop853::new(tol));
            let mut g = f;
            let run9 = adaptive(
                &mut |t, y, k, h| v9.step(&mut g, t, y, k, h).unwrap(),
                Vern9::next_h,
                f,
                y0,
            );
            let run8 = adaptive(
                &mut |t, y, k, h| d8.step(&mut g, t, y, k, h).unwrap(),
                Dop853::next_h,
                f,
                y0,
            );
            eprintln!("vern9 {run9:?}, dop853 {run8:?}, exact {exact}");
            assert!((run9.0 - exact).abs() < 1e-8, "{}", run9.0 - exact);
            assert!((run9.0 - run8.0).abs() < 1e-8, "{}", run9.0 - run8.0);
            assert!(run9.1 < run8.1, "{} vs {} steps", run9.1, run8.1);
        }
    }
}
