//! The closed-loop settings of a config (docs/interface.md `[control]`, `[plant]`;
//! docs/model.md §12): what the controller does, and where the simulated robot (the plant)
//! differs from the controller's model. Plain data; the loop is [`crate::control`].

use super::{Friction, Load, PlatformBody, Robot};

/// Default controller rate f_c, Hz.
pub const DEFAULT_RATE: f64 = 1000.0;
/// Default closed-loop bandwidth f_bw of the default gains, Hz (capped at f_c / 20).
pub const DEFAULT_BANDWIDTH: f64 = 20.0;
/// Default damping ratio ζ of the default gains.
pub const DEFAULT_DAMPING: f64 = 0.7;
/// Default seed of the encoder noise.
pub const DEFAULT_SEED: u64 = 1;

/// The drive-force feedforward of the joint PD law (docs/model.md §12).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Feedforward {
    /// τ_ff = 0: PD alone.
    None,
    /// τ_ff = τ_ideal(X_ref, Ẋ_ref, Ẍ_ref), the frictionless inverse model.
    Ideal,
    /// τ_ff = τ with friction at the reference, normals from the frictionless reactions (the
    /// paper's one-pass procedure).
    OnePass,
    /// τ_ff = τ with coupled friction at the reference.
    Coupled,
    /// τ = τ_coupled(X̂, X̂̇, Ẍ_ref) + K_p e + K_d ė with X̂ from the forward kinematics of the
    /// measured q and X̂̇ = J_q(X̂)⁻¹ q̇_est.
    ComputedTorque,
}

impl Feedforward {
    /// Every law, in the order of reports.
    pub const ALL: [Feedforward; 5] = [
        Feedforward::None,
        Feedforward::Ideal,
        Feedforward::OnePass,
        Feedforward::Coupled,
        Feedforward::ComputedTorque,
    ];

    /// The config and summary.json spelling.
    pub fn as_str(&self) -> &'static str {
        match self {
            Feedforward::None => "none",
            Feedforward::Ideal => "ideal",
            Feedforward::OnePass => "one-pass",
            Feedforward::Coupled => "coupled",
            Feedforward::ComputedTorque => "computed-torque",
        }
    }

    /// The law spelled `s` ([`Feedforward::as_str`]), if any.
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.as_str() == s)
    }
}

/// `[control]`: the discrete controller (docs/model.md §12).
#[derive(Debug, Clone, PartialEq)]
pub struct ControlSpec {
    /// Controller rate f_c, Hz (> 0); τ is held constant over each period 1/f_c (zero-order
    /// hold). Config `rate`, default [`DEFAULT_RATE`].
    pub rate: f64,
    /// Proportional gains K_p per leg, N/m. Config `kp`; `None`: from the joint-space mass
    /// matrix, K_p,n = ω² M_q,nn with ω = 2π·`bandwidth` ([`crate::control::gains`]).
    pub kp: Option<[f64; 3]>,
    /// Derivative gains K_d per leg, N·s/m. Config `kd`; `None`: K_d,n = 2ζω M_q,nn.
    pub kd: Option<[f64; 3]>,
    /// Bandwidth f_bw of the default gains, Hz. Config `bandwidth`, default
    /// [`DEFAULT_BANDWIDTH`] or f_c / 20 if smaller.
    pub bandwidth: f64,
    /// Damping ratio ζ of the default gains. Config `damping`, default [`DEFAULT_DAMPING`].
    pub damping: f64,
    /// The feedforward of the run. Config `feedforward`, default `"coupled"`.
    pub feedforward: Feedforward,
    /// Encoder noise σ on each measured leg displacement, m (Gaussian, independent per leg and
    /// period). Config `noise`, default 0.
    pub noise: f64,
    /// Seed of the encoder noise. Config `seed`, default [`DEFAULT_SEED`].
    pub seed: u64,
}

impl Default for ControlSpec {
    /// The documented defaults.
    fn default() -> Self {
        ControlSpec {
            rate: DEFAULT_RATE,
            kp: None,
            kd: None,
            bandwidth: DEFAULT_BANDWIDTH.min(DEFAULT_RATE / 20.0),
            damping: DEFAULT_DAMPING,
            feedforward: Feedforward::Coupled,
            noise: 0.0,
            seed: DEFAULT_SEED,
        }
    }
}

/// `[plant]`: the simulated robot where it differs from the model, resolved (the config's
/// `[plant.friction]`, `[plant.platform]`, `[plant.load]` merged key by key over the model's
/// tables). The other bodies and the geometry are the model's.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantSpec {
    /// Friction of the plant's nine joints.
    pub friction: Friction,
    /// The plant's platform (payload: mass, COM, inertia).
    pub platform: PlatformBody,
    /// The load on the plant's platform.
    pub load: Load,
}

impl PlantSpec {
    /// `(model robot, plant spec) => plant robot`: the model with friction, platform and load
    /// replaced.
    pub fn apply(&self, model: &Robot) -> Robot {
        let mut r = model.clone();
        r.friction = self.friction.clone();
        r.platform = self.platform.clone();
        r.load = self.load.clone();
        r
    }
}

impl Robot {
    /// The plant: the robot with its `[plant]` overrides, or the robot itself.
    pub fn plant_robot(&self) -> Robot {
        match &self.plant {
            Some(p) => p.apply(self),
            None => self.clone(),
        }
    }
}
