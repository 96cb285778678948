//! Error diffusion of contone planes to packed 1-bit planes.
//!
//! Knows nothing about inks or layers: a plane is coverage 0..1 in, dots out.

pub mod bitplane;
pub mod error_diffusion;
mod kernel;
pub mod wavefront;

pub use bitplane::BitPlane;
pub use error_diffusion::{Modulation, Scan, diffuse, diffuse_f32, diffuse_modulated, diffuse_u8};
pub use wavefront::{diffuse_wavefront, diffuse_wavefront_modulated};
