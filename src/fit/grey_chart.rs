//! The inputs of a grey-balance fit read from measurement directories: a
//! measured chart's patches (with the rule that says which to leave out)
//! and the grey balance it was printed with, from its manifest found
//! through the directory's `ingest.json` and checked against its SHA-256.
//! Also the shading figures of a fitted table (`summary.json`'s `shading`).

use std::path::Path;

use super::FitError;
use super::grey_balance::{GreyChart, GreyChartRecord, GreyPatch, ShadingFigures, shading_figures};
use crate::chart::Manifest;
use crate::chart::design_response::DesignResponse;
use crate::ingest::IngestRecord;
use crate::io::{Custody, InputFile};
use crate::table::{MeasurementRow, MeasurementTable, read_measurements_bytes};

/// Whether a patch's reading is left out of the grey-balance fit: any
/// quality flag raised, except the outlier flag on the blank patch (both
/// layers at level 0), which is always an outlier of its level-space
/// neighbours (the first step off white is the largest), so that flag says
/// nothing about its reading.
pub fn left_out_of_grey_fit(row: &MeasurementRow) -> bool {
    let blank = row.melanin_index == 0 && row.hemoglobin_index == 0;
    crate::table::measurement::named_flags(&row.flags)
        .iter()
        .any(|&(name, raised)| raised && !(name == "flag_outlier" && blank))
}

/// A measurement directory's (from `skincal ingest`: `measurements.parquet`
/// and `ingest.json`) patches and the grey balance of the chart it measured,
/// read from the chart's manifest, which must be unchanged since the
/// ingest (SHA-256), as must the table itself (checked by `custody` against
/// the record's seal). Every failure is the user's, with a message naming
/// the directory or the file.
pub fn read_grey_chart(
    dir: &Path,
    custody: &mut Custody,
) -> Result<(GreyChart, GreyChartRecord), FitError> {
    let user = |m: String| FitError::Input(m);
    let (manifest, rows, measurements) = read_measured_chart(dir, custody)?;
    let table = Path::new(&measurements.path);
    let patches = rows
        .rows
        .iter()
        .map(|r| {
            Ok(GreyPatch {
                melanin_index: r.melanin_index.max(0) as usize,
                hemoglobin_index: r.hemoglobin_index.max(0) as usize,
                shading: r.shading.ok_or_else(|| {
                    user(format!(
                        "{}: the table has no column 'shading'",
                        table.display()
                    ))
                })?,
                pigments: [r.melanin, r.hemoglobin],
                flagged: left_out_of_grey_fit(r),
            })
        })
        .collect::<Result<Vec<_>, FitError>>()?;
    let grey_balance = manifest.spec.color.grey_balance;
    Ok((
        GreyChart {
            grey_balance,
            grey_offset: manifest.spec.color.grey_offset,
            grey_offset_tint: manifest.spec.color.grey_offset_tint,
            basis: manifest.basis,
            levels: [
                manifest.melanin_levels.clone(),
                manifest.hemoglobin_levels.clone(),
            ],
            patches,
        },
        GreyChartRecord {
            measurements,
            grey_balance,
        },
    ))
}

/// The response of a measured chart (a measurement directory, as
/// [`read_grey_chart`] reads it) to its design levels, fitted on its
/// patches that [`left_out_of_grey_fit`] keeps
/// ([`DesignResponse::fit`]), and the chart's manifest. What
/// `target --measured-chart` designs the next chart's levels through.
pub fn read_design_response(
    dir: &Path,
    custody: &mut Custody,
) -> Result<(DesignResponse, Manifest), FitError> {
    let (manifest, rows, measurements) = read_measured_chart(dir, custody)?;
    let level =
        |levels: &[f64], i: i64| usize::try_from(i).ok().and_then(|i| levels.get(i).copied());
    let pairs: Vec<([f64; 2], [f64; 2])> = rows
        .rows
        .iter()
        .filter(|r| !left_out_of_grey_fit(r))
        .filter_map(|r| {
            let d = [
                level(&manifest.melanin_levels, r.melanin_index)?,
                level(&manifest.hemoglobin_levels, r.hemoglobin_index)?,
            ];
            Some((d, [r.melanin, r.hemoglobin]))
        })
        .collect();
    let response = DesignResponse::fit(&pairs, measurements)
        .map_err(|e| FitError::Input(format!("{}: {e}", dir.display())))?;
    Ok((response, manifest))
}

/// A measurement directory's chart manifest (unchanged since the ingest,
/// SHA-256), its table (checked by `custody` against the record's seal)
/// and the table's path and SHA-256.
fn read_measured_chart(
    dir: &Path,
    custody: &mut Custody,
) -> Result<(Manifest, MeasurementTable, InputFile), FitError> {
    let user = |m: String| FitError::Input(m);
    let table = dir.join("measurements.parquet");
    let record_path = dir.join("ingest.json");
    let record = IngestRecord::read(&record_path).map_err(|e| user(e.to_string()))?;
    let target = record.inputs.get("target").ok_or_else(|| {
        user(format!(
            "{}: ingest.json names no target manifest",
            dir.display()
        ))
    })?;
    let manifest_path = Path::new(&target.path);
    let sha = crate::io::sha256_file(manifest_path).map_err(|e| {
        user(format!(
            "{}: the chart's manifest {} (named by its ingest.json): {e}",
            dir.display(),
            manifest_path.display()
        ))
    })?;
    if sha != target.sha256 {
        return Err(user(format!(
            "{}: {} changed since it was ingested (SHA-256 differs): ingest the chart again",
            dir.display(),
            manifest_path.display()
        )));
    }
    let manifest = Manifest::read(manifest_path).map_err(|e| user(e.to_string()))?;
    let bytes = crate::io::read_bytes(&table).map_err(|e| user(e.to_string()))?;
    custody
        .check(&table, &bytes, &record.seal_of(&record_path, &table))
        .map_err(|e| user(e.to_string()))?;
    let rows = read_measurements_bytes(&table, &bytes).map_err(|e| user(e.to_string()))?;
    let measurements = InputFile {
        path: table.display().to_string(),
        sha256: crate::io::sha256_hex(&bytes),
    };
    Ok((manifest, rows, measurements))
}

/// The shading figures ([`shading_figures`]) of a measurement table's
/// unflagged patches; `None` for a table without the `shading` column.
pub fn chart_shading(table: &MeasurementTable) -> Option<ShadingFigures> {
    let mut m = Vec::new();
    let mut h = Vec::new();
    let mut k = Vec::new();
    for r in table.rows.iter().filter(|r| !r.flags.any()) {
        m.push(r.melanin);
        h.push(r.hemoglobin);
        k.push(r.shading?);
    }
    shading_figures(&m, &h, &k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::PatchFlags;

    fn row(mi: i64, hi: i64, flags: PatchFlags, shading: Option<f64>) -> MeasurementRow {
        MeasurementRow {
            id: mi * 10 + hi,
            melanin_index: mi,
            hemoglobin_index: hi,
            melanin_cmyk: [0.0; 4],
            hemoglobin_cmyk: [0.0; 4],
            melanin: 0.1 * mi as f64,
            hemoglobin: 0.1 * hi as f64,
            melanin_rgb: [0.5; 3],
            hemoglobin_rgb: [0.5; 3],
            flags,
            shading,
            design: None,
            rgb: None,
        }
    }

    #[test]
    fn the_blank_patch_keeps_its_reading_despite_the_outlier_flag() {
        let outlier = PatchFlags {
            outlier: true,
            ..Default::default()
        };
        let dusty = PatchFlags {
            nonuniform: true,
            ..Default::default()
        };
        assert!(!left_out_of_grey_fit(&row(0, 0, outlier, None)));
        assert!(left_out_of_grey_fit(&row(0, 1, outlier, None)));
        assert!(left_out_of_grey_fit(&row(0, 0, dusty, None)));
        assert!(!left_out_of_grey_fit(&row(
            2,
            3,
            PatchFlags::default(),
            None
        )));
    }

    #[test]
    fn chart_shading_takes_the_unflagged_patches_and_needs_the_column() {
        let flagged = PatchFlags {
            dark: true,
            ..Default::default()
        };
        let mut rows: Vec<MeasurementRow> = (0..3)
            .flat_map(|i| (0..3).map(move |j| (i, j)))
            .map(|(i, j)| row(i, j, PatchFlags::default(), Some(0.01 * (i + j) as f64)))
            .collect();
        rows.push(row(5, 5, flagged, Some(9.0)));
        let table = MeasurementTable {
            rows,
            columns: Vec::new(),
        };
        let with = chart_shading(&table).expect("figures");
        let unflagged = MeasurementTable {
            rows: table.rows[..9].to_vec(),
            columns: Vec::new(),
        };
        assert_eq!(Some(with), chart_shading(&unflagged));
        let without = MeasurementTable {
            rows: table
                .rows
                .iter()
                .map(|r| MeasurementRow {
                    shading: None,
                    ..r.clone()
                })
                .collect(),
            columns: Vec::new(),
        };
        assert!(chart_shading(&without).is_none());
    }
}
