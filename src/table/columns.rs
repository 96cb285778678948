//! Typed columns out of a polars frame, with errors that name the column.

use polars::prelude::*;

/// A column as `f64` (null = NaN).
pub fn floats(df: &DataFrame, name: &str) -> Result<Vec<f64>, String> {
    let col = cast(df, name, &DataType::Float64)?;
    let ca = col.f64().map_err(|e| format!("column {name}: {e}"))?;
    Ok(ca.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
}

/// A column as `i64` (null = -1).
pub fn ints(df: &DataFrame, name: &str) -> Result<Vec<i64>, String> {
    let col = cast(df, name, &DataType::Int64)?;
    let ca = col.i64().map_err(|e| format!("column {name}: {e}"))?;
    Ok(ca.iter().map(|v| v.unwrap_or(-1)).collect())
}

/// A column as booleans (null = false).
pub fn bools(df: &DataFrame, name: &str) -> Result<Vec<bool>, String> {
    let col = cast(df, name, &DataType::Boolean)?;
    let ca = col.bool().map_err(|e| format!("column {name}: {e}"))?;
    Ok(ca.iter().map(|v| v.unwrap_or(false)).collect())
}

/// A column as strings (null = empty).
pub fn strings(df: &DataFrame, name: &str) -> Result<Vec<String>, String> {
    let col = cast(df, name, &DataType::String)?;
    let ca = col.str().map_err(|e| format!("column {name}: {e}"))?;
    Ok(ca.iter().map(|v| v.unwrap_or("").to_string()).collect())
}

fn cast(df: &DataFrame, name: &str, to: &DataType) -> Result<Column, String> {
    df.column(name)
        .map_err(|_| format!("the table has no column '{name}'"))?
        .cast(to)
        .map_err(|e| format!("column {name}: {e}"))
}

/// A table of text cells: the header and the rows (`None` = empty cell).
pub type TextTable = (Vec<String>, Vec<Vec<Option<String>>>);

/// Reads a CSV file with every column as text: the header and, per row, each
/// cell (`None` where empty). For tables people fill in by hand, whose cells
/// are validated one by one afterwards.
pub fn read_text_csv(path: &std::path::Path) -> Result<TextTable, String> {
    super::check_csv_file(path)?;
    let df = CsvReadOptions::default()
        .with_has_header(true)
        .with_infer_schema_length(Some(0))
        .try_into_reader_with_file_path(Some(path.to_path_buf()))
        .and_then(|r| r.finish())
        .map_err(|e| {
            format!(
                "cannot read '{}' as CSV: {}",
                path.display(),
                crate::format::clip(&e.to_string())
            )
        })?;
    let header: Vec<String> = df
        .get_column_names()
        .iter()
        .map(|n| n.to_string())
        .collect();
    let columns: Vec<Vec<Option<String>>> = df
        .columns()
        .iter()
        .map(|c| {
            let c = c.cast(&DataType::String).map_err(|e| e.to_string())?;
            let ca = c.str().map_err(|e| e.to_string())?;
            Ok(ca
                .iter()
                .map(|v| v.map(str::trim).filter(|v| !v.is_empty()).map(String::from))
                .collect())
        })
        .collect::<Result<_, String>>()?;
    let rows = (0..df.height())
        .map(|i| columns.iter().map(|c| c[i].clone()).collect())
        .collect();
    Ok((header, rows))
}
