//! The closed loop, the acceptance test of a calibration: a photographed
//! print compared with the skin photo it was rendered from — pigment maps
//! (RMSE as a share of the original's range, offset, correlation) and
//! appearance (S-CIELAB CIEDE2000 against the original without its
//! shading) — plus the edge-spread measure of translucency.
//!
//! Knows nothing of the virtual lab: a print job's photo is registered
//! from the job's own marks ([`job`]); [`compare_print`] takes any mapping
//! from print millimetres to photo pixels.

pub mod appearance;
pub mod comparison;
pub mod edge;
pub mod file;
pub mod gamut_floor;
pub mod images;
pub mod job;
pub mod maps;
pub mod original;
pub mod photo;
pub mod refine;
pub mod regions;
pub mod response;

pub use appearance::{AppearanceSettings, VIEWING_DISTANCE_MM, compare_appearance};
pub use comparison::{COMPARISON, COMPARISON_FORMAT, COMPARISON_SCHEMA_VERSION, ComparisonFile};
pub use edge::measure_edge;
pub use file::{CLOSED_LOOP, CLOSED_LOOP_FORMAT, CLOSED_LOOP_SCHEMA_VERSION, ClosedLoopFile};
pub use images::side_by_side_images;
pub use job::{
    Gamut, JobComparison, NO_IDENTITY_WARNING, compare_job, job_placement, print_as_original,
};
pub use maps::{AppearanceDifference, MapAgreement, MapComparison, MockupComparison, compare_maps};
pub use original::{OriginalError, OriginalFiles, load_original, record_original};
pub use photo::{
    ClosedLoopError, ComparedPrint, ORIGINAL_SMOOTH_PX, Original, PhotoLight, compare_print,
    print_smooth_px, reflectance,
};
pub use regions::{REGION_COLUMNS, REGION_ROWS, RegionColour};
