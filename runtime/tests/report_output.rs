//! Report files: CSV determinism and layout, figures and snapshot strip
//! produced as real PNG/SVG files, summary JSON, errors on empty input.

use pushrec::record::Sample;
use pushrec::report::{
    csv_header, plot_overlay, plot_snapshots, snapshot_poses, write_csv, write_figures, write_report,
    ReportError, RunInfo, SnapshotParams, SnapshotPose, Tolerance, FIGURE_STEMS,
};
use std::path::{Path, PathBuf};

/// A fresh output directory under cargo's test scratch space.
fn out_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("report").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A push-recovery-like run: 2 s at 1 kHz, push 0.5–0.6 s, a damped
/// excursion of x, z and pitch afterwards, forces shifting front to hind.
fn synthetic_run(gain: f64) -> Vec<Sample> {
    (0..=2000)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let a = if t < 0.5 { 0.0 } else { (-(t - 0.5) * gain).exp() * ((t - 0.5) * 6.0).sin() };
            let mut s = Sample { t, mu: 0.25, ..Sample::default() };
            s.base_desired[2] = 0.45;
            s.q[0] = 0.15 * a;
            s.q[2] = 0.45 + 0.008 * a;
            s.q[4] = 0.02 * a;
            s.acc_desired = [-2.0 * a, 0.0, -0.1 * a, 0.0, -0.3 * a, 0.0];
            s.acc_admissible = s.acc_desired.map(|v| v.clamp(-1.0, 1.0));
            for l in 0..4 {
                let front = if l == 0 || l == 3 { 1.0 } else { -1.0 };
                let fz = 105.0 + 40.0 * front * a;
                s.force_true_local[l] = [12.0 * a + 1.0, 0.3 * a, fz];
                s.force_predicted_local[l] = [11.0 * a + 1.0, 0.0, fz - 2.0];
                for j in 0..3 {
                    s.tau[3 * l + j] = (5.0 + 3.0 * j as f64) * (1.0 + front * a);
                }
            }
            s.tau_limit = [30.0; 12];
            s.edge_moments = [20.0 - 15.0 * a, 25.0, 22.0, 25.0 + 10.0 * a];
            if (0.5..=0.6).contains(&t) {
                s.push = [250.0, 0.0, 0.0];
            }
            s.qp_iterations = 2 + (k % 3) as u32;
            s.qp_time_us = 3.0;
            s
        })
        .collect()
}

/// PNG signature, IHDR chunk, positive width and height; returns (w, h).
fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(bytes.len() > 2000, "{} is only {} bytes", path.display(), bytes.len());
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{} signature", path.display());
    assert_eq!(&bytes[12..16], b"IHDR");
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert!(w > 100 && h > 100, "{}: {w}×{h}", path.display());
    assert_eq!(&bytes[bytes.len() - 8..bytes.len() - 4], b"IEND", "{} is complete", path.display());
    (w, h)
}

fn assert_svg(path: &Path) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(text.contains("<svg") && text.trim_end().ends_with("</svg>"), "{}", path.display());
}

#[test]
fn csv_is_byte_identical_and_well_formed() {
    let dir = out_dir("csv");
    let run = synthetic_run(3.0);
    let (a, b) = (dir.join("a.csv"), dir.join("b.csv"));
    write_csv(&run, &a).unwrap();
    write_csv(&run, &b).unwrap();
    let (ta, tb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert_eq!(ta, tb);

    let text = String::from_utf8(ta).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), run.len() + 1);
    let header: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(header, csv_header());
    for name in ["t", "pitch_d", "acc_admissible_z", "tau_RH_KFE", "f_true_LH_n", "f_pred_RF_t2", "edge_41"] {
        assert!(header.contains(&name), "missing column {name}");
    }
    assert!(!header.iter().any(|h| h.contains("time_us")), "wall time is not logged");
    assert!(lines.iter().all(|l| l.split(',').count() == header.len()));

    let row: Vec<&str> = lines[1234].split(',').collect();
    let col = |name: &str| row[header.iter().position(|h| *h == name).unwrap()];
    let s = &run[1233];
    assert_eq!(col("x").parse::<f64>().unwrap(), s.q[0]);
    assert_eq!(col("f_true_LF_t1").parse::<f64>().unwrap(), s.force_true_local[0][0]);
    assert_eq!(col("min_edge_moment").parse::<f64>().unwrap(), s.min_edge_moment());
    assert_eq!(col("qp_iterations"), s.qp_iterations.to_string());
}

#[test]
fn report_writes_figures_summary_and_log() {
    let dir = out_dir("full");
    let run = synthetic_run(3.0);
    let info = RunInfo {
        scenario: "synthetic".into(),
        torque_law: "paper".into(),
        stability: "full".into(),
        backend: "dense".into(),
        robot: "test".into(),
    };
    let metrics = write_report(&run, &info, None, &Tolerance::default(), &dir).unwrap();
    assert!(metrics.x.max > 0.05);
    for stem in FIGURE_STEMS {
        png_size(&dir.join(format!("{stem}.png")));
        assert_svg(&dir.join(format!("{stem}.svg")));
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["run"]["backend"], "dense");
    assert!(json["metrics"]["x"]["rms"].as_f64().unwrap() > 0.0);
    assert_eq!(json["metrics"]["cone_true"].as_array().unwrap().len(), 4);
    assert!(dir.join("log.csv").metadata().unwrap().len() > 10_000);
}

#[test]
fn non_finite_data_is_drawn_not_fatal() {
    let dir = out_dir("nan");
    let mut run = synthetic_run(3.0);
    for s in &mut run[1500..] {
        s.q[0] = f64::NAN;
        s.force_true_local[2][2] = f64::INFINITY;
    }
    write_figures(&run, &dir).unwrap();
    png_size(&dir.join("fig_base.png"));
    let svg = std::fs::read_to_string(dir.join("fig_base.svg")).unwrap();
    assert!(svg.contains("non-finite values omitted"), "the panel is flagged");
}

#[test]
fn overlay_and_snapshot_strip_are_drawn() {
    let dir = out_dir("overlay");
    let (soft, stiff) = (synthetic_run(2.0), synthetic_run(6.0));
    plot_overlay(&[("low gains", &soft), ("high gains", &stiff)], &dir.join("overlay_gains")).unwrap();
    png_size(&dir.join("overlay_gains.png"));
    assert_svg(&dir.join("overlay_gains.svg"));

    let legs = |s: &Sample| -> [[[f64; 3]; 3]; 4] {
        let (x, z) = (s.q[0], s.q[2]);
        [(0.25, 1.0), (-0.25, 1.0), (-0.25, -1.0), (0.25, -1.0)].map(|(dx, y)| {
            [[x + dx, 0.185 * y, z], [x + dx + 0.05, 0.185 * y, z - 0.2], [dx, 0.185 * y, 0.0]]
        })
    };
    let poses = snapshot_poses(&soft, &[0.0, 0.55, 0.8, 1.2], legs);
    assert_eq!(poses.len(), 4);
    assert!((poses[1].time - 0.55).abs() < 1e-9 && poses[1].push[0] == 250.0);
    let params = SnapshotParams { slope_deg: 10.0, ..SnapshotParams::default() };
    plot_snapshots(&poses, &params, &dir.join("snapshots")).unwrap();
    let (w, h) = png_size(&dir.join("snapshots.png"));
    assert!(w > 3 * h, "a strip of four panels: {w}×{h}");
    assert_svg(&dir.join("snapshots.svg"));
}

#[test]
fn empty_input_is_an_error_naming_the_file() {
    let dir = out_dir("empty");
    let file = dir.join("log.csv");
    let err = write_csv(&[], &file).unwrap_err();
    assert!(matches!(&err, ReportError::Empty { file: f } if *f == file), "{err}");
    assert!(err.to_string().contains("log.csv"));
    assert!(matches!(write_figures(&[], &dir), Err(ReportError::Empty { .. })));
    assert!(matches!(plot_overlay(&[], &dir.join("o")), Err(ReportError::Empty { .. })));
    assert!(matches!(plot_overlay(&[("a", &[])], &dir.join("o")), Err(ReportError::Empty { .. })));
    let params = SnapshotParams::default();
    assert!(matches!(plot_snapshots(&[], &params, &dir.join("s")), Err(ReportError::Empty { .. })));
    let pose = SnapshotPose { time: 0.0, base: [0.0; 6], legs: [[[0.0; 3]; 3]; 4], push: [0.0; 3] };
    let bad = SnapshotParams { body_size: [0.0, 0.3, 0.1], ..params };
    assert!(matches!(plot_snapshots(&[pose], &bad, &dir.join("s")), Err(ReportError::Invalid { .. })));
    let info = RunInfo {
        scenario: "empty".into(),
        torque_law: "paper".into(),
        stability: "full".into(),
        backend: "dense".into(),
        robot: "test".into(),
    };
    let err = write_report(&[], &info, None, &Tolerance::default(), &dir).unwrap_err();
    assert!(matches!(err, ReportError::Empty { .. }), "{err}");
}
