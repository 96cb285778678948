//! Calibration names that are safe as directory names on every file system
//! a team shares a registry on (ext4, NTFS, SMB, APFS).

use super::super::{CalibrationError, invalid};

/// Longest accepted name, characters.
pub const MAX_NAME_LEN: usize = 64;

/// Windows reserves these device names (with any extension) in every
/// directory: `NUL`, `nul.json` or `COM1.x` cannot be created on NTFS or an
/// SMB share (Microsoft, "Naming Files, Paths, and Namespaces").
const WINDOWS_DEVICES: [&str; 22] = [
    "CON", "PRN", "AUX", "NUL", "COM1", "COM2", "COM3", "COM4", "COM5", "COM6", "COM7", "COM8",
    "COM9", "LPT1", "LPT2", "LPT3", "LPT4", "LPT5", "LPT6", "LPT7", "LPT8", "LPT9",
];

/// Names: 1..=64 characters of `A-Z a-z 0-9 . _ -`, starting with a letter
/// or digit, not ending in `.` (Windows drops a trailing dot), no `..`, not a
/// Windows device name, and not a name the registry uses for its own files
/// (`index.json`, `vNNNN.json`).
pub fn validate_name(name: &str) -> Result<(), CalibrationError> {
    let shown = crate::format::clip_to(name, 80);
    let refuse = |why: &str| {
        Err(invalid(format!(
            "'{shown}' is not a valid calibration name: {why} (use 1-{MAX_NAME_LEN} letters, digits, '.', '_' or '-', starting with a letter or digit, e.g. ujf-clear-2026-12)"
        )))
    };
    let ok_chars = name
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-'));
    let first_ok = name
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphanumeric());
    if name.is_empty() || name.chars().count() > MAX_NAME_LEN {
        return refuse("wrong length");
    }
    if !ok_chars || !first_ok || name.contains("..") {
        return refuse("characters outside the portable set");
    }
    if name.ends_with('.') {
        return refuse("a trailing '.' is dropped by Windows");
    }
    let stem = name.split('.').next().unwrap_or(name).to_ascii_uppercase();
    if WINDOWS_DEVICES.contains(&stem.as_str()) {
        return refuse("a Windows device name");
    }
    let lower = name.to_ascii_lowercase();
    if lower == "index.json" || super::parse_version_file(&lower).is_some() {
        return refuse("the name of a registry file");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn portable_names_pass_and_unportable_ones_are_refused() {
        for ok in [
            "ujf-skin",
            "a",
            "ujf.clear_2026-12",
            "console",
            "nul0",
            "v1",
        ] {
            assert!(validate_name(ok).is_ok(), "{ok}");
        }
        for bad in [
            "",
            "../x",
            "a/b",
            ".hidden",
            "a..b",
            "x y",
            "x.",
            "NUL",
            "nul.json",
            "Com1",
            "LPT9.x",
            "index.json",
            "v0001.json",
            "V0042.JSON",
            "é",
        ] {
            assert!(validate_name(bad).is_err(), "{bad}");
        }
        assert!(validate_name(&"a".repeat(64)).is_ok());
        assert!(validate_name(&"a".repeat(65)).is_err());
    }

    #[test]
    fn a_huge_name_is_not_echoed_whole() {
        let e = validate_name(&"x".repeat(1_000_000))
            .unwrap_err()
            .to_string();
        assert!(e.len() < 400, "{} bytes", e.len());
    }
}
