//! The 1-DOF stick–slip case against its analytic solution (docs/model.md §11), built from the
//! forward model's integrator and event location ([`rps3::integrate`], the event bracket of
//! [`rps3::dynamics::forward_run::EVENT_TOL`]) and its stick/slip rule
//! ([`rps3::friction::stiction_search`]: a joint arriving at zero speed sticks while the
//! friction needed stays within (1 − STICK_MARGIN)·F_s, a stuck one breaks away when the needed
//! friction reaches F_s and slips the way it accelerates; switching functions v·d and
//! F_s − |needed|):
//! mass 1 kg dragged by a spring k = 2 N/m whose end moves at 0.1 m/s, F_s = 1.5 N, F_c = 1 N,
//! no viscous friction. First breakaway at 7.5 s; then (each slip starts from the same state)
//! slip 2.611259 s, stick 5.000000 s, period 7.611259 s, peak speed 0.467423 m/s.
//!
//! Analytic: while slipping, the stretch s = v t − x obeys s̈ = −(k s − F_c)/m: it oscillates
//! about F_c/k = 0.5 m with ω = √(k/m), from s = F_s/k = 0.75 m with ṡ = v, and the slip ends
//! when ẋ = 0 (ṡ = v again) at s = 0.25 m by symmetry; sticking lasts until k s = F_s again,
//! (0.75 − 0.25)/v = 5 s. Slip time 2(π − atan(ω·0.25/v))/ω, peak speed v + ω·A with
//! A = √(0.25² + (v/ω)²).

use nalgebra::Vector2;
use rps3::dynamics::forward_run::EVENT_TOL;
use rps3::friction::stiction_search::STICK_MARGIN;
use rps3::integrate::{event, Dopri5, Tolerances};

const M: f64 = 1.0;
const K: f64 = 2.0;
const V: f64 = 0.1;
const FS: f64 = 1.5;
const FC: f64 = 1.0;

#[derive(Clone, Copy, PartialEq, Debug)]
enum Mode {
    Stick,
    Slip(f64),
}

/// State (x, ẋ) with time as the independent variable.
fn rhs(mode: Mode, t: f64, y: &Vector2<f64>) -> Vector2<f64> {
    match mode {
        Mode::Stick => Vector2::zeros(),
        Mode::Slip(s) => Vector2::new(y[1], (K * (V * t - y[0]) - FC * s) / M),
    }
}

/// Switching function: sliding speed along the direction (slip), cone margin (stick).
fn switching(mode: Mode, t: f64, y: &Vector2<f64>) -> f64 {
    match mode {
        Mode::Stick => FS - (K * (V * t - y[0])).abs(),
        Mode::Slip(s) => s * y[1],
    }
}

/// At a stop: stick if the friction needed to hold, the spring force, is within
/// (1 − STICK_MARGIN)·F_s (the rule of a joint arriving from sliding); else slide the way the
/// spring pulls (the direction of the acceleration).
fn decide(t: f64, y: &Vector2<f64>) -> Mode {
    let needed = K * (V * t - y[0]);
    if needed.abs() <= (1.0 - STICK_MARGIN) * FS {
        Mode::Stick
    } else {
        Mode::Slip(needed.signum())
    }
}

#[test]
fn stick_slip_limit_cycle_matches_the_analytic_solution() {
    let mut rk = Dopri5::new(Tolerances {
        rtol: 1e-12,
        atol: 1e-14,
    });
    let (mut t, mut y) = (0.0, Vector2::new(0.0, 0.0));
    let mut mode = decide(t, &y);
    assert_eq!(mode, Mode::Stick);
    let mut events: Vec<(f64, Mode)> = Vec::new();
    let mut peak = 0.0f64;
    let mut h: f64 = 1e-3;
    let t_end = 40.0;
    while t < t_end && events.len() < 12 {
        let hh = h.min(t_end - t);
        let k1 = rhs(mode, t, &y);
        let mut f =
            |tt: f64, yy: &Vector2<f64>| -> Result<Vector2<f64>, ()> { Ok(rhs(mode, tt, yy)) };
        let s = rk.step(&mut f, t, &y, &k1, hh).unwrap();
        if s.err > 1.0 {
            h = Dopri5::next_h(hh, s.err, true);
            continue;
        }
        let (g0, g1) = (switching(mode, t, &y), switching(mode, t + hh, &s.y));
        if g0 > 0.0 && g1 <= 0.0 {
            let (t0, y0) = (t, y);
            let m = mode;
            let mut g = |hx: f64| -> Result<f64, ()> {
                let mut f =
                    |tt: f64, yy: &Vector2<f64>| -> Result<Vector2<f64>, ()> { Ok(rhs(m, tt, yy)) };
                let st = rk.step(&mut f, t0, &y0, &rhs(m, t0, &y0), hx)?;
                Ok(switching(m, t0 + hx, &st.y))
            };
            let hs = event::locate(&mut g, hh, g0, g1, EVENT_TOL * t0.max(1.0)).unwrap();
            let mut f =
                |tt: f64, yy: &Vector2<f64>| -> Result<Vector2<f64>, ()> { Ok(rhs(m, tt, yy)) };
            let st = rk.step(&mut f, t0, &y0, &rhs(m, t0, &y0), hs).unwrap();
            t = t0 + hs;
            y = st.y;
            mode = match mode {
                Mode::Stick => Mode::Slip((K * (V * t - y[0])).signum()),
                Mode::Slip(_) => decide(t, &y),
            };
            if mode == Mode::Stick {
                y[1] = 0.0;
            }
            events.push((t, mode));
            h = 1e-3;
            continue;
        }
        // The peak speed: ẍ crosses zero from above while slipping forward, located the same way.
        let acc = |tt: f64, yy: &Vector2<f64>| rhs(mode, tt, yy)[1];
        let (a0, a1) = (acc(t, &y), acc(t + hh, &s.y));
        if matches!(mode, Mode::Slip(_)) && a0 > 0.0 && a1 <= 0.0 {
            let (t0, y0, m) = (t, y, mode);
            let mut g = |hx: f64| -> Result<f64, ()> {
                let mut f =
                    |tt: f64, yy: &Vector2<f64>| -> Result<Vector2<f64>, ()> { Ok(rhs(m, tt, yy)) };
                let st = rk.step(&mut f, t0, &y0, &rhs(m, t0, &y0), hx)?;
                Ok(rhs(m, t0 + hx, &st.y)[1])
            };
            let hp = event::locate(&mut g, hh, a0, a1, EVENT_TOL * t0.max(1.0)).unwrap();
            let mut f =
                |tt: f64, yy: &Vector2<f64>| -> Result<Vector2<f64>, ()> { Ok(rhs(m, tt, yy)) };
            let st = rk.step(&mut f, t0, &y0, &rhs(m, t0, &y0), hp).unwrap();
            peak = peak.max(st.y[1]);
        }
        t += hh;
        y = s.y;
        peak = peak.max(y[1]);
        h = Dopri5::next_h(hh, s.err, false).min(0.05);
    }
    let w = (K / M).sqrt();
    let slip = 2.0 * (std::f64::consts::PI - (w * 0.25 / V).atan()) / w;
    let peak_exact = V + w * (0.25f64.powi(2) + (V / w).powi(2)).sqrt();
    assert!((slip - 2.611259).abs() < 1e-6 && (peak_exact - 0.467423).abs() < 1e-6);
    assert!(matches!(events[0].1, Mode::Slip(s) if s > 0.0));
    assert!(
        (events[0].0 - 7.5).abs() < 1e-6,
        "first breakaway {}",
        events[0].0
    );
    // Alternating slip / stick; every slip and stick phase and the period, against the
    // analytic values (the rounded figures checked above).
    let (mut e_slip, mut e_stick, mut e_period) = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..events.len() - 1 {
        let d = events[k + 1].0 - events[k].0;
        match events[k].1 {
            Mode::Slip(_) => {
                assert_eq!(events[k + 1].1, Mode::Stick);
                e_slip = e_slip.max((d - slip).abs());
            }
            Mode::Stick => {
                assert!(matches!(events[k + 1].1, Mode::Slip(_)));
                e_stick = e_stick.max((d - 5.0).abs());
            }
        }
        if k + 2 < events.len() {
            let p = events[k + 2].0 - events[k].0;
            e_period = e_period.max((p - (slip + 5.0)).abs());
        }
    }
    let e_peak = (peak - peak_exact).abs();
    eprintln!(
        "{} events to {:.3} s: first breakaway error {:.2e} s; max errors slip {e_slip:.2e} s, \
         stick {e_stick:.2e} s, period {e_period:.2e} s, peak speed {e_peak:.2e} m/s \
         (analytic slip {slip:.9} s, peak {peak_exact:.9} m/s)",
        events.len(),
        events.last().unwrap().0,
        (events[0].0 - 7.5).abs()
    );
    assert!(events.len() >= 8);
    assert!(
        e_slip < 1e-6 && e_stick < 1e-6 && e_period < 1e-6,
        "{e_slip} {e_stick} {e_period}"
    );
    assert!(e_peak < 1e-6, "peak speed {peak}");
}
