//! The shape of a CSV file, checked before polars reads it: polars fills a
//! row that is one field short with nulls, renames duplicate column names,
//! and quotes kilobytes of the file in some errors. A table a person
//! edited by hand deserves a message that names the line instead.
//!
//! Quote-aware per RFC 4180 (a quoted field may hold commas, doubled quotes
//! and line breaks). Hand-written: the check is twenty lines, and the
//! `csv` crate would be a second CSV parser beside polars' for it.

/// Why a CSV file's shape is wrong, naming the line (1-based).
pub fn check(text: &str) -> Result<(), String> {
    let mut fields_per_row: Vec<(usize, usize)> = Vec::new();
    let (mut line, mut row_start_line, mut fields) = (1usize, 1usize, 1usize);
    let mut in_quotes = false;
    let mut row_has_content = false;
    let mut header_cells: Vec<String> = Vec::new();
    let mut cell = String::new();
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if in_quotes && chars.peek() == Some(&'"') => {
                chars.next();
            }
            '"' => in_quotes = !in_quotes,
            ',' if !in_quotes => {
                fields += 1;
                if fields_per_row.is_empty() {
                    header_cells.push(std::mem::take(&mut cell));
                }
            }
            '\n' if !in_quotes => {
                if row_has_content {
                    if fields_per_row.is_empty() {
                        header_cells.push(std::mem::take(&mut cell));
                    }
                    fields_per_row.push((row_start_line, fields));
                }
                line += 1;
                row_start_line = line;
                fields = 1;
                row_has_content = false;
                continue;
            }
            '\n' => line += 1,
            '\r' if !in_quotes => continue,
            _ if fields_per_row.is_empty() && !in_quotes => cell.push(c),
            _ => {}
        }
        if fields_per_row.is_empty() && in_quotes && c != '"' {
            cell.push(c);
        }
        row_has_content = true;
    }
    if in_quotes {
        return Err(format!(
            "line {row_start_line}: a quoted field is never closed"
        ));
    }
    if row_has_content {
        if fields_per_row.is_empty() {
            header_cells.push(cell);
        }
        fields_per_row.push((row_start_line, fields));
    }
    let Some(&(_, width)) = fields_per_row.first() else {
        return Err("the file is empty (no header line)".into());
    };
    let names: Vec<&str> = header_cells.iter().map(|h| h.trim()).collect();
    for (i, name) in names.iter().enumerate() {
        if name.is_empty() {
            return Err(format!("line 1: column {} has no name", i + 1));
        }
        if names[..i].contains(name) {
            return Err(format!(
                "line 1: the column name '{}' appears twice",
                crate::format::clip_to(name, 60)
            ));
        }
    }
    if let Some(&(at, n)) = fields_per_row.iter().find(|(_, n)| *n != width) {
        return Err(format!(
            "line {at}: {n} field(s), but the header has {width}"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::check;

    #[test]
    fn a_rectangular_table_passes() {
        assert!(check("a,b,c\n1,2,3\n4,5,6\n").is_ok());
        assert!(check("a,b\r\n1,2\r\n").is_ok());
        assert!(
            check("a,\"b,c\"\n\"x\ny\",2\n").is_ok(),
            "quoted commas and breaks"
        );
        assert!(check("a,b\n1,\"say \"\"hi\"\"\"\n").is_ok());
        assert!(check("a,b\n1,2").is_ok(), "no final newline");
        assert!(check("a,b\n1,2\n\n").is_ok(), "a trailing empty line");
    }

    #[test]
    fn ragged_rows_duplicates_and_open_quotes_name_the_line() {
        assert_eq!(
            check("a,b,c\n1,2,3\n4,5\n").unwrap_err(),
            "line 3: 2 field(s), but the header has 3"
        );
        assert!(
            check("a,b,a\n1,2,3\n")
                .unwrap_err()
                .contains("'a' appears twice")
        );
        assert!(
            check("a,,c\n1,2,3\n")
                .unwrap_err()
                .contains("column 2 has no name")
        );
        let open = format!("a,b\n1,\"{}\n", "x".repeat(100_000));
        let e = check(&open).unwrap_err();
        assert_eq!(e, "line 2: a quoted field is never closed");
        assert!(check("").is_err());
    }
}
