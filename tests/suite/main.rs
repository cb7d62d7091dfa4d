//! The integration tests, as one test binary (one link instead of one per file; `cargo test`
//! runs it, `cargo test --test suite NAME` runs the tests whose path contains NAME, such as
//! `reduce::` or `fixtures_gen`). Each module was a file of `tests/` of its own; most run the
//! real binary (`CARGO_BIN_EXE_ratmotion`) in a temporary folder, and all of them use the
//! crate only through its public surface.

mod common;
mod strategies;

mod agreement;
mod animation_inputs;
mod bad_inputs;
mod bake;
mod batch;
mod certified_cases;
mod cli;
mod cli_bake;
mod cli_seam;
mod fixtures_gen;
mod node_poses;
mod paper_fixtures;
mod preview;
mod properties;
mod realworld_files;
mod reduce;
mod relative_poses;
mod rigs;
mod robustness;
mod spec;
mod summaries;
mod textures;
mod weights;
