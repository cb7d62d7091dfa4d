//! The math core: dual numbers, dual quaternions, poses, Bernstein and B-spline bases, and a
//! banded solve. No I/O, no file formats.

pub(crate) mod banded;
pub mod bernstein;
pub mod bspline;
pub mod dual;
pub mod dual_quat;
pub mod pose;
pub(crate) mod search;

#[cfg(test)]
mod bspline_props;
