//! Studies with printed samples: the clear-layer study ([`clear`], its run
//! [`samples`]) and the
//! subjective evaluation of its samples by the semantic differential method
//! ([`ratings`], [`evaluate`]), after Nagasawa et al. 2022 (J. Imaging
//! 8(3):73, §6.2 and §7).

pub mod clear;

pub mod evaluate;
pub mod factor_count;
pub mod html;
pub mod pairs;
pub mod ratings;
pub mod samples;
pub mod table3;
