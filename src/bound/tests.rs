//! Each path's velocity against a central difference of its positions, and each acceleration
//! bound against second differences at many times inside the interval.

use glam::{DQuat, DVec3, DVec4};

use super::*;
use crate::math::dual::Dual;
use crate::math::pose::Pose;
use crate::motion::{BezierMotion, Motion};

fn points() -> Vec<DVec3> {
    vec![
        DVec3::new(1.5, -0.5, 0.25),
        DVec3::new(-2.0, 1.0, 3.0),
        DVec3::ZERO,
    ]
}

fn check_path(p: &dyn RigidPath, a: f64, b: f64) {
    let h = 1e-5 * (b - a);
    for j in 1..40 {
        let t = a + (b - a) * f64::from(j) / 40.0;
        for y in points() {
            let x = |t: f64| p.state(t, Side::After).point(y);
            let fd = (x(t + h) - x(t - h)) / (2.0 * h);
            let v = p.state(t, Side::After).point_velocity(y);
            assert!(
                (fd - v).length() <= 1e-5 * (1.0 + v.length()),
                "t = {t}, y = {y}: velocity {v}, central difference {fd}"
            );
            let h2 = 1e-3 * (b - a);
            let acc = (x(t + h2) - 2.0 * x(t) + x(t - h2)) / (h2 * h2);
            let bound = p.accel_bound(a, b, y);
            assert!(
                acc.length() <= bound * (1.0 + 1e-3) + 1e-6,
                "t = {t}, y = {y}: second difference {} above the bound {bound}",
                acc.length()
            );
        }
    }
}

fn q(axis: DVec3, deg: f64) -> DQuat {
    DQuat::from_axis_angle(axis.normalize(), deg.to_radians())
}

#[test]
fn played_segments_have_their_velocities_and_bounds() {
    let (q0, q1) = (
        q(DVec3::new(1.0, 2.0, 0.5), 20.0),
        q(DVec3::new(0.0, 1.0, 1.0), 130.0),
    );
    let (p0, p1) = (DVec3::new(0.0, 1.0, 2.0), DVec3::new(3.0, -1.0, 0.5));
    let (t0, t1) = (0.5, 1.7);
    let tr = [
        TranslationSegment::Linear { t0, t1, p0, p1 },
        TranslationSegment::Cubic {
            t0,
            t1,
            controls: [p0, p0 + DVec3::new(2.0, 0.0, 1.0), p1 - DVec3::Y, p1],
        },
    ];
    let m = |a: DVec4| a * 0.4;
    let (v0, v1) = (DVec4::from(q0), DVec4::from(q1));
    let rot = [
        RotationSegment::Slerp { t0, t1, q0, q1 },
        RotationSegment::Nlerp { t0, t1, q0, q1 },
        RotationSegment::Cubic {
            t0,
            t1,
            controls: [
                v0,
                v0 + m(DVec4::new(1.0, 0.0, 0.5, 0.0)),
                v1 - m(DVec4::X),
                v1,
            ],
        },
    ];
    for t in tr {
        for r in rot {
            let path = PlayedPath::new(vec![(t0, t, r)], t1);
            check_path(&path, t0, t1);
            // And on a sub-interval, where the bounds are tighter (and finite).
            check_path(&path, 0.9, 1.1);
            for y in points() {
                assert!(path.accel_bound(0.9, 1.1, y).is_finite());
            }
        }
    }
}

fn motion() -> BezierMotion {
    let poses = vec![
        Pose::new(DQuat::IDENTITY, DVec3::ZERO),
        Pose::new(q(DVec3::Z, 80.0), DVec3::new(2.0, 1.0, 0.0)),
        Pose::new(
            q(DVec3::new(1.0, 1.0, 0.0), 150.0),
            DVec3::new(0.0, 3.0, 1.0),
        ),
        Pose::new(q(DVec3::X, 200.0), DVec3::new(-1.0, 0.0, 2.0)),
    ];
    let weights = vec![
        Dual::new(1.0, 0.0),
        Dual::new(2.5, 1.5),
        Dual::new(0.5, -2.0),
        Dual::new(1.0, 0.0),
    ];
    BezierMotion::try_new(poses, weights, 2.0).expect("a motion")
}

#[test]
fn the_exact_path_has_its_velocities_and_bounds() {
    let m = motion();
    let path = ExactPath::new(&m);
    check_path(&path, 0.0, 2.0);
    check_path(&path, 0.3, 0.5);
    check_path(&path, 1.9, 2.0);
}

#[test]
fn the_bound_holds_between_samples_and_is_tight() {
    let m = motion();
    let exact = ExactPath::new(&m);
    // A played path from keys of the motion at a few times, slerp and lerp.
    let times = [0.0, 0.35, 0.8, 1.2, 2.0];
    let mut pieces = Vec::new();
    for w in times.windows(2) {
        let (a, b) = (m.pose(w[0]), m.pose(w[1]));
        pieces.push((
            w[0],
            TranslationSegment::Linear {
                t0: w[0],
                t1: w[1],
                p0: a.translation,
                p1: b.translation,
            },
            RotationSegment::Slerp {
                t0: w[0],
                t1: w[1],
                q0: a.rotation,
                q1: b.rotation,
            },
        ));
    }
    let played = PlayedPath::new(pieces, 2.0);
    let c = certify(&exact, &played, 0.0, 2.0, &points(), 0.0);
    // The deviation sampled much more finely, with glam's slerp.
    let mut dense = 0.0f64;
    for j in 0..=40_000 {
        let t = 2.0 * f64::from(j) / 40_000.0;
        let k = times.partition_point(|&x| x <= t).clamp(1, times.len() - 1) - 1;
        let u = (t - times[k]) / (times[k + 1] - times[k]);
        let (a, b) = (m.pose(times[k]), m.pose(times[k + 1]));
        let r = a.rotation.slerp(b.rotation, u);
        let d = a.translation.lerp(b.translation, u);
        let e = m.pose(t);
        for y in points() {
            dense = dense.max((e.rotation * y + e.translation - (r * y + d)).length());
        }
    }
    assert!(
        c.bound >= dense,
        "bound {} below the dense maximum {dense}",
        c.bound
    );
    assert!(
        c.bound <= 1.15 * dense,
        "bound {} loose against {dense}",
        c.bound
    );
    assert!(c.sampled <= dense * (1.0 + 1e-9));
}

/// Two played paths (as re-keying compares them): the keys of a motion at 9 times against the
/// same motion's keys at 3 of them, bounded against a dense sampling with glam's slerp.
#[test]
fn two_played_paths_are_bounded_too() {
    let m = motion();
    let path = |times: &[f64]| {
        let pieces = times
            .windows(2)
            .map(|w| {
                let (a, b) = (m.pose(w[0]), m.pose(w[1]));
                (
                    w[0],
                    TranslationSegment::Linear {
                        t0: w[0],
                        t1: w[1],
                        p0: a.translation,
                        p1: b.translation,
                    },
                    RotationSegment::Slerp {
                        t0: w[0],
                        t1: w[1],
                        q0: a.rotation,
                        q1: b.rotation,
                    },
                )
            })
            .collect();
        PlayedPath::new(pieces, 2.0)
    };
    let fine: Vec<f64> = (0..=8).map(|i| 0.25 * f64::from(i)).collect();
    let coarse = [0.0, 1.0, 2.0];
    let c = certify(&path(&fine), &path(&coarse), 0.0, 2.0, &points(), 0.0);
    let play = |times: &[f64], t: f64| {
        let k = times.partition_point(|&x| x <= t).clamp(1, times.len() - 1) - 1;
        let u = (t - times[k]) / (times[k + 1] - times[k]);
        let (a, b) = (m.pose(times[k]), m.pose(times[k + 1]));
        (
            a.rotation.slerp(b.rotation, u),
            a.translation.lerp(b.translation, u),
        )
    };
    let mut dense = 0.0f64;
    for j in 0..=40_000 {
        let t = 2.0 * f64::from(j) / 40_000.0;
        let ((r1, d1), (r2, d2)) = (play(&fine, t), play(&coarse, t));
        for y in points() {
            dense = dense.max((r1 * y + d1 - (r2 * y + d2)).length());
        }
    }
    assert!(c.bound >= dense, "bound {} below {dense}", c.bound);
    assert!(
        c.bound <= 1.15 * dense,
        "bound {} loose against {dense}",
        c.bound
    );
    // Refined closer (what `verify --against` does where 10% does not decide): still above
    // the dense samples, and within 0.5% of them.
    let close = certify_within(
        &path(&fine),
        &path(&coarse),
        (0.0, 2.0),
        &points(),
        0.0,
        1.002,
    );
    assert!(close.bound >= dense, "bound {} below {dense}", close.bound);
    assert!(
        close.bound <= 1.005 * dense && close.bound <= c.bound,
        "bound {} loose against {dense} (10%: {})",
        close.bound,
        c.bound
    );
    // Asked to decide a check 0.1% above the dense samples (10% tightness alone leaves it
    // undecided): halved until the bound is within it, still above them.
    let check = 1.001 * dense;
    let decided = certify_deciding(
        &path(&fine),
        &path(&coarse),
        (0.0, 2.0),
        &points(),
        (0.0, TIGHT),
        check,
    );
    assert!(c.bound > check, "10% already decides: {} {check}", c.bound);
    assert!(
        decided.bound >= dense && decided.bound <= check,
        "bound {} against {dense}, check {check}",
        decided.bound
    );
}

/// One LINEAR segment (slerp, lerp) between two fixed poses over `[t0, t1]`, the path's whole
/// domain: as a [`PlayedPath`], and as written here from glTF's rules, held past its ends.
#[derive(Clone, Copy)]
struct Held {
    t0: f64,
    t1: f64,
}

impl Held {
    const Q: [(f64, f64, f64, f64); 2] = [(1.0, 2.0, 0.5, 20.0), (0.0, 1.0, 1.0, 60.0)];
    const P: [[f64; 3]; 2] = [[0.0, 1.0, 2.0], [0.5, 0.8, 2.1]];

    fn ends() -> ((DQuat, DQuat), (DVec3, DVec3)) {
        let q_of = |(x, y, z, deg): (f64, f64, f64, f64)| q(DVec3::new(x, y, z), deg);
        let (q0, q1) = (q_of(Self::Q[0]), q_of(Self::Q[1]));
        ((q0, q1), (DVec3::from(Self::P[0]), DVec3::from(Self::P[1])))
    }

    fn path(self) -> PlayedPath {
        let ((q0, q1), (p0, p1)) = Self::ends();
        let Held { t0, t1 } = self;
        PlayedPath::new(
            vec![(
                t0,
                TranslationSegment::Linear { t0, t1, p0, p1 },
                RotationSegment::Slerp { t0, t1, q0, q1 },
            )],
            t1,
        )
    }

    fn pose(self, t: f64) -> (DQuat, DVec3) {
        let ((q0, q1), (p0, p1)) = Self::ends();
        let u = ((t - self.t0) / (self.t1 - self.t0)).clamp(0.0, 1.0);
        (q0.slerp(q1, u), p0.lerp(p1, u))
    }
}

/// The bound between `a` and `b` over `span` holds their deviation at 20,000 times, each
/// played as written here, within 10% of it (and 1%).
fn bounded_as_held(a: Held, b: Held, span: (f64, f64)) {
    let c = certify(&a.path(), &b.path(), span.0, span.1, &points(), 0.0);
    let mut worst = 0.0f64;
    for j in 0..=20_000 {
        let t = span.0 + (span.1 - span.0) * f64::from(j) / 20_000.0;
        let ((ra, da), (rb, db)) = (a.pose(t), b.pose(t));
        for y in points() {
            worst = worst.max(((ra * y + da) - (rb * y + db)).length());
        }
    }
    assert!(worst > 0.0);
    assert!(
        worst <= c.bound,
        "dense {worst:e} above the bound {:e}",
        c.bound
    );
    assert!(
        c.bound <= TIGHT * worst * 1.01,
        "bound {:e}, dense {worst:e}",
        c.bound
    );
}

#[test]
fn a_path_that_stops_inside_the_interval_is_bounded_as_held_there() {
    // The input's last key at 1.0, a re-keyed segment to the same end pose at the f32 time
    // just after it (as a key time rounds): past 1.0 the input holds its end pose, as a glTF
    // player holds it, while its own state there still carries the end's rate. Checked
    // against a slerp written here, held past its ends, at dense times.
    let stop = 1.0;
    let late = stop + 1e-4;
    let input = Held { t0: 0.0, t1: stop };
    assert_eq!(input.path().domain(), (0.0, stop));
    let played = Held { t0: 0.0, t1: late };
    bounded_as_held(input, played, (stop - 1e-3, late));
    // Past both ends, the two hold the same pose: nothing to bound.
    let after = certify(
        &input.path(),
        &played.path(),
        late,
        late + 1.0,
        &points(),
        0.0,
    );
    assert!(after.bound <= 1e-12, "{after:?}");
    // And at the start: a played path from a key 1e-4 before the input's first, to the same
    // end, over an interval that begins before both (held at their first poses).
    let early = -1e-4;
    let played = Held {
        t0: early,
        t1: stop,
    };
    bounded_as_held(input, played, (2.0 * early, 1e-3));
    let before = certify(
        &input.path(),
        &played.path(),
        3.0 * early,
        2.0 * early,
        &points(),
        0.0,
    );
    assert!(before.bound <= 1e-12, "{before:?}");
}
