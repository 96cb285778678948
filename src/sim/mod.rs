//! The virtual lab: stands in for the skin, printer and camera that no
//! machine here has. Used by the demo, the tests and the benchmarks; never by
//! production code paths.

pub mod noise;
pub mod skin;

pub use skin::{SkinOptions, SyntheticSkin, synthesize_skin};
