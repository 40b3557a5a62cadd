use decochain::report::*;
use std::fs;

#[test]
fn publishing_replaces_the_report_figures_and_keeps_the_bench_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    let figures = out.join("figures");
    fs::create_dir_all(&figures).unwrap();
    fs::write(figures.join("perf-scaling.svg"), "bench").unwrap();
    fs::write(figures.join("figure-renamed.svg"), "stale").unwrap();
    let staging = out.join("staging");
    fs::create_dir_all(staging.join("figures")).unwrap();
    fs::write(staging.join("figures").join("figure0.svg"), "new").unwrap();
    fs::write(staging.join("REPORT.md"), "# Report").unwrap();
    publish(&staging, out).unwrap();
    let read = |name: &str| fs::read_to_string(figures.join(name)).ok();
    assert_eq!(read("perf-scaling.svg").as_deref(), Some("bench"));
    assert_eq!(read("figure0.svg").as_deref(), Some("new"));
    assert_eq!(read("figure-renamed.svg"), None);
    assert_eq!(
        fs::read_to_string(out.join("REPORT.md")).unwrap(),
        "# Report"
    );
}

mod heatmap;
mod plot;
mod schematic;
