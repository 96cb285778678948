//! A stage record's own seal. `ingest.json` and `summary.json` seal the
//! files written beside them (`outputs`); they seal themselves too, with
//! the SHA-256 of their own RFC 8785 (JCS) form without that field, in a
//! top-level `checksum`, so a record changed after its stage wrote it (a
//! flipped byte, a hand edit) is refused by the stage that reads it
//! instead of steering it. Records of a schema before the seal carry none
//! and are read as before.

use std::path::Path;

use serde::Serialize;
use serde_json::Value;

use crate::calibration::canonical::{ChecksumForm, payload};
use crate::format::{FileFormat, FormatError};

/// The top-level field of the seal.
pub const SEAL_FIELD: &str = "checksum";

/// The seal of `record`: SHA-256 (lower-case hex) of its JCS form without
/// [`SEAL_FIELD`].
pub fn seal_of(record: &Value) -> String {
    crate::io::sha256_hex(&payload(record, ChecksumForm::Jcs))
}

/// `record` as pretty JSON text (newline-terminated) with its seal.
pub fn sealed_json<T: Serialize>(record: &T) -> Result<String, serde_json::Error> {
    let mut value = serde_json::to_value(record)?;
    let seal = seal_of(&value);
    if let Value::Object(map) = &mut value {
        map.insert(SEAL_FIELD.into(), Value::String(seal));
    }
    Ok(serde_json::to_string_pretty(&value)? + "\n")
}

/// Whether `version` (semver `MAJOR.MINOR.PATCH`) is at least `since`.
fn at_least(version: &str, since: &str) -> bool {
    let parts = |v: &str| -> Vec<u64> { v.split('.').map(|p| p.parse().unwrap_or(0)).collect() };
    parts(version) >= parts(since)
}

/// Checks the seal of `text`, a record of `format` read from `path` whose
/// header the format's reader has already accepted: records of schema
/// `since` or later must carry a seal that matches their contents.
pub fn check_seal(
    format: &FileFormat,
    path: &Path,
    text: &str,
    since: &str,
) -> Result<(), FormatError> {
    let invalid = |reason: String| format.invalid(path, reason);
    let value: Value =
        serde_json::from_str(text).map_err(|e| invalid(format!("cannot check its seal: {e}")))?;
    let version = value["schema_version"].as_str().unwrap_or("");
    let recorded = value.get(SEAL_FIELD);
    if recorded.is_none() && !at_least(version, since) {
        return Ok(());
    }
    let rerun = format!(
        "re-run {} to write it again (files it sealed are checked against it)",
        format.written_by
    );
    match recorded.and_then(Value::as_str) {
        Some(seal) if seal == seal_of(&value) => Ok(()),
        Some(_) => Err(invalid(format!(
            "its checksum does not match its contents: it was changed after {} wrote it; {rerun}",
            format.written_by
        ))),
        None => Err(invalid(format!(
            "schema {} records carry a checksum of their own and this one has none; {rerun}",
            crate::format::clip_to(version, 20)
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FORMAT: FileFormat = FileFormat {
        name: "skincal.test",
        version: "1.1.0",
        file: "test.json",
        written_by: "`skincal test`",
    };

    #[test]
    fn a_sealed_record_reads_and_any_change_or_a_missing_seal_is_refused() {
        let record =
            serde_json::json!({"format": "skincal.test", "schema_version": "1.1.0", "rmse": 0.25});
        let text = sealed_json(&record).unwrap();
        let path = Path::new("test.json");
        check_seal(&FORMAT, path, &text, "1.1.0").unwrap();
        let changed = text.replace("0.25", "0.26");
        let e = check_seal(&FORMAT, path, &changed, "1.1.0").unwrap_err();
        assert!(e.to_string().contains("re-run `skincal test`"), "{e}");
        let unsealed = serde_json::to_string(&record).unwrap();
        assert!(check_seal(&FORMAT, path, &unsealed, "1.1.0").is_err());
        // A record from before the seal reads as before.
        let old = unsealed.replace("1.1.0", "1.0.0");
        check_seal(&FORMAT, path, &old, "1.1.0").unwrap();
        // Whitespace and key order are not content.
        let compact =
            serde_json::to_string(&serde_json::from_str::<Value>(&text).unwrap()).unwrap();
        check_seal(&FORMAT, path, &compact, "1.1.0").unwrap();
    }
}
