//! What `reduce` and `verify` both measure, below both: the boxes and corners each animated
//! node moves ([`geometry`]), a file's channels as played ([`channels`], [`playback`]), the
//! gap between two plays of a scale ([`scale_gap`]), and two plays of one animation compared,
//! certified and sampled ([`compare`]). `reduce` certifies the file it writes with the same
//! code that `verify --against` runs on it.

pub mod channels;
pub mod compare;
pub mod geometry;
pub mod playback;
pub mod scale_gap;
pub mod world;

pub use compare::{certify_pair, sample_pair, PairBound};
pub use geometry::scene_tolerance;
