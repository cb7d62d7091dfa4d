//! Speed against time (the paper's Figs. 1 and 3: the same path at another speed): the linear
//! speed of a model point and the angular speed, from the exact derivatives.

use std::fmt::Write;

use glam::DVec3;

use crate::math::dual_quat::{pure, qconj, qmul, quat_to_vec4};
use crate::motion::{Motion, Side};

/// One sample: time, linear speed of the point, angular speed in radians per second.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedSample {
    /// Seconds.
    pub time: f64,
    /// `|d/dt (R(t) p + d(t))|`.
    pub linear: f64,
    /// `|omega| = |2 vec(q' q*)|`.
    pub angular: f64,
}

/// Speeds of `point` under `motion` at `count + 1` uniform times, from the exact derivatives
/// (`d/dt (q p q*) = q' p q* + q p q'*`).
pub fn speeds(motion: &impl Motion, point: DVec3, count: usize) -> Vec<SpeedSample> {
    let (a, b) = motion.domain();
    (0..=count)
        .map(|j| {
            let time = a + (b - a) * j as f64 / count.max(1) as f64;
            let (pose, d) = motion.pose_deriv(time, Side::After);
            let q = quat_to_vec4(pose.rotation);
            let dq = d.rotation;
            let p = pure(point);
            let rot_rate = (qmul(qmul(dq, p), qconj(q)) + qmul(qmul(q, p), qconj(dq))).truncate();
            let linear = (rot_rate + d.translation).length();
            let angular = (2.0 * qmul(dq, qconj(q)).truncate()).length();
            SpeedSample {
                time,
                linear,
                angular,
            }
        })
        .collect()
}

const COLORS: [&str; 2] = ["#1e3c8c", "#aa2828"];

/// Two charts stacked, linear speed above, angular speed (degrees per second) below, one
/// polyline per motion (`linear-M`, `angular-M`), with axes and ticks.
pub fn plot_svg(series: &[(String, Vec<SpeedSample>)]) -> String {
    let (w, h) = (800.0, 560.0);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#
    );
    let _ = writeln!(s, r##"<rect width="100%" height="100%" fill="#faf8f3"/>"##);
    let t0 = series
        .iter()
        .flat_map(|x| x.1.first())
        .map(|x| x.time)
        .fold(f64::INFINITY, f64::min);
    let t1 = series
        .iter()
        .flat_map(|x| x.1.last())
        .map(|x| x.time)
        .fold(f64::NEG_INFINITY, f64::max);
    for (row, (name, unit, get)) in [
        (
            "linear speed",
            "units/s",
            (|x: &SpeedSample| x.linear) as fn(&SpeedSample) -> f64,
        ),
        ("angular speed", "deg/s", |x: &SpeedSample| {
            x.angular.to_degrees()
        }),
    ]
    .into_iter()
    .enumerate()
    {
        let top = 30.0 + row as f64 * 270.0;
        let (left, right, bottom) = (70.0, w - 20.0, top + 210.0);
        let vmax = series
            .iter()
            .flat_map(|x| x.1.iter().map(get))
            .fold(0.0f64, f64::max)
            .max(1e-12)
            * 1.05;
        let x = |t: f64| left + (right - left) * (t - t0) / (t1 - t0).max(1e-12);
        let y = |v: f64| bottom - (bottom - top) * v / vmax;
        let _ = writeln!(
            s,
            r##"<g id="axes-{row}"><polyline points="{left},{top} {left},{bottom} {right},{bottom}" fill="none" stroke="#333"/>"##
        );
        for k in 0..=4 {
            let v = vmax * f64::from(k) / 4.0;
            let tt = t0 + (t1 - t0) * f64::from(k) / 4.0;
            let _ = writeln!(
                s,
                r##"<text x="{:.1}" y="{:.1}" font-family="sans-serif" font-size="12" text-anchor="end" fill="#333">{v:.3}</text>"##,
                left - 6.0,
                y(v) + 4.0
            );
            let _ = writeln!(
                s,
                r##"<text x="{:.1}" y="{:.1}" font-family="sans-serif" font-size="12" text-anchor="middle" fill="#333">{tt:.2} s</text>"##,
                x(tt),
                bottom + 16.0
            );
        }
        let _ = writeln!(
            s,
            r##"<text x="{left}" y="{:.1}" font-family="sans-serif" font-size="14" fill="#333">{name} ({unit})</text></g>"##,
            top - 8.0
        );
        for (m, (label, samples)) in series.iter().enumerate() {
            let pts: Vec<String> = samples
                .iter()
                .map(|p| format!("{:.1},{:.1}", x(p.time), y(get(p))))
                .collect();
            let c = COLORS[m.min(1)];
            let _ = writeln!(
                s,
                r#"<polyline id="{}-{m}" points="{}" fill="none" stroke="{c}" stroke-width="2"/>"#,
                if row == 0 { "linear" } else { "angular" },
                pts.join(" ")
            );
            if row == 0 {
                let _ = writeln!(
                    s,
                    r#"<text x="{:.1}" y="{:.1}" font-family="sans-serif" font-size="13" fill="{c}" text-anchor="end">{}</text>"#,
                    right,
                    top + 16.0 + 16.0 * m as f64,
                    label.replace('&', "&amp;").replace('<', "&lt;")
                );
            }
        }
    }
    s.push_str("</svg>\n");
    s
}
