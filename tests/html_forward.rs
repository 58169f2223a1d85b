//! `rps3 forward` writes `report.html` (docs/interface.md "HTML report"): a self-contained page
//! beside timeseries.csv and summary.json, with the run's rows (1001 here), the forward plots
//! and the stick/slip events, ≤ 10 MB, written before summary.json (older than it).

use std::process::Command;

#[test]
fn forward_writes_a_self_contained_report() {
    let d = tempfile::tempdir().unwrap();
    let base =
        rps3::model::config::to_toml(&rps3::model::presets::preset("zhang2018-regular").unwrap());
    let cfg = d.path().join("f.toml");
    std::fs::write(
        &cfg,
        format!("{base}\n[forward]\nduration = 0.05\nsamples = 1001\ndrive = \"inverse\"\n"),
    )
    .unwrap();
    let out = d.path().join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_rps3"))
        .args([
            "forward",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    let code = o.status.code().unwrap_or(-1);
    // Exit 0, or 4 for a run that stopped early: the report is written either way.
    assert!(code == 0 || code == 4, "{code}\n{stdout}\n{stderr}");
    assert!(stdout.contains("report.html"), "{stdout}");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.len() <= 10_000_000, "{} bytes", html.len());
    eprintln!("report.html: {} bytes", html.len());
    for s in [
        "aria-label=\"time\"",
        "\"command\":\"forward\"",
        "Stuck joints",
        "Energy balance",
        "timeseries.csv",
    ] {
        assert!(html.contains(s), "{s}");
    }
    assert!(
        !html.contains("src=\"http") && !html.contains("href=\"http"),
        "nothing fetched"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let rows = json["rows"].as_u64().unwrap() as usize;
    // One time per row in the page's data.
    let data = &html[html.find("id=\"run-data\">").unwrap()..];
    let time = &data[data.find("\"time\":[").unwrap() + 8..];
    let n = time[..time.find(']').unwrap()].split(',').count();
    assert_eq!(n, rows);
    assert_eq!(code == 4, !json["failure"].is_null());
    assert_eq!(
        json["failure"].is_null(),
        !html.contains("\"kind\":\"failure\"")
    );
}
