//! `ratmotion`: exact rational rigid-body motions.
//!
//! A motion is a curve in the space of dual quaternions, a rational Bézier or B-spline curve
//! whose control dual quaternions carry dual weights `w + eps w0`, or a C2 spline through key
//! poses (Purwar and Ge, J. Mech. Des. 127, 2005). This crate evaluates such motions exactly
//! (poses, derivatives, the affine control structure and exact point trajectories), reads them
//! from a JSON motion spec, bakes them into glTF animations within a tolerance, re-keys the
//! animations of existing files within a tolerance, verifies files against their motions or
//! against each other, and samples motions frame by frame.
//!
//! Everything is at the crate's root:
//!
//! - **Motions**: the [`Motion`] trait (poses and their derivatives at any time) and the
//!   [`BezierMotion`], [`BSplineMotion`] and [`InterpolatingMotion`] that implement it, built
//!   from [`Pose`]s and [`Dual`] weights; [`point_trajectory`] and [`control_matrices`] give
//!   the exact path of a point and the affine control structure. This core does no I/O.
//! - **The spec**: [`SpecFile`] reads the JSON motion spec (`docs/spec.md`) into
//!   [`MotionSpec`]s.
//! - **Files**: [`load`] reads OBJ, glTF or GLB into a [`Loaded`] [`Document`] with its
//!   validated [`GltfView`] and [`SceneGraph`]; [`write()`] writes one atomically.
//! - **[`bake()`]** places motions in a document ([`Placement`]) and keys them within a
//!   [`Tolerance`] ([`BakeOptions`], [`BakeReport`]); **[`reduce()`]** re-keys a document's own
//!   animations ([`ReduceOptions`], [`ReduceReport`]); **[`verify()`]** and [`verify_against`]
//!   play a file back and certify its error ([`VerifyReport`]); **[`sample_frames`]** gives the
//!   exact poses frame by frame ([`FrameRate`], [`Frame`]).
//!
//! The command line's own layer, its arguments and checked jobs, is the one public module,
//! [`job`].
//!
//! # Examples
//!
//! A motion from a spec, evaluated:
//!
//! ```
//! use ratmotion::{Motion, Side, SpecFile};
//!
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/paper/fig5.json");
//! let spec = SpecFile::load(path.as_ref())?;
//! let motion = &spec.motions[0].motion;
//! assert_eq!(motion.domain(), (0.0, 3.0));
//! let pose = motion.pose(1.5); // rotation (glam DQuat) and translation (DVec3)
//! let (_, rate) = motion.pose_deriv(1.5, Side::After); // both per second
//! assert!((pose.rotation.length() - 1.0).abs() < 1e-15);
//! assert!(rate.translation.length() > 0.0);
//! # Ok::<(), ratmotion::SpecError>(())
//! ```
//!
//! The same motion baked onto the teapot and verified:
//!
//! ```
//! use ratmotion::{bake, load, verify, BakeOptions, Baked, Place, Placement, SpecFile};
//!
//! let dir = env!("CARGO_MANIFEST_DIR");
//! let spec = SpecFile::load(format!("{dir}/fixtures/paper/fig5.json").as_ref())?;
//! let teapot = load(format!("{dir}/fixtures/teapot.obj").as_ref())?;
//! let graph = teapot.view.scene_graph(&teapot.document.bin)?;
//! let motion = &spec.motions[0].motion;
//! let placements = [Placement {
//!     place: Place::NewRoot,
//!     motion,
//!     name: Some("fig5"),
//! }];
//! let opts = BakeOptions::default();
//! let (doc, report) = bake(
//!     teapot.document,
//!     &graph,
//!     &placements,
//!     "fig5",
//!     &opts,
//!     &mut |_| {},
//! )?;
//! assert!(report.certified_error <= report.tolerance);
//!
//! let view = ratmotion::GltfView::new(&doc)?;
//! let baked = Baked {
//!     view: &view,
//!     bin: &doc.bin,
//! };
//! let check = verify(baked, &graph, &placements, "fig5", None, opts.player)?;
//! assert!(check.passed());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

mod bake;
mod bound;
mod cli;
mod fit;
mod frames;
mod io;
pub mod job;
mod math;
mod measure;
mod motion;
mod preview;
mod reduce;
mod scene;
mod spec;
mod verify;

pub use math::bspline::uniform_knots;
pub use math::dual::Dual;
pub use math::dual_quat::DualQuat;
pub use math::pose::{Pose, PoseDeriv};
pub use motion::{
    control_matrices, point_trajectory, BSplineMotion, BezierMotion, BezierPiece,
    InterpolatingMotion, Key, Motion, MotionError, PiecewiseBezier, RationalBezierPiece, Side,
};

pub use spec::{AnyMotion, MotionSpec, SpecError, SpecFile};

pub use io::{
    from_bytes, load, write, ChannelData, ChannelPath, ChannelValues, Container, Document,
    GltfView, InputError, Loaded, OutputError, Source, Written,
};
pub use scene::SceneGraph;

pub use bake::{
    bake, BakeError, BakeOptions, BakeReport, ChannelReport, Interpolation, KeyError, OptionsError,
    Place, Placement, Player, Rotations, Tolerance, ToleranceBasis, ToleranceError,
};
pub use reduce::{
    reduce, AnimationReport, Kept, KeptReason, NodeReport, ReduceError, ReduceOptions,
    ReduceReport, SamplerCounts,
};
pub use verify::{verify, verify_against, Baked, Outcome, VerifyError, VerifyReport};

pub use frames::{
    sample as sample_frames, sample_at as sample_frames_at, Frame, FrameRate, FrameRateError,
};

/// The README's Rust code, run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

/// Random motions for the unit tests' property tests: the suite's own file
/// (`tests/suite/strategies.rs`), which names the crate `ratmotion` as the suite does.
#[cfg(test)]
#[path = "../tests/suite/strategies.rs"]
mod strategies;
#[cfg(test)]
extern crate self as ratmotion;
