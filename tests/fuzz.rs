//! Mutation fuzzing of the input readers (a stable-toolchain stand-in for cargo-fuzz): proptest
//! drives seeded mutations of every preset's TOML text and random measurement CSV files
//! through the library as the CLI would run them (load → a short simulate; parse → prepare for
//! `identify`). Every input must end in success or a clean error with a documented exit code
//! (2, 3, 4; 1 is for outputs only) — never a panic — within a time bound, and a success must
//! carry only finite drive forces.
//!
//! The default suite runs 10⁴ cases of each kind (`RPS3_FUZZ_CASES` overrides); the long runs
//! of 10⁶ are `#[ignore]`d, spread over every core: `cargo test --release --test fuzz --
//! --ignored` (add `--nocapture` for the progress lines).

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use rps3::identify::data::parse_measurements;
use rps3::identify::{prepare, Prepare};
use rps3::model::config::{parse_config, to_toml};
use rps3::model::presets::{preset, PRESETS};
use rps3::Error;
use std::path::Path;
use std::time::{Duration, Instant};

mod common;
use common::numbers;

/// Slowest admissible case (load, a 5-sample simulate or the identify preparation).
const CASE_BOUND: Duration = Duration::from_secs(10);
/// Longest admissible error message (long inputs are cut in messages).
const MESSAGE_BOUND: usize = 4000;

/// SplitMix64: the mutation generator (seeded by proptest).
struct Mix(u64);

impl Mix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    /// A number as TOML or CSV text: ordinary, tiny, huge, signed zero, non-finite, garbage.
    fn number(&mut self) -> String {
        match self.below(12) {
            0 => "0".into(),
            1 => "-0.0".into(),
            2 => "nan".into(),
            3 => "inf".into(),
            4 => "-inf".into(),
            5 => format!("1e{}", self.below(700) as i64 - 350),
            6 => format!("-1e{}", self.below(700) as i64 - 350),
            7 => "1e308".into(),
            8 => "\"x\"".into(),
            9 => format!("{}", self.next() as i64),
            _ => format!(
                "{}",
                (self.next() as f64 / u64::MAX as f64 - 0.5) * 10f64.powi(self.below(7) as i32 - 3)
            ),
        }
    }
}

/// `(text, seed) => mutated text`: 1–4 of number replacement, line deletion or duplication,
/// byte flip, insertion or deletion, truncation, a long string value.
fn mutate(text: &str, seed: u64) -> String {
    let mut g = Mix(seed);
    let mut s = text.to_string();
    for _ in 0..1 + g.below(4) {
        match g.below(8) {
            0..=2 => {
                let nums = numbers(&s);
                if !nums.is_empty() {
                    let (a, b) = nums[g.below(nums.len())];
                    let n = g.number();
                    s.replace_range(a..b, &n);
                }
            }
            3 => {
                let lines: Vec<&str> = s.lines().collect();
                if lines.is_empty() {
                    continue;
                }
                let k = g.below(lines.len());
                let mut v: Vec<&str> = lines.clone();
                if g.below(2) == 0 {
                    v.remove(k);
                } else {
                    v.insert(k, lines[k]);
                }
                s = v.join("\n");
            }
            4 => {
                let mut b = s.into_bytes();
                if !b.is_empty() {
                    let k = g.below(b.len());
                    match g.below(3) {
                        0 => b[k] ^= 1 << g.below(8),
                        1 => b.insert(k, (g.next() & 0xff) as u8),
                        _ => {
                            b.remove(k);
                        }
                    }
                }
                s = String::from_utf8_lossy(&b).into_owned();
            }
            5 => {
                let k = g.below(s.len());
                let k = (0..=k).rev().find(|&i| s.is_char_boundary(i)).unwrap_or(0);
                s.truncate(k);
            }
            6 => s = s.replacen("name = \"", &format!("name = \"{}", "y".repeat(100_000)), 1),
            _ => {
                // A whole numeric array element replaced by a number of another magnitude.
                let nums = numbers(&s);
                if !nums.is_empty() {
                    let (a, b) = nums[g.below(nums.len())];
                    let v: f64 = s[a..b].parse().unwrap_or(1.0);
                    let f = 10f64.powi(g.below(40) as i32 - 20);
                    s.replace_range(a..b, &format!("{:e}", v * f));
                }
            }
        }
    }
    s
}

/// A documented error: exit code 2, 3 or 4 and a bounded, non-empty message.
fn clean(e: &Error, input: &str) -> std::result::Result<(), TestCaseError> {
    let code = e.exit_code();
    let msg = e.to_string();
    prop_assert!(
        matches!(code, 2..=4),
        "exit {code}: {msg} for input {:.300}",
        input
    );
    prop_assert!(!msg.is_empty());
    prop_assert!(
        msg.len() <= MESSAGE_BOUND,
        "message of {} bytes: {:.300}",
        msg.len(),
        msg
    );
    Ok(())
}

/// Load `text` and, if valid, simulate its first samples: a clean result (module doc).
fn config_case(text: &str) -> std::result::Result<(), TestCaseError> {
    let t0 = Instant::now();
    match parse_config(text, "fuzz.toml", Path::new(".")) {
        Err(e) => clean(&e, text)?,
        Ok(mut robot) => {
            if let Some(spec) = robot.trajectory.as_mut() {
                spec.samples = spec.samples.min(5);
                if let rps3::model::TrajectorySource::Samples { .. } = spec.source {
                    return Ok(());
                }
            }
            match rps3::simulate::run(&robot, &|| {}) {
                Err(e) => clean(&e, text)?,
                Ok(recs) => {
                    for r in &recs {
                        if let (Some(a), Some(b)) = (r.tau_ideal(), r.tau()) {
                            prop_assert!(
                                a.iter().chain(b.iter()).all(|v| v.is_finite()),
                                "non-finite τ at t = {} accepted for {:.300}",
                                r.t,
                                text
                            );
                        }
                    }
                }
            }
        }
    }
    prop_assert!(t0.elapsed() < CASE_BOUND, "slow case: {:.300}", text);
    Ok(())
}

/// A random measurement file: a (mostly right) header, rows near a plausible motion of the
/// regular robot with random defects.
fn measurement_text(seed: u64) -> String {
    let mut g = Mix(seed);
    let mut cols: Vec<String> = ["t", "q1", "q2", "q3", "tau_1", "tau_2", "tau_3"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    match g.below(6) {
        0 => {
            let k = g.below(cols.len());
            cols.remove(k);
        }
        1 => cols.push("extra".into()),
        2 => {
            let (a, b) = (g.below(7), g.below(7));
            cols.swap(a, b);
        }
        _ => {}
    }
    let mut s = cols.join(",") + "\n";
    let rows = g.below(120);
    let dt = if g.below(4) == 0 {
        1e-3 * (1 + g.below(50)) as f64
    } else {
        1e-3
    };
    for i in 0..rows {
        let t = i as f64 * dt;
        let cells: Vec<String> = cols
            .iter()
            .map(|c| {
                if g.below(200) == 0 {
                    return g.number();
                }
                match c.as_str() {
                    "t" => {
                        if g.below(300) == 0 {
                            format!("{}", t - 2.0 * dt)
                        } else {
                            format!("{t}")
                        }
                    }
                    "q1" | "q2" | "q3" => format!("{}", 0.01 * (6.0 * t + i as f64 * 0.0).sin()),
                    _ => format!("{}", 100.0 + 50.0 * (3.0 * t).cos()),
                }
            })
            .collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    if g.below(5) == 0 {
        s = mutate(&s, g.next());
    }
    s
}

/// Parse `text` as a measurement file and, if valid, prepare it for `identify` on the regular
/// robot: a clean result (module doc).
fn measurement_case(text: &str) -> std::result::Result<(), TestCaseError> {
    let t0 = Instant::now();
    match parse_measurements(text, "fuzz.csv") {
        Err(e) => clean(&e, text)?,
        Ok(m) => {
            let robot = preset("zhang2018-regular").unwrap();
            if let Err(e) = prepare(&robot, &m, &Prepare::default()) {
                clean(&e, text)?;
            }
        }
    }
    prop_assert!(t0.elapsed() < CASE_BOUND, "slow case: {:.300}", text);
    Ok(())
}

fn cases(default: u32) -> u32 {
    std::env::var("RPS3_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Counts the cases run and, on a long run (≥ 10⁵ cases), states the count on stderr every
/// 10⁵ cases, so that an interrupted run still reports how far it got (seen with
/// `-- --ignored --nocapture`; each thread of [`on_every_core`] counts its own part).
fn progress(done: &std::cell::Cell<u64>, n: u32, what: &str, t0: Instant) {
    let k = done.get() + 1;
    done.set(k);
    if n >= 100_000 && k.is_multiple_of(100_000) {
        eprintln!(
            "fuzz: {k} of {n} {what} in {:.1} s",
            t0.elapsed().as_secs_f64()
        );
    }
}

fn run_configs(n: u32) {
    let texts: Vec<String> = PRESETS
        .iter()
        .map(|(name, _)| to_toml(&preset(name).unwrap()))
        .collect();
    let mut runner = TestRunner::new(Config {
        cases: n,
        failure_persistence: None,
        ..Config::default()
    });
    let t0 = Instant::now();
    let done = std::cell::Cell::new(0u64);
    runner
        .run(&(0..texts.len(), any::<u64>()), |(k, seed)| {
            progress(&done, n, "mutated configs", t0);
            config_case(&mutate(&texts[k], seed))
        })
        .unwrap();
    eprintln!(
        "fuzz: {n} mutated configs in {:.1} s",
        t0.elapsed().as_secs_f64()
    );
}

fn run_measurements(n: u32) {
    let mut runner = TestRunner::new(Config {
        cases: n,
        failure_persistence: None,
        ..Config::default()
    });
    let t0 = Instant::now();
    let done = std::cell::Cell::new(0u64);
    runner
        .run(&any::<u64>(), |seed| {
            progress(&done, n, "measurement files", t0);
            measurement_case(&measurement_text(seed))
        })
        .unwrap();
    eprintln!(
        "fuzz: {n} measurement files in {:.1} s",
        t0.elapsed().as_secs_f64()
    );
}

#[test]
fn mutated_preset_configs_never_panic() {
    run_configs(cases(10_000));
}

#[test]
fn random_measurement_files_never_panic() {
    run_measurements(cases(10_000));
}

/// Runs `n` cases as k independent runs of about n/k cases each on k threads, k = the
/// machine's cores (each run draws its own random cases, so together they are n cases).
/// A failing case panics its thread, and the scope passes the panic on.
fn on_every_core(n: u32, run: fn(u32)) {
    let k = std::thread::available_parallelism().map_or(1, |k| k.get()) as u32;
    std::thread::scope(|s| {
        for i in 0..k {
            let part = n / k + u32::from(i < n % k);
            s.spawn(move || run(part));
        }
    });
}

#[test]
#[ignore = "long: 10^6 mutated configs (cargo test --release --test fuzz -- --ignored)"]
fn mutated_preset_configs_never_panic_long() {
    on_every_core(cases(1_000_000), run_configs);
}

#[test]
#[ignore = "long: 10^6 measurement files (cargo test --release --test fuzz -- --ignored)"]
fn random_measurement_files_never_panic_long() {
    on_every_core(cases(1_000_000), run_measurements);
}
