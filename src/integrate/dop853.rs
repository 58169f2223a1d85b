//! The Dormand–Prince 8(5,3) pair DOP853 (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.10,
//! the coefficients of their code `dop853`), one step:
//! `(f, t, y, f(t, y), h) => (y(t + h) to 8th order, scaled error estimate, f(t + h, y_new))`.
//!
//! Twelve stages, the last at t + h, and one more evaluation at the new point (its derivative
//! starts the next step): 12 evaluations per step. The error estimate combines the embedded
//! 5th- and 3rd-order differences e₅, e₃ (each scaled by atol + rtol·max(|y_i|, |y_new,i|)) as
//! in `dop853`: ‖e‖ = ‖e₅‖² / √(n (‖e₅‖² + 0.01 ‖e₃‖²)); a step is accepted when ‖e‖ ≤ 1.
//! Step-size control: h_new = h·min(5, max(0.2, 0.9·‖e‖^(−1/8))), no increase right after a
//! rejection. Order 8 (local error O(h⁹)).

// The coefficients as published (30 digits; the compiler rounds them to f64).
#![allow(clippy::excessive_precision)]

use super::dopri5::{
    combine, error_scale, finite_or_reject, initial_step, next_step, Step, Tolerances,
};
use nalgebra::SVector;

/// The DOP853 stepper with its statistics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dop853 {
    /// Tolerances.
    pub tol: Tolerances,
    /// Right-hand-side evaluations.
    pub evaluations: usize,
}

/// Stage times c_i.
const C: [f64; 12] = [
    0.0,
    0.526001519587677318785587544488e-1,
    0.789002279381515978178381316732e-1,
    0.118350341907227396726757197510,
    0.281649658092772603273242802490,
    0.333333333333333333333333333333,
    0.25,
    0.307692307692307692307692307692,
    0.651282051282051282051282051282,
    0.6,
    0.857142857142857142857142857142,
    1.0,
];

/// Stage coefficients a_ij (row i: j < i).
const A: [&[f64]; 12] = [
    &[],
    &[5.26001519587677318785587544488e-2],
    &[
        1.97250569845378994544595329183e-2,
        5.91751709536136983633785987549e-2,
    ],
    &[
        2.95875854768068491816892993775e-2,
        0.0,
        8.87627564304205475450678981324e-2,
    ],
    &[
        2.41365134159266685502369798665e-1,
        0.0,
        -8.84549479328286085344864962717e-1,
        9.24834003261792003115737966543e-1,
    ],
    &[
        3.7037037037037037037037037037e-2,
        0.0,
        0.0,
        1.70828608729473871279604482173e-1,
        1.25467687566822425016691814123e-1,
    ],
    &[
        3.7109375e-2,
        0.0,
        0.0,
        1.70252211019544039314978060272e-1,
        6.02165389804559606850219397283e-2,
        -1.7578125e-2,
    ],
    &[
        3.70920001185047927108779319836e-2,
        0.0,
        0.0,
        1.70383925712239993810214054705e-1,
        1.07262030446373284651809199168e-1,
        -1.53194377486244017527936158236e-2,
        8.27378916381402288758473766002e-3,
    ],
    &[
        6.24110958716075717114429577812e-1,
        0.0,
        0.0,
        -3.36089262944694129406857109825,
        -8.68219346841726006818189891453e-1,
        2.75920996994467083049415600797e1,
        2.01540675504778934086186788979e1,
        -4.34898841810699588477366255144e1,
    ],
    &[
        4.77662536438264365890433908527e-1,
        0.0,
        0.0,
        -2.48811461997166764192642586468,
        -5.90290826836842996371446475743e-1,
        2.12300514481811942347288949897e1,
        1.52792336328824235832596922938e1,
        -3.32882109689848629194453265587e1,
        -2.03312017085086261358222928593e-2,
    ],
    &[
        -9.3714243008598732571704021658e-1,
        0.0,
        0.0,
        5.18637242884406370830023853209,
        1.09143734899672957818500254654,
        -8.14978701074692612513997267357,
        -1.85200656599969598641566180701e1,
        2.27394870993505042818970056734e1,
        2.49360555267965238987089396762,
        -3.0467644718982195003823669022,
    ],
    &[
        2.27331014751653820792359768449,
        0.0,
        0.0,
        -1.05344954667372501984066689879e1,
        -2.00087205822486249909675718444,
        -1.79589318631187989172765950534e1,
        2.79488845294199600508499808837e1,
        -2.85899827713502369474065508674,
        -8.87285693353062954433549289258,
        1.23605671757943030647266201528e1,
        6.43392746015763530355970484046e-1,
    ],
];

/// 8th-order weights b_i.
const B: [f64; 12] = [
    5.42937341165687622380535766363e-2,
    0.0,
    0.0,
    0.0,
    0.0,
    4.45031289275240888144113950566,
    1.89151789931450038304281599044,
    -5.8012039600105847814672114227,
    3.1116436695781989440891606237e-1,
    -1.52160949662516078556178806805e-1,
    2.01365400804030348374776537501e-1,
    4.47106157277725905176885569043e-2,
];

/// The 5th-order error weights (8th − embedded 5th).
const E5: [f64; 12] = [
    0.1312004499419488073250102996e-1,
    0.0,
    0.0,
    0.0,
    0.0,
    -0.1225156446376204440720569753e1,
    -0.4957589496572501915214079952,
    0.1664377182454986536961530415e1,
    -0.3503288487499736816886487290,
    0.3341791187130174790297318841,
    0.8192320648511571246570742613e-1,
    -0.2235530786388629525884427845e-1,
];

/// The 3rd-order error weights: b minus the embedded 3rd-order weights (non-zero at 0, 8, 11).
const BHH: [(usize, f64); 3] = [
    (0, 0.244094488188976377952755905512),
    (8, 0.733846688281611857341361741547),
    (11, 0.220588235294117647058823529412e-1),
];

impl Dop853 {
    /// A stepper with tolerances `tol`.
    pub fn new(tol: Tolerances) -> Self {
        Dop853 {
            tol,
            evaluations: 0,
        }
    }

    /// `(f, t, y, f(t, y), h) => step` (module doc). `f` may fail (the state left the domain):
    /// its error is returned and the step counts as not taken.
    pub fn step<const N: usize, E, F>(
        &mut self,
        f: &mut F,
        t: f64,
        y: &SVector<f64, N>,
        k1: &SVector<f64, N>,
        h: f64,
    ) -> Result<Step<N>, E>
    where
        F: FnMut(f64, &SVector<f64, N>) -> Result<SVector<f64, N>, E>,
    {
        let comb = |ks: &[SVector<f64, N>], a: &[f64]| combine(y, ks, a, h);
        let mut ks: [SVector<f64, N>; 12] = [*k1; 12];
        self.evaluations += 12;
        for i in 1..12 {
            let yi = comb(&ks[..i], A[i]);
            ks[i] = f(t + C[i] * h, &yi)?;
        }
        let y_new = comb(&ks, &B);
        let dy = f(t + h, &y_new)?;
        let (mut e5, mut e3) = (SVector::<f64, N>::zeros(), SVector::<f64, N>::zeros());
        for (i, k) in ks.iter().enumerate() {
            if E5[i] != 0.0 {
                e5 += k * E5[i];
            }
            if B[i] != 0.0 {
                e3 += k * B[i];
            }
        }
        for &(i, b) in &BHH {
            e3 -= ks[i] * b;
        }
        let (mut s5, mut s3) = (0.0, 0.0);
        for i in 0..N {
            let sc = error_scale(&self.tol, y, &y_new, i);
            s5 += (e5[i] / sc).powi(2);
            s3 += (e3[i] / sc).powi(2);
        }
        let norm = if s5 == 0.0 && s3 == 0.0 {
            0.0
        } else {
            h.abs() * s5 / (N as f64 * (s5 + 0.01 * s3)).sqrt()
        };
        Ok(Step {
            y: y_new,
            dy,
            err: finite_or_reject(norm),
        })
    }

    /// `(h, error norm, rejected just before) => next step length` (module doc).
    pub fn next_h(h: f64, err: f64, after_reject: bool) -> f64 {
        next_step(h, err, after_reject, 1.0 / 8.0)
    }

    /// `(y₀, f(t₀, y₀), h_max) => initial step` ([`initial_step`]).
    pub fn initial_h<const N: usize>(
        &self,
        y: &SVector<f64, N>,
        dy: &SVector<f64, N>,
        h_max: f64,
    ) -> f64 {
        initial_step(&self.tol, y, dy, h_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    /// The tableau is consistent: Σ_j a_ij = c_i, Σ b_i = 1, Σ e₅ = 0 (a typo in any
    /// coefficient breaks one of these or the order below).
    #[test]
    fn tableau_is_consistent() {
        for i in 0..12 {
            let s: f64 = A[i].iter().sum();
            assert!((s - C[i]).abs() < 1e-14, "row {i}: {s} vs {}", C[i]);
        }
        assert!((B.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        assert!(E5.iter().sum::<f64>().abs() < 1e-14);
        let b3: f64 = B.iter().sum::<f64>() - BHH.iter().map(|x| x.1).sum::<f64>();
        assert!(b3.abs() < 1e-14, "{b3}");
    }

    /// Harmonic oscillator y'' = −y over 10 s with adaptive steps: global error near the
    /// tolerance in fewer than 200 steps; eighth order: halving h divides the one-step error by
    /// ≈ 2⁹ = 512.
    #[test]
    fn oscillator_accuracy_and_order() {
        let mut f = |_t: f64, y: &Vector2<f64>| -> Result<Vector2<f64>, ()> {
            Ok(Vector2::new(y[1], -y[0]))
        };
        let tol = Tolerances {
            rtol: 1e-10,
            atol: 1e-12,
        };
        let mut rk = Dop853::new(tol);
        let (mut t, mut y) = (0.0, Vector2::new(1.0, 0.0));
        let mut k = f(t, &y).unwrap();
        let mut h = rk.initial_h(&y, &k, 1.0);
        let mut rejected = false;
        let mut steps = 0;
        while t < 10.0 {
            let hh = h.min(10.0 - t);
            let s = rk.step(&mut f, t, &y, &k, hh).unwrap();
            if s.err <= 1.0 {
                t += hh;
                y = s.y;
                k = s.dy;
                h = Dop853::next_h(hh, s.err, rejected);
                rejected = false;
                steps += 1;
            } else {
                h = Dop853::next_h(hh, s.err, true);
                rejected = true;
            }
        }
        assert!((y[0] - 10f64.cos()).abs() < 1e-8, "{}", y[0] - 10f64.cos());
        assert!(steps < 200, "{steps}");
        // Order on a nonlinear problem (the oscillator's linear error cancels beyond order 8):
        // y' = −y², y(0) = 1, y = 1/(1 + t).
        let mut g = |_t: f64, y: &Vector2<f64>| -> Result<Vector2<f64>, ()> {
            Ok(Vector2::new(-y[0] * y[0], 0.0))
        };
        let y0 = Vector2::new(1.0, 0.0);
        let k0 = g(0.0, &y0).unwrap();
        let mut e = |h: f64, rk: &mut Dop853| {
            let s = rk.step(&mut g, 0.0, &y0, &k0, h).unwrap();
            (s.y[0] - 1.0 / (1.0 + h)).abs()
        };
        let e1 = e(0.2, &mut rk);
        let e2 = e(0.1, &mut rk);
        let ratio = e1 / e2;
        eprintln!("dop853 one-step error ratio {ratio}");
        // 2⁹ asymptotically; 278 at these h (1/(1 + t) has radius 1): far above the 2⁶ of a
        // 5th-order method, which a wrong coefficient would leave at most.
        assert!(ratio > 200.0 && ratio < 700.0, "{ratio}");
    }
}
