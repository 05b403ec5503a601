//! `detumble run --report` writes a self-contained `report.html` into the run's folder (and
//! only when asked); the page's content is checked by `crates/detumble/tests/replay.rs` and,
//! in a real browser, by `tools/report/test/browser_test.mjs`.

use std::process::Command;

#[test]
fn run_with_report_writes_report_html() {
    let dir = std::env::temp_dir().join(format!("detumble-report-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let run = |extra: &[&str], out: &std::path::Path| {
        let o = Command::new(env!("CARGO_BIN_EXE_detumble"))
            .args([
                "run",
                "sim1_deformable",
                "--set",
                "duration=3",
                "--set",
                "effector.schedule=[0.0, 2.0]",
                "--no-plots",
            ])
            .args(extra)
            .arg("--out")
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    run(&[], &dir.join("plain"));
    assert!(!dir.join("plain/sim1_deformable/report.html").exists(), "no report unless asked");
    run(&["--report"], &dir.join("with"));
    let html = std::fs::read_to_string(dir.join("with/sim1_deformable/report.html")).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>") && html.trim_end().ends_with("</html>"));
    for needle in ["id=\"detumble-meta\"", "id=\"detumble-frames-0\"", "Summary metrics", "three.js"] {
        assert!(html.contains(needle), "{needle} missing");
    }
    // 3 s at 20 Hz: 60 frames of a few hundred bytes, the viewer (~0.6 MB) and the figures
    assert!(html.len() < 2_000_000, "{} bytes", html.len());
    let _ = std::fs::remove_dir_all(&dir);
}
