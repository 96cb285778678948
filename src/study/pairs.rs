//! The adjective pairs of a rating sheet: the built-in sheet (Table 2 of
//! Nagasawa et al. 2022, J. Imaging, in the paper's words and order), a
//! lab's own sheet read from a TOML file, and the self-describing header
//! cells with which a rating sheet records its pairs.
//!
//! A pairs file is an array of `[[pair]]` tables (`patches/pairs-table2.toml`
//! is the built-in sheet):
//!
//! ```toml
//! [[pair]]
//! id = "artificial_natural"   # snake_case, unique: the sheet's column
//! left = "Artificial"         # the -5 pole
//! right = "Natural"           # the +5 pole
//! skin_ness = true            # on exactly one pair: it orients the skin-ness factor
//! ```

use std::path::Path;

use serde::Deserialize;

/// One bipolar adjective pair of the SD scale: -5 means `left`, +5 `right`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AdjectivePair {
    /// snake_case, e.g. `artificial_natural`; the column of the wide form
    /// and the `pair` value of the long form.
    pub id: String,
    /// The negative pole (-5).
    pub left: String,
    /// The positive pole (+5).
    pub right: String,
    /// True on the one pair that orients the skin-ness factor: its loading
    /// on that factor is made positive.
    pub skin_ness: bool,
}

impl AdjectivePair {
    /// A pair that does not orient the skin-ness factor.
    pub fn new(id: &str, left: &str, right: &str) -> Self {
        AdjectivePair {
            id: id.to_string(),
            left: left.to_string(),
            right: right.to_string(),
            skin_ness: false,
        }
    }

    /// `left-right`, the pair's text form.
    pub fn label(&self) -> String {
        format!("{}-{}", self.left, self.right)
    }

    /// The wide sheet's column header that records the pair itself:
    /// `id: Left – Right`, with [`SKIN_NESS_MARK`] on the orienting pair.
    pub fn header(&self) -> String {
        let mark = if self.skin_ness { SKIN_NESS_MARK } else { "" };
        format!(
            "{}{HEADER_ID_SEPARATOR}{}{POLE_SEPARATOR}{}{mark}",
            self.id, self.left, self.right
        )
    }

    /// The pair a [`header`](Self::header) cell records, or `None` when the
    /// cell is not of that form (a bare id or `left-right` text).
    pub fn from_header(cell: &str) -> Option<Self> {
        let cell = cell.trim();
        let (cell, skin_ness) = match cell.strip_suffix(SKIN_NESS_MARK) {
            Some(rest) => (rest, true),
            None => (cell, false),
        };
        let (id, poles) = cell.split_once(HEADER_ID_SEPARATOR)?;
        let (left, right) = poles.split_once(POLE_SEPARATOR)?;
        let pair = AdjectivePair {
            id: id.trim().to_string(),
            left: left.trim().to_string(),
            right: right.trim().to_string(),
            skin_ness,
        };
        check_pair(&pair).ok().map(|_| pair)
    }
}

/// Between a header's id and its poles.
const HEADER_ID_SEPARATOR: &str = ": ";
/// Between a header's two poles (an en dash: pair words may contain hyphens).
const POLE_SEPARATOR: &str = " – ";
/// The end of the orienting pair's header.
pub const SKIN_NESS_MARK: &str = " (orients skin-ness)";

/// Table 2 of Nagasawa et al. 2022: the built-in sheet.
const TABLE_2: &str = include_str!("../../patches/pairs-table2.toml");

/// The built-in sheet: the 13 adjective pairs of the paper's Table 2 in its
/// words and order, Artificial–Natural orienting the skin-ness factor.
pub fn paper_pairs() -> Vec<AdjectivePair> {
    parse_pairs(TABLE_2).expect("the built-in pairs file is valid")
}

/// Why a pairs file or a sheet's pairs cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PairsError {
    #[error("cannot read the pairs file '{path}': {reason}")]
    Read { path: String, reason: String },
    #[error("{0}")]
    Invalid(String),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PairsFile {
    pair: Vec<PairEntry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PairEntry {
    id: String,
    left: String,
    right: String,
    #[serde(default)]
    skin_ness: bool,
}

/// Reads a pairs file (see the module documentation).
pub fn read_pairs_file(path: &Path) -> Result<Vec<AdjectivePair>, PairsError> {
    let text = std::fs::read_to_string(path).map_err(|e| PairsError::Read {
        path: path.display().to_string(),
        reason: e.to_string(),
    })?;
    parse_pairs(&text).map_err(|e| {
        PairsError::Invalid(format!(
            "{}: {}",
            path.display(),
            crate::format::clip(&e.to_string())
        ))
    })
}

/// Parses and checks a pairs file's text.
pub fn parse_pairs(text: &str) -> Result<Vec<AdjectivePair>, PairsError> {
    let file: PairsFile = toml::from_str(text).map_err(|e| {
        let mut message = crate::format::clip(e.message());
        if let Some(span) = e.span() {
            let line = text[..span.start.min(text.len())].lines().count().max(1);
            message = format!("line {line}: {message}");
        }
        PairsError::Invalid(message)
    })?;
    let pairs: Vec<AdjectivePair> = file
        .pair
        .into_iter()
        .map(|p| AdjectivePair {
            id: p.id,
            left: p.left,
            right: p.right,
            skin_ness: p.skin_ness,
        })
        .collect();
    check_pairs(&pairs)?;
    Ok(pairs)
}

/// Characters a pair's words may not hold (they would break the sheet's
/// self-describing header or its CSV cells).
const FORBIDDEN: [char; 5] = [',', '"', ':', '\n', '\r'];

fn check_pair(pair: &AdjectivePair) -> Result<(), String> {
    let id_ok = !pair.id.is_empty()
        && pair
            .id
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
    if !id_ok {
        return Err(format!(
            "pair id {:?}: use snake_case (a-z, 0-9, _), e.g. \"artificial_natural\"",
            clip(&pair.id)
        ));
    }
    for (pole, word) in [("left", &pair.left), ("right", &pair.right)] {
        if word.trim().is_empty() || word.contains(FORBIDDEN) || word.contains(POLE_SEPARATOR) {
            return Err(format!(
                "pair {}: its {pole} word {:?} is empty or holds one of , \" : – or a line break",
                pair.id,
                clip(word)
            ));
        }
    }
    Ok(())
}

/// Checks a sheet's pairs: at least two, each valid, ids unique, exactly one
/// orienting the skin-ness factor.
pub fn check_pairs(pairs: &[AdjectivePair]) -> Result<(), PairsError> {
    let invalid = PairsError::Invalid;
    if pairs.len() < 2 {
        return Err(invalid(format!(
            "{} adjective pair(s): a sheet needs at least two [[pair]] tables",
            pairs.len()
        )));
    }
    for (i, pair) in pairs.iter().enumerate() {
        check_pair(pair).map_err(|e| invalid(format!("[[pair]] {}: {e}", i + 1)))?;
        if let Some(first) = pairs[..i].iter().position(|p| p.id == pair.id) {
            return Err(invalid(format!(
                "[[pair]] {} repeats the id {:?} of [[pair]] {}: every pair needs its own id",
                i + 1,
                pair.id,
                first + 1
            )));
        }
    }
    let orienting: Vec<&str> = pairs
        .iter()
        .filter(|p| p.skin_ness)
        .map(|p| p.id.as_str())
        .collect();
    match orienting.len() {
        1 => Ok(()),
        0 => Err(invalid(
            "no pair orients the skin-ness factor: set `skin_ness = true` on one pair (the paper's is artificial_natural)".into(),
        )),
        _ => Err(invalid(format!(
            "{} pairs set skin_ness = true ({}): set it on exactly one",
            orienting.len(),
            orienting.join(", ")
        ))),
    }
}

fn clip(s: &str) -> String {
    crate::format::clip_to(s, 80)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_built_in_pairs_are_table_2_in_its_words_and_order() {
        let table_2 = [
            ("Rough", "Smooth"),
            ("Rough", "Slippery"),
            ("Not-slippery", "Slippery"),
            ("Dark", "Bright"),
            ("Sober", "Brilliant"),
            ("Mat", "Glossy"),
            ("Heavy", "Light"),
            ("Nonelastic", "Elastic"),
            ("Dry", "Wet"),
            ("Hard", "Soft"),
            ("Cold", "Hot"),
            ("Not transparent", "Transparent"),
            ("Artificial", "Natural"),
        ];
        let pairs = paper_pairs();
        let words: Vec<(&str, &str)> = pairs
            .iter()
            .map(|p| (p.left.as_str(), p.right.as_str()))
            .collect();
        assert_eq!(words, table_2);
        let orienting: Vec<&str> = pairs
            .iter()
            .filter(|p| p.skin_ness)
            .map(|p| p.id.as_str())
            .collect();
        assert_eq!(orienting, ["artificial_natural"]);
        // The two "Rough" pairs stay distinct.
        assert_eq!(pairs[0].id, "rough_smooth");
        assert_eq!(pairs[1].id, "rough_slippery");
    }

    #[test]
    fn headers_record_the_pairs_and_read_back() {
        for pair in paper_pairs() {
            let header = pair.header();
            assert_eq!(AdjectivePair::from_header(&header), Some(pair), "{header}");
        }
        assert_eq!(AdjectivePair::from_header("rough_smooth"), None);
        assert_eq!(AdjectivePair::from_header("Rough-Smooth"), None);
    }

    #[test]
    fn bad_pairs_files_say_what_to_fix() {
        let one = "[[pair]]\nid = \"a_b\"\nleft = \"a\"\nright = \"b\"\nskin_ness = true\n";
        let two = "[[pair]]\nid = \"c_d\"\nleft = \"c\"\nright = \"d\"\n";
        let e = parse_pairs(&format!("{one}{one}")).unwrap_err().to_string();
        assert!(e.contains("repeats the id \"a_b\" of [[pair]] 1"), "{e}");
        let e = parse_pairs(&format!("{two}{}", two.replace("c_d", "e_f")))
            .unwrap_err()
            .to_string();
        assert!(e.contains("no pair orients the skin-ness factor"), "{e}");
        let e = parse_pairs(&format!("{one}{}", one.replace("a_b", "x_y")))
            .unwrap_err()
            .to_string();
        assert!(e.contains("exactly one"), "{e}");
        let e = parse_pairs(&format!(
            "{one}[[pair]]\nid = \"Bad Id\"\nleft = \"x\"\nright = \"y\"\n"
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("[[pair]] 2") && e.contains("snake_case"), "{e}");
        let e = parse_pairs(&format!(
            "{one}[[pair]]\nid = \"x_y\"\nleft = \"x\"\nrigth = \"y\"\n"
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("line 8") && e.contains("rigth"), "{e}");
        assert!(parse_pairs(&format!("{one}{two}")).is_ok());
    }
}
