//! The canonical serialisation that a calibration's checksum covers: JSON
//! with object keys sorted by Unicode code point, no whitespace, strings and
//! numbers as serde_json writes them (numbers in the shortest form that reads
//! back to the same `f64`). Written by hand because serde_json's key order
//! depends on a cargo feature (`preserve_order`) any dependency may enable.

use serde_json::Value;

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

/// The canonical form of `value` with the top-level `checksum` field left out.
pub fn canonical_without_checksum(value: &Value) -> String {
    let mut v = value.clone();
    if let Value::Object(map) = &mut v {
        map.remove("checksum");
    }
    let mut out = String::new();
    write_canonical(&v, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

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
