//! Error diffusion of contone planes to packed 1-bit planes.
//!
//! Knows nothing about inks or layers: a plane is coverage 0..1 in, dots out.

pub mod bitplane;
pub mod error_diffusion;

pub use bitplane::BitPlane;
pub use error_diffusion::{Scan, diffuse, diffuse_f32, diffuse_u8};
