//! The magnitude sweep of every numeric key of every preset: each number in turn replaced by
//! ±1e20, ±1e154, ±1e308 must be refused at load time (exit 3) with an error naming that key
//! — never accepted into a solve where it would overflow, hang a decomposition or be blamed
//! on another key. Each parse is bounded in time.

use rps3::model::config::{parse_config, to_toml};
use rps3::model::presets::{preset, PRESETS};
use std::path::Path;
use std::time::{Duration, Instant};

mod common;
use common::numbers;

#[test]
fn every_numeric_key_of_every_preset_rejects_absurd_magnitudes() {
    let mut tried = 0;
    for (name, _) in PRESETS {
        let text = to_toml(&preset(name).unwrap());
        let lines: Vec<&str> = text.lines().collect();
        for (li, line) in lines.iter().enumerate() {
            let code = line.split('#').next().unwrap_or("");
            let Some((key, value)) = code.split_once(" = ") else {
                continue;
            };
            // Strings are not numbers (a preset's name may hold digits: `tsai-3rps`).
            if value.trim_start().starts_with('"') {
                continue;
            }
            let off = key.len() + 3;
            for (a, b) in numbers(value) {
                for m in ["1e20", "-1e20", "1e154", "-1e154", "1e308", "-1e308"] {
                    let mut edited = lines.clone();
                    let new = format!("{}{}{}", &code[..off + a], m, &code[off + b..]);
                    edited[li] = &new;
                    let doc = edited.join("\n");
                    let t0 = Instant::now();
                    let r = parse_config(&doc, "sweep.toml", Path::new("."));
                    assert!(t0.elapsed() < Duration::from_secs(2), "{name}: {new}: slow");
                    tried += 1;
                    let e = match r {
                        Err(e) => e,
                        Ok(_) => panic!("{name}: accepted `{new}`"),
                    };
                    assert_eq!(e.exit_code(), 3);
                    let msg = e.to_string();
                    // The key of the edited line (the first segment of an inline table's line).
                    let k = key.trim();
                    assert!(msg.contains(k), "{name}: `{new}` blamed elsewhere: {msg}");
                    assert!(msg.len() < 600, "{name}: message too long: {msg}");
                }
            }
        }
    }
    assert!(tried > 1000, "only {tried} edits");
}
