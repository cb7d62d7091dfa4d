//! Speed against time (the paper's Figs. 1 and 3: the same path at another speed): the linear
//! speed of a model point and the angular speed, from the exact derivatives.

use glam::DVec3;

use super::{Anchor, Group, Item, Picture, Rgb, BACKGROUND};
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
pub fn speeds(motion: &(impl Motion + ?Sized), point: DVec3, count: usize) -> Vec<SpeedSample> {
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

const COLORS: [Rgb; 2] = [Rgb(30, 60, 140), Rgb(170, 40, 40)];
const INK: Rgb = Rgb(51, 51, 51);

fn label(at: [f64; 2], text: String, size: f64, color: Rgb, anchor: Anchor) -> Item {
    Item::Text {
        at,
        text,
        color,
        size,
        anchor,
    }
}

/// Two charts stacked, linear speed above, angular speed (degrees per second) below, one
/// polyline per motion (groups `linear-M`, `angular-M`), with axes and ticks (`axes-R`) and
/// the motions' names (`legend-M`); written as SVG or PNG like any picture.
pub fn plot(series: &[(String, Vec<SpeedSample>)]) -> Picture {
    let w = 800.0;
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
    type Row = (&'static str, &'static str, fn(&SpeedSample) -> f64);
    let rows: [Row; 2] = [
        ("linear speed", "units/s", |x| x.linear),
        ("angular speed", "deg/s", |x| x.angular.to_degrees()),
    ];
    let mut groups = Vec::new();
    for (row, (name, unit, get)) in rows.into_iter().enumerate() {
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
        let mut axes = vec![Item::Line {
            points: vec![[left, top], [left, bottom], [right, bottom]],
            stroke: INK,
            width: 1.0,
        }];
        for k in 0..=4 {
            let v = vmax * f64::from(k) / 4.0;
            let tt = t0 + (t1 - t0) * f64::from(k) / 4.0;
            axes.push(label(
                [left - 6.0, y(v) + 4.0],
                format!("{v:.3}"),
                12.0,
                INK,
                Anchor::End,
            ));
            axes.push(label(
                [x(tt), bottom + 16.0],
                format!("{tt:.2} s"),
                12.0,
                INK,
                Anchor::Middle,
            ));
        }
        axes.push(label(
            [left, top - 8.0],
            format!("{name} ({unit})"),
            14.0,
            INK,
            Anchor::Start,
        ));
        groups.push(Group {
            id: format!("axes-{row}"),
            items: axes,
        });
        for (m, (name, samples)) in series.iter().enumerate() {
            let c = COLORS[m.min(1)];
            groups.push(Group {
                id: format!("{}-{m}", if row == 0 { "linear" } else { "angular" }),
                items: vec![Item::Line {
                    points: samples.iter().map(|p| [x(p.time), y(get(p))]).collect(),
                    stroke: c,
                    width: 2.0,
                }],
            });
            if row == 0 {
                groups.push(Group {
                    id: format!("legend-{m}"),
                    items: vec![label(
                        [right, top + 16.0 + 16.0 * m as f64],
                        name.clone(),
                        13.0,
                        c,
                        Anchor::End,
                    )],
                });
            }
        }
    }
    Picture {
        width: 800,
        height: 560,
        background: BACKGROUND,
        groups,
    }
}
