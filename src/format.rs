//! The header every JSON file skincal hands from one stage to the next
//! carries — `"format"` (what the file is) and `"schema_version"` (semver of
//! its layout) — and the one check of it that every reader uses.
//!
//! A reader accepts its own format name and any schema version with the
//! major number it was written for; minor and patch versions only add
//! fields, which older readers ignore. Everything else is refused with a
//! message that names the file, what was found and what this skincal reads.
//!
//! ```
//! use skincal::format::FileFormat;
//!
//! const NOTES: FileFormat = FileFormat {
//!     name: "example.notes",
//!     version: "1.2.0",
//!     file: "notes.json",
//!     written_by: "the example",
//! };
//! let path = std::path::Path::new("notes.json");
//! assert!(NOTES.check(path, "example.notes", "1.0.3").is_ok());
//! let refused = NOTES.check(path, "example.notes", "2.0.0").unwrap_err();
//! assert!(refused.to_string().contains("this skincal reads 1.x.y"));
//! assert!(NOTES.check(path, "other.format", "1.0.0").is_err());
//! ```

use std::path::{Path, PathBuf};

use serde::Deserialize;
use serde::de::DeserializeOwned;

/// What a file says it is, and the version of its layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FileFormat {
    /// The `"format"` value, e.g. `skincal.fit`.
    pub name: &'static str,
    /// The `"schema_version"` this skincal writes (semver `MAJOR.MINOR.PATCH`).
    pub version: &'static str,
    /// What people call such a file, for messages (`summary.json`).
    pub file: &'static str,
    /// Which command writes such a file, for messages ("`skincal ingest`").
    pub written_by: &'static str,
}

/// Why a file was refused. Where it is known, the file's path leads the message.
#[derive(Debug)]
pub struct FormatError {
    /// The file, when the reader knows it.
    pub path: Option<PathBuf>,
    /// What is wrong with it.
    pub kind: FormatErrorKind,
}

/// What is wrong with a file.
#[derive(Debug)]
pub enum FormatErrorKind {
    /// The file could not be read.
    Read(String),
    /// It is not JSON at all.
    NotJson(String),
    /// It is JSON, but not of the expected layout.
    Syntax {
        file: &'static str,
        written_by: &'static str,
        reason: String,
    },
    /// It is another kind of file.
    WrongFormat {
        found: String,
        expected: &'static str,
        file: &'static str,
        written_by: &'static str,
    },
    /// It parses, but its values contradict the schema or each other
    /// (a negative RMSE, counts that disagree); `reason` names the field.
    Invalid { file: &'static str, reason: String },
    /// Its major schema version is not the one this skincal reads.
    Version {
        found: String,
        major: String,
        writes: &'static str,
    },
}

impl std::fmt::Display for FormatError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some(p) = &self.path {
            write!(f, "'{}': ", p.display())?;
        }
        match &self.kind {
            FormatErrorKind::Read(reason) => write!(f, "cannot read it: {reason}"),
            FormatErrorKind::NotJson(reason) => write!(f, "not JSON ({reason})"),
            FormatErrorKind::Syntax {
                file,
                written_by,
                reason,
            } => write!(f, "not a {file} as {written_by} writes it: {reason}"),
            FormatErrorKind::WrongFormat {
                found,
                expected,
                file,
                written_by,
            } => write!(
                f,
                "its \"format\" is {found:?}, expected {expected:?}: not a {file} written by {written_by}"
            ),
            FormatErrorKind::Invalid { file, reason } => {
                write!(f, "not a usable {file}: {}", clip(reason))
            }
            FormatErrorKind::Version {
                found,
                major,
                writes,
            } => write!(
                f,
                "schema_version {found:?} is not supported: this skincal reads {major}.x.y (writes {writes})"
            ),
        }
    }
}

impl std::error::Error for FormatError {}

impl FormatError {
    /// The same error, naming `path`.
    pub fn at(mut self, path: &Path) -> Self {
        self.path = Some(path.to_path_buf());
        self
    }
}

/// The two header fields, read before the rest of the file.
#[derive(Deserialize)]
struct Header {
    #[serde(default)]
    format: Option<String>,
    #[serde(default)]
    schema_version: Option<String>,
}

/// At most this many characters of a parser's message are quoted back.
const MAX_QUOTED: usize = 200;

/// A file's checks against itself, run by every reader after parsing:
/// ranges, finiteness, counts and shapes that must agree. The message names
/// the field (`comparison.maps.melanin.correlation is 1e30, expected -1..1`).
pub trait SelfCheck {
    fn self_check(&self) -> Result<(), String>;
}

impl FileFormat {
    /// An [`FormatErrorKind::Invalid`] error of this format naming `path`.
    pub fn invalid(&self, path: &Path, reason: String) -> FormatError {
        FormatError {
            path: Some(path.to_path_buf()),
            kind: FormatErrorKind::Invalid {
                file: self.file,
                reason,
            },
        }
    }

    /// Runs `value`'s [`SelfCheck`], as an error naming `path`.
    pub fn self_check<T: SelfCheck>(&self, path: &Path, value: T) -> Result<T, FormatError> {
        value
            .self_check()
            .map_err(|reason| self.invalid(path, reason))?;
        Ok(value)
    }

    /// The major version this skincal reads (the first field of [`Self::version`]).
    pub fn major(&self) -> &'static str {
        self.version.split('.').next().unwrap_or(self.version)
    }

    /// Checks a header already read: the format name must be [`Self::name`]
    /// and the major version [`Self::major`]. The error names no file (see
    /// [`Self::check`]).
    pub fn check_header(&self, format: &str, schema_version: &str) -> Result<(), FormatError> {
        let kind = if format != self.name {
            FormatErrorKind::WrongFormat {
                found: clip(format),
                expected: self.name,
                file: self.file,
                written_by: self.written_by,
            }
        } else if schema_version.split('.').next() != Some(self.major()) {
            FormatErrorKind::Version {
                found: clip(schema_version),
                major: self.major().to_string(),
                writes: self.version,
            }
        } else {
            return Ok(());
        };
        Err(FormatError { path: None, kind })
    }

    /// [`Self::check_header`] naming `path`.
    pub fn check(
        &self,
        path: &Path,
        format: &str,
        schema_version: &str,
    ) -> Result<(), FormatError> {
        self.check_header(format, schema_version)
            .map_err(|e| e.at(path))
    }

    /// Parses `text` as a file of this format: the header first (so an old
    /// or foreign file gets the version message, not a field-level one),
    /// then the whole layout.
    pub fn parse_json_text<T: DeserializeOwned>(&self, text: &str) -> Result<T, FormatError> {
        self.parse_with_default(text, "")
    }

    /// [`Self::parse_json`] for a format whose first files carried no
    /// `schema_version`: such a file is read as of `version_if_missing`.
    pub fn parse_json_or_legacy<T: DeserializeOwned>(
        &self,
        path: &Path,
        text: &str,
        version_if_missing: &str,
    ) -> Result<T, FormatError> {
        self.parse_with_default(text, version_if_missing)
            .map_err(|e| e.at(path))
    }

    fn parse_with_default<T: DeserializeOwned>(
        &self,
        text: &str,
        version_if_missing: &str,
    ) -> Result<T, FormatError> {
        let header: Header = serde_json::from_str(text).map_err(|e| self.syntax(&e))?;
        self.check_header(
            header.format.as_deref().unwrap_or(""),
            header
                .schema_version
                .as_deref()
                .unwrap_or(version_if_missing),
        )?;
        serde_json::from_str(text).map_err(|e| self.syntax(&e))
    }

    /// [`Self::parse_json_text`] of the contents of `path`, naming it.
    pub fn parse_json<T: DeserializeOwned>(
        &self,
        path: &Path,
        text: &str,
    ) -> Result<T, FormatError> {
        self.parse_json_text(text).map_err(|e| e.at(path))
    }

    /// Reads and parses `path` as a file of this format.
    pub fn read_json<T: DeserializeOwned>(&self, path: &Path) -> Result<T, FormatError> {
        self.parse_json(path, &read_to_string(path)?)
    }

    fn syntax(&self, e: &serde_json::Error) -> FormatError {
        let reason = clip(&e.to_string());
        let kind = if e.is_syntax() || e.is_eof() {
            FormatErrorKind::NotJson(reason)
        } else {
            FormatErrorKind::Syntax {
                file: self.file,
                written_by: self.written_by,
                reason,
            }
        };
        FormatError { path: None, kind }
    }
}

/// The text of `path`, or a [`FormatErrorKind::Read`] naming it.
pub fn read_to_string(path: &Path) -> Result<String, FormatError> {
    std::fs::read_to_string(path).map_err(|e| FormatError {
        path: Some(path.to_path_buf()),
        kind: FormatErrorKind::Read(e.to_string()),
    })
}

/// `s` cut to [`MAX_QUOTED`] characters, an ellipsis marking the cut (an
/// input is never echoed whole): every message that quotes input or a
/// parser's report passes through it.
pub fn clip(s: &str) -> String {
    clip_to(s, MAX_QUOTED)
}

/// `s` cut to `max_chars` characters, an ellipsis marking the cut (for a
/// name or a cell quoted inside a longer message).
pub fn clip_to(s: &str, max_chars: usize) -> String {
    match s.char_indices().nth(max_chars) {
        Some((i, _)) => format!("{}…", &s[..i]),
        None => s.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const F: FileFormat = FileFormat {
        name: "skincal.test",
        version: "2.1.0",
        file: "test.json",
        written_by: "the tests",
    };

    #[derive(Debug, Deserialize)]
    struct Doc {
        value: f64,
    }

    #[test]
    fn same_major_is_read_and_others_are_refused_with_the_reason() {
        let p = Path::new("x.json");
        let ok: Doc = F
            .parse_json(
                p,
                r#"{"format":"skincal.test","schema_version":"2.7.1","value":3}"#,
            )
            .unwrap();
        assert_eq!(ok.value, 3.0);
        let old = F
            .parse_json::<Doc>(p, r#"{"format":"skincal.test","schema_version":"1.0.0"}"#)
            .unwrap_err();
        assert!(matches!(old.kind, FormatErrorKind::Version { .. }), "{old}");
        assert!(old.to_string().contains("reads 2.x.y"), "{old}");
        let foreign = F
            .parse_json::<Doc>(
                p,
                r#"{"format":"other","schema_version":"2.0.0","value":1}"#,
            )
            .unwrap_err();
        assert!(
            matches!(foreign.kind, FormatErrorKind::WrongFormat { .. }),
            "{foreign}"
        );
        let headless = F.parse_json::<Doc>(p, r#"{"value":1}"#).unwrap_err();
        assert!(matches!(headless.kind, FormatErrorKind::WrongFormat { .. }));
        let broken = F.parse_json::<Doc>(p, "{").unwrap_err();
        assert!(
            matches!(broken.kind, FormatErrorKind::NotJson(_)),
            "{broken}"
        );
        let wrong_layout = F
            .parse_json::<Doc>(p, r#"{"format":"skincal.test","schema_version":"2.0.0"}"#)
            .unwrap_err();
        assert!(
            matches!(wrong_layout.kind, FormatErrorKind::Syntax { .. }),
            "{wrong_layout}"
        );
    }

    #[test]
    fn a_huge_foreign_format_is_not_echoed_whole() {
        let long = "x".repeat(100_000);
        let text = format!(r#"{{"format":"{long}","schema_version":"2.0.0"}}"#);
        let e = F.parse_json::<Doc>(Path::new("x.json"), &text).unwrap_err();
        assert!(e.to_string().len() < 600, "{}", e.to_string().len());
    }
}
