//! The printable chart: levels, layout, layer colours through the ICC
//! profile, halftoned plates, manifest, CGATS patch list and preview.
//!
//! Fits nothing.

pub mod cgats;
pub mod design_response;
pub mod identity;
pub mod inks;
pub mod layout;
pub mod levels;
pub mod manifest;
pub mod manifest_check;
pub mod preview;
pub mod raster;
pub mod reachable;
pub mod spec;
pub mod stack;
pub mod tiff_out;

use std::collections::BTreeMap;

use sha2::{Digest, Sha256};

pub use layout::Layout;
pub use manifest::Manifest;
pub use spec::ChartSpec;

use crate::color::{CmykConverter, ColorError};
use crate::pigment::PigmentBasis;
use inks::{layer_inks_offset, offset_density};
use manifest::{ChartSize, MANIFEST_FORMAT, MANIFEST_SCHEMA_VERSION};
use raster::{RasterGrid, planned_bytes, render_plates};
use stack::StackDescription;

/// Why a chart cannot be made.
#[derive(Debug, thiserror::Error)]
pub enum ChartError {
    /// The spec is malformed or has an unusable value.
    #[error("chart spec: {0}")]
    Spec(String),
    /// The chart is larger than the printer bed.
    #[error(
        "the chart does not fit on the printer bed: it needs {width_mm:.1} x {height_mm:.1} mm, the bed is {bed_x_mm:.1} x {bed_y_mm:.1} mm; reduce layout.patch_mm, gap_mm or margin_mm, or the level counts"
    )]
    DoesNotFit {
        /// Needed width, mm.
        width_mm: f64,
        /// Needed height, mm.
        height_mm: f64,
        /// Bed x, mm.
        bed_x_mm: f64,
        /// Bed y, mm.
        bed_y_mm: f64,
    },
    /// The plates would not fit in memory.
    #[error(
        "the plates would need {needed_mib} MiB but only {available_mib} MiB of memory is available: lower layout.dpi or the chart size"
    )]
    TooLarge {
        /// Planned size, MiB.
        needed_mib: u64,
        /// Available memory, MiB.
        available_mib: u64,
    },
    /// A layer's inks at a level exceed the spec's ink limit.
    #[error(
        "the {layer} layer at level {index} (concentration {concentration:.3}) needs {total:.0} % ink (C {c:.0} + M {m:.0} + Y {y:.0} + K {k:.0} %), over the ink limit of {limit:.0} % (color.ink_limit_percent, --ink-limit): lower that layer's levels or its grey offset, or print through a profile with more black generation",
        total = 100.0 * cmyk.iter().map(|&v| f64::from(v)).sum::<f64>(),
        c = 100.0 * cmyk[0], m = 100.0 * cmyk[1], y = 100.0 * cmyk[2], k = 100.0 * cmyk[3]
    )]
    OverInkLimit {
        /// `melanin` or `hemoglobin`.
        layer: &'static str,
        /// Level index (0-based).
        index: usize,
        /// Its concentration, density units.
        concentration: f64,
        /// Its CMYK coverages, 0..1.
        cmyk: [f32; 4],
        /// The limit, percent (C + M + Y + K).
        limit: f64,
    },
    /// The colour conversion cannot be set up.
    #[error(transparent)]
    Color(#[from] ColorError),
    /// An output could not be encoded.
    #[error("cannot encode {0}")]
    Encode(String),
    /// A target manifest that cannot be read or understood.
    #[error("target manifest '{path}': {reason}")]
    Manifest {
        /// Its path.
        path: std::path::PathBuf,
        /// What is wrong.
        reason: String,
    },
}

impl ChartError {
    /// True when the user can fix it (everything but an encoder failure).
    pub fn is_user_error(&self) -> bool {
        !matches!(self, ChartError::Encode(_))
    }
}

/// The first level of either layer whose CMYK coverages add up to more
/// than `limit` percent, as an error; every patch inks one melanin and one
/// hemoglobin level, so the levels are what to check.
fn check_ink_limit(
    melanin: &[inks::LayerInk],
    hemoglobin: &[inks::LayerInk],
    limit: f64,
) -> Result<(), ChartError> {
    for (layer, inks) in [("melanin", melanin), ("hemoglobin", hemoglobin)] {
        for (index, ink) in inks.iter().enumerate() {
            let total: f64 = 100.0 * ink.cmyk.iter().map(|&v| f64::from(v)).sum::<f64>();
            if total > limit + 1e-4 {
                return Err(ChartError::OverInkLimit {
                    layer,
                    index,
                    concentration: ink.concentration,
                    cmyk: ink.cmyk,
                    limit,
                });
            }
        }
    }
    Ok(())
}

/// The concentrations of the chart's levels, resolved from the spec (or
/// from an image, by the caller).
#[derive(Debug, Clone, PartialEq)]
pub struct ChartLevels {
    /// Melanin levels, density units.
    pub melanin: Vec<f64>,
    /// Hemoglobin levels, density units.
    pub hemoglobin: Vec<f64>,
}

impl ChartLevels {
    /// The levels of the spec's explicit ranges.
    pub fn from_spec(spec: &ChartSpec) -> Self {
        let l = &spec.levels;
        Self {
            melanin: levels::levels(l.melanin.count, l.melanin.min, l.melanin.max, l.spacing),
            hemoglobin: levels::levels(
                l.hemoglobin.count,
                l.hemoglobin.min,
                l.hemoglobin.max,
                l.spacing,
            ),
        }
    }
}

/// Everything a chart consists of, ready to be written.
pub struct ChartFiles {
    /// `(file name, bytes)`, the manifest last.
    pub files: Vec<(String, Vec<u8>)>,
    /// The manifest (also among the files).
    pub manifest: Manifest,
}

/// Builds the whole chart in memory. Checks the bed fit and the memory the
/// plates need before allocating them.
pub fn build_chart(
    spec: &ChartSpec,
    levels: &ChartLevels,
    basis: &PigmentBasis,
    converter: &CmykConverter,
    clear_series: &[(u32, u32)],
) -> Result<ChartFiles, ChartError> {
    spec.validate()?;
    let mut layout = Layout::new(&spec.layout, levels.melanin.len(), levels.hemoglobin.len())?;
    // The chart's identity: what it prints (spec, levels, basis, profile,
    // series), never when it was made.
    let content = serde_json::to_vec(&(
        spec,
        &levels.melanin,
        &levels.hemoglobin,
        basis,
        converter.info(),
        clear_series,
    ))
    .map_err(|e| ChartError::Encode(format!("the chart's identity: {e}")))?;
    layout.identity = identity::IdentityMark::place(
        identity::code_of(&content),
        layout.width_mm,
        layout.height_mm,
        spec.layout.margin_mm,
        spec.layout.fiducial_mm,
    );
    let dpi = spec.layout.dpi;
    let needed = planned_bytes(&layout, dpi, spec.stack.white);
    if let Some(available) = crate::io::memory_budget_bytes() {
        // The plates are held once in memory and once more while hashing and
        // writing is not streamed: ask for twice their size.
        if 2 * needed > available {
            return Err(ChartError::TooLarge {
                needed_mib: 2 * needed / (1 << 20),
                available_mib: available / (1 << 20),
            });
        }
    }
    let [grey_m, grey_h] = spec.color.grey_balance;
    let [offset_m, offset_h] = spec
        .color
        .grey_offset
        .map(|o| offset_density(o, spec.color.grey_offset_tint));
    let melanin = layer_inks_offset(&levels.melanin, basis.melanin, grey_m, offset_m, converter);
    let hemoglobin = layer_inks_offset(
        &levels.hemoglobin,
        basis.hemoglobin,
        grey_h,
        offset_h,
        converter,
    );
    if let Some(limit) = spec.color.ink_limit_percent {
        check_ink_limit(&melanin, &hemoglobin, limit)?;
    }
    let plates = render_plates(
        &layout,
        &melanin,
        &hemoglobin,
        dpi,
        &spec.halftone,
        spec.stack.white,
    )?;
    let created = crate::io::utc_timestamp();
    let producer = format!("skincal {}", env!("CARGO_PKG_VERSION"));

    let mut files = plates.files;
    files.push((
        "target.ti1".into(),
        cgats::write_ti1(&layout, &melanin, &hemoglobin, &producer, &created).into_bytes(),
    ));
    for layer in ["melanin", "hemoglobin"] {
        files.push((
            format!("target-{layer}.ti1"),
            cgats::write_layer_ti1(
                &layout,
                &melanin,
                &hemoglobin,
                layer,
                converter.expected(),
                (&producer, &created),
            )
            .into_bytes(),
        ));
    }
    files.push((
        "preview.png".into(),
        preview::render_preview(&layout, &melanin, &hemoglobin)?,
    ));
    let hashes = files
        .iter()
        .map(|(name, bytes)| (name.clone(), hex(&Sha256::digest(bytes))))
        .collect();
    let (width_px, height_px) = RasterGrid::size_px(&layout, dpi);
    let series = clear_series
        .iter()
        .map(|&(n2, n3)| {
            StackDescription::new(spec::StackSpec {
                n2,
                n3,
                ..spec.stack
            })
        })
        .collect();
    let manifest = Manifest {
        format: MANIFEST_FORMAT.into(),
        schema_version: MANIFEST_SCHEMA_VERSION.into(),
        created,
        producer,
        spec: spec.clone(),
        melanin_levels: levels.melanin.clone(),
        hemoglobin_levels: levels.hemoglobin.clone(),
        basis: *basis,
        profile: converter.info().clone(),
        chart: ChartSize {
            width_mm: layout.width_mm,
            height_mm: layout.height_mm,
            dpi,
            width_px,
            height_px,
        },
        fiducials: layout.fiducials.clone(),
        identity: layout.identity.clone(),
        patches: Manifest::patches(&layout, &melanin, &hemoglobin),
        stack: StackDescription::new(spec.stack),
        clear_series: series,
        plane_coverage: plates.coverage.into_iter().collect::<BTreeMap<_, _>>(),
        files: hashes,
        render: None,
    };
    files.push(("manifest.json".into(), manifest.to_json().into_bytes()));
    Ok(ChartFiles { files, manifest })
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}
