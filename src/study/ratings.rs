//! Semantic-differential (SD) ratings of printed skin mockups.
//!
//! Nagasawa et al. (2022), J. Imaging 8(3):73, section 7: every subject rates
//! every sample on a list of adjective pairs with an integer score from -5
//! (the left adjective fits) to +5 (the right adjective fits). This module
//! reads a rating sheet (its pairs: [`super::pairs`]) from a
//! generic table (the CSV reader converts the file into a [`RawTable`]),
//! validates it and holds the scores as a dense subject × sample × pair array.
//!
//! # Sheet forms
//!
//! The form is detected from the header (column names are matched
//! case-insensitively, surrounding spaces ignored):
//!
//! * **long**: columns `subject`, `sample`, `pair`, `score`, one row per
//!   rating; other columns are ignored. `pair` holds a pair id
//!   (`artificial_natural`) or its text (`artificial-natural`,
//!   `artificial–natural`).
//! * **wide**: columns `subject`, `sample`, then one column per adjective pair
//!   (headed by the id, the `left-right` text, or — as `skincal study clear`
//!   writes it — the self-describing `id: Left – Right` that records the pair
//!   itself, see [`AdjectivePair::header`]), one row per subject × sample.
//!   Any other column is an error.
//!
//! Line numbers in error messages are CSV line numbers: the header is line 1,
//! the first data row line 2.

use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;

use nalgebra::DMatrix;

pub use super::pairs::AdjectivePair;

/// The SD scale: integer scores from -5 (left adjective) to +5 (right adjective).
pub const SCALE: (i32, i32) = (-5, 5);

/// Most offending lines or cells named in one error message.
const MAX_LISTED: usize = 8;

/// A table of strings as read from a CSV file: a header and data rows
/// (`None` = empty cell). Row `i` of `rows` is CSV line `i + 2`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RawTable {
    pub header: Vec<String>,
    pub rows: Vec<Vec<Option<String>>>,
}

/// A validated, complete rating sheet: a score for every subject, sample and
/// adjective pair.
#[derive(Debug, Clone, PartialEq)]
pub struct Ratings {
    /// Adjective-pair ids in sheet order (wide: column order; long: first seen).
    pub pairs: Vec<String>,
    /// Subjects in first-seen order.
    pub subjects: Vec<String>,
    /// Samples in first-seen order.
    pub samples: Vec<String>,
    /// `[subject][sample][pair]`, flattened in that order.
    scores: Vec<f64>,
}

impl Ratings {
    /// Ratings from a function of `(subject, sample, pair)` indices, for
    /// synthetic data and tests. Nothing is validated: scores off the SD
    /// scale are kept as they are.
    pub fn from_fn(
        subjects: Vec<String>,
        samples: Vec<String>,
        pairs: Vec<String>,
        mut score: impl FnMut(usize, usize, usize) -> f64,
    ) -> Self {
        let mut scores = Vec::with_capacity(subjects.len() * samples.len() * pairs.len());
        for u in 0..subjects.len() {
            for s in 0..samples.len() {
                for j in 0..pairs.len() {
                    scores.push(score(u, s, j));
                }
            }
        }
        Self {
            pairs,
            subjects,
            samples,
            scores,
        }
    }

    /// The score subject `subject` gave sample `sample` on pair `pair`
    /// (indices into the name lists). Panics when an index is out of range.
    pub fn score(&self, subject: usize, sample: usize, pair: usize) -> f64 {
        assert!(
            subject < self.subjects.len() && sample < self.samples.len() && pair < self.pairs.len(),
            "rating index ({subject}, {sample}, {pair}) out of range"
        );
        self.scores[self.index(subject, sample, pair)]
    }

    /// The data matrix of the factor analysis: one row per observation
    /// (subject × sample, subject-major: row `subject * samples + sample`),
    /// one column per pair.
    pub fn observation_matrix(&self) -> DMatrix<f64> {
        let (m, p) = (self.samples.len(), self.pairs.len());
        DMatrix::from_fn(self.subjects.len() * m, p, |row, j| {
            self.score(row / m, row % m, j)
        })
    }

    /// Mean score over subjects, samples × pairs.
    pub fn sample_means(&self) -> DMatrix<f64> {
        let n = self.subjects.len() as f64;
        DMatrix::from_fn(self.samples.len(), self.pairs.len(), |s, j| {
            (0..self.subjects.len())
                .map(|u| self.score(u, s, j))
                .sum::<f64>()
                / n
        })
    }

    fn index(&self, subject: usize, sample: usize, pair: usize) -> usize {
        (subject * self.samples.len() + sample) * self.pairs.len() + pair
    }
}

/// A cell of the sheet: its CSV line, its column and what it held.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SheetCell {
    pub line: usize,
    pub column: String,
    pub value: String,
}

/// A rating that appears twice.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Duplicate {
    pub line: usize,
    pub first_line: usize,
    pub subject: String,
    pub sample: String,
    pub pair: String,
}

/// A (subject, sample, pair) combination nobody entered.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MissingRating {
    pub subject: String,
    pub sample: String,
    pub pair: String,
}

/// Why a rating sheet was rejected. Every row-level variant lists all
/// offending lines (messages name at most 20 and count the rest).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RatingsError {
    #[error("the rating sheet has no data rows: add one row per {0}")]
    Empty(&'static str),
    #[error(
        "the rating sheet lacks the column(s) {}; found {}. Use `subject,sample,pair,score` \
         (long form) or `subject,sample,<pair id>...` (wide form)",
        quoted(missing),
        quoted(found)
    )]
    MissingColumns {
        missing: Vec<String>,
        found: Vec<String>,
    },
    #[error(
        "unknown column(s) {} in the wide rating sheet: a wide sheet has `subject`, `sample` \
         and one column per adjective pair (id or `left-right` text); known pairs: {}",
        quoted(columns), known.join(", ")
    )]
    UnknownColumns {
        columns: Vec<String>,
        known: Vec<String>,
    },
    #[error(
        "column(s) {} appear twice (the same adjective pair or name): keep one of each",
        quoted(columns)
    )]
    DuplicateColumns { columns: Vec<String> },
    #[error(
        "empty subject or sample: {}. Every row needs both a subject and a sample name",
        list(cells.iter().map(|c| format!("line {} ({})", c.line, c.column)))
    )]
    EmptyId { cells: Vec<SheetCell> },
    #[error(
        "score is not a number: {}. Enter a whole number from {} to +{}",
        list(cells.iter().map(cell_text)), SCALE.0, SCALE.1
    )]
    NotANumber { cells: Vec<SheetCell> },
    #[error(
        "score off the SD scale: {}. Scores must be whole numbers from {} to +{} \
         ({} = left adjective, +{} = right adjective)",
        list(cells.iter().map(cell_text)), SCALE.0, SCALE.1, SCALE.0, SCALE.1
    )]
    OffScale { cells: Vec<SheetCell> },
    #[error(
        "unknown adjective pair: {}. Use a pair id or its `left-right` text; known pairs: {}",
        list(cells.iter().map(cell_text)), known.join(", ")
    )]
    UnknownPair {
        cells: Vec<SheetCell>,
        known: Vec<String>,
    },
    #[error(
        "unknown sample: {}. Known samples: {}; fix the name or add the sample to the study",
        list(cells.iter().map(cell_text)), known.join(", ")
    )]
    UnknownSample {
        cells: Vec<SheetCell>,
        known: Vec<String>,
    },
    #[error(
        "duplicate rating: {}. Each subject rates each sample on each pair once: delete or \
         correct the repeated rows",
        list(duplicates.iter().map(|d| format!(
            "line {} repeats line {} ({} / {} / {})",
            d.line, d.first_line, d.subject, d.sample, d.pair
        )))
    )]
    Duplicate { duplicates: Vec<Duplicate> },
    #[error(
        "empty score cell(s): {}. Every subject must rate every sample on every pair",
        list(cells.iter().map(|c| format!("line {} column `{}`", c.line, c.column)))
    )]
    EmptyCells { cells: Vec<SheetCell> },
    #[error(
        "{} rating(s) missing (subject / sample / pair): {}. Every subject must rate every \
         sample on every pair: add the missing ratings or remove the incomplete subject",
        missing.len(),
        list(missing.iter().map(|m| format!("{} / {} / {}", m.subject, m.sample, m.pair)))
    )]
    MissingRatings { missing: Vec<MissingRating> },
    #[error("{}", .0.iter().map(ToString::to_string).collect::<Vec<_>>().join("\n"))]
    Several(Vec<RatingsError>),
}

/// Names in backquotes, each cut to 40 characters, at most [`MAX_LISTED`].
fn quoted(names: &[String]) -> String {
    if names.is_empty() {
        return "none".to_string();
    }
    list(names.iter().map(|n| format!("`{}`", cut(n))))
}

/// `s` cut to 40 characters, an ellipsis marking the cut.
fn cut(s: &str) -> String {
    crate::format::clip_to(s, 40)
}

/// A cell as `line N (`column` = "value")`, column and value cut to 40
/// characters (a message never echoes a sheet).
fn cell_text(cell: &SheetCell) -> String {
    format!(
        "line {} (`{}` = \"{}\")",
        cell.line,
        cut(&cell.column),
        cut(&cell.value)
    )
}

/// Joins at most [`MAX_LISTED`] items and counts the rest.
fn list(items: impl Iterator<Item = String>) -> String {
    let items: Vec<String> = items.collect();
    let mut text = items
        .iter()
        .take(MAX_LISTED)
        .map(|item| crate::format::clip(item))
        .collect::<Vec<_>>()
        .join(", ");
    if items.len() > MAX_LISTED {
        let _ = write!(text, " and {} more", items.len() - MAX_LISTED);
    }
    text
}

/// Lower case, single spaces, dashes (`-`, `–`, `—`) without spaces around them.
fn normalise(text: &str) -> String {
    let text = text.trim().to_lowercase().replace(['–', '—'], "-");
    let text = text.split_whitespace().collect::<Vec<_>>().join(" ");
    text.replace(" -", "-").replace("- ", "-")
}

/// The index in `pairs` of the pair named `name` (id or `left-right` text).
fn find_pair(pairs: &[AdjectivePair], name: &str) -> Option<usize> {
    if let Some(recorded) = AdjectivePair::from_header(name) {
        return pairs.iter().position(|p| p.id == recorded.id);
    }
    let name = normalise(name);
    pairs
        .iter()
        .position(|p| normalise(&p.id) == name || normalise(&p.label()) == name)
}

/// The pairs a wide sheet records in its header (every column but `subject`
/// and `sample` of the form [`AdjectivePair::header`]), in column order;
/// `None` when it does not record them (a long sheet, or bare ids).
pub fn pairs_in_header(header: &[String]) -> Option<Vec<AdjectivePair>> {
    let pairs: Vec<AdjectivePair> = header
        .iter()
        .filter(|h| !matches!(normalise(h).as_str(), "subject" | "sample"))
        .map(|h| AdjectivePair::from_header(h))
        .collect::<Option<_>>()?;
    (!pairs.is_empty()).then_some(pairs)
}

/// Reads and validates a rating sheet in long or wide form (see the module
/// documentation). `pairs` lists the adjective pairs the sheet may use;
/// `known_samples`, when given, the sample names it may use.
///
/// Row-level problems (empty names, bad scores, unknown pairs or samples,
/// duplicates, empty wide-form cells) are all collected; one kind is
/// returned as its variant, several as [`RatingsError::Several`]. Only a
/// sheet without them is checked for completeness: every subject must have
/// rated every sample on every pair that occurs in the sheet.
pub fn parse_ratings(
    table: &RawTable,
    pairs: &[AdjectivePair],
    known_samples: Option<&[String]>,
) -> Result<Ratings, RatingsError> {
    let columns: Vec<String> = table.header.iter().map(|h| normalise(h)).collect();
    let find = |name: &str| columns.iter().position(|c| c == name);
    let (subject, sample) = (find("subject"), find("sample"));
    let (pair, score) = (find("pair"), find("score"));
    let long = pair.is_some() && score.is_some();
    let mut missing = Vec::new();
    for (name, column) in [("subject", subject), ("sample", sample)] {
        if column.is_none() {
            missing.push(name.to_string());
        }
    }
    let (Some(subject), Some(sample)) = (subject, sample) else {
        return Err(RatingsError::MissingColumns {
            missing,
            found: table.header.clone(),
        });
    };
    if table.rows.is_empty() {
        return Err(RatingsError::Empty(if long {
            "subject, sample and adjective pair"
        } else {
            "subject and sample"
        }));
    }
    let mut sheet = Sheet::new(table, subject, sample, known_samples);
    if let (true, Some(pair), Some(score)) = (long, pair, score) {
        sheet.read_long(pairs, pair, score);
    } else {
        sheet.read_wide(pairs)?;
    }
    sheet.finish(pairs, known_samples)
}

/// Everything gathered while reading the rows.
struct Sheet<'a> {
    table: &'a RawTable,
    subject: usize,
    sample: usize,
    known_samples: Option<&'a [String]>,
    subjects: Vec<String>,
    samples: Vec<String>,
    /// Indices into the caller's pair list, sheet order.
    pair_order: Vec<usize>,
    /// (subject, sample, pair index in `pairs`) → (score, line).
    ratings: HashMap<(usize, usize, usize), (f64, usize)>,
    empty_ids: Vec<SheetCell>,
    not_numbers: Vec<SheetCell>,
    off_scale: Vec<SheetCell>,
    unknown_pairs: Vec<SheetCell>,
    unknown_samples: Vec<SheetCell>,
    duplicates: Vec<Duplicate>,
    empty_cells: Vec<SheetCell>,
}

impl<'a> Sheet<'a> {
    fn new(
        table: &'a RawTable,
        subject: usize,
        sample: usize,
        known_samples: Option<&'a [String]>,
    ) -> Self {
        Self {
            table,
            subject,
            sample,
            known_samples,
            subjects: Vec::new(),
            samples: Vec::new(),
            pair_order: Vec::new(),
            ratings: HashMap::new(),
            empty_ids: Vec::new(),
            not_numbers: Vec::new(),
            off_scale: Vec::new(),
            unknown_pairs: Vec::new(),
            unknown_samples: Vec::new(),
            duplicates: Vec::new(),
            empty_cells: Vec::new(),
        }
    }

    fn cell(&self, row: usize, column: usize) -> Option<&'a str> {
        self.table.rows[row]
            .get(column)
            .and_then(|c| c.as_deref())
            .map(str::trim)
            .filter(|c| !c.is_empty())
    }

    fn cell_ref(&self, row: usize, column: usize) -> SheetCell {
        SheetCell {
            line: row + 2,
            column: self.table.header[column].clone(),
            value: self.cell(row, column).unwrap_or_default().to_string(),
        }
    }

    /// The (subject, sample) indices of a row, registering new names; `None`
    /// (with the problem recorded) when a name is empty or the sample unknown.
    fn identify(&mut self, row: usize) -> Option<(usize, usize)> {
        let mut ok = true;
        for column in [self.subject, self.sample] {
            if self.cell(row, column).is_none() {
                self.empty_ids.push(self.cell_ref(row, column));
                ok = false;
            }
        }
        if let (Some(known), Some(sample)) = (self.known_samples, self.cell(row, self.sample))
            && !known.iter().any(|k| k.trim() == sample)
        {
            self.unknown_samples.push(self.cell_ref(row, self.sample));
            ok = false;
        }
        if !ok {
            return None;
        }
        let (subject, sample) = (self.cell(row, self.subject)?, self.cell(row, self.sample)?);
        Some((
            index_of(&mut self.subjects, subject),
            index_of(&mut self.samples, sample),
        ))
    }

    /// The score in a cell, or `None` with the problem recorded.
    fn score(&mut self, row: usize, column: usize) -> Option<f64> {
        let text = self.cell(row, column)?;
        let Some(value) = text.parse::<f64>().ok().filter(|v| v.is_finite()) else {
            self.not_numbers.push(self.cell_ref(row, column));
            return None;
        };
        let (low, high) = (f64::from(SCALE.0), f64::from(SCALE.1));
        if value.fract() != 0.0 || value < low || value > high {
            self.off_scale.push(self.cell_ref(row, column));
            return None;
        }
        Some(value)
    }

    fn record(&mut self, key: (usize, usize, usize), score: f64, line: usize, pair: &str) {
        if let Some(&(_, first_line)) = self.ratings.get(&key) {
            self.duplicates.push(Duplicate {
                line,
                first_line,
                subject: self.subjects[key.0].clone(),
                sample: self.samples[key.1].clone(),
                pair: pair.to_string(),
            });
        } else {
            self.ratings.insert(key, (score, line));
        }
    }

    fn read_long(&mut self, pairs: &[AdjectivePair], pair_column: usize, score_column: usize) {
        for row in 0..self.table.rows.len() {
            let ids = self.identify(row);
            let pair = match self.cell(row, pair_column) {
                None => {
                    self.unknown_pairs.push(self.cell_ref(row, pair_column));
                    None
                }
                Some(name) => {
                    let found = find_pair(pairs, name);
                    if found.is_none() {
                        self.unknown_pairs.push(self.cell_ref(row, pair_column));
                    }
                    found
                }
            };
            let score = match self.cell(row, score_column) {
                None => {
                    self.empty_cells.push(self.cell_ref(row, score_column));
                    None
                }
                Some(_) => self.score(row, score_column),
            };
            if let Some(j) = pair
                && !self.pair_order.contains(&j)
            {
                self.pair_order.push(j);
            }
            if let (Some((u, s)), Some(j), Some(score)) = (ids, pair, score) {
                self.record((u, s, j), score, row + 2, &pairs[j].id);
            }
        }
    }

    fn read_wide(&mut self, pairs: &[AdjectivePair]) -> Result<(), RatingsError> {
        let mut unknown = Vec::new();
        let mut repeated = Vec::new();
        let mut pair_columns = Vec::new();
        for (column, name) in self.table.header.iter().enumerate() {
            if column == self.subject || column == self.sample {
                continue;
            }
            match find_pair(pairs, name) {
                None => unknown.push(name.clone()),
                Some(j) if self.pair_order.contains(&j) => repeated.push(name.clone()),
                Some(j) => {
                    self.pair_order.push(j);
                    pair_columns.push((column, j));
                }
            }
        }
        if !unknown.is_empty() {
            return Err(RatingsError::UnknownColumns {
                columns: unknown,
                known: pairs.iter().map(|p| p.id.to_string()).collect(),
            });
        }
        if !repeated.is_empty() {
            return Err(RatingsError::DuplicateColumns { columns: repeated });
        }
        if pair_columns.is_empty() {
            return Err(RatingsError::MissingColumns {
                missing: vec!["<adjective pair>".to_string()],
                found: self.table.header.clone(),
            });
        }
        for row in 0..self.table.rows.len() {
            let ids = self.identify(row);
            for &(column, j) in &pair_columns {
                let score = if self.cell(row, column).is_none() {
                    self.empty_cells.push(self.cell_ref(row, column));
                    None
                } else {
                    self.score(row, column)
                };
                if let (Some((u, s)), Some(score)) = (ids, score) {
                    self.record((u, s, j), score, row + 2, &pairs[j].id);
                }
            }
        }
        Ok(())
    }

    fn finish(
        self,
        pairs: &[AdjectivePair],
        known_samples: Option<&[String]>,
    ) -> Result<Ratings, RatingsError> {
        let known: Vec<String> = known_samples.unwrap_or_default().to_vec();
        let pair_ids: Vec<String> = pairs.iter().map(|p| p.id.to_string()).collect();
        let mut errors = Vec::new();
        let mut push = |condition: bool, error: RatingsError| {
            if condition {
                errors.push(error);
            }
        };
        push(
            !self.empty_ids.is_empty(),
            RatingsError::EmptyId {
                cells: self.empty_ids,
            },
        );
        push(
            !self.not_numbers.is_empty(),
            RatingsError::NotANumber {
                cells: self.not_numbers,
            },
        );
        push(
            !self.off_scale.is_empty(),
            RatingsError::OffScale {
                cells: self.off_scale,
            },
        );
        push(
            !self.unknown_pairs.is_empty(),
            RatingsError::UnknownPair {
                cells: self.unknown_pairs,
                known: pair_ids,
            },
        );
        push(
            !self.unknown_samples.is_empty(),
            RatingsError::UnknownSample {
                cells: self.unknown_samples,
                known,
            },
        );
        push(
            !self.duplicates.is_empty(),
            RatingsError::Duplicate {
                duplicates: self.duplicates,
            },
        );
        push(
            !self.empty_cells.is_empty(),
            RatingsError::EmptyCells {
                cells: self.empty_cells,
            },
        );
        match errors.len() {
            0 => {}
            1 => return Err(errors.remove(0)),
            _ => return Err(RatingsError::Several(errors)),
        }
        let mut scores = BTreeMap::new();
        let mut missing = Vec::new();
        for u in 0..self.subjects.len() {
            for s in 0..self.samples.len() {
                for (k, &j) in self.pair_order.iter().enumerate() {
                    match self.ratings.get(&(u, s, j)) {
                        Some(&(score, _)) => {
                            scores.insert((u, s, k), score);
                        }
                        None => missing.push(MissingRating {
                            subject: self.subjects[u].clone(),
                            sample: self.samples[s].clone(),
                            pair: pairs[j].id.to_string(),
                        }),
                    }
                }
            }
        }
        if !missing.is_empty() {
            return Err(RatingsError::MissingRatings { missing });
        }
        Ok(Ratings::from_fn(
            self.subjects,
            self.samples,
            self.pair_order
                .iter()
                .map(|&j| pairs[j].id.to_string())
                .collect(),
            |u, s, k| scores[&(u, s, k)],
        ))
    }
}

fn index_of(names: &mut Vec<String>, name: &str) -> usize {
    names.iter().position(|n| n == name).unwrap_or_else(|| {
        names.push(name.to_string());
        names.len() - 1
    })
}

/// Quotes a CSV field when it holds a comma, quote or line break.
pub(crate) fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// A blank wide-form rating sheet: header `subject,sample`, then one column
/// per pair headed `id: Left – Right` (the orienting pair marked), so that
/// the sheet records its own pairs; then one row per subject (`S1` …
/// `S{subjects}`) × sample with empty score cells, to be filled with whole
/// numbers from -5 (left adjective) to +5 (right adjective). A plain CSV
/// without comment lines: spreadsheet programs and pandas read it as it is.
pub fn template_csv(samples: &[String], pairs: &[AdjectivePair], subjects: usize) -> String {
    let mut csv = String::from("subject,sample");
    for pair in pairs {
        csv.push(',');
        csv.push_str(&csv_field(&pair.header()));
    }
    csv.push('\n');
    for subject in 1..=subjects.max(1) {
        for sample in samples {
            csv.push_str(&format!("S{subject},"));
            csv.push_str(&csv_field(sample));
            csv.push_str(&",".repeat(pairs.len()));
            csv.push('\n');
        }
    }
    csv
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::pairs::paper_pairs;

    /// Splits a CSV without quoted fields into a table.
    fn table(csv: &str) -> RawTable {
        let mut lines = csv.lines();
        let header = lines
            .next()
            .unwrap()
            .split(',')
            .map(str::to_string)
            .collect();
        let rows = lines
            .map(|line| {
                line.split(',')
                    .map(|c| (!c.is_empty()).then(|| c.to_string()))
                    .collect()
            })
            .collect();
        RawTable { header, rows }
    }

    fn names(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| s.to_string()).collect()
    }

    fn pairs() -> Vec<AdjectivePair> {
        let mut pairs = vec![
            AdjectivePair::new(SKIN_LIKE, "not skin-like", "skin-like"),
            AdjectivePair::new("matte_glossy", "matte", "glossy"),
            AdjectivePair::new("dry_moist", "dry", "moist"),
        ];
        pairs[0].skin_ness = true;
        pairs
    }

    const SKIN_LIKE: &str = "not_skin_like_skin_like";

    const WIDE: &str = "subject,sample,not_skin_like_skin_like,matte-glossy,Dry – Moist\n\
                        A,n2,3,-1,0\n\
                        A,n4,5,2,-5\n\
                        B,n2,-2,4,1\n\
                        B,n4,0,-3,2\n";

    fn long() -> String {
        let mut csv = String::from("Subject,SAMPLE,pair,score,comment\n");
        let texts = ["not skin-like–skin-like", "matte_glossy", "dry-moist"];
        for line in WIDE.lines().skip(1) {
            let cells: Vec<&str> = line.split(',').collect();
            for (j, text) in texts.iter().enumerate() {
                csv.push_str(&format!(
                    "{},{},{text},{},x\n",
                    cells[0],
                    cells[1],
                    cells[2 + j]
                ));
            }
        }
        csv
    }

    fn error(csv: &str, known: Option<&[String]>) -> String {
        parse_ratings(&table(csv), &pairs(), known)
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn long_and_wide_forms_give_identical_ratings() {
        let wide = parse_ratings(&table(WIDE), &pairs(), None).unwrap();
        let long = parse_ratings(&table(&long()), &pairs(), None).unwrap();
        assert_eq!(wide, long);
        assert_eq!(wide.subjects, names(&["A", "B"]));
        assert_eq!(wide.samples, names(&["n2", "n4"]));
        assert_eq!(wide.pairs, names(&[SKIN_LIKE, "matte_glossy", "dry_moist"]));
        assert_eq!(wide.score(1, 0, 1), 4.0);
        assert_eq!(wide.score(0, 1, 2), -5.0);
        let x = wide.observation_matrix();
        assert_eq!(x.shape(), (4, 3));
        // Row 2 = subject B, sample n2.
        assert_eq!(
            x.row(2).iter().copied().collect::<Vec<_>>(),
            [-2.0, 4.0, 1.0]
        );
        let means = wide.sample_means();
        assert_eq!(means[(0, 0)], 0.5);
        assert_eq!(means[(1, 2)], -1.5);
    }

    #[test]
    fn out_of_range_and_non_integer_scores_are_named_by_line() {
        let csv = WIDE.replace("A,n4,5,2,-5", "A,n4,7,2.5,-5");
        let message = error(&csv, None);
        assert!(message.contains("score off the SD scale"), "{message}");
        assert!(
            message.contains("line 3 (`not_skin_like_skin_like` = \"7\")"),
            "{message}"
        );
        assert!(
            message.contains("line 3 (`matte-glossy` = \"2.5\")"),
            "{message}"
        );
        assert!(message.contains("-5 to +5"), "{message}");
        let long = long().replace("A,n2,matte_glossy,-1", "A,n2,matte_glossy,-6");
        let message = error(&long, None);
        assert!(message.contains("line 3 (`score` = \"-6\")"), "{message}");
        let message = error(&WIDE.replace(",-3,", ",abc,"), None);
        assert!(message.contains("not a number: line 5"), "{message}");
        // "3.0" is a whole number.
        assert!(parse_ratings(&table(&WIDE.replace(",3,", ",3.0,")), &pairs(), None).is_ok());
    }

    #[test]
    fn all_offending_lines_are_listed_up_to_twenty() {
        let mut csv = String::from("subject,sample,pair,score\n");
        for i in 0..25 {
            csv.push_str(&format!("S{i},n2,dry_moist,9\n"));
        }
        let message = error(&csv, None);
        assert!(
            message.contains("line 2 ") && message.contains("line 9 "),
            "{message}"
        );
        assert!(!message.contains("line 10 "), "{message}");
        assert!(message.contains("and 17 more"), "{message}");
        match parse_ratings(&table(&csv), &pairs(), None).unwrap_err() {
            RatingsError::OffScale { cells } => assert_eq!(cells.len(), 25),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn unknown_sample_lists_the_known_ones() {
        let known = names(&["n2", "n4", "n6"]);
        let csv = WIDE.replace("B,n4", "B,n5");
        let message = error(&csv, Some(&known));
        assert!(
            message.contains("unknown sample: line 5 (`sample` = \"n5\")"),
            "{message}"
        );
        assert!(message.contains("Known samples: n2, n4, n6"), "{message}");
        assert!(parse_ratings(&table(WIDE), &pairs(), Some(&known)).is_ok());
    }

    #[test]
    fn missing_ratings_are_named() {
        // Drop B's rating of n4 entirely and one long-form rating.
        let wide: String = WIDE.lines().take(4).map(|l| format!("{l}\n")).collect();
        let message = error(&wide, None);
        assert!(message.contains("3 rating(s) missing"), "{message}");
        assert!(
            message.contains("B / n4 / not_skin_like_skin_like"),
            "{message}"
        );
        assert!(message.contains("B / n4 / dry_moist"), "{message}");
        let long: String = long()
            .lines()
            .filter(|l| !l.starts_with("A,n4,matte_glossy"))
            .map(|l| format!("{l}\n"))
            .collect();
        let message = error(&long, None);
        assert!(message.contains("1 rating(s) missing"), "{message}");
        assert!(message.contains("A / n4 / matte_glossy"), "{message}");
        // An empty wide cell is named by line and column.
        let message = error(&WIDE.replace("B,n2,-2,4,1", "B,n2,-2,,1"), None);
        assert!(
            message.contains("empty score cell(s): line 4 column `matte-glossy`"),
            "{message}"
        );
    }

    #[test]
    fn duplicates_are_named_with_both_lines() {
        let csv = format!("{WIDE}A,n2,1,1,1\n");
        let message = error(&csv, None);
        assert!(
            message.contains("line 6 repeats line 2 (A / n2 / "),
            "{message}"
        );
        match parse_ratings(&table(&csv), &pairs(), None).unwrap_err() {
            RatingsError::Duplicate { duplicates } => assert_eq!(duplicates.len(), 3),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn unknown_pairs_columns_and_empty_names_are_named() {
        let long = long().replace("B,n2,matte_glossy", "B,n2,shiny");
        let message = error(&long, None);
        assert!(
            message.contains("unknown adjective pair: line 9 (`pair` = \"shiny\")"),
            "{message}"
        );
        assert!(
            message.contains("known pairs: not_skin_like_skin_like"),
            "{message}"
        );
        let wide = WIDE.replace("Dry – Moist", "dry_moist,notes");
        let message = error(&wide, None);
        assert!(message.contains("unknown column(s) `notes`"), "{message}");
        let wide = WIDE.replace("B,n4,0", ",n4,0").replace("A,n4", "A,");
        let message = error(&wide, None);
        assert!(
            message.contains("empty subject or sample: line 3 (sample), line 5 (subject)"),
            "{message}"
        );
        let message = error("who,sample,score\nA,n2,1\n", None);
        assert!(
            message.contains("lacks the column(s) `subject`"),
            "{message}"
        );
        // Several kinds at once are all reported.
        let both = WIDE
            .replace("A,n4,5", "A,n4,8")
            .replace("B,n2,-2", ",n2,-2");
        match parse_ratings(&table(&both), &pairs(), None).unwrap_err() {
            RatingsError::Several(errors) => assert_eq!(errors.len(), 2),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn filled_template_parses_back_in_wide_form() {
        let samples = names(&["n2=2 n3=2", "n2=4 n3=2", "n2=6 n3=6"]);
        let paper = paper_pairs();
        let template = template_csv(&samples, &paper, 1);
        let first = template.lines().next().unwrap();
        assert!(
            first.starts_with(
                "subject,sample,rough_smooth: Rough – Smooth,rough_slippery: Rough – Slippery"
            ),
            "{first}"
        );
        assert!(first.ends_with("artificial_natural: Artificial – Natural (orients skin-ness)"));
        assert_eq!(template.lines().count(), 4);
        assert_eq!(template_csv(&samples, &paper, 9).lines().count(), 1 + 27);
        // The sheet records its pairs.
        let header: Vec<String> = first.split(',').map(String::from).collect();
        assert_eq!(pairs_in_header(&header), Some(paper.clone()));
        // Unfilled: every cell is reported empty.
        let message = parse_ratings(&table(&template), &paper, None)
            .unwrap_err()
            .to_string();
        assert!(message.contains("and 31 more"), "{message}");
        let mut filled = String::new();
        for (i, line) in template.lines().enumerate() {
            if i == 0 {
                filled.push_str(line);
            } else {
                let mut cells: Vec<String> = line.split(',').map(str::to_string).collect();
                for (j, cell) in cells.iter_mut().enumerate().skip(2) {
                    *cell = ((i + j) as i32 % 11 - 5).to_string();
                }
                filled.push_str(&cells.join(","));
            }
            filled.push('\n');
        }
        let ratings = parse_ratings(&table(&filled), &paper, Some(&samples)).unwrap();
        assert_eq!(ratings.samples, samples);
        assert_eq!(ratings.subjects, names(&["S1"]));
        assert_eq!(ratings.pairs.len(), 13);
        // Row 3 (i = 3), first pair column (j = 2): (3 + 2) % 11 - 5 = 0.
        assert_eq!(ratings.score(0, 2, 0), 0.0);
        assert_eq!(ratings.score(0, 0, 12), ((1 + 14) % 11 - 5) as f64);
    }
}
