//! `simulate --out DIR` is checked before any computation, names the real cause, and never
//! leaves a half-written run: the previous run's files go first, new files appear only when
//! complete (summary.json last), and a second concurrent writer is refused.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn rps3() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rps3"))
}

/// The regular preset with `samples` samples, written into `dir`; returns the path.
fn config(dir: &std::path::Path, samples: usize) -> String {
    let text = String::from_utf8(
        rps3()
            .args(["preset", "zhang2018-regular"])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap()
    .replace("samples = 1001", &format!("samples = {samples}"));
    let p = dir.join(format!("robot-{samples}.toml"));
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

fn simulate(cfg: &str, out: &std::path::Path) -> (i32, String) {
    let o = rps3()
        .args(["simulate", "--config", cfg, "--out"])
        .arg(out)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn bad_out_is_refused_before_computing_with_the_real_cause() {
    let d = tempfile::tempdir().unwrap();
    // Large enough that computing first would take minutes.
    let big = config(d.path(), 2_000_000);
    let file = d.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let link = d.path().join("dangling");
    std::os::unix::fs::symlink(d.path().join("nowhere"), &link).unwrap();
    for (out, want) in [
        (file.clone(), "not a directory"),
        (file.join("sub"), "is not a directory"),
        (link, "dangling symbolic link"),
    ] {
        let t0 = Instant::now();
        let (code, err) = simulate(&big, &out);
        assert_eq!(code, 1, "{err}");
        assert!(err.contains(want), "{out:?}: {err}");
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "checked only after computing"
        );
    }
}

#[test]
fn a_second_concurrent_writer_fails_clearly() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config(d.path(), 21);
    let out = d.path().join("run");
    let held = rps3::report::out_dir::OutDir::open(&out).unwrap();
    let (code, err) = simulate(&cfg, &out);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("another rps3 run"), "{err}");
    drop(held);
    let (code, err) = simulate(&cfg, &out);
    assert_eq!(code, 0, "{err}");
    for f in ["timeseries.csv", "summary.json", "drive_forces.svg"] {
        assert!(out.join(f).exists(), "{f}");
    }
}

#[test]
fn a_killed_run_leaves_no_complete_looking_files() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("run");
    let (code, err) = simulate(&config(d.path(), 21), &out);
    assert_eq!(code, 0, "{err}");
    assert!(out.join("summary.json").exists());
    // A long run into the same directory, killed part-way.
    let big = config(d.path(), 2_000_000);
    let mut child = rps3()
        .args(["simulate", "--config", &big, "--out"])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Wait until the new run has cleaned the directory (the previous summary is gone).
    let t0 = Instant::now();
    while out.join("summary.json").exists() && t0.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
    child.kill().unwrap();
    child.wait().unwrap();
    for f in ["timeseries.csv", "summary.json", "drive_forces.svg"] {
        assert!(!out.join(f).exists(), "{f} visible after a killed run");
    }
    // The lock died with the process: the next run works.
    let (code, err) = simulate(&config(d.path(), 21), &out);
    assert_eq!(code, 0, "{err}");
}
