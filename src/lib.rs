//! `ratmotion`: exact rational rigid-body motions.
//!
//! A motion is a curve in the space of dual quaternions, a rational Bézier or B-spline curve
//! whose control dual quaternions carry dual weights `w + eps w0`, or a C2 spline through key
//! poses (Purwar and Ge, J. Mech. Des. 127, 2005). This crate evaluates such motions exactly
//! (poses, derivatives, the affine control structure and exact point trajectories), reads them
//! from a JSON motion spec, bakes them into glTF animations within a tolerance, and writes
//! them as dense per-frame transforms and pictures.
//!
//! The modules, in the order data flows through them: [`math`] (dual numbers, dual
//! quaternions, poses, Bernstein and B-spline bases; no I/O) and [`motion`] (the [`Motion`]
//! trait and the Bézier, B-spline and interpolating motions, the control structure) are the
//! core; [`spec`] reads and writes the JSON motion spec; [`io`] is the only owner of glTF,
//! reading OBJ, glTF and GLB into a [`Document`] with its validated [`GltfView`] and writing
//! every output atomically; [`scene`] is a document's node hierarchy at rest; [`bake`](mod@bake)
//! places motions in a document ([`bake::placement`], shared with `verify`) and keys within
//! a tolerance; [`bound`] certifies the error between two rigid motions over every time (the
//! exact motion and what a player draws from keys, or two played animations); [`reduce`]
//! re-keys a file's existing animations with the same placement and bound;
//! [`verify`](mod@verify) plays a baked file back with a player of its own and compares it
//! with the exact motions (or with the file it was re-keyed from); [`frames`] samples motions
//! frame by frame; [`preview`] draws pictures and plots; [`cli`] holds the command line's raw
//! arguments and [`job`] turns them into checked jobs, runs them and prints their outcomes.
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

pub mod bake;
pub mod bound;
pub mod cli;
pub mod fit;
pub mod frames;
pub mod io;
pub mod job;
pub mod math;
pub mod measure;
pub mod motion;
pub mod preview;
pub mod reduce;
pub mod scene;
pub mod spec;
pub mod verify;

pub use bake::{bake, BakeOptions, BakeReport, Interpolation, Place, Placement, Player, Tolerance};
pub use frames::FrameRate;
pub use io::{Document, GltfView, Loaded};
pub use math::dual::Dual;
pub use math::dual_quat::DualQuat;
pub use math::pose::{Pose, PoseDeriv};
pub use motion::{
    BSplineMotion, BezierMotion, InterpolatingMotion, Key, Motion, MotionError, PiecewiseBezier,
    Side,
};
pub use spec::{AnyMotion, MotionSpec, SpecError, SpecFile};
pub use verify::{verify, VerifyReport};
