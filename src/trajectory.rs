//! Exact point trajectories as data: the `ratmotion trajectory` output.

use glam::DVec3;
use serde_json::{json, Value};

use crate::motion::{point_trajectory, Motion};
use crate::spec::SpecFile;

/// The trajectory of `point` under every motion of a spec, as JSON: per motion, rational
/// Bézier pieces of degree `2n` with homogeneous control points `H_k P = (w x, w y, w z, w)` and
/// the piece's time range. The point at time `t` of a piece is
/// `sum_k B_k^{2n}(u) (P_k.xyz) / sum_k B_k^{2n}(u) P_k.w`, `u = (t - start) / (end - start)`.
pub fn trajectory_json(spec: &SpecFile, point: DVec3) -> Value {
    let motions: Vec<Value> = spec
        .motions
        .iter()
        .map(|m| {
            let pieces: Vec<Value> = point_trajectory(m.motion.curve(), point)
                .into_iter()
                .map(|p| {
                    json!({
                        "start": p.start,
                        "end": p.end,
                        "degree": p.degree(),
                        "control_points": p.points.iter().map(|h| h.to_array()).collect::<Vec<_>>(),
                    })
                })
                .collect();
            json!({
                "name": m.name,
                "target": m.target,
                "pieces": pieces,
            })
        })
        .collect();
    json!({
        "point": point.to_array(),
        "form": "rational Bezier pieces; control_points are homogeneous [w*x, w*y, w*z, w]; \
                 u = (t - start) / (end - start)",
        "motions": motions,
    })
}
