//! A log–log scatter plot as SVG (error against run time), written directly: axes with decade
//! ticks and labels, one colour per series, each point labelled, and a legend.

use std::fmt::Write;

pub use crate::logging::plots::{Axes, Point, Series};

/// The plot of `series` on log–log axes, as an SVG document. Values ≤ 0 on the y axis (exact
/// answers) are drawn on a floor line at the bottom, labelled `0`.
pub fn scatter(title: &str, x_label: &str, y_label: &str, series: &[Series]) -> String {
    const W: f64 = 1000.0;
    const H: f64 = 640.0;
    let (left, right, top, bottom) = (90.0, 300.0, 50.0, 70.0);
    let (pw, ph) = (W - left - right, H - top - bottom);
    let axes = Axes::fit(series, [left, top, pw, ph]);
    let Axes { x0, x1, y0, y1, .. } = axes;
    let sx = |x: f64| axes.sx(x);
    let sy = |y: f64| axes.sy(y);
    let esc = |s: &str| s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;");
    let mut svg = String::new();
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(svg, r#"<rect width="{W}" height="{H}" fill="white"/>"#);
    let _ = writeln!(
        svg,
        r#"<text x="{}" y="28" font-size="16" text-anchor="middle">{}</text>"#,
        left + pw / 2.0,
        esc(title)
    );
    // Axes, decade ticks and grid.
    let _ = writeln!(
        svg,
        r#"<rect class="frame" x="{left}" y="{top}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
    );
    for d in x0 as i32..=x1 as i32 {
        let x = sx(10f64.powi(d));
        let _ = writeln!(
            svg,
            r##"<line x1="{x:.1}" y1="{top}" x2="{x:.1}" y2="{}" stroke="#ddd"/><text x="{x:.1}" y="{}" text-anchor="middle">1e{d}</text>"##,
            top + ph,
            top + ph + 18.0
        );
    }
    for d in (y0 as i32 + 1)..=y1 as i32 {
        let y = sy(10f64.powi(d));
        let _ = writeln!(
            svg,
            r##"<line x1="{left}" y1="{y:.1}" x2="{}" y2="{y:.1}" stroke="#ddd"/><text x="{}" y="{:.1}" text-anchor="end">1e{d}</text>"##,
            left + pw,
            left - 6.0,
            y + 4.0
        );
    }
    let floor = sy(0.0);
    let _ = writeln!(
        svg,
        r##"<line x1="{left}" y1="{floor:.1}" x2="{}" y2="{floor:.1}" stroke="#999" stroke-dasharray="4 3"/><text x="{}" y="{:.1}" text-anchor="end">0</text>"##,
        left + pw,
        left - 6.0,
        floor + 4.0
    );
    let _ = writeln!(
        svg,
        r#"<text class="x-label" x="{}" y="{}" text-anchor="middle">{}</text>"#,
        left + pw / 2.0,
        H - 20.0,
        esc(x_label)
    );
    let _ = writeln!(
        svg,
        r#"<text class="y-label" x="20" y="{}" text-anchor="middle" transform="rotate(-90 20 {})">{}</text>"#,
        top + ph / 2.0,
        top + ph / 2.0,
        esc(y_label)
    );
    const COLOURS: [&str; 8] = ["#3c8cff", "#ff8c28", "#50c878", "#e650a0", "#c8a800", "#9670e6", "#20a0b0", "#606060"];
    let marker = |m: usize, x: f64, y: f64, c: &str, class: &str| match m % 3 {
        0 => format!(r#"<circle class="{class}" cx="{x:.1}" cy="{y:.1}" r="4.5" fill="{c}">"#),
        1 => format!(r#"<rect class="{class}" x="{:.1}" y="{:.1}" width="8" height="8" fill="{c}">"#, x - 4.0, y - 4.0),
        _ => format!(
            r#"<polygon class="{class}" points="{:.1},{y:.1} {x:.1},{:.1} {:.1},{y:.1} {x:.1},{:.1}" fill="{c}">"#,
            x - 5.0,
            y - 5.0,
            x + 5.0,
            y + 5.0
        ),
    };
    let close = |m: usize| ["</circle>", "</rect>", "</polygon>"][m % 3];
    for (k, s) in series.iter().enumerate() {
        let c = COLOURS[s.colour % COLOURS.len()];
        for (x, y, label) in &s.points {
            let (px, py) = (sx(*x), sy(*y));
            let _ = writeln!(
                svg,
                r#"{}<title>{}: {} ({x:.3e}, {y:.3e})</title>{}<text x="{:.1}" y="{:.1}" font-size="9" fill="{c}">{}</text>"#,
                marker(s.marker, px, py, c, "point"),
                esc(&s.name),
                esc(label),
                close(s.marker),
                px + 6.0,
                py - 5.0,
                esc(label)
            );
        }
        let ly = top + 14.0 + 18.0 * k as f64;
        let _ = writeln!(
            svg,
            r#"{}{}<text class="legend" x="{}" y="{}">{}</text>"#,
            marker(s.marker, W - right + 20.0, ly, c, "key"),
            close(s.marker),
            W - right + 30.0,
            ly + 4.0,
            esc(&s.name)
        );
    }
    svg.push_str("</svg>\n");
    svg
}
