//! Keys per tolerance, and growth: run by `bench/run.sh` (or `cargo bench --bench keys`).
//!
//! For each case, on the teapot at the default tolerance (1e-4 of its diagonal): keys of the
//! adaptive LINEAR and CUBICSPLINE bakes, the lowest uniform rate that meets the same
//! tolerance (found by bisection on the rate, each candidate checked like a bake), and a
//! uniform 30 fps bake with its measured error. Writes `bench/work/keys.json`, and dense 240 fps
//! GLBs for the script to resample with gltf-transform. Then growth: bake time and keys as
//! Bézier degree and B-spline span count grow. `--smoke` runs a few small cases only.
#![allow(clippy::cast_possible_truncation)]

use std::path::PathBuf;
use std::time::Instant;

use ratmotion::job::placements;
use ratmotion::FrameRate;
use ratmotion::{bake, BakeOptions, BakeReport, Interpolation, Player};
use ratmotion::{write, Container, Document, Loaded};
use ratmotion::{AnyMotion, MotionSpec, SpecFile};
use ratmotion::{BSplineMotion, BezierMotion, Dual, Pose};
use serde_json::json;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn options(interpolation: Interpolation, dense: Option<f64>) -> BakeOptions {
    BakeOptions {
        rotations: ratmotion::Rotations::Float,
        interpolation,
        player: Player::Gltf,
        tolerance: None,
        dense_fps: dense.map(|f| FrameRate::new(f).expect("a frame rate")),
    }
}

/// Bakes every motion of `spec` on the teapot, as the `bake` command places them.
fn bake_on(
    teapot: &Loaded,
    spec: &SpecFile,
    name: &str,
    opts: &BakeOptions,
) -> (Document, BakeReport) {
    let graph = teapot
        .view
        .scene_graph(&teapot.document.bin)
        .expect("graph");
    let placements =
        placements(spec, teapot.source, std::path::Path::new(name)).expect("placements");
    bake(
        teapot.document.clone(),
        &graph,
        &placements,
        name,
        opts,
        &mut |_| {},
    )
    .expect("bake")
}

fn run(teapot: &Loaded, spec: &SpecFile, opts: &BakeOptions) -> BakeReport {
    bake_on(teapot, spec, "bench", opts).1
}

fn keys(r: &BakeReport) -> usize {
    r.channels.iter().map(|c| c.keys).max().unwrap_or(0)
}

fn err(r: &BakeReport) -> f64 {
    r.channels.iter().map(|c| c.max_error).fold(0.0, f64::max)
}

/// The fewest uniform keys (by rate) that meet the tolerance.
fn lowest_uniform(teapot: &Loaded, spec: &SpecFile) -> (usize, f64, f64) {
    let (mut lo, mut hi) = (1.0f64, 4000.0f64);
    let mut best = None;
    for _ in 0..30 {
        let fps = (lo * hi).sqrt();
        let r = run(teapot, spec, &options(Interpolation::Linear, Some(fps)));
        if r.within_tolerance() {
            best = Some((keys(&r), fps, err(&r)));
            hi = fps;
        } else {
            lo = fps;
        }
        if hi / lo < 1.002 {
            break;
        }
    }
    best.expect("some rate meets the tolerance")
}

fn bezier_spec(n: usize) -> SpecFile {
    let poses: Vec<Pose> = (0..=n)
        .map(|i| {
            let f = i as f64 / n as f64;
            Pose::new(
                glam::DQuat::from_axis_angle(glam::DVec3::new(0.2, 1.0, 0.3).normalize(), 3.0 * f),
                glam::DVec3::new(20.0 * f, 4.0 * (6.0 * f).sin(), 3.0 * (4.0 * f).cos()),
            )
        })
        .collect();
    let weights = vec![Dual::ONE; n + 1];
    let m = BezierMotion::try_new(poses, weights, 4.0).expect("valid");
    SpecFile {
        motions: vec![MotionSpec {
            name: None,
            target: None,
            motion: AnyMotion::Bezier(m),
        }],
        single: true,
        warnings: Vec::new(),
    }
}

fn bspline_spec(spans: usize) -> SpecFile {
    let n = spans + 3;
    let poses: Vec<Pose> = (0..n)
        .map(|i| {
            let f = i as f64;
            Pose::new(
                glam::DQuat::from_axis_angle(glam::DVec3::new(0.2, 1.0, 0.3).normalize(), 0.3 * f),
                glam::DVec3::new(
                    12.0 * (0.01 * f).sin(),
                    3.0 * (0.5 * f).sin(),
                    12.0 * (0.01 * f).cos(),
                ),
            )
        })
        .collect();
    let weights = vec![Dual::ONE; n];
    let knots = ratmotion::uniform_knots(3, n);
    let m = BSplineMotion::try_new(&poses, &weights, 3, &knots, spans as f64 * 0.1).expect("valid");
    SpecFile {
        motions: vec![MotionSpec {
            name: None,
            target: None,
            motion: AnyMotion::BSpline(m),
        }],
        single: true,
        warnings: Vec::new(),
    }
}

fn timed(teapot: &Loaded, spec: &SpecFile, i: Interpolation) -> (f64, usize) {
    let mut best = f64::INFINITY;
    let mut k = 0;
    for _ in 0..3 {
        let t = Instant::now();
        let r = run(teapot, spec, &options(i, None));
        best = best.min(t.elapsed().as_secs_f64());
        k = keys(&r);
    }
    (best * 1e3, k)
}

fn main() {
    let smoke = std::env::args().any(|a| a == "--smoke" || a == "--test");
    let work = root().join("bench/work");
    std::fs::create_dir_all(&work).expect("bench/work");
    let teapot = ratmotion::load(&root().join("fixtures/teapot.obj")).expect("teapot");
    let mut cases: Vec<(String, PathBuf)> = [
        "fig1a", "fig1b", "fig2a", "fig2b", "fig3a", "fig3b", "fig4", "fig5", "fig6",
    ]
    .iter()
    .map(|f| {
        (
            f.to_string(),
            root().join(format!("fixtures/paper/{f}.json")),
        )
    })
    .collect();
    for f in ["fast_slow_bezier", "burst_bspline", "uneven_interpolate"] {
        cases.push((f.to_string(), root().join(format!("bench/specs/{f}.json"))));
    }
    if smoke {
        cases.truncate(2);
    }
    let mut rows = Vec::new();
    println!(
        "| case | adaptive LINEAR | adaptive CUBIC | lowest uniform (fps) | 30 fps keys (error) | tolerance |"
    );
    println!("|---|---|---|---|---|---|");
    for (name, path) in &cases {
        let spec = SpecFile::load(path).expect("spec");
        let lin = run(&teapot, &spec, &options(Interpolation::Linear, None));
        let cub = run(&teapot, &spec, &options(Interpolation::Cubic, None));
        let (uk, ufps, uerr) = lowest_uniform(&teapot, &spec);
        let u30 = run(&teapot, &spec, &options(Interpolation::Linear, Some(30.0)));
        println!(
            "| {name} | {} ({:.2e}) | {} ({:.2e}) | {uk} ({ufps:.1} fps, {uerr:.2e}) | {} ({:.2e}) | {:.2e} |",
            keys(&lin),
            err(&lin),
            keys(&cub),
            err(&cub),
            keys(&u30),
            err(&u30),
            lin.tolerance
        );
        // A dense 240 fps bake for gltf-transform's resample.
        let (doc, _) = bake_on(
            &teapot,
            &spec,
            name,
            &options(Interpolation::Linear, Some(240.0)),
        );
        let dense = work.join(format!("{name}_dense240.glb"));
        write(doc, &dense, Container::Glb, &[]).expect("write");
        rows.push(json!({
            "case": name, "spec": path, "tolerance": lin.tolerance,
            "linear": {"keys": keys(&lin), "error": err(&lin)},
            "cubic": {"keys": keys(&cub), "error": err(&cub)},
            "uniform_min": {"keys": uk, "fps": ufps, "error": uerr},
            "uniform_30": {"keys": keys(&u30), "error": err(&u30)},
            "dense240": dense,
        }));
    }
    let lin_total: usize = rows
        .iter()
        .map(|r| r["linear"]["keys"].as_u64().unwrap_or(0) as usize)
        .sum();
    let cub_total: usize = rows
        .iter()
        .map(|r| r["cubic"]["keys"].as_u64().unwrap_or(0) as usize)
        .sum();
    let uni_total: usize = rows
        .iter()
        .map(|r| r["uniform_min"]["keys"].as_u64().unwrap_or(0) as usize)
        .sum();
    println!(
        "\ntotals: LINEAR {lin_total}, CUBIC {cub_total}, lowest uniform {uni_total}: ratios {:.3} and {:.3}",
        lin_total as f64 / uni_total as f64,
        cub_total as f64 / uni_total as f64
    );
    // Growth.
    let mut growth = Vec::new();
    let degrees: Vec<usize> = if smoke {
        vec![1, 3]
    } else {
        vec![1, 2, 3, 5, 8, 12, 16, 20]
    };
    let spans: Vec<usize> = if smoke {
        vec![10]
    } else {
        vec![10, 100, 1000, 10000]
    };
    println!(
        "\n| motion | LINEAR keys | LINEAR ms | CUBIC keys | CUBIC ms |\n|---|---|---|---|---|"
    );
    for n in degrees {
        let spec = bezier_spec(n);
        let (lt, lk) = timed(&teapot, &spec, Interpolation::Linear);
        let (ct, ck) = timed(&teapot, &spec, Interpolation::Cubic);
        println!("| Bezier degree {n} | {lk} | {lt:.1} | {ck} | {ct:.1} |");
        growth.push(json!({"motion": format!("Bezier degree {n}"), "linear_keys": lk, "linear_ms": lt, "cubic_keys": ck, "cubic_ms": ct}));
    }
    for s in spans {
        let spec = bspline_spec(s);
        let (lt, lk) = timed(&teapot, &spec, Interpolation::Linear);
        let (ct, ck) = timed(&teapot, &spec, Interpolation::Cubic);
        println!("| B-spline {s} spans | {lk} | {lt:.1} | {ck} | {ct:.1} |");
        growth.push(json!({"motion": format!("B-spline {s} spans"), "linear_keys": lk, "linear_ms": lt, "cubic_keys": ck, "cubic_ms": ct}));
    }
    let out = json!({"cases": rows, "growth": growth, "totals": {"linear": lin_total, "cubic": cub_total, "uniform_min": uni_total}});
    std::fs::write(
        work.join("keys.json"),
        serde_json::to_vec_pretty(&out).expect("json"),
    )
    .expect("write keys.json");
}
