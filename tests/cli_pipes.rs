//! Writing to a closed pipe (`rps3 check … | head -1`) never panics (exit 101) and never
//! changes the command's exit code; the same with stderr closed. The pipes' read ends are
//! closed before the command starts, so every write fails with EPIPE (deterministic).

use std::process::{Command, Stdio};

fn closed_pipe() -> std::io::PipeWriter {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    writer
}

/// `args` run with stdout (and, if `stderr_too`, stderr) on a closed pipe => exit code.
fn run_closed(args: &[&str], stderr_too: bool) -> i32 {
    let dir = tempfile::tempdir().unwrap();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_rps3"));
    cmd.args(args).current_dir(dir.path()).stdout(closed_pipe());
    if stderr_too {
        cmd.stderr(closed_pipe());
    } else {
        cmd.stderr(Stdio::piped());
    }
    let out = cmd.output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    out.status.code().unwrap_or(-1)
}

#[test]
fn closed_stdout_and_stderr_never_panic() {
    let sim_toml = {
        let p = std::env::temp_dir().join(format!("rps3-pipe-{}.toml", std::process::id()));
        let text = String::from_utf8(
            Command::new(env!("CARGO_BIN_EXE_rps3"))
                .args(["preset", "zhang2018-regular"])
                .output()
                .unwrap()
                .stdout,
        )
        .unwrap()
        .replace("samples = 1001", "samples = 21");
        std::fs::write(&p, text).unwrap();
        p
    };
    let sim = sim_toml.to_str().unwrap();
    let cases: &[(&[&str], i32)] = &[
        (&["presets"], 0),
        (&["preset", "zhang2018"], 0),
        (&["validate", "--config", "zhang2018"], 0),
        (&["check", "--config", "zhang2018"], 4),
        (
            &[
                "check",
                "--config",
                "zhang2018-regular",
                "--pose",
                "0,0.515,65",
            ],
            0,
        ),
        (&["check", "--config", "no-such-robot"], 3),
        (&["simulate", "--config", sim, "--out", "run"], 0),
        (&["simulate", "--config", "zhang2018", "--out", "sing"], 4),
        (&["--help"], 0),
        (&["check"], 2),
    ];
    for stderr_too in [false, true] {
        for (args, want) in cases {
            assert_eq!(
                run_closed(args, stderr_too),
                *want,
                "{args:?}, stderr closed: {stderr_too}"
            );
        }
    }
    let _ = std::fs::remove_file(&sim_toml);
}
