//! The measurement table as skincal reads it back: one typed row per patch
//! ([`MeasurementRow`]), its schema checked once on reading
//! ([`MeasurementTable::from_frame`]). Every reader of `measurements.parquet`
//! (the fit, the grey balance, the report) takes these rows; the columns
//! and their units are in `docs/measurements.md`.

use polars::prelude::DataFrame;

use super::TableError;
use super::columns::{bools, floats, ints};
use super::schema::{CHANNELS, FLAGS, HEMOGLOBIN_CMYK, INKS, MELANIN_CMYK};

/// The quality flags of a patch, as ingest raised them (the `flag_*`
/// columns; an empty cell reads as not raised).
pub use crate::capture::patches::PatchFlags;

/// The flags in table order ([`FLAGS`]), each with its column name.
pub fn named_flags(flags: &PatchFlags) -> [(&'static str, bool); 5] {
    [
        (FLAGS[0], flags.nonuniform),
        (FLAGS[1], flags.clipped),
        (FLAGS[2], flags.dark),
        (FLAGS[3], flags.outlier),
        (FLAGS[4], flags.missing),
    ]
}

/// The raised flags' names without the `flag_` prefix, in table order.
pub fn raised_flags(flags: &PatchFlags) -> Vec<String> {
    named_flags(flags)
        .iter()
        .filter(|(_, f)| *f)
        .map(|(name, _)| name.trim_start_matches("flag_").to_string())
        .collect()
}

/// One patch of the measurement table: the columns skincal reads back
/// (the table holds more: `docs/measurements.md`). An empty cell reads as
/// NaN (numbers), -1 (indices) or not raised (flags).
#[derive(Clone, Debug, PartialEq)]
pub struct MeasurementRow {
    /// Patch id of the target manifest (`id`).
    pub id: i64,
    /// Melanin level index, 0-based (`melanin_index`).
    pub melanin_index: i64,
    /// Hemoglobin level index, 0-based (`hemoglobin_index`).
    pub hemoglobin_index: i64,
    /// CMYK (0..1) that printed the melanin layer (`mel_cmyk_c` … `_k`).
    pub melanin_cmyk: [f64; 4],
    /// CMYK (0..1) that printed the hemoglobin layer (`hem_cmyk_c` … `_k`).
    pub hemoglobin_cmyk: [f64; 4],
    /// Measured melanin concentration `c_m`, density units (`melanin`).
    pub melanin: f64,
    /// Measured hemoglobin concentration `c_h`, density units (`hemoglobin`).
    pub hemoglobin: f64,
    /// Melanin component colour `exp(-c_m s_m)`, linear RGB relative to
    /// white, 0..1 (`melanin_{r,g,b}`).
    pub melanin_rgb: [f64; 3],
    /// Hemoglobin component colour `exp(-c_h s_h)`, linear RGB relative to
    /// white, 0..1 (`hemoglobin_{r,g,b}`).
    pub hemoglobin_rgb: [f64; 3],
    /// The quality flags (`flag_*`).
    pub flags: PatchFlags,
    /// Measured shading `k`, density units (`shading`); `None` when the
    /// table has no such column.
    pub shading: Option<f64>,
    /// Designed `[c_m, c_h]`, density units (`design_melanin`,
    /// `design_hemoglobin`); `None` when the table lacks them.
    pub design: Option<[f64; 2]>,
    /// Linear camera RGB relative to white, 10 % trimmed mean
    /// (`{r,g,b}_trimmed_mean`); `None` when the table lacks them.
    pub rgb: Option<[f64; 3]>,
}

/// A measurement table read back: its rows in table order and the names
/// of every column the file holds.
#[derive(Clone, Debug, PartialEq)]
pub struct MeasurementTable {
    pub rows: Vec<MeasurementRow>,
    /// Every column of the file, in order.
    pub columns: Vec<String>,
}

/// The columns every measurement table must have (what the fit needs).
pub fn required_columns() -> Vec<String> {
    let mut needed: Vec<String> = [
        "id",
        "melanin_index",
        "hemoglobin_index",
        "melanin",
        "hemoglobin",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for pigment in ["melanin", "hemoglobin"] {
        needed.extend(CHANNELS.iter().map(|c| format!("{pigment}_{c}")));
    }
    for prefix in [MELANIN_CMYK, HEMOGLOBIN_CMYK] {
        needed.extend(INKS.iter().map(|c| format!("{prefix}_{c}")));
    }
    needed.extend(FLAGS.iter().map(|s| s.to_string()));
    needed
}

impl MeasurementTable {
    /// Number of patches.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// True when the table has no rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The typed rows of a table, its schema checked: every
    /// [`required_columns`] present and of a type that reads as its own
    /// (numbers, indices, flags); `shading`, the design columns and the
    /// trimmed means read where present.
    pub fn from_frame(df: &DataFrame) -> Result<Self, TableError> {
        let columns: Vec<String> = df
            .get_column_names()
            .iter()
            .map(|n| n.to_string())
            .collect();
        let has = |name: &str| columns.iter().any(|c| c == name);
        let missing: Vec<String> = required_columns().into_iter().filter(|n| !has(n)).collect();
        if !missing.is_empty() {
            return Err(TableError::Read(format!(
                "the measurement table lacks the column(s) {}: is it a measurements.parquet written by `skincal ingest`?",
                missing.join(", ")
            )));
        }
        let read = TableError::Read;
        let f = |name: &str| floats(df, name).map_err(read);
        let i = |name: &str| ints(df, name).map_err(read);
        let b = |name: &str| bools(df, name).map_err(read);
        let optional = |names: &[String]| -> Result<Option<Vec<Vec<f64>>>, TableError> {
            if names.iter().all(|n| has(n)) {
                Ok(Some(names.iter().map(|n| f(n)).collect::<Result<_, _>>()?))
            } else {
                Ok(None)
            }
        };
        let group = |names: Vec<String>| -> Result<Vec<Vec<f64>>, TableError> {
            names.iter().map(|n| f(n)).collect()
        };
        let prefixed = |prefix: &str, parts: &[&str]| -> Vec<String> {
            parts.iter().map(|p| format!("{prefix}_{p}")).collect()
        };
        let (ids, mi, hi) = (i("id")?, i("melanin_index")?, i("hemoglobin_index")?);
        let (c_m, c_h) = (f("melanin")?, f("hemoglobin")?);
        let mel_cmyk = group(prefixed(MELANIN_CMYK, &INKS))?;
        let hem_cmyk = group(prefixed(HEMOGLOBIN_CMYK, &INKS))?;
        let mel_rgb = group(prefixed("melanin", &CHANNELS))?;
        let hem_rgb = group(prefixed("hemoglobin", &CHANNELS))?;
        let flags: Vec<Vec<bool>> = FLAGS.iter().map(|n| b(n)).collect::<Result<_, _>>()?;
        let shading = optional(&["shading".to_string()])?;
        let design = optional(&["design_melanin".into(), "design_hemoglobin".into()])?;
        let rgb = optional(
            &CHANNELS
                .iter()
                .map(|c| format!("{c}_trimmed_mean"))
                .collect::<Vec<_>>(),
        )?;
        let at3 = |v: &[Vec<f64>], k: usize| [v[0][k], v[1][k], v[2][k]];
        let at4 = |v: &[Vec<f64>], k: usize| [v[0][k], v[1][k], v[2][k], v[3][k]];
        let rows = (0..ids.len())
            .map(|k| MeasurementRow {
                id: ids[k],
                melanin_index: mi[k],
                hemoglobin_index: hi[k],
                melanin_cmyk: at4(&mel_cmyk, k),
                hemoglobin_cmyk: at4(&hem_cmyk, k),
                melanin: c_m[k],
                hemoglobin: c_h[k],
                melanin_rgb: at3(&mel_rgb, k),
                hemoglobin_rgb: at3(&hem_rgb, k),
                flags: PatchFlags {
                    nonuniform: flags[0][k],
                    clipped: flags[1][k],
                    dark: flags[2][k],
                    outlier: flags[3][k],
                    missing: flags[4][k],
                },
                shading: shading.as_ref().map(|s| s[0][k]),
                design: design.as_ref().map(|d| [d[0][k], d[1][k]]),
                rgb: rgb.as_ref().map(|v| at3(v, k)),
            })
            .collect();
        Ok(MeasurementTable { rows, columns })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use polars::prelude::*;

    fn frame(with_optional: bool) -> DataFrame {
        let mut cols: Vec<Column> = Vec::new();
        for name in required_columns() {
            let col = if name.starts_with("flag_") {
                Column::new(name.as_str().into(), [name == "flag_outlier", false])
            } else if ["id", "melanin_index", "hemoglobin_index"].contains(&name.as_str()) {
                Column::new(name.as_str().into(), [3i64, 4])
            } else {
                Column::new(name.as_str().into(), [0.25f64, 0.5])
            };
            cols.push(col);
        }
        if with_optional {
            for name in ["shading", "design_melanin", "design_hemoglobin"] {
                cols.push(Column::new(name.into(), [0.1f64, 0.2]));
            }
            for c in CHANNELS {
                cols.push(Column::new(
                    format!("{c}_trimmed_mean").into(),
                    [0.7f64, 0.8],
                ));
            }
        }
        DataFrame::new(2, cols).unwrap()
    }

    #[test]
    fn rows_read_typed_and_optional_columns_only_where_present() {
        let full = MeasurementTable::from_frame(&frame(true)).unwrap();
        assert_eq!(full.len(), 2);
        let r = &full.rows[0];
        assert_eq!((r.id, r.melanin_index, r.hemoglobin_index), (3, 3, 3));
        assert_eq!(r.melanin_cmyk, [0.25; 4]);
        assert_eq!(r.shading, Some(0.1));
        assert_eq!(r.design, Some([0.1, 0.1]));
        assert_eq!(r.rgb, Some([0.7; 3]));
        assert!(r.flags.outlier && r.flags.any() && !full.rows[1].flags.any());
        assert_eq!(raised_flags(&r.flags), ["outlier"]);
        let bare = MeasurementTable::from_frame(&frame(false)).unwrap();
        assert_eq!(bare.rows[1].shading, None);
        assert_eq!(bare.rows[1].design, None);
        assert_eq!(bare.rows[1].rgb, None);
    }

    #[test]
    fn a_table_without_a_required_column_is_refused_naming_it() {
        let df = frame(true).drop("melanin_index").unwrap();
        let e = MeasurementTable::from_frame(&df).unwrap_err().to_string();
        assert!(
            e.contains("melanin_index") && e.contains("skincal ingest"),
            "{e}"
        );
    }
}
