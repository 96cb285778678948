//! The canonical serialisations that a calibration's checksum covers.
//!
//! - Schema 2 (what `publish` writes): RFC 8785, the JSON Canonicalization
//!   Scheme (keys sorted by UTF-16 code units, ECMAScript number form),
//!   through the maintained `serde_json_canonicalizer` crate, so that any
//!   language with a JCS library verifies a file (Python: `rfc8785`; see
//!   `docs/calibration-format.md`).
//! - Schema 1 (files published before): keys sorted by code point, no
//!   whitespace, numbers as serde_json writes them. Kept to read old files;
//!   written by hand because serde_json's key order depends on a cargo
//!   feature (`preserve_order`) any dependency may enable.

use serde_json::Value;

/// Which canonical form a file's checksum was computed over.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChecksumForm {
    /// Schema 1.x: skincal's own canonical form ([`write_canonical`]).
    Skincal1,
    /// Schema 2.x: RFC 8785 (JCS).
    Jcs,
}

impl ChecksumForm {
    /// The form of a file of `schema_version` (`1.*` is [`Self::Skincal1`]).
    pub fn of_schema(schema_version: &str) -> Self {
        if schema_version.split('.').next() == Some("1") {
            Self::Skincal1
        } else {
            Self::Jcs
        }
    }
}

/// SHA-256 (lower-case hex) of `value` without its top-level `checksum`, in
/// the canonical form of its own `schema_version`.
pub fn checksum_of(value: &Value) -> String {
    let form = ChecksumForm::of_schema(value["schema_version"].as_str().unwrap_or(""));
    crate::io::sha256_hex(&payload(value, form))
}

/// The bytes a checksum of `form` covers: `value` without its `checksum`.
pub fn payload(value: &Value, form: ChecksumForm) -> Vec<u8> {
    match form {
        ChecksumForm::Skincal1 => canonical_without_checksum(value).into_bytes(),
        ChecksumForm::Jcs => serde_json_canonicalizer::to_vec(&without_checksum(value))
            .expect("a JSON value canonicalises"),
    }
}

/// `value` with its top-level `checksum` field removed.
fn without_checksum(value: &Value) -> Value {
    let mut v = value.clone();
    if let Value::Object(map) = &mut v {
        map.remove("checksum");
    }
    v
}

/// Appends the canonical form of `value` to `out`.
pub fn write_canonical(value: &Value, out: &mut String) {
    match value {
        Value::Object(map) => {
            let mut keys: Vec<&String> = map.keys().collect();
            keys.sort();
            out.push('{');
            for (i, k) in keys.into_iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                out.push_str(&Value::String(k.clone()).to_string());
                out.push(':');
                write_canonical(&map[k], out);
            }
            out.push('}');
        }
        Value::Array(items) => {
            out.push('[');
            for (i, v) in items.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                write_canonical(v, out);
            }
            out.push(']');
        }
        other => out.push_str(&other.to_string()),
    }
}

/// Schema 1's canonical form of `value` with the top-level `checksum` field left out.
pub fn canonical_without_checksum(value: &Value) -> String {
    let mut out = String::new();
    write_canonical(&without_checksum(value), &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jcs_sorts_keys_and_writes_numbers_as_ecmascript_does() {
        let v: Value = serde_json::from_str(
            r#"{"schema_version": "2.0.0", "b": [1e21, 1e-7, 0.1, 100.0, -0.0], "a": "é", "checksum": "c"}"#,
        )
        .unwrap();
        assert_eq!(
            String::from_utf8(payload(&v, ChecksumForm::Jcs)).unwrap(),
            r#"{"a":"é","b":[1e+21,1e-7,0.1,100,0],"schema_version":"2.0.0"}"#
        );
        assert_eq!(ChecksumForm::of_schema("1.0.0"), ChecksumForm::Skincal1);
        assert_eq!(ChecksumForm::of_schema("2.3.1"), ChecksumForm::Jcs);
    }

    #[test]
    fn keys_sorted_and_no_whitespace_at_any_depth() {
        let v: Value =
            serde_json::from_str(r#"{"b": [1, {"z": 0.1, "a": "x"}], "a": null, "checksum": "c"}"#)
                .unwrap();
        assert_eq!(
            canonical_without_checksum(&v),
            r#"{"a":null,"b":[1,{"a":"x","z":0.1}]}"#
        );
    }
}
