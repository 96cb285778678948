//! The measurement table: one row per patch, written as Parquet and CSV with
//! polars (pandas reads both with no glue), and as CGATS (`measurements.ti3`)
//! for colour tools. Columns and units: `docs/measurements.md`.
//!
//! Computes no science: it lays out what ingest measured next to what the
//! target designed. [`schema`] owns the column names. The fit's result
//! tables (`loo.parquet`, `loo.csv`, `curves.csv`) are laid out by
//! `fit::tables` with this module's encoders ([`to_parquet`], [`to_csv`]);
//! the CLI writes them.

pub mod columns;
pub mod csv_shape;
pub mod measurement;
pub mod schema;

pub use measurement::{MeasurementRow, MeasurementTable, PatchFlags};

use polars::prelude::*;

use crate::capture::patches::MergedReading;
use crate::chart::cgats::{CgatsHeader, cgats_document, on_layer_axis, percent};
use crate::chart::manifest::ManifestPatch;

/// Why a table could not be written.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    /// The design and the measurements do not line up.
    #[error("{0}")]
    Mismatch(String),
    /// polars failed to build or encode the table.
    #[error("cannot write the measurement table: {0}")]
    Encode(String),
    /// A table file that cannot be read.
    #[error("{0}")]
    Read(String),
}

impl TableError {
    /// True when the user can fix it (an unreadable input table).
    pub fn is_user_error(&self) -> bool {
        matches!(self, TableError::Read(_))
    }
}

/// Reads `measurements.parquet` (or `.csv`) written by `skincal ingest`
/// into typed rows, its schema checked ([`MeasurementTable::from_frame`];
/// messages name the file).
pub fn read_measurements(path: &std::path::Path) -> Result<MeasurementTable, TableError> {
    let bytes = std::fs::read(path).map_err(|e| {
        TableError::Read(format!(
            "cannot read '{}' as a measurement table: {e}",
            path.display()
        ))
    })?;
    read_measurements_bytes(path, &bytes)
}

/// [`read_measurements`] of the bytes already read from `path` (`path`
/// names the file in messages and says, by its extension, whether it is
/// CSV): so that a reader checks exactly the bytes it uses against their
/// seal (`io::Custody`).
pub fn read_measurements_bytes(
    path: &std::path::Path,
    bytes: &[u8],
) -> Result<MeasurementTable, TableError> {
    let df = read_measurement_frame(path, bytes)?;
    MeasurementTable::from_frame(&df).map_err(|e| match e {
        TableError::Read(m) => TableError::Read(format!("{}: {m}", path.display())),
        other => other,
    })
}

/// Reads a measurement table's bytes (`.csv` by `path`'s extension, else
/// Parquet) as a polars frame, every column as written.
fn read_measurement_frame(path: &std::path::Path, bytes: &[u8]) -> Result<DataFrame, TableError> {
    let bad = |e: PolarsError| {
        TableError::Read(format!(
            "cannot read '{}' as a measurement table: {}",
            path.display(),
            crate::format::clip(&e.to_string())
        ))
    };
    let is_csv = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    if is_csv {
        let text = std::str::from_utf8(bytes)
            .map_err(|e| TableError::Read(format!("'{}': not UTF-8 text ({e})", path.display())))?;
        csv_shape::check(text)
            .map_err(|m| TableError::Read(format!("'{}': {m}", path.display())))?;
        CsvReadOptions::default()
            .with_has_header(true)
            .into_reader_with_file_handle(std::io::Cursor::new(bytes))
            .finish()
            .map_err(bad)
    } else {
        read_parquet_bytes(bytes).map_err(|e| {
            TableError::Read(format!(
                "cannot read '{}' as a measurement table: {e}",
                path.display()
            ))
        })
    }
}

/// Reads Parquet bytes, a panic inside polars' reader contained as in
/// [`read_parquet`].
pub fn read_parquet_bytes(bytes: &[u8]) -> Result<DataFrame, String> {
    crate::io::contain_panic(|| ParquetReader::new(std::io::Cursor::new(bytes)).finish())
        .map_err(|what| format!("a damaged Parquet file (the reader failed: {what})"))?
        .map_err(|e| crate::format::clip(&e.to_string()))
}

/// Reads a Parquet file. A panic inside polars' reader (it asserts on some
/// damaged files) is contained and reported as damage; messages are clipped.
pub fn read_parquet(path: &std::path::Path) -> Result<DataFrame, String> {
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    crate::io::contain_panic(|| ParquetReader::new(file).finish())
        .map_err(|what| format!("a damaged Parquet file (the reader failed: {what})"))?
        .map_err(|e| crate::format::clip(&e.to_string()))
}

/// Reads `path` and checks its CSV shape ([`csv_shape::check`]); the
/// message names the file and the line.
pub fn check_csv_file(path: &std::path::Path) -> Result<(), String> {
    let text = crate::format::read_to_string(path).map_err(|e| e.to_string())?;
    csv_shape::check(&text).map_err(|m| format!("'{}': {m}", path.display()))
}

use schema::{CHANNELS, FLAGS, INKS};

/// The measurement table of a chart: design columns from the manifest,
/// measured columns from the merged readings (same order, same ids).
pub fn measurements_frame(
    patches: &[ManifestPatch],
    readings: &[MergedReading],
) -> Result<DataFrame, TableError> {
    if patches.len() != readings.len()
        || patches
            .iter()
            .zip(readings)
            .any(|(p, r)| p.id != r.reading.id)
    {
        return Err(TableError::Mismatch(
            "the readings do not follow the manifest's patches".into(),
        ));
    }
    let mut cols: Vec<Column> = Vec::new();
    let int = |name: &str, f: &dyn Fn(&ManifestPatch) -> usize| {
        Column::new(
            name.into(),
            patches.iter().map(|p| f(p) as i64).collect::<Vec<_>>(),
        )
    };
    cols.push(int("id", &|p| p.id));
    cols.push(Column::new(
        "location".into(),
        patches
            .iter()
            .map(|p| p.location.clone())
            .collect::<Vec<_>>(),
    ));
    cols.push(int("row", &|p| p.row));
    cols.push(int("col", &|p| p.col));
    cols.push(int("melanin_index", &|p| p.melanin_index));
    cols.push(int("hemoglobin_index", &|p| p.hemoglobin_index));
    let float = |name: String, v: Vec<f64>| Column::new(name.into(), v);
    cols.push(float(
        "design_melanin".into(),
        patches.iter().map(|p| p.melanin.concentration).collect(),
    ));
    cols.push(float(
        "design_hemoglobin".into(),
        patches.iter().map(|p| p.hemoglobin.concentration).collect(),
    ));
    for (layer, get) in [("mel", 0usize), ("hem", 1)] {
        for (k, ink) in INKS.iter().enumerate() {
            let v = patches
                .iter()
                .map(|p| if get == 0 { p.melanin.cmyk[k] } else { p.hemoglobin.cmyk[k] } as f64)
                .collect();
            cols.push(float(format!("{layer}_cmyk_{ink}"), v));
        }
    }
    for (k, ch) in CHANNELS.iter().enumerate() {
        let stat = |name: &str, f: &dyn Fn(&MergedReading) -> f64| {
            float(format!("{ch}_{name}"), readings.iter().map(f).collect())
        };
        cols.push(Column::new(
            format!("{ch}_count").into(),
            readings
                .iter()
                .map(|r| r.reading.rgb[k].count as i64)
                .collect::<Vec<_>>(),
        ));
        cols.push(stat("trimmed_mean", &|r| r.reading.rgb[k].trimmed_mean));
        cols.push(stat("mean", &|r| r.reading.rgb[k].mean));
        cols.push(stat("median", &|r| r.reading.rgb[k].median));
        cols.push(stat("sd", &|r| r.reading.rgb[k].sd));
        cols.push(stat("mad", &|r| r.reading.rgb[k].mad));
        cols.push(stat("disagreement", &|r| r.disagreement[k]));
    }
    cols.push(float(
        "clipped_share".into(),
        readings.iter().map(|r| r.reading.clipped_share).collect(),
    ));
    cols.push(float(
        "melanin".into(),
        readings.iter().map(|r| r.reading.melanin).collect(),
    ));
    cols.push(float(
        "hemoglobin".into(),
        readings.iter().map(|r| r.reading.hemoglobin).collect(),
    ));
    cols.push(float(
        "shading".into(),
        readings.iter().map(|r| r.reading.shading).collect(),
    ));
    for (estimate, get) in [
        (
            "area_mean",
            &(|r: &MergedReading| r.reading.area_mean_pigments)
                as &dyn Fn(&MergedReading) -> [f64; 3],
        ),
        ("per_pixel", &|r: &MergedReading| {
            r.reading.per_pixel_pigments
        }),
        ("density_mean", &|r: &MergedReading| {
            r.reading.density_mean_pigments
        }),
    ] {
        for (k, pigment) in ["melanin", "hemoglobin", "shading"].iter().enumerate() {
            cols.push(float(
                format!("{pigment}_{estimate}"),
                readings.iter().map(|r| get(r)[k]).collect(),
            ));
        }
    }
    for (k, ch) in CHANNELS.iter().enumerate() {
        cols.push(float(
            format!("melanin_{ch}"),
            readings.iter().map(|r| r.reading.melanin_rgb[k]).collect(),
        ));
    }
    for (k, ch) in CHANNELS.iter().enumerate() {
        cols.push(float(
            format!("hemoglobin_{ch}"),
            readings
                .iter()
                .map(|r| r.reading.hemoglobin_rgb[k])
                .collect(),
        ));
    }
    cols.push(Column::new(
        "photos_used".into(),
        readings
            .iter()
            .map(|r| r.photos_used as i64)
            .collect::<Vec<_>>(),
    ));
    let flag = |name: &str, f: &dyn Fn(&MergedReading) -> bool| {
        Column::new(name.into(), readings.iter().map(f).collect::<Vec<bool>>())
    };
    cols.push(flag(FLAGS[0], &|r| r.reading.flags.nonuniform));
    cols.push(flag(FLAGS[1], &|r| r.reading.flags.clipped));
    cols.push(flag(FLAGS[2], &|r| r.reading.flags.dark));
    cols.push(flag(FLAGS[3], &|r| r.reading.flags.outlier));
    cols.push(flag(FLAGS[schema::FLAG_MISSING], &|r| {
        r.reading.flags.missing
    }));
    DataFrame::new(patches.len(), cols).map_err(|e| TableError::Encode(e.to_string()))
}

/// Parquet bytes of a table that every Arrow reader opens. polars 0.55
/// writes the file's Arrow schema (the `ARROW:schema` key) with its newest
/// types, strings as `string_view`, which pyarrow before 15 cannot read
/// ("Unrecognized type: 24"); its writer has no compat-level option, so
/// the key is written here from the table's schema at polars' oldest compat
/// level (strings as `large_string`). The Parquet pages are the same either
/// way: UTF-8 byte arrays.
pub fn to_parquet(df: &mut DataFrame) -> Result<Vec<u8>, TableError> {
    let arrow = df.schema().to_arrow(CompatLevel::oldest());
    let key = polars_parquet::write::schema_to_metadata_key(&arrow);
    let metadata = KeyValueMetadata::from_static(vec![(key.key, key.value.unwrap_or_default())]);
    let mut buf = Vec::new();
    ParquetWriter::new(&mut buf)
        .with_key_value_metadata(Some(metadata))
        .finish(df)
        .map_err(|e| TableError::Encode(e.to_string()))?;
    Ok(buf)
}

/// CSV bytes of a table (header row, comma-separated).
pub fn to_csv(df: &mut DataFrame) -> Result<Vec<u8>, TableError> {
    let mut buf = Vec::new();
    CsvWriter::new(&mut buf)
        .include_header(true)
        .finish(df)
        .map_err(|e| TableError::Encode(e.to_string()))?;
    Ok(buf)
}

/// The camera's linear RGB relative to white and its standard deviation,
/// each as three space-separated percentages.
fn camera_fields(r: &MergedReading) -> (String, String) {
    let rgb = r.reading.rgb;
    (
        rgb.map(|s| format!("{:.4}", 100.0 * s.trimmed_mean))
            .join(" "),
        rgb.map(|s| format!("{:.4}", 100.0 * s.sd)).join(" "),
    )
}

/// `measurements.ti3`: CGATS with the design CMYK of both layers (%) and the
/// measured RGB (linear, relative to white, %) with its standard deviation.
pub fn write_ti3(
    patches: &[ManifestPatch],
    readings: &[MergedReading],
    originator: &str,
    created: &str,
) -> String {
    let fields = [
        "SAMPLE_ID",
        "SAMPLE_LOC",
        "MEL_CMYK_C",
        "MEL_CMYK_M",
        "MEL_CMYK_Y",
        "MEL_CMYK_K",
        "HEM_CMYK_C",
        "HEM_CMYK_M",
        "HEM_CMYK_Y",
        "HEM_CMYK_K",
        "RGB_R",
        "RGB_G",
        "RGB_B",
        "STDEV_R",
        "STDEV_G",
        "STDEV_B",
    ];
    let rows = patches.iter().zip(readings).map(|(p, r)| {
        let (rgb, sd) = camera_fields(r);
        format!(
            "{} \"{}\" {} {} {rgb} {sd}",
            p.id,
            p.location,
            percent(&p.melanin.cmyk),
            percent(&p.hemoglobin.cmyk)
        )
    });
    let header = CgatsHeader {
        kind: "CTI3",
        descriptor: "skincal measurements: design CMYK of both layers, measured linear RGB relative to white",
        originator,
        created,
        extra: &[],
    };
    cgats_document(&header, &fields, &fields[2..10], rows)
}

/// `measurements-{layer}.ti3`: one layer's patches in the form ArgyllCMS's
/// tools take (`average`, `splitti3 -w`, `colprof`, `profcheck`): a
/// CMYK → XYZ output-device table (`DEVICE_CLASS "OUTPUT"`, `COLOR_REP
/// "CMYK_XYZ"`) of the patches where the other layer is at its first level
/// (one CMYK set per file, as Argyll's format holds: with both layers
/// printed, a layer's CMYK does not determine the colour), that layer's
/// design CMYK (%) as the device values, XYZ (D50, white Y = 100) from the
/// measured linear RGB through `colorimetry` (the camera's characterisation,
/// or read as linear sRGB: approximate), and the camera RGB and its
/// standard deviation (%) beside them. `layer` is `melanin` or `hemoglobin`.
pub fn write_layer_ti3(
    patches: &[ManifestPatch],
    readings: &[MergedReading],
    layer: &str,
    colorimetry: &crate::color::camera_model::CameraColorimetry,
    originator: &str,
    created: &str,
) -> String {
    let fields: Vec<&str> = crate::chart::cgats::CMYK_XYZ_FIELDS
        .into_iter()
        .chain(["RGB_R", "RGB_G", "RGB_B", "STDEV_R", "STDEV_G", "STDEV_B"])
        .collect();
    let melanin = layer == "melanin";
    let rows = patches
        .iter()
        .zip(readings)
        .filter(|(p, r)| {
            on_layer_axis(layer, p.melanin_index, p.hemoglobin_index) && !r.reading.flags.missing
        })
        .map(|(p, r)| {
            let rgb = r.reading.rgb.map(|s| s.trimmed_mean as f32);
            let xyz = colorimetry
                .xyz_d50(rgb)
                .map(|v| format!("{:.4}", 100.0 * v))
                .join(" ");
            let cmyk = if melanin {
                &p.melanin.cmyk
            } else {
                &p.hemoglobin.cmyk
            };
            let (camera, sd) = camera_fields(r);
            format!(
                "{} \"{}\" {} {xyz} {camera} {sd}",
                p.id,
                p.location,
                percent(cmyk)
            )
        });
    let descriptor = format!(
        "skincal {layer}-layer measurements (the other layer at its first level): design CMYK, XYZ D50 from camera RGB ({})",
        colorimetry.describe()
    );
    let header = CgatsHeader {
        kind: "CTI3",
        descriptor: &descriptor,
        originator,
        created,
        extra: &[("DEVICE_CLASS", "OUTPUT"), ("COLOR_REP", "CMYK_XYZ")],
    };
    cgats_document(&header, &fields, &[], rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parquet_files_declare_only_arrow_types_old_readers_know() {
        let mut df = DataFrame::new(
            2,
            vec![
                Column::new("name".into(), ["a", "b"]),
                Column::new("value".into(), [1.0f64, 2.0]),
                Column::new("flag".into(), [true, false]),
            ],
        )
        .unwrap();
        let bytes = to_parquet(&mut df).unwrap();
        let metadata =
            polars_parquet::read::read_metadata(&mut std::io::Cursor::new(&bytes)).unwrap();
        let written = metadata
            .key_value_metadata()
            .as_ref()
            .and_then(|kv| kv.iter().find(|k| k.key == "ARROW:schema"))
            .and_then(|k| k.value.clone())
            .expect("an ARROW:schema key");
        // The key is the schema at the oldest compat level, whose text is
        // `large_string` (polars' own reader turns it back into a view).
        let key = |level| {
            polars_parquet::write::schema_to_metadata_key(&df.schema().to_arrow(level)).value
        };
        assert_eq!(Some(written.clone()), key(CompatLevel::oldest()));
        assert_ne!(Some(written), key(CompatLevel::newest()));
        let oldest = df.schema().to_arrow(CompatLevel::oldest());
        let types: Vec<String> = oldest
            .iter_values()
            .map(|f| format!("{:?}", f.dtype))
            .collect();
        assert_eq!(types, ["LargeUtf8", "Float64", "Boolean"], "{types:?}");
        // polars reads it back as it wrote it.
        let back = ParquetReader::new(std::io::Cursor::new(bytes))
            .finish()
            .unwrap();
        assert!(back.equals(&df));
    }
}
