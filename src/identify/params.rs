//! The parameters `rps3 identify` estimates (docs/model.md §13): μ_c and f_v per joint class
//! (six), optionally the payload (platform mass and COM). `(robot, θ) => robot'` and back.
//!
//! Each parameter has a *plausible magnitude* s_k: the Jacobian's columns are scaled by it (the
//! reported cond is that of the scaled Jacobian) and a parameter is identifiable when its std
//! is below [`IDENTIFIABLE_FRACTION`]·s_k.

use crate::model::{JointClass, Robot};

/// A parameter is identifiable when std < `IDENTIFIABLE_FRACTION` × its plausible magnitude.
pub const IDENTIFIABLE_FRACTION: f64 = 0.1;
/// Plausible magnitude of a Coulomb coefficient μ_c (dimensionless).
pub const PLAUSIBLE_COULOMB: f64 = 0.1;
/// Plausible magnitude of a viscous coefficient f_v, N·s/m at the sliding surface.
pub const PLAUSIBLE_VISCOUS: f64 = 10.0;

/// One estimable parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Param {
    /// μ_c of a class (index into [`JointClass::ALL`]).
    Coulomb(usize),
    /// f_v of a class (index into [`JointClass::ALL`]), N·s/m.
    Viscous(usize),
    /// Platform mass, kg.
    PlatformMass,
    /// Platform COM component (0, 1, 2 = x, y, z) in the platform frame, m.
    PlatformCom(usize),
}

/// Which parameters to estimate (`--params`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamSet {
    /// The six friction coefficients.
    Friction,
    /// The six friction coefficients, the platform mass and its COM.
    FrictionPayload,
}

impl ParamSet {
    /// `"friction"` or `"friction+payload"` => set; anything else is `None`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "friction" => Some(ParamSet::Friction),
            "friction+payload" => Some(ParamSet::FrictionPayload),
            _ => None,
        }
    }

    /// The command-line spelling.
    pub fn as_str(&self) -> &'static str {
        match self {
            ParamSet::Friction => "friction",
            ParamSet::FrictionPayload => "friction+payload",
        }
    }

    /// The parameters, friction first (μ_c of the three classes, then f_v), then the payload.
    pub fn params(&self) -> Vec<Param> {
        let mut p: Vec<Param> = (0..3).map(Param::Coulomb).collect();
        p.extend((0..3).map(Param::Viscous));
        if *self == ParamSet::FrictionPayload {
            p.push(Param::PlatformMass);
            p.extend((0..3).map(Param::PlatformCom));
        }
        p
    }
}

impl Param {
    /// The name in `identification.json` (the config key it writes), e.g.
    /// `friction.prismatic.coulomb`, `platform.mass`, `platform.com[0]`.
    pub fn name(&self) -> String {
        match *self {
            Param::Coulomb(c) => format!("friction.{}.coulomb", JointClass::ALL[c].as_str()),
            Param::Viscous(c) => format!("friction.{}.viscous", JointClass::ALL[c].as_str()),
            Param::PlatformMass => "platform.mass".into(),
            Param::PlatformCom(i) => format!("platform.com[{i}]"),
        }
    }

    /// The SI unit.
    pub fn unit(&self) -> &'static str {
        match self {
            Param::Coulomb(_) => "1",
            Param::Viscous(_) => "N·s/m",
            Param::PlatformMass => "kg",
            Param::PlatformCom(_) => "m",
        }
    }

    /// True for the friction coefficients (linear in the one-pass regressor).
    pub fn is_friction(&self) -> bool {
        matches!(self, Param::Coulomb(_) | Param::Viscous(_))
    }

    /// The plausible magnitude s_k (module doc): 0.1 for μ_c, 10 N·s/m for f_v, the nominal
    /// platform mass (at least 1 kg), the robot's L_c for a COM component.
    pub fn plausible(&self, nominal: &Robot) -> f64 {
        match self {
            Param::Coulomb(_) => PLAUSIBLE_COULOMB,
            Param::Viscous(_) => PLAUSIBLE_VISCOUS,
            Param::PlatformMass => nominal.platform.mass.max(1.0),
            Param::PlatformCom(_) => {
                let l = nominal.geometry.characteristic_length();
                if l > 0.0 && l.is_finite() {
                    l
                } else {
                    1.0
                }
            }
        }
    }

    /// The value of this parameter in `robot`.
    pub fn get(&self, robot: &Robot) -> f64 {
        match *self {
            Param::Coulomb(c) => class(robot, c).0,
            Param::Viscous(c) => class(robot, c).1,
            Param::PlatformMass => robot.platform.mass,
            Param::PlatformCom(i) => robot.platform.com[i],
        }
    }

    /// Set this parameter in `robot` to `v`.
    pub fn set(&self, robot: &mut Robot, v: f64) {
        match *self {
            Param::Coulomb(c) => set_class(robot, c, Some(v), None),
            Param::Viscous(c) => set_class(robot, c, None, Some(v)),
            Param::PlatformMass => robot.platform.mass = v,
            Param::PlatformCom(i) => robot.platform.com[i] = v,
        }
    }
}

/// `(robot, class index) => (μ_c, f_v)` of that class.
fn class(robot: &Robot, c: usize) -> (f64, f64) {
    let k = robot.friction.class(JointClass::ALL[c]);
    (k.coulomb, k.viscous)
}

/// Set μ_c and/or f_v of one class. Setting μ_c keeps the class's μ_s ≥ μ_c relation as it
/// was: μ_s moves with μ_c when they were equal (the default), else it is raised to μ_c if needed.
fn set_class(robot: &mut Robot, c: usize, coulomb: Option<f64>, viscous: Option<f64>) {
    let k = robot.friction.class_mut(JointClass::ALL[c]);
    if let Some(v) = coulomb {
        if k.stiction == k.coulomb {
            k.stiction = v;
        } else {
            k.stiction = k.stiction.max(v);
        }
        k.coulomb = v;
    }
    if let Some(v) = viscous {
        k.viscous = v;
    }
}

/// `(robot, parameters, θ) => robot with θ` (a copy).
pub fn with_values(robot: &Robot, params: &[Param], values: &[f64]) -> Robot {
    let mut r = robot.clone();
    for (p, v) in params.iter().zip(values) {
        p.set(&mut r, *v);
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::presets::preset;

    #[test]
    fn names_and_round_trip() {
        let robot = preset("zhang2018-regular").unwrap();
        let ps = ParamSet::FrictionPayload.params();
        assert_eq!(ps.len(), 10);
        assert_eq!(ps[0].name(), "friction.prismatic.coulomb");
        assert_eq!(ps[5].name(), "friction.spherical.viscous");
        assert_eq!(ps[6].name(), "platform.mass");
        for (k, p) in ps.iter().enumerate() {
            let mut r = robot.clone();
            p.set(&mut r, 0.5 + k as f64);
            assert_eq!(p.get(&r), 0.5 + k as f64);
            assert!(p.plausible(&robot) > 0.0);
        }
        assert_eq!(ParamSet::parse("friction"), Some(ParamSet::Friction));
        assert_eq!(ParamSet::parse("payload"), None);
    }
}
