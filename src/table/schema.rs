//! The column names of the measurement table, owned here and used by every
//! reader and writer of it (units and meanings: `docs/measurements.md`).

/// Camera channels, in column-name order (`r_mean`, `melanin_g`, ...).
pub const CHANNELS: [&str; 3] = ["r", "g", "b"];
/// Inks, in column-name order (`mel_cmyk_c`, ...).
pub const INKS: [&str; 4] = ["c", "m", "y", "k"];
/// Prefix of the melanin layer's CMYK columns (`mel_cmyk_c` … `mel_cmyk_k`).
pub const MELANIN_CMYK: &str = "mel_cmyk";
/// Prefix of the hemoglobin layer's CMYK columns.
pub const HEMOGLOBIN_CMYK: &str = "hem_cmyk";
/// The quality flags, in table order; the last is `flag_missing`.
pub const FLAGS: [&str; 5] = [
    "flag_nonuniform",
    "flag_clipped",
    "flag_dark",
    "flag_outlier",
    "flag_missing",
];
/// Index of `flag_missing` in [`FLAGS`].
pub const FLAG_MISSING: usize = 4;
