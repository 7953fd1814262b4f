//! The report's error statistics against closed forms, and its page self-contained.

use bragg_view::report::{ReportFrame, ReportInput, TruthFrame, error_stats, render_html};

fn frame(id: &str, dx: f64) -> ReportFrame {
    ReportFrame {
        frame: id.into(),
        time_s: None,
        tip_mm: [dx, 10.0, 0.0],
        centerline_mm: vec![[dx, 0.0, 0.0], [dx, 10.0, 0.0]],
        curvature_per_mm: vec![0.01, 0.02],
    }
}

fn truth(id: &str) -> TruthFrame {
    TruthFrame {
        frame: id.into(),
        tip_mm: [0.0, 10.0, 0.0],
        centerline_mm: vec![[0.0, 0.0, 0.0], [0.0, 10.0, 0.0]],
    }
}

/// Frames shifted by 3 and 4 mm from their truth: mean 3.5, RMS √12.5, max 4; each
/// centreline is off by its shift at every point.
#[test]
fn errors_are_the_shifts() {
    let frames = [frame("a", 3.0), frame("b", 4.0), frame("c", 100.0)];
    let s = error_stats(&frames, &[truth("a"), truth("b")]).expect("matched");
    assert_eq!(s.matched, 2);
    assert!((s.tip_mean_mm - 3.5).abs() < 1e-12);
    assert!((s.tip_rms_mm - 12.5f64.sqrt()).abs() < 1e-12);
    assert!((s.tip_max_mm - 4.0).abs() < 1e-12);
    assert!((s.shape_rms_mm.expect("shapes") - 3.5).abs() < 1e-12);
    assert!((s.shape_max_mm.expect("shapes") - 4.0).abs() < 1e-12);
    assert!(error_stats(&frames, &[truth("zz")]).is_none());
}

#[test]
fn the_page_is_self_contained() {
    let input = ReportInput {
        title: "<rec>".into(),
        nodes: vec!["n1".into(), "n2".into()],
        frames: vec![frame("a", 3.0), frame("b", 4.0)],
        rejected: 1,
        truth: Some(vec![truth("a")]),
    };
    let html = render_html(&input);
    assert!(html.starts_with("<!doctype html>"));
    assert_eq!(html.matches("<svg").count(), 3);
    assert!(html.contains("id=\"errors\""));
    assert!(html.contains("&lt;rec&gt;") && !html.contains("<rec>"));
    assert!(!html.contains("http") && !html.contains("<script"));
    assert!(html.contains("2 good frames, 1 rejected"));
}
