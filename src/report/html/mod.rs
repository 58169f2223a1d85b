//! `report.html`: one self-contained page per run — a 3D view of the robot animated over the
//! run, plots linked to its time slider, the model summary and the diagnostics.
//!
//! # For the other commands (`forward`, `control`, …)
//!
//! Describe the run with a [`RunReport`] and call [`write_report`] (or [`render`] for the
//! text). Nothing here depends on how the run was computed:
//!
//! 1. `time`: the sample times, s (every per-sample array below has this length).
//! 2. `scene`: the robot's bodies per sample. Build it with [`Scene::from_kinematics`] from
//!    each sample's [`Kinematics`] (the inverse kinematics of the state the run reached:
//!    `kinematics::inverse_kinematics(robot, &state)` gives every body's motion), then fill
//!    the joint data with [`Scene::set_joints`] for each sample: a state per joint
//!    ([`JointState`]: sliding, at rest, stuck, failed), its share of the friction
//!    dissipation, and optionally the joint reaction forces; [`Scene::set_load`] for the load.
//!    A sample without a solution (failed) keeps `ok = false` and is drawn greyed.
//! 3. `plots`: any number of [`Plot`]s, each one unit and several [`Line`]s (NaN = gap).
//! 4. `summary`/`diagnostics`: [`Section`]s of key/value rows (units in the value text).
//! 5. `events`: [`Event`]s with time and joint (failures, stick–slip, switches); failures are
//!    also listed at the top of the page.
//! 6. `config` (the effective TOML), `files` (the CSV/JSON/SVG beside the report).
//!
//! The page inlines three.js and uPlot (vendored under `src/report/html/vendor/`, pinned, with
//! their licences) and the run as JSON; it fetches nothing. The time slider is an
//! `input[type=range]` with `aria-label="time"` beside a play/pause button; playback starts
//! paused.

pub mod control;
pub mod forward;
pub mod markdown_page;
pub mod simulate;

use crate::kinematics::Kinematics;
use serde::Serialize;

const TEMPLATE: &str = include_str!("template.html");
const APP_JS: &str = include_str!("app.js");
const STYLE_CSS: &str = include_str!("style.css");
const THREE_JS: &str = include_str!("vendor/three-0.187.0.min.js");
const UPLOT_JS: &str = include_str!("vendor/uPlot-1.6.32.iife.min.js");
const UPLOT_CSS: &str = include_str!("vendor/uPlot-1.6.32.min.css");
const THREE_LICENSE: &str = include_str!("vendor/three.LICENSE");
const UPLOT_LICENSE: &str = include_str!("vendor/uPlot.LICENSE");

/// Joint order of every per-joint array: R1, R2, R3, P1, P2, P3, S1, S2, S3.
pub const JOINT_NAMES: [&str; 9] = ["R1", "R2", "R3", "P1", "P2", "P3", "S1", "S2", "S3"];

/// State of a joint at one sample (drawn as its colour in the "state" mode).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum JointState {
    /// Sliding (its friction opposes a non-zero sliding speed).
    Sliding,
    /// Sliding speed below the run's stated threshold (e.g. at a Coulomb switching instant).
    AtRest,
    /// Held at zero sliding speed by friction (forward dynamics / control).
    Stuck,
    /// No solution at this sample.
    Failed,
}

/// The bodies of the robot over the run, fixed-frame coordinates, m.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Scene {
    /// Base joint centres R_n, m.
    pub base_joints: [[f64; 3]; 3],
    /// Revolute axes a_n (unit), fixed frame.
    pub revolute_axes: [[f64; 3]; 3],
    /// Drawn length of each cylinder from R_n along the leg, m.
    pub cylinder_length: f64,
    /// Drawn length of each rod back from S_n along the leg, m.
    pub rod_length: f64,
    /// Per sample: a solution exists (false: drawn greyed).
    pub ok: Vec<bool>,
    /// Per sample: O2, m.
    pub o2: Vec<[f64; 3]>,
    /// Per sample: the platform rotation matrix, row-major.
    pub rotation: Vec<[f64; 9]>,
    /// Per sample: S1, S2, S3, m.
    pub spherical: Vec<[[f64; 3]; 3]>,
    /// Per sample and joint ([`JOINT_NAMES`] order): state.
    pub joint_state: Vec<[JointState; 9]>,
    /// Per sample and joint: share of the friction dissipation |P_j| / Σ|P|, 0–1 (0 when no
    /// friction acts).
    pub friction_share: Vec<[f64; 9]>,
    /// Per sample: the force of each joint's reaction (action of the lower body on the upper),
    /// N, fixed frame; `None` where none is known.
    pub reactions: Vec<Option<[[f64; 3]; 9]>>,
    /// Per sample: load force on the platform at O2, N, fixed frame.
    pub load_force: Vec<[f64; 3]>,
    /// Per sample: load moment, N·m, fixed frame.
    pub load_moment: Vec<[f64; 3]>,
}

fn v3(v: &nalgebra::Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

impl Scene {
    /// `(base joints, axes, per-sample kinematics or None) => scene` with the bodies placed;
    /// joints start as sliding (failed where the kinematics are missing), shares 0, no
    /// reactions, no load. Cylinder length 0.55·min ρ and rod length max ρ − 0.45·min ρ over
    /// the run, so the rod always ends inside the cylinder.
    pub fn from_kinematics(
        base_joints: [[f64; 3]; 3],
        revolute_axes: [[f64; 3]; 3],
        kins: &[Option<&Kinematics>],
    ) -> Scene {
        let n = kins.len();
        let mut s = Scene {
            base_joints,
            revolute_axes,
            ..Default::default()
        };
        let (mut rmin, mut rmax) = (f64::INFINITY, 0.0_f64);
        let mut last: Option<&Kinematics> = None;
        for k in kins {
            match k {
                Some(k) => {
                    for l in &k.legs {
                        rmin = rmin.min(l.rho);
                        rmax = rmax.max(l.rho);
                    }
                    s.ok.push(true);
                    s.o2.push(v3(&k.o2));
                    let r = k.platform.rot;
                    s.rotation.push(std::array::from_fn(|i| r[(i / 3, i % 3)]));
                    s.spherical.push(std::array::from_fn(|j| v3(&k.legs[j].s)));
                    s.joint_state.push([JointState::Sliding; 9]);
                    last = Some(k);
                }
                None => {
                    // Keep the previous pose (or the base) so that the animation stays put.
                    s.ok.push(false);
                    match last {
                        Some(k) => {
                            s.o2.push(v3(&k.o2));
                            let r = k.platform.rot;
                            s.rotation.push(std::array::from_fn(|i| r[(i / 3, i % 3)]));
                            s.spherical.push(std::array::from_fn(|j| v3(&k.legs[j].s)));
                        }
                        None => {
                            s.o2.push([0.0; 3]);
                            s.rotation
                                .push([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
                            s.spherical.push(base_joints);
                        }
                    }
                    s.joint_state.push([JointState::Failed; 9]);
                }
            }
        }
        // Samples before the first solved one copy its pose.
        if let Some(first) = s.ok.iter().position(|&ok| ok) {
            for i in 0..first {
                s.o2[i] = s.o2[first];
                s.rotation[i] = s.rotation[first];
                s.spherical[i] = s.spherical[first];
            }
        }
        if !rmin.is_finite() {
            rmin = 0.5;
            rmax = 0.5;
        }
        s.cylinder_length = 0.55 * rmin;
        s.rod_length = rmax - 0.45 * rmin;
        s.friction_share = vec![[0.0; 9]; n];
        s.reactions = vec![None; n];
        s.load_force = vec![[0.0; 3]; n];
        s.load_moment = vec![[0.0; 3]; n];
        s
    }

    /// Set sample `i`'s joint data ([`JOINT_NAMES`] order).
    pub fn set_joints(
        &mut self,
        i: usize,
        state: [JointState; 9],
        friction_share: [f64; 9],
        reactions: Option<[[f64; 3]; 9]>,
    ) {
        self.joint_state[i] = state;
        self.friction_share[i] = friction_share;
        self.reactions[i] = reactions;
    }

    /// Set sample `i`'s load (force N, moment N·m, fixed frame, at O2).
    pub fn set_load(&mut self, i: usize, force: [f64; 3], moment: [f64; 3]) {
        self.load_force[i] = force;
        self.load_moment[i] = moment;
    }
}

/// One curve of a plot.
#[derive(Debug, Clone, Serialize)]
pub struct Line {
    /// Legend label.
    pub label: String,
    /// CSS colour.
    pub color: String,
    /// Dash pattern in px (on, off, …); empty: solid.
    pub dash: Vec<f64>,
    /// One value per sample (NaN: gap; written as null).
    pub values: Vec<f64>,
}

/// One plot: lines against time in one unit.
#[derive(Debug, Clone, Serialize)]
pub struct Plot {
    /// Title.
    pub title: String,
    /// Unit of every line, e.g. "N" (shown on the axis and in the hover read-out).
    pub unit: String,
    /// A sentence under the title (sign convention, definition).
    pub note: String,
    /// The lines.
    pub lines: Vec<Line>,
}

/// A table of key/value rows.
#[derive(Debug, Clone, Serialize)]
pub struct Section {
    /// Heading.
    pub title: String,
    /// (key, value with unit) rows.
    pub rows: Vec<(String, String)>,
}

/// Something that happened at one time (and joint or leg).
#[derive(Debug, Clone, Serialize)]
pub struct Event {
    /// Time, s.
    pub t: f64,
    /// Joint or leg name ("P2", "leg 1", "" when none).
    pub joint: String,
    /// "failure", "switch", "stick", "slip", … (failures are highlighted).
    pub kind: String,
    /// One-line description.
    pub message: String,
}

/// A file beside the report.
#[derive(Debug, Clone, Serialize)]
pub struct FileLink {
    /// Path relative to the report.
    pub href: String,
    /// What it holds.
    pub description: String,
}

/// Everything `report.html` shows about one run.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    /// Page title, e.g. "zhang2018-regular — simulate".
    pub title: String,
    /// The command that made the run ("simulate", "forward", "control").
    pub command: String,
    /// Tool version (the crate version).
    pub tool_version: String,
    /// Exit code the command returns for this run (4: infeasible; the failures are shown).
    pub exit_code: i32,
    /// Sample times, s.
    pub time: Vec<f64>,
    /// The 3D scene.
    pub scene: Scene,
    /// The plots linked to the time slider.
    pub plots: Vec<Plot>,
    /// Model summary (geometry, masses, friction, load).
    pub summary: Vec<Section>,
    /// Diagnostics (singularity margins, energy audit, iterations, …).
    pub diagnostics: Vec<Section>,
    /// Events with time and joint.
    pub events: Vec<Event>,
    /// The effective configuration (TOML text).
    pub config: String,
    /// Files beside the report.
    pub files: Vec<FileLink>,
}

/// Round to 7 significant digits for the page (the CSV keeps full precision); non-finite
/// values become NaN (written as null).
fn round_sig(v: f64) -> f64 {
    if !v.is_finite() || v == 0.0 {
        return if v.is_finite() { 0.0 } else { f64::NAN };
    }
    let e = v.abs().log10().floor() as i32;
    let k = 10f64.powi(6 - e);
    if !k.is_finite() || k == 0.0 {
        return v;
    }
    (v * k).round() / k
}

/// Recursively round every number of a JSON value ([`round_sig`]); NaN becomes null.
fn round_json(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Number(n) => {
            if let Some(f) = n.as_f64() {
                if n.is_f64() {
                    *v = serde_json::Number::from_f64(round_sig(f))
                        .map_or(serde_json::Value::Null, serde_json::Value::Number);
                }
            }
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(round_json),
        serde_json::Value::Object(o) => o.values_mut().for_each(round_json),
        _ => {}
    }
}

/// Text safe inside a `<script>` element: `</` and `<!--` cannot close or open anything.
fn script_safe(s: &str) -> String {
    s.replace("</", "<\\/").replace("<!--", "<\\!--")
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// `run => the page's HTML text`: the template with the styles, the vendored libraries, the
/// application script and the run's JSON (numbers to 7 significant digits) inlined.
pub fn render(run: &RunReport) -> Result<String, String> {
    let mut json = serde_json::to_value(run).map_err(|e| e.to_string())?;
    round_json(&mut json);
    let data = serde_json::to_string(&json).map_err(|e| e.to_string())?;
    let licences =
        format!("three.js 0.187.0 (MIT):\n{THREE_LICENSE}\nuPlot 1.6.32 (MIT):\n{UPLOT_LICENSE}");
    // Placeholders are replaced in one pass, in order, so that nothing inserted is rescanned.
    let parts = [
        ("{{TITLE}}", html_escape(&run.title)),
        ("{{STYLE}}", format!("{UPLOT_CSS}\n{STYLE_CSS}")),
        ("{{LICENSES}}", html_escape(&licences)),
        ("{{DATA}}", script_safe(&data)),
        ("{{THREE}}", script_safe(THREE_JS)),
        ("{{UPLOT}}", script_safe(UPLOT_JS)),
        ("{{APP}}", script_safe(APP_JS)),
    ];
    let mut out = String::with_capacity(TEMPLATE.len() + data.len() + THREE_JS.len() + 200_000);
    let mut rest = TEMPLATE;
    for (key, value) in &parts {
        let at = rest
            .find(key)
            .ok_or_else(|| format!("report template lacks {key}"))?;
        out.push_str(&rest[..at]);
        out.push_str(value);
        rest = &rest[at + key.len()..];
    }
    out.push_str(rest);
    Ok(out)
}

/// `(output directory, run) => DIR/report.html`, written atomically through
/// [`OutDir::write`](crate::report::out_dir::OutDir::write) (before `summary.json`, the run
/// marker, if the caller writes one).
pub fn write_report(out: &crate::report::out_dir::OutDir, run: &RunReport) -> crate::Result<()> {
    let html =
        render(run).map_err(|e| crate::Error::output(out.join("report.html").display(), e))?;
    out.write("report.html", html.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_sig_keeps_seven_digits() {
        assert_eq!(round_sig(123.456789), 123.4568);
        assert_eq!(round_sig(-0.000123456789), -0.0001234568);
        assert_eq!(round_sig(0.0), 0.0);
        assert!(round_sig(f64::INFINITY).is_nan());
    }

    #[test]
    fn script_safe_cannot_close_the_script() {
        let s = script_safe("a</script><!-- b");
        assert!(!s.contains("</") && !s.contains("<!--"));
    }

    #[test]
    fn vendored_libraries_and_licences_present() {
        assert!(THREE_JS.starts_with("/**") || THREE_JS.contains("Three.js Authors"));
        assert!(THREE_LICENSE.contains("MIT") || THREE_LICENSE.contains("Permission is hereby"));
        assert!(UPLOT_JS.contains("uPlot (v1.6.32)"));
        assert!(UPLOT_LICENSE.contains("Permission is hereby"));
        // Nothing in the inlined code may end the script element early.
        for (name, s) in [("three", THREE_JS), ("uPlot", UPLOT_JS), ("app", APP_JS)] {
            assert!(!s.contains("</script"), "{name}");
        }
    }
}
