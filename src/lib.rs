//! skincal: calibration and model-fitting workbench for printing human-skin
//! mockups on a layered UV inkjet printer (white, clear, CMYK), after
//! Nagasawa et al., "Fabrication of a Human Skin Mockup with a Multilayered
//! Concentration Map of Pigment Components Using a UV Printer" (J. Imaging,
//! 2022), with Tsumura's pigment separation (Tsumura, Haneishi & Miyake,
//! JOSA A 16(9), 1999; Tsumura et al., ACM TOG 22(3), 2003).
//!
//! The modules, in the order data flows through them (the project's
//! `docs/architecture.md` describes the whole design):
//!
//! - [`color`]: transfer curves, optical density, CIELAB / CIEDE2000, ICC transforms.
//! - [`roi`]: a rectangle of an image in pixels and its `X,Y,W,H` form.
//! - `filter` (internal): the one separable filter (the lab's blurs, S-CIELAB,
//!   the shading zero's smoothing).
//! - [`pigment`]: the melanin/hemoglobin basis, its estimation (PCA + FastICA)
//!   and the per-pixel decomposition (Tsumura et al.).
//! - [`halftone`]: Floyd–Steinberg error diffusion to packed bit planes.
//! - [`chart`]: the printable 900-patch chart: spec, levels, layout, layer
//!   stack, plates, manifest, CGATS, preview.
//! - [`sim`]: the virtual lab (spectral printer, camera, skin) that stands in
//!   for the printer and the camera. Never used by production code paths.
//! - [`capture`]: image files in and out, white/dark reference correction,
//!   regions, chart registration, patch reading and quality flags.
//! - [`ingest`]: photos of a printed chart into the measurement table and
//!   `ingest.json`.
//! - [`table`]: the measurement table (polars: Parquet, CSV) and its CGATS form.
//! - [`fit`]: models from measured pigments to CMYK (LUT, regression, network),
//!   leave-one-out scores and t-tests between methods; `summary.json`.
//! - [`stats`]: medians, order statistics, correlation, t-tests, Holm, factor analysis.
//! - [`calibration`]: the versioned, checksummed calibration file, its
//!   loading and prediction, and the registry that publishes it.
//! - [`render`]: a skin photo and a calibration become a print job.
//! - [`closed_loop`]: a photographed print against its skin photo (pigment
//!   maps, CIEDE2000, edge spread): the acceptance test of a calibration.
//! - [`report`]: a fit as one self-contained HTML report with plotters SVG plots.
//! - [`study`]: the clear-layer study and the semantic-differential evaluation.
//! - [`format`]: the `format` / `schema_version` header every file carries,
//!   and its one check.
//! - [`io`]: atomic file writes, hashes, timestamps.
//!
//! A production tool needs only [`calibration`]:
//!
//! ```no_run
//! use skincal::calibration::Calibration;
//!
//! let calibration = Calibration::load("registry/ujf-skin/v0001.json".as_ref())?;
//! // CMYK (0..1) of the melanin and the hemoglobin layer for c_m = 0.2, c_h = 0.1.
//! let layers = calibration.predict_one(0.2, 0.1);
//! println!("{layers:?}");
//! # Ok::<(), skincal::calibration::CalibrationError>(())
//! ```

pub mod calibration;
pub mod capture;
pub mod chart;
pub mod closed_loop;
pub mod color;
pub(crate) mod filter;
pub mod fit;
pub mod format;
pub mod halftone;
pub mod ingest;
pub mod io;
pub mod least_squares;
pub mod pigment;
pub mod record_seal;
pub mod render;
pub mod report;
pub mod roi;
pub mod sim;
pub mod stats;
pub mod study;
pub mod table;
