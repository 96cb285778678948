//! The closed loop, the acceptance test of a calibration: a photographed
//! print compared with the skin photo it was rendered from — pigment maps
//! (RMSE as a share of the original's range, offset, correlation) and
//! appearance (S-CIELAB CIEDE2000 against the original without its
//! shading) — plus the edge-spread measure of translucency.
//!
//! Knows nothing of the virtual lab: where the print lies in its photo is
//! handed in as a mapping from print millimetres to photo pixels.

pub mod appearance;
pub mod edge;
pub mod file;
pub mod maps;
pub mod photo;

pub use appearance::{VIEWING_DISTANCE_MM, compare_appearance};
pub use edge::measure_edge;
pub use file::{CLOSED_LOOP, CLOSED_LOOP_FORMAT, CLOSED_LOOP_SCHEMA_VERSION, ClosedLoopFile};
pub use maps::{AppearanceDifference, MapAgreement, MapComparison, MockupComparison, compare_maps};
pub use photo::{
    ClosedLoopError, ComparedPrint, ORIGINAL_SMOOTH_PX, Original, PRINT_SMOOTH_PX, compare_print,
    reflectance, side_by_side_pngs,
};
