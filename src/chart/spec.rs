//! The chart specification (TOML), documented field by field in
//! `patches/README.md`, with validation that says what to fix.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::ChartError;
use crate::color::RenderingIntent;
use crate::halftone::{Modulation, Scan};

/// The default spec, `patches/skin-30x30.toml`, built into the binary.
pub const DEFAULT_SPEC_TOML: &str = include_str!("../../patches/skin-30x30.toml");

/// Levels per pigment of the grey-balance charts ([`grey_balance_spec`]).
pub const GREY_BALANCE_LEVELS: usize = 6;

/// The spec of the small charts a grey balance is measured from (`skincal
/// grey-balance`, the demo's first stage): the default spec with
/// [`GREY_BALANCE_LEVELS`] levels per pigment (36 patches) over the same
/// ranges.
pub fn grey_balance_spec() -> ChartSpec {
    let mut spec = ChartSpec::default_spec();
    spec.levels.melanin.count = GREY_BALANCE_LEVELS;
    spec.levels.hemoglobin.count = GREY_BALANCE_LEVELS;
    spec
}

/// Most levels accepted per pigment.
pub const MAX_LEVELS: usize = 100;
/// Highest accepted printer resolution, dpi.
pub const MAX_DPI: u32 = 4800;
/// Highest accepted number of clear layers in one group.
pub const MAX_CLEAR_LAYERS: u32 = 50;

/// A whole chart specification.
///
/// ```
/// use skincal::chart::ChartSpec;
///
/// // The built-in 30 × 30 chart (patches/skin-30x30.toml).
/// let spec = ChartSpec::default_spec();
/// assert_eq!(spec.levels.melanin.count * spec.levels.hemoglobin.count, 900);
/// assert!(spec.validate().is_ok());
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChartSpec {
    /// Concentration levels of the two pigments.
    pub levels: LevelsSpec,
    /// Geometry on the printer bed.
    pub layout: LayoutSpec,
    /// Layer stack.
    pub stack: StackSpec,
    /// Colour conversion.
    #[serde(default)]
    pub color: ColorSpec,
    /// Halftoning.
    #[serde(default)]
    pub halftone: HalftoneSpec,
}

/// Levels of both pigments.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LevelsSpec {
    /// Melanin levels.
    pub melanin: PigmentLevels,
    /// Hemoglobin levels.
    pub hemoglobin: PigmentLevels,
    /// Spacing of the levels between min and max.
    #[serde(default)]
    pub spacing: Spacing,
    /// Derive both ranges from a skin photo instead (see [`FromImage`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from_image: Option<FromImage>,
}

/// The levels of one pigment, concentrations in density units (≥ 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PigmentLevels {
    /// Number of levels, 1..=100.
    pub count: usize,
    /// Lowest concentration (≥ 0). Ignored with `from_image`.
    #[serde(default)]
    pub min: f64,
    /// Highest concentration (> min). Ignored with `from_image`.
    #[serde(default = "one")]
    pub max: f64,
}

fn one() -> f64 {
    1.0
}

/// Spacing of the levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Spacing {
    /// Equal steps in concentration.
    #[default]
    Linear,
    /// Equal steps in the square root of concentration: denser near min,
    /// where skin tones cluster.
    Sqrt,
    /// With `from_image` only: each level halfway between the linear one
    /// and the skin's own quantile at the same rank, so the levels are
    /// denser where the skin has most pixels and still reach its extremes.
    Skin,
}

/// Ranges taken from a skin photo's separation with the spec's basis:
/// `[p_low, p_high]` percentiles of each map, widened by `margin` times the
/// span on both sides, the lower end clamped at 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FromImage {
    /// The photo (relative paths are relative to the spec file).
    pub image: PathBuf,
    /// Percentiles (0..100) of each map that bound the range (default 1 and 99).
    #[serde(default = "default_percentiles")]
    pub percentiles: [f64; 2],
    /// Widening on each side, as a fraction of the span (default 0.1).
    #[serde(default = "default_margin")]
    pub margin: f64,
    /// Transfer curve of the photo (default by bit depth, as `skincal separate`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transfer: Option<String>,
    /// Linear white level, fraction of full scale (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub white_level: Option<f32>,
    /// The photo's white reference (relative to the spec file), instead of a level.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub white: Option<PathBuf>,
    /// The photo's dark frame (relative to the spec file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dark: Option<PathBuf>,
    /// The printer's white in the photo's basis (`c_m`, `c_h`; e.g. from
    /// `skincal grey-balance`), or the chart's base where a tinted grey
    /// offset moves its blank off the white: the levels count from it.
    /// Absent: 0, the skin's origin taken for the printer's white.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub printer_white: Option<[f64; 2]>,
    /// How a chart printed before this one measured its design levels
    /// (`target --measured-chart`): the levels are then the designs the
    /// skin's concentrations need through it, and `printer_white` is not
    /// used. Absent: the levels count from the printer's white.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub design_response: Option<super::design_response::DesignResponse>,
}

/// The percentiles `target --levels-from` takes: the skin's freckles and
/// nevi are its darkest 0.5 % (the demo skin's melanin p99.5 is 0.81, its
/// p99.9 1.94), and a chart that stops below them clamps them flat.
pub const LEVELS_FROM_SKIN_PERCENTILES: [f64; 2] = [0.5, 99.9];
/// The widening `target --levels-from` takes, fraction of the span.
pub const LEVELS_FROM_SKIN_MARGIN: f64 = 0.05;

impl FromImage {
    /// The rule `target --levels-from` records: the skin photo `image`
    /// (with its `white` reference and `dark` frame), its
    /// [`LEVELS_FROM_SKIN_PERCENTILES`] widened by
    /// [`LEVELS_FROM_SKIN_MARGIN`], counted from the printer's white
    /// `printer_white` (`c_m`, `c_h`) when known. Pair it with
    /// [`Spacing::Skin`].
    pub fn skin(
        image: PathBuf,
        white: Option<PathBuf>,
        dark: Option<PathBuf>,
        printer_white: Option<[f64; 2]>,
    ) -> Self {
        FromImage {
            image,
            percentiles: LEVELS_FROM_SKIN_PERCENTILES,
            margin: LEVELS_FROM_SKIN_MARGIN,
            transfer: None,
            white_level: None,
            white,
            dark,
            printer_white,
            design_response: None,
        }
    }
}

fn default_percentiles() -> [f64; 2] {
    [1.0, 99.0]
}

fn default_margin() -> f64 {
    0.1
}

/// Geometry, millimetres and dpi.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LayoutSpec {
    /// Side of a square patch, mm (> 0).
    pub patch_mm: f64,
    /// Gap between patches, mm (≥ 0).
    pub gap_mm: f64,
    /// Blank margin outside the fiducials, mm (≥ 0).
    pub margin_mm: f64,
    /// Side of a corner fiducial, mm (> 0).
    pub fiducial_mm: f64,
    /// Printer resolution, dpi: x (across the head) and y (feed direction).
    pub dpi: [u32; 2],
    /// Printable bed, mm: x and y.
    pub bed_mm: [f64; 2],
    /// Shuffle patch positions with `seed`.
    pub scramble: bool,
    /// Seed of the shuffle.
    pub seed: u64,
}

/// Layer stack: clear layer counts and the white reflector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StackSpec {
    /// Clear layers on top of the melanin layer.
    pub n1: u32,
    /// Clear layers between the melanin and hemoglobin layers.
    pub n2: u32,
    /// Clear layers between the hemoglobin layer and the white.
    pub n3: u32,
    /// White ink reflector at the bottom.
    pub white: bool,
}

impl StackSpec {
    /// Each clear count within `0..=MAX_CLEAR_LAYERS` (the one bound every
    /// reader of a stack applies: `render --clear`, manifests, calibrations).
    pub fn check(&self) -> Result<(), String> {
        if [self.n1, self.n2, self.n3]
            .iter()
            .any(|&n| n > MAX_CLEAR_LAYERS)
        {
            return Err(format!(
                "clear layers n1 = {}, n2 = {}, n3 = {}; each must be 0..={MAX_CLEAR_LAYERS}",
                self.n1, self.n2, self.n3
            ));
        }
        Ok(())
    }
}

/// Colour conversion.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColorSpec {
    /// The printer's CMYK ICC output profile (relative to the spec file); none = fallback.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile: Option<PathBuf>,
    /// Rendering intent.
    #[serde(default)]
    pub intent: RenderingIntent,
    /// Grey balance of the melanin and hemoglobin layers' design colours:
    /// neutral density taken out per unit concentration (−1..=1; 0 = the
    /// pigments' own colours, the paper's design; negative adds neutral
    /// density, for a skin darker than the design prints). Chosen from measured
    /// charts by `skincal grey-balance` (see `chart::inks`).
    #[serde(default, skip_serializing_if = "is_zero_pair")]
    pub grey_balance: [f64; 2],
    /// Neutral density added to each layer's design colour at every level,
    /// its white included (0..=1, [`super::inks::GREY_OFFSET_LIMIT`]; 0 =
    /// none): for a skin darker along the grey axis than the printer's
    /// white, which no balance can reach (a balance scales with the level).
    /// Chosen by `skincal grey-balance --chart` (see `chart::inks`).
    #[serde(default, skip_serializing_if = "is_zero_pair")]
    pub grey_offset: [f64; 2],
    /// The grey offset's tint: the density it adds per unit in R, G, B
    /// (each > 0, averaging 1; absent = neutral, 1 in every channel). Set
    /// by `skincal grey-balance --chart` to the skin's origin when a
    /// neutral offset would pass [`super::inks::GREY_OFFSET_LIMIT`]; a
    /// tinted offset may reach [`super::inks::TINTED_GREY_OFFSET_LIMIT`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grey_offset_tint: Option<[f64; 3]>,
    /// The most ink either layer may lay down at a patch, total area
    /// coverage C + M + Y + K in percent, 0..=400 (e.g. 300, what many UV
    /// inks allow; absent = no limit). A design with a level over it is
    /// refused before anything is written (`skincal target --ink-limit`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ink_limit_percent: Option<f64>,
}

/// True for `[0, 0]` (a pair serde leaves out).
pub(crate) fn is_zero_pair(v: &[f64; 2]) -> bool {
    *v == [0.0, 0.0]
}

impl ColorSpec {
    /// The grey balance within ±[`super::inks::GREY_BALANCE_LIMIT`] and the
    /// grey offset within 0..=[`super::inks::GREY_OFFSET_LIMIT`] (tinted:
    /// [`super::inks::TINTED_GREY_OFFSET_LIMIT`], the tint positive and
    /// averaging 1), finite;
    /// the message names the field (`color.grey_balance`, …). Shared by
    /// the spec's validation and the manifest check.
    pub fn check_grey(&self) -> Result<(), String> {
        let balance = self.grey_balance;
        if !balance
            .iter()
            .all(|g| g.is_finite() && g.abs() <= super::inks::GREY_BALANCE_LIMIT)
        {
            return Err(format!(
                "color.grey_balance {balance:?} is invalid: each must be -1..=1 (density per unit concentration)"
            ));
        }
        let limit = match self.grey_offset_tint {
            None => super::inks::GREY_OFFSET_LIMIT,
            Some(tint) => {
                let mean = tint.iter().sum::<f64>() / 3.0;
                if !tint.iter().all(|w| w.is_finite() && *w > 0.0) || (mean - 1.0).abs() > 1e-6 {
                    return Err(format!(
                        "color.grey_offset_tint {tint:?} is invalid: each must be above 0 and the three must average 1"
                    ));
                }
                super::inks::TINTED_GREY_OFFSET_LIMIT
            }
        };
        if let Some(limit) = self
            .ink_limit_percent
            .filter(|l| !(l.is_finite() && *l > 0.0 && *l <= 400.0))
        {
            return Err(format!(
                "color.ink_limit_percent {limit} is invalid: it must be above 0 and at most 400 (C + M + Y + K, percent)"
            ));
        }
        let offset = self.grey_offset;
        if !offset
            .iter()
            .all(|o| o.is_finite() && (0.0..=limit).contains(o))
        {
            return Err(format!(
                "color.grey_offset {offset:?} is invalid: each must be 0..={limit} (density{})",
                if self.grey_offset_tint.is_some() {
                    ", tinted"
                } else {
                    ", neutral"
                }
            ));
        }
        Ok(())
    }
}

/// Halftoning: Floyd–Steinberg error diffusion, each plate's threshold
/// modulated by noise of its own ([`Modulation`]), so that the eight
/// plates' dots fall independently of each other. `Default` is what a spec
/// or manifest without the keys means: plain Floyd–Steinberg, one screen
/// for every plate; the default spec (`patches/skin-30x30.toml`) sets
/// [`DEFAULT_THRESHOLD_NOISE`].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HalftoneSpec {
    /// Row scan order of the Floyd–Steinberg diffusion.
    #[serde(default)]
    pub scan: Scan,
    /// Seed of the plates' threshold noise (every plate derives its own
    /// from it; the same seed gives the same bytes).
    #[serde(default)]
    pub seed: u64,
    /// Half-width of the threshold noise, fraction of full coverage
    /// (0..=0.5). Absent (in specs and manifests written before it
    /// existed): 0, one plain screen shared by every plate.
    #[serde(default)]
    pub threshold_noise: f64,
}

/// The threshold noise of the default spec and of `skincal render`: the
/// smallest round amplitude at which plates of equal tone are as
/// independent as random patterns (tested in `halftone::error_diffusion`).
pub const DEFAULT_THRESHOLD_NOISE: f64 = 0.25;
/// The largest threshold noise, a fraction of full coverage: the bound of
/// `--threshold-noise`, of a spec's and of a manifest's `halftone.threshold_noise`.
pub const MAX_THRESHOLD_NOISE: f64 = 0.5;

impl LayoutSpec {
    /// The first length or resolution that is not possible, naming it
    /// (`layout.patch_mm is -1, ...`).
    pub fn check(&self) -> Result<(), String> {
        for (name, v, strictly) in [
            ("patch_mm", self.patch_mm, true),
            ("fiducial_mm", self.fiducial_mm, true),
            ("gap_mm", self.gap_mm, false),
            ("margin_mm", self.margin_mm, false),
            ("bed_mm[0]", self.bed_mm[0], true),
            ("bed_mm[1]", self.bed_mm[1], true),
        ] {
            let ok = v.is_finite()
                && v <= super::manifest_check::MAX_SIDE_MM
                && if strictly { v > 0.0 } else { v >= 0.0 };
            if !ok {
                let need = if strictly { "in (0, " } else { "in [0, " };
                return Err(format!(
                    "layout.{name} is {v}, it must be {need}{}] (millimetres)",
                    super::manifest_check::MAX_SIDE_MM
                ));
            }
        }
        if self.dpi.iter().any(|&d| d == 0 || d > MAX_DPI) {
            return Err(format!(
                "layout.dpi {:?} is invalid: each must be 1..={MAX_DPI}",
                self.dpi
            ));
        }
        Ok(())
    }
}

impl HalftoneSpec {
    /// The threshold noise within `0..=MAX_THRESHOLD_NOISE`.
    pub fn check(&self) -> Result<(), String> {
        let noise = self.threshold_noise;
        if noise.is_finite() && (0.0..=MAX_THRESHOLD_NOISE).contains(&noise) {
            Ok(())
        } else {
            Err(format!(
                "halftone.threshold_noise is {noise}, it must be 0..={MAX_THRESHOLD_NOISE} (a fraction of full coverage; {DEFAULT_THRESHOLD_NOISE} decorrelates the plates)"
            ))
        }
    }

    /// The modulation of plate `plane` (`4 × layer + ink`, melanin first).
    pub fn plate_modulation(&self, plane: usize) -> Modulation {
        Modulation {
            seed: self.seed,
            amplitude: self.threshold_noise,
        }
        .for_plane(plane as u64)
    }
}

impl ChartSpec {
    /// Parses TOML text (`origin` names it in error messages).
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, ChartError> {
        toml::from_str(text).map_err(|e| ChartError::Spec(format!("{origin}: {e}")))
    }

    /// The built-in default spec.
    pub fn default_spec() -> Self {
        Self::from_toml(DEFAULT_SPEC_TOML, "patches/skin-30x30.toml")
            .expect("the default spec parses")
    }

    /// The spec as TOML text, which [`ChartSpec::from_toml`] reads back
    /// into the same spec (for a command line that needs a spec file).
    pub fn to_toml(&self) -> Result<String, ChartError> {
        toml::to_string(self).map_err(|e| ChartError::Spec(format!("cannot write the spec: {e}")))
    }

    /// Checks every number for sanity (sizes positive, counts within limits).
    /// Bed fit and memory are checked by the layout and the writer.
    pub fn validate(&self) -> Result<(), ChartError> {
        let bad = |m: String| Err(ChartError::Spec(m));
        for (name, l) in [
            ("melanin", &self.levels.melanin),
            ("hemoglobin", &self.levels.hemoglobin),
        ] {
            if l.count == 0 || l.count > MAX_LEVELS {
                return bad(format!(
                    "levels.{name}.count is {}, it must be 1..={MAX_LEVELS}",
                    l.count
                ));
            }
            if self.levels.from_image.is_none() && self.levels.spacing == Spacing::Skin {
                return bad(
                    "levels.spacing = \"skin\" needs levels.from_image (or target --levels-from)"
                        .into(),
                );
            }
            if self.levels.from_image.is_none()
                && !(l.min.is_finite() && l.max.is_finite() && l.min >= 0.0 && l.max > l.min)
            {
                return bad(format!(
                    "levels.{name} range [{}, {}] is invalid: need 0 <= min < max (density units)",
                    l.min, l.max
                ));
            }
        }
        if let Some(f) = &self.levels.from_image {
            let [lo, hi] = f.percentiles;
            if !(0.0..hi).contains(&lo) || hi > 100.0 || !(f.margin.is_finite() && f.margin >= 0.0)
            {
                return bad("levels.from_image: need 0 <= percentiles[0] < percentiles[1] <= 100 and margin >= 0".into());
            }
        }
        self.layout.check().map_err(ChartError::Spec)?;
        self.color.check_grey().or_else(bad)?;
        self.halftone.check().or_else(bad)?;
        self.stack.check().or_else(bad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_spec_parses_and_is_valid() {
        let spec = ChartSpec::default_spec();
        spec.validate().unwrap();
        assert_eq!(
            (spec.levels.melanin.count, spec.levels.hemoglobin.count),
            (30, 30)
        );
        assert_eq!(spec.layout.dpi, [720, 1200]);
        assert_eq!((spec.stack.n1, spec.stack.n2, spec.stack.n3), (1, 2, 4));
    }

    #[test]
    fn the_grey_balance_spec_is_the_default_at_six_levels_and_reads_back() {
        let spec = grey_balance_spec();
        // What the demo wrote before the typed spec: the default text with
        // each `count = 30` made 6.
        let edited = DEFAULT_SPEC_TOML.replace("count = 30", "count = 6");
        assert_eq!(spec, ChartSpec::from_toml(&edited, "t").unwrap());
        let text = spec.to_toml().unwrap();
        assert_eq!(ChartSpec::from_toml(&text, "t").unwrap(), spec);
        // Every spec round-trips, the optional keys included.
        let mut other = ChartSpec::default_spec();
        other.color.grey_balance = [0.18, 0.2];
        other.color.grey_offset = [0.2, 0.0];
        other.color.profile = Some("printer.icc".into());
        other.levels.spacing = Spacing::Sqrt;
        let back = ChartSpec::from_toml(&other.to_toml().unwrap(), "t").unwrap();
        assert_eq!(back, other);
    }

    #[test]
    fn a_grey_balance_may_add_density_within_its_limits() {
        let mut spec = ChartSpec::default_spec();
        spec.color.grey_balance = [-0.5, 1.0];
        spec.color.grey_offset = [1.0, 0.0];
        assert!(spec.validate().is_ok());
        for (balance, offset, named) in [
            ([-1.01, 0.0], [0.0, 0.0], "grey_balance"),
            ([0.0, f64::NAN], [0.0, 0.0], "grey_balance"),
            ([0.0, 0.0], [-0.1, 0.0], "grey_offset"),
            ([0.0, 0.0], [0.0, 1.5], "grey_offset"),
        ] {
            spec.color.grey_balance = balance;
            spec.color.grey_offset = offset;
            let e = spec.validate().unwrap_err().to_string();
            assert!(e.contains(named), "{e}");
        }
        // A tinted offset may go past the neutral limit, to its own.
        spec.color.grey_balance = [0.0, 0.0];
        spec.color.grey_offset = [1.5, 0.0];
        spec.color.grey_offset_tint = Some([0.8, 1.0, 1.2]);
        assert!(spec.validate().is_ok());
        let back = ChartSpec::from_toml(&spec.to_toml().unwrap(), "t").unwrap();
        assert_eq!(back, spec);
        for (offset, tint) in [
            ([3.1, 0.0], [0.8, 1.0, 1.2]),
            ([1.0, 0.0], [0.0, 1.5, 1.5]),
            ([1.0, 0.0], [1.0, 1.0, 1.1]),
            ([1.0, 0.0], [f64::NAN, 1.0, 1.0]),
        ] {
            spec.color.grey_offset = offset;
            spec.color.grey_offset_tint = Some(tint);
            let e = spec.validate().unwrap_err().to_string();
            assert!(e.contains("grey_offset"), "{tint:?}: {e}");
        }
    }

    #[test]
    fn invalid_specs_say_what_is_wrong() {
        let cases: [(&str, &str, &str); 5] = [
            ("patch_mm = 5.0", "patch_mm = 0.0", "patch_mm"),
            ("patch_mm = 5.0", "patch_mm = -2.0", "patch_mm"),
            (
                "count = 30, min = 0.0, max = 0.9 }\nhemoglobin",
                "count = 1000, min = 0.0, max = 0.9 }\nhemoglobin",
                "count",
            ),
            ("dpi = [720, 1200]", "dpi = [0, 1200]", "dpi"),
            ("n3 = 4", "n3 = 500", "clear"),
        ];
        for (from, to, hint) in cases {
            let text = DEFAULT_SPEC_TOML.replacen(from, to, 1);
            assert_ne!(text, DEFAULT_SPEC_TOML, "{from}");
            let err = ChartSpec::from_toml(&text, "t")
                .and_then(|s| s.validate())
                .unwrap_err();
            assert!(err.to_string().contains(hint), "{err}");
        }
        let typo = DEFAULT_SPEC_TOML.replacen("gap_mm", "gapmm", 1);
        assert!(
            ChartSpec::from_toml(&typo, "t")
                .unwrap_err()
                .to_string()
                .contains("gapmm")
        );
    }
}
