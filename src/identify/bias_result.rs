//! The result of the filter-bias check ([`super::bias`]; docs/model.md §13): one [`Shift`] per
//! identifiable friction parameter and the check's [`FilterBias`] summary, carried by
//! [`super::estimate::Identification`] and written to `identification.json` (`filter_bias`).

/// The shift of one friction parameter between the two windows.
#[derive(Debug, Clone, PartialEq)]
pub struct Shift {
    /// The parameter's name (as in `parameters`).
    pub name: String,
    /// One-pass estimate with the `--window` filter (over the checked parameters), SI.
    pub one_pass: f64,
    /// One-pass estimate with the shorter window, SI.
    pub one_pass_short: f64,
    /// one_pass_short − one_pass, SI.
    pub shift: f64,
    /// shift / std_correlated of the reported estimate (∞ when that std is 0).
    pub shift_std: f64,
    /// The standard deviation of the shift's own noise (delete-a-block jackknife,
    /// [`super::bias`]),
    /// SI; ∞ when there are too few blocks.
    pub shift_noise_std: f64,
    /// shift / shift_noise_std (∞ when that is 0).
    pub shift_z: f64,
    /// |shift_z| > [`super::bias::BIAS_THRESHOLD`] and |shift_std| >
    /// [`super::bias::BIAS_THRESHOLD`] ([`super::bias`]).
    pub biased: bool,
}

/// The result of the check.
#[derive(Debug, Clone, PartialEq)]
pub struct FilterBias {
    /// The shorter window actually used, s (2m'Δt).
    pub short_window_s: f64,
    /// The threshold in standard deviations of the shift's noise ([`super::bias::BIAS_THRESHOLD`]).
    pub threshold_std: f64,
    /// Jackknife blocks used for the shift's noise (0 when skipped).
    pub jackknife_blocks: usize,
    /// One entry per identifiable friction parameter (empty when skipped).
    pub shifts: Vec<Shift>,
    /// Why the check was not run (`None`: it was).
    pub skipped: Option<String>,
    /// The warning (`None`: no identifiable parameter shifted beyond the threshold).
    pub warning: Option<String>,
}
