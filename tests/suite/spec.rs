//! The motion spec contract: every form it accepts, and an error naming the file, line,
//! column and field for what it refuses.

use std::f64::consts::FRAC_1_SQRT_2;
use std::path::Path;

use glam::{DMat3, DQuat, DVec3};
use ratmotion::Motion;
use ratmotion::{AnyMotion, SpecError, SpecFile};

fn parse(text: &str) -> Result<SpecFile, SpecError> {
    SpecFile::parse(text.as_bytes(), Path::new("spec.json"))
}

fn err(text: &str) -> (usize, String, String) {
    match parse(text) {
        Err(SpecError::Invalid {
            line,
            field,
            message,
            file,
            ..
        }) => {
            assert_eq!(file, Path::new("spec.json"));
            (line, field.to_string(), message)
        }
        Err(e) => panic!("unexpected error {e}"),
        Ok(s) => panic!("accepted: {s:?}"),
    }
}

#[test]
fn rotation_forms_agree() {
    let text = r#"{"motions": [
      {"poses": [{"rotation": {"quaternion": [0, 0, 2, 2]}}, {}]},
      {"poses": [{"rotation": {"axis": [0, 0, 5], "angle_deg": 90}}, {}]},
      {"poses": [{"rotation": {"axis": [0, 0, 1], "angle_rad": 1.5707963267948966}}, {}]},
      {"poses": [{"rotation": {"euler_deg": [0, 0, 90]}}, {}]}
    ]}"#;
    let spec = parse(text).unwrap();
    assert!(!spec.single);
    for m in &spec.motions {
        let AnyMotion::Bezier(b) = &m.motion else {
            panic!()
        };
        let q = b.poses()[0].rotation;
        let expected = DQuat::from_xyzw(0.0, 0.0, FRAC_1_SQRT_2, FRAC_1_SQRT_2);
        assert!(q.dot(expected).abs() > 1.0 - 1e-15, "{q}");
    }
}

#[test]
fn euler_is_blenders_xyz_mode() {
    // Blender XYZ Euler (90, 0, 90): R = Rz(90) Rx(90) sends X to Y and Y to Z.
    let spec = parse(r#"{"poses": [{"rotation": {"euler_deg": [90, 0, 90]}}, {}]}"#).unwrap();
    let AnyMotion::Bezier(b) = &spec.motions[0].motion else {
        panic!()
    };
    let r = DMat3::from_quat(b.poses()[0].rotation);
    assert!((r * DVec3::X - DVec3::Y).length() < 1e-15);
    assert!((r * DVec3::Y - DVec3::Z).length() < 1e-15);
    // (30, 45, 60) against the matrix product Rz Ry Rx written out.
    let spec = parse(r#"{"poses": [{"rotation": {"euler_deg": [30, 45, 60]}}, {}]}"#).unwrap();
    let AnyMotion::Bezier(b) = &spec.motions[0].motion else {
        panic!()
    };
    let (x, y, z) = (30f64.to_radians(), 45f64.to_radians(), 60f64.to_radians());
    let rx = DMat3::from_cols_array(&[1., 0., 0., 0., x.cos(), x.sin(), 0., -x.sin(), x.cos()]);
    let ry = DMat3::from_cols_array(&[y.cos(), 0., -y.sin(), 0., 1., 0., y.sin(), 0., y.cos()]);
    let rz = DMat3::from_cols_array(&[z.cos(), z.sin(), 0., -z.sin(), z.cos(), 0., 0., 0., 1.]);
    let expected = rz * ry * rx;
    let got = DMat3::from_quat(b.poses()[0].rotation);
    assert!((got - expected)
        .to_cols_array()
        .iter()
        .all(|v| v.abs() < 1e-15));
}

#[test]
fn weight_forms_and_defaults() {
    let spec = parse(
        r#"{"poses": [{"weight": 2}, {"weight": [3, -1]}, {"weight": {"real": 0.5, "dual": 4}},
                      {"weight": {"real": 1.5}}, {}]}"#,
    )
    .unwrap();
    let AnyMotion::Bezier(b) = &spec.motions[0].motion else {
        panic!()
    };
    let w: Vec<(f64, f64)> = b.weights().iter().map(|w| (w.re, w.du)).collect();
    assert_eq!(w, vec![(2., 0.), (3., -1.), (0.5, 4.), (1.5, 0.), (1., 0.)]);
    assert_eq!(b.duration(), 1.0);
    assert_eq!(b.poses()[4].translation, DVec3::ZERO);
}

#[test]
fn signs_are_made_continuous_unless_kept() {
    let text = |keep: bool| {
        format!(
            r#"{{"keep_signs": {keep}, "poses": [{{"rotation": {{"quaternion": [0, 0, 0, 1]}}}},
               {{"rotation": {{"quaternion": [0, 0, 0.6, -0.8]}}}}]}}"#
        )
    };
    let flipped = parse(&text(false)).unwrap();
    let AnyMotion::Bezier(b) = &flipped.motions[0].motion else {
        panic!()
    };
    assert!(b.poses()[1].rotation.w > 0.0);
    let kept = parse(&text(true)).unwrap();
    let AnyMotion::Bezier(k) = &kept.motions[0].motion else {
        panic!()
    };
    assert!(k.poses()[1].rotation.w < 0.0);
    // The two curves differ between the ends (the long way round against the short one).
    let (pf, pk) = (
        flipped.motions[0].motion.pose(0.5),
        kept.motions[0].motion.pose(0.5),
    );
    assert!(pf.rotation.dot(pk.rotation).abs() < 0.9);
}

#[test]
fn bspline_and_interpolate_fields() {
    let spec = parse(
        r#"{"motions": [
          {"kind": "bspline", "duration": 4, "poses": [{}, {"translation": [1, 0, 0]}, {"translation": [2, 1, 0]}, {"translation": [3, 0, 0]}, {"translation": [4, 0, 1]}]},
          {"kind": "bspline", "degree": 2, "knots": [0, 0, 0, 0.5, 0.5, 1, 1, 1], "poses": [{}, {}, {}, {}, {}]},
          {"kind": "interpolate", "poses": [{"time": 0.5}, {"time": 1.5, "translation": [1, 0, 0]}, {"time": 2, "translation": [0, 1, 0]}]}
        ]}"#,
    )
    .unwrap();
    let AnyMotion::BSpline(b0) = &spec.motions[0].motion else {
        panic!()
    };
    assert_eq!(b0.degree(), 3);
    assert_eq!(b0.knots(), &[0., 0., 0., 0., 2., 4., 4., 4., 4.]);
    let AnyMotion::BSpline(b1) = &spec.motions[1].motion else {
        panic!()
    };
    assert_eq!(b1.continuity_at(0.5), Some(0));
    let AnyMotion::Interpolate(i) = &spec.motions[2].motion else {
        panic!()
    };
    assert_eq!(i.spline().degree(), 2, "lowered to poses - 1");
    assert_eq!(spec.motions[2].motion.domain(), (0.5, 2.0));
}

#[test]
fn refusals_name_line_field_and_expectation() {
    #[rustfmt::skip]
    let cases: &[(&str, usize, &str, &str)] = &[
        ("{\"poses\": [{}, {\"wieght\": 2}]}", 1, "poses[1].wieght", "unknown field `wieght`"),
        ("{\n\"poses\": [{},\n {\"weight\": 0}]}", 3, "poses[1].weight", "must be non-zero"),
        ("{\"poses\": [{}, {\"weight\": [1]}]}", 1, "poses[1].weight", "[w, w0]"),
        ("{\"poses\": [{}, {\"weight\": \"one\"}]}", 1, "poses[1].weight", "a weight: a number"),
        ("{\"poses\": [{\"rotation\": {\"quaternion\": [0, 0, 0, 0]}}, {}]}", 1, "poses[0].rotation", "quaternion is zero"),
        ("{\"poses\": [{\"rotation\": {\"axis\": [0, 0, 0], \"angle_deg\": 3}}, {}]}", 1, "poses[0].rotation", "axis is zero"),
        ("{\"poses\": [{\"rotation\": {\"axis\": [0, 0, 1]}}, {}]}", 1, "poses[0].rotation", "a rotation is one of"),
        ("{\"poses\": [{\"rotation\": {\"quaternion\": [0, 0, 1]}}, {}]}", 1, "poses[0].rotation.quaternion", "invalid length 3"),
        ("{\"poses\": [{\"translation\": [1, 2]}, {}]}", 1, "poses[0].translation", "invalid length 2"),
        ("{\"poses\": [{\"translation\": [1e999, 2, 3]}, {}]}", 1, "poses[0].translation[0]", "number out of range"),
        ("{\"poses\": [{}]}", 1, "poses", "at least 2 poses"),
        ("{\"poses\": []}", 1, "poses", "at least 2 poses"),
        ("{\"kind\": \"bezier\"}", 1, "", "missing field `poses`"),
        ("{\"kind\": \"nurbs\", \"poses\": [{}, {}]}", 1, "kind", "unknown variant `nurbs`"),
        ("{\"duration\": 0, \"poses\": [{}, {}]}", 1, "duration", "positive number of seconds"),
        ("{\"duration\": -2, \"poses\": [{}, {}]}", 1, "duration", "positive number"),
        ("{\"poses\": [{\"time\": 1}, {}]}", 1, "poses[0].time", "belongs to interpolate"),
        ("{\"knots\": [0, 0, 1, 1], \"poses\": [{}, {}]}", 1, "knots", "belongs to bspline"),
        ("{\"degree\": 3, \"poses\": [{}, {}]}", 1, "degree", "poses - 1 = 1"),
        ("{\"kind\": \"bspline\", \"degree\": 4, \"poses\": [{}, {}, {}]}", 1, "degree", "at least 5 poses"),
        ("{\"kind\": \"bspline\", \"degree\": 0, \"poses\": [{}, {}, {}]}", 1, "degree", "at least 1"),
        ("{\"kind\": \"bspline\", \"degree\": -1, \"poses\": [{}, {}, {}]}", 1, "degree", "invalid value"),
        ("{\"kind\": \"bspline\", \"degree\": 1, \"knots\": [0, 0, 1, 1], \"poses\": [{}, {}, {}]}", 1, "knots", "expected 5 knots"),
        ("{\"kind\": \"bspline\", \"degree\": 1, \"knots\": [0, 0, 0.7, 0.5, 1, 1], \"poses\": [{}, {}, {}, {}]}", 1, "knots", "must not decrease"),
        ("{\"kind\": \"bspline\", \"degree\": 1, \"knots\": [0, 0.1, 0.5, 1, 1], \"poses\": [{}, {}, {}]}", 1, "knots", "clamped"),
        ("{\"kind\": \"interpolate\", \"poses\": [{\"time\": 0}, {}]}", 1, "poses[1].time", "needs a time"),
        ("{\"kind\": \"interpolate\", \"poses\": [{\"time\": 1}, {\"time\": 1}]}", 1, "poses[1].time", "increase strictly"),
        ("{\"kind\": \"interpolate\", \"poses\": [{\"time\": 2}, {\"time\": 1}]}", 1, "poses[1].time", "increase strictly"),
        ("{\"kind\": \"interpolate\", \"duration\": 2, \"poses\": [{\"time\": 0}, {\"time\": 1}]}", 1, "duration", "remove `duration`"),
        ("{\"poses\": [{}, {\"weight\": -1}]}", 1, "", "undefined near t = 0.500000 s"),
        ("{\"motions\": [{\"poses\": [{}, {}]}], \"name\": \"x\"}", 1, "", "not both"),
        ("{\"motions\": []}", 1, "motions", "empty"),
        ("{\"motions\": [{\"poses\": [{}, {}]},\n {\"poses\": [{}, {\"weight\": 0}]}]}", 2, "motions[1].poses[1].weight", "non-zero"),
        ("{\"motions\": [{\"poses\": [{}, {}]},\n {\"kind\": \"interpolate\", \"poses\": [{\"time\": 3}, {\"time\": 1}]}\n]}", 2, "motions[1].poses[1].time", "increase strictly"),
        ("{\"motions\": [{\"motions\": []}]}", 1, "motions[0].motions", "only a file's top level"),
        ("{\"poses\": [{}, {}]} trailing", 1, "", "trailing characters"),
        ("{\"poses\": [{}, {}]", 1, "", "EOF"),
        ("\u{feff}{\"poses\": [{}, {}]}", 1, "", "expected value"),
        ("", 1, "", "EOF"),
    ];
    let mut failures = Vec::new();
    for &(text, line, field, needle) in cases {
        let (l, f, m) = err(text);
        if (l, f.as_str()) != (line, field) || !m.contains(needle) {
            failures.push(format!("{text:?}\n  got line {l}, field {f:?}: {m}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn error_display_names_file_line_column_and_field() {
    let e = SpecFile::parse(
        b"{\"poses\": [{},\n  {\"weight\": 0}]}",
        Path::new("dir/m.json"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("dir/m.json:2:"), "{e}");
    assert!(e.contains("poses[1].weight: "), "{e}");
    let io = SpecFile::load(Path::new("/nonexistent/spec.json"))
        .unwrap_err()
        .to_string();
    assert!(io.contains("/nonexistent/spec.json"), "{io}");
}

#[test]
fn written_bezier_specs_read_back_to_the_same_motion() {
    let spec = parse(
        r#"{"name": "m", "target": "node", "duration": 2.5, "keep_signs": true,
            "poses": [{"translation": [1, 2, 3], "rotation": {"axis": [1, 2, 3], "angle_deg": 200}, "weight": [2, 1]},
                      {"rotation": {"quaternion": [0, 0, 0, -1]}, "weight": 3}]}"#,
    )
    .unwrap();
    let text = serde_json::to_string(&spec.to_json().unwrap()).unwrap();
    let back = parse(&text).unwrap();
    assert_eq!(back.motions[0].name.as_deref(), Some("m"));
    assert_eq!(back.motions[0].target.as_deref(), Some("node"));
    for j in 0..=20 {
        let t = 2.5 * f64::from(j) / 20.0;
        let (a, b) = (
            spec.motions[0].motion.eval(t),
            back.motions[0].motion.eval(t),
        );
        assert!((a - b).max_abs() < 1e-14, "t {t}");
    }
    // A B-spline is written back as one (controls as poses with dual weights, its knots):
    // the same motion read back.
    let bs = parse(
        r#"{"kind": "bspline", "degree": 2, "duration": 2, "knots": [0, 0, 0, 0.3, 1, 1, 1],
            "poses": [{}, {"translation": [1, 0, 0], "weight": [2, 0.5]},
                      {"rotation": {"axis": [0, 0, 1], "angle_deg": 90}}, {"translation": [0, 2, 1]}]}"#,
    )
    .unwrap();
    let back = parse(&serde_json::to_string(&bs.to_json().unwrap()).unwrap()).unwrap();
    for j in 0..=20 {
        let t = 2.0 * f64::from(j) / 20.0;
        let (a, b) = (bs.motions[0].motion.eval(t), back.motions[0].motion.eval(t));
        assert!((a - b).max_abs() < 1e-12, "t {t}");
    }
    // Interpolating motions are refused.
    let im = parse(
        r#"{"kind": "interpolate", "poses": [{"time": 0}, {"time": 1, "translation": [1, 0, 0]}]}"#,
    )
    .unwrap();
    assert!(im
        .to_json()
        .unwrap_err()
        .to_string()
        .contains("only bezier"));
}

#[test]
fn start_delays_bezier_and_bspline_motions_and_is_written_back() {
    for body in [
        r#""kind": "bezier", "duration": 2, "poses": [{}, {"translation": [1, 2, 0], "weight": [2, 1]}, {"rotation": {"axis": [0, 0, 1], "angle_deg": 90}}]"#,
        r#""kind": "bspline", "duration": 2, "poses": [{}, {"translation": [1, 0, 0]}, {"translation": [1, 1, 0]}, {"rotation": {"axis": [1, 0, 0], "angle_deg": 60}}, {"translation": [0, 1, 2]}]"#,
    ] {
        let plain = parse(&format!("{{{body}}}")).unwrap();
        let late = parse(&format!("{{\"start\": 0.7, {body}}}")).unwrap();
        let (a, b) = (&plain.motions[0].motion, &late.motions[0].motion);
        assert_eq!(a.domain(), (0.0, 2.0));
        assert_eq!(b.domain(), (0.7, 2.7));
        for i in 0..=20 {
            let t = 0.1 * f64::from(i);
            let (p, q) = (a.pose(t), b.pose(t + 0.7));
            assert!(p.translation.distance(q.translation) < 1e-12, "{body} {t}");
            assert!(p.rotation.dot(q.rotation).abs() > 1.0 - 1e-15);
        }
        // Written back with its start, and read back to the same motion.
        let json = late.to_json().unwrap();
        assert_eq!(json["start"], 0.7, "{json}");
        let again = parse(&json.to_string()).unwrap();
        assert_eq!(again.motions[0].motion.domain(), (0.7, 2.7));
        let (p, q) = (again.motions[0].motion.pose(1.9), b.pose(1.9));
        assert!(p.translation.distance(q.translation) < 1e-12);
    }
    for (text, says) in [
        (
            r#"{"start": -0.5, "poses": [{}, {}]}"#,
            "at least 0 seconds",
        ),
        (r#"{"start": 1e400, "poses": [{}, {}]}"#, ""),
        (
            r#"{"kind": "interpolate", "start": 1, "poses": [{"time": 0}, {"time": 1}]}"#,
            "remove `start`",
        ),
        (
            r#"{"motions": [{"poses": [{}, {}]}], "start": 1}"#,
            "not both",
        ),
    ] {
        let (_, _, m) = err(text);
        assert!(m.contains(says), "{text}: {m}");
    }
}

#[test]
fn relative_poses_need_a_node_and_errors_sit_at_their_field() {
    let (line, field, m) =
        err("{\"poses\": [{},\n {\"rotate\": {\"axis\": [1, 0, 0], \"angle_deg\": 5}}]}");
    assert_eq!((line, field.as_str()), (2, "poses[1].rotate"));
    assert!(m.contains("relative to a node's rest pose"), "{m}");
    let (line, field, _) = err("{\"poses\": [{},\n\n {\"translate\": [1, 0, 0]}]}");
    assert_eq!((line, field.as_str()), (3, "poses[1].translate"));
    // Node poses need a scene; without one the spec says so (and no warning is made).
    let e = parse("{\"poses\": [{\"node\": \"A\"}, {}]}").unwrap_err();
    assert!(e.needs_scene(), "{e}");
    // A cross-field error of one motion is placed at its field, not at the end of the file.
    let (line, field, _) =
        err("{\n \"duration\": 1,\n \"degree\": 5,\n \"poses\": [{}, {}]\n}\n\n\n");
    assert_eq!((line, field.as_str()), (3, "degree"));
}
