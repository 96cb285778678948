//! sRGB to printer CMYK, through a CMYK ICC output profile with LittleCMS
//! (`lcms2`): the printer's own profile file, the virtual printer's vendor
//! profile built into the binary ([`VIRTUAL_PRINTER_PROFILE`], the default
//! when no profile is given), or a documented approximate fallback
//! ([`fallback_cmyk`], asked for by name: [`FALLBACK_NAME`]).

use std::path::{Path, PathBuf};

use lcms2::{Flags, InfoType, Intent, Locale, PixelFormat, Profile, Transform};
use md5::Md5;
use sha2::{Digest, Sha256};

use super::ColorError;
use super::expected::ExpectedColour;

/// Rendering intent of the sRGB → CMYK conversion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RenderingIntent {
    /// ICC perceptual (the default): the whole source gamut is compressed into the printer's.
    #[default]
    Perceptual,
    /// ICC relative colorimetric: in-gamut colours exact relative to the media white.
    Relative,
    /// Relative colorimetric with black-point compensation.
    RelativeBpc,
}

/// The virtual printer's vendor profile, `patches/virtual-printer-ujf.icc`:
/// a CMYK output profile that ArgyllCMS's `colprof` built from `skincal
/// simulate printer-characterisation --printer ujf-like` (the virtual
/// lab's `ujf-like` printer, one CMYK layer on white, read with a
/// spectrophotometer; patches/README.md gives the commands). Data, not
/// code: production paths use it without the virtual lab.
pub const VIRTUAL_PRINTER_PROFILE: &[u8] = include_bytes!("../../patches/virtual-printer-ujf.icc");

/// What `--profile` (and a chart spec's `color.profile`) names the
/// approximate built-in conversion by, instead of a file.
pub const FALLBACK_NAME: &str = "builtin-fallback";

/// What `--profile` names the virtual printer's vendor profile
/// ([`VIRTUAL_PRINTER_PROFILE`]) by: the default, asked for by name.
pub const VIRTUAL_PRINTER_NAME: &str = "virtual-printer";

/// What a profile is, for manifests and calibration files.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ProfileInfo {
    /// The profile's description tag, or "built-in fallback".
    pub description: String,
    /// Where it was read from (`None` for the built-in ones: the fallback
    /// and the embedded virtual-printer profile, which has a `sha256`).
    pub path: Option<PathBuf>,
    /// Hex SHA-256 of the profile's bytes (`None` for the fallback).
    pub sha256: Option<String>,
    /// Hex MD5 of the profile's bytes (as ICC profile IDs use MD5).
    pub md5: Option<String>,
    /// The rendering intent used.
    pub intent: RenderingIntent,
}

/// Converts 16-bit sRGB colours to CMYK coverages (0..1 per ink).
pub struct CmykConverter {
    transform: Option<Transform<[u16; 3], [u16; 4]>>,
    /// The colour its CMYK is expected to print (the profile's forward
    /// table; the virtual printer's for the fallback).
    expected: ExpectedColour,
    info: ProfileInfo,
}

impl CmykConverter {
    /// Reads an ICC profile and builds the transform from sRGB.
    ///
    /// Fails when the file is missing or not an ICC profile, or when the
    /// profile's colour space is not CMYK.
    pub fn from_profile(path: &Path, intent: RenderingIntent) -> Result<Self, ColorError> {
        let bytes = std::fs::read(path).map_err(|e| ColorError::Profile {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        Self::from_profile_bytes(&bytes, path, Some(path.to_path_buf()), intent)
    }

    /// Builds the transform from sRGB through the ICC profile `bytes`;
    /// `name` says where they came from in error messages (and is the
    /// description when the profile has none), `path` is what
    /// [`ProfileInfo`] records.
    pub fn from_profile_bytes(
        bytes: &[u8],
        name: &Path,
        path: Option<PathBuf>,
        intent: RenderingIntent,
    ) -> Result<Self, ColorError> {
        let profile = Profile::new_icc(bytes).map_err(|e| ColorError::Profile {
            path: name.to_path_buf(),
            reason: format!("not a readable ICC profile ({e})"),
        })?;
        let space = profile.color_space();
        if space != lcms2::ColorSpaceSignature::CmykData {
            return Err(ColorError::NotCmyk {
                path: name.to_path_buf(),
                space: format!("{space:?}"),
            });
        }
        let (lcms_intent, flags) = match intent {
            RenderingIntent::Perceptual => (Intent::Perceptual, Flags::default()),
            RenderingIntent::Relative => (Intent::RelativeColorimetric, Flags::default()),
            RenderingIntent::RelativeBpc => {
                (Intent::RelativeColorimetric, Flags::BLACKPOINT_COMPENSATION)
            }
        };
        let transform = Transform::new_flags(
            &Profile::new_srgb(),
            PixelFormat::RGB_16,
            &profile,
            PixelFormat::CMYK_16,
            lcms_intent,
            flags,
        )
        .map_err(|e| ColorError::Profile {
            path: name.to_path_buf(),
            reason: format!("LittleCMS cannot build an sRGB to CMYK transform with it ({e})"),
        })?;
        let description = profile
            .info(InfoType::Description, Locale::none())
            .filter(|d| !d.trim().is_empty())
            .unwrap_or_else(|| name.display().to_string());
        let expected =
            ExpectedColour::from_profile_bytes(bytes).ok_or_else(|| ColorError::Profile {
                path: name.to_path_buf(),
                reason: "LittleCMS cannot build its CMYK to XYZ (forward) transform".into(),
            })?;
        Ok(Self {
            transform: Some(transform),
            expected,
            info: ProfileInfo {
                description,
                path,
                sha256: Some(hex(&Sha256::digest(bytes))),
                md5: Some(hex(&Md5::digest(bytes))),
                intent,
            },
        })
    }

    /// The virtual printer's vendor profile ([`VIRTUAL_PRINTER_PROFILE`]):
    /// what a chart, a conventional print and a study use when no profile
    /// is given.
    pub fn virtual_printer(intent: RenderingIntent) -> Self {
        Self::from_profile_bytes(
            VIRTUAL_PRINTER_PROFILE,
            Path::new("built-in virtual-printer-ujf.icc"),
            None,
            intent,
        )
        .expect("the embedded profile builds a transform for every intent (tested)")
    }

    /// The conversion a chart spec's or `--profile`'s value names: none or
    /// [`VIRTUAL_PRINTER_NAME`], the virtual printer's vendor profile;
    /// [`FALLBACK_NAME`], the approximate fallback; anything else, that
    /// profile file.
    pub fn named(profile: Option<&Path>, intent: RenderingIntent) -> Result<Self, ColorError> {
        match profile {
            None => Ok(Self::virtual_printer(intent)),
            Some(p) if p == Path::new(VIRTUAL_PRINTER_NAME) => Ok(Self::virtual_printer(intent)),
            Some(p) if p == Path::new(FALLBACK_NAME) => Ok(Self::fallback()),
            Some(p) => Self::from_profile(p, intent),
        }
    }

    /// The built-in approximate conversion (see [`fallback_cmyk`]).
    pub fn fallback() -> Self {
        Self {
            transform: None,
            expected: ExpectedColour::virtual_printer(),
            info: ProfileInfo {
                description: "built-in fallback (complement with 50 % grey-component replacement; approximate)".into(),
                path: None,
                sha256: None,
                md5: None,
                intent: RenderingIntent::Perceptual,
            },
        }
    }

    /// True when no ICC profile is used.
    pub fn is_fallback(&self) -> bool {
        self.transform.is_none()
    }

    /// The profile's description, hashes and intent.
    pub fn info(&self) -> &ProfileInfo {
        &self.info
    }

    /// The colour CMYK is expected to print: the profile's forward table,
    /// or for the fallback (which has none) the virtual printer's vendor
    /// profile, the printer skincal's defaults describe.
    pub fn expected(&self) -> &ExpectedColour {
        &self.expected
    }

    /// CMYK coverages (0..1: 0 = no ink, 1 = full ink) of 16-bit sRGB colours.
    pub fn convert(&self, srgb16: &[[u16; 3]]) -> Vec<[f32; 4]> {
        match &self.transform {
            Some(t) => {
                let mut out = vec![[0u16; 4]; srgb16.len()];
                t.transform_pixels(srgb16, &mut out);
                out.iter().map(|c| c.map(|v| v as f32 / 65535.0)).collect()
            }
            None => srgb16
                .iter()
                .map(|c| fallback_cmyk(c.map(|v| v as f32 / 65535.0)))
                .collect(),
        }
    }
}

/// The approximate conversion (`--profile builtin-fallback`): the complement of the
/// encoded sRGB, `C' = 1 - R` (etc.), with half of the grey component moved
/// to black, `K = min(C', M', Y') / 2`, and the remainder rescaled so that
/// `1 - C' = (1 - C)(1 - K)` (the multiplicative model of ink over paper).
/// It ignores the real inks' unwanted absorptions and dot gain entirely.
pub fn fallback_cmyk(srgb: [f32; 3]) -> [f32; 4] {
    let [c, m, y] = srgb.map(|v| 1.0 - v.clamp(0.0, 1.0));
    let k = 0.5 * c.min(m).min(y);
    if k >= 1.0 {
        return [0.0, 0.0, 0.0, 1.0];
    }
    let scale = |v: f32| ((v - k) / (1.0 - k)).clamp(0.0, 1.0);
    [scale(c), scale(m), scale(y), k]
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each intent with the LittleCMS intent and flags it stands for.
    fn intents() -> [(RenderingIntent, Intent, Flags); 3] {
        [
            (
                RenderingIntent::Perceptual,
                Intent::Perceptual,
                Flags::default(),
            ),
            (
                RenderingIntent::Relative,
                Intent::RelativeColorimetric,
                Flags::default(),
            ),
            (
                RenderingIntent::RelativeBpc,
                Intent::RelativeColorimetric,
                Flags::BLACKPOINT_COMPENSATION,
            ),
        ]
    }

    /// CMYK profiles that Debian packages install (see .ci/run).
    pub(crate) fn installed_cmyk_profile() -> Option<PathBuf> {
        [
            "/usr/share/color/icc/ghostscript/default_cmyk.icc",
            "/usr/share/color/icc/ghostscript/ps_cmyk.icc",
        ]
        .iter()
        .map(PathBuf::from)
        .find(|p| p.is_file())
    }

    #[test]
    fn the_vendor_profile_answers_to_its_name_and_the_fallback_to_its_own() {
        let intent = RenderingIntent::Perceptual;
        let default = CmykConverter::named(None, intent).unwrap();
        let named = CmykConverter::named(Some(Path::new(VIRTUAL_PRINTER_NAME)), intent).unwrap();
        assert_eq!(named.info(), default.info());
        assert!(default.info().sha256.is_some());
        let fallback = CmykConverter::named(Some(Path::new(FALLBACK_NAME)), intent).unwrap();
        assert_eq!(fallback.info().sha256, None);
    }

    #[test]
    fn matches_a_direct_littlecms_transform() {
        let Some(path) = installed_cmyk_profile() else {
            // CI sets SKINCAL_REQUIRE_ALL=1: there a missing profile fails
            // the test, as a missing tool fails the integration tests
            // (tests/it/common.rs `missing_tool`); unset, empty or 0 is off.
            let why = "no CMYK ICC profile installed (apt-get install libgs-common)";
            let required =
                std::env::var("SKINCAL_REQUIRE_ALL").is_ok_and(|v| !v.is_empty() && v != "0");
            assert!(!required, "SKINCAL_REQUIRE_ALL is set and {why}");
            eprintln!("SKIPPED: {why}");
            return;
        };
        let colours: [[u8; 3]; 6] = [
            [255, 255, 255],
            [230, 190, 170],
            [200, 140, 120],
            [120, 70, 60],
            [60, 90, 200],
            [0, 0, 0],
        ];
        let profile = Profile::new_file(&path).unwrap();
        for (intent, lcms_intent, flags) in intents() {
            let direct: Transform<[u8; 3], [u8; 4]> = Transform::new_flags(
                &Profile::new_srgb(),
                PixelFormat::RGB_8,
                &profile,
                PixelFormat::CMYK_8,
                lcms_intent,
                flags,
            )
            .unwrap();
            let mut want = vec![[0u8; 4]; colours.len()];
            direct.transform_pixels(&colours, &mut want);
            let ours = CmykConverter::from_profile(&path, intent).unwrap();
            let got = ours.convert(&colours.map(|c| c.map(|v| v as u16 * 257)));
            for ((g, w), c) in got.iter().zip(&want).zip(&colours) {
                for k in 0..4 {
                    let diff = (g[k] - w[k] as f32 / 255.0).abs();
                    assert!(
                        diff <= 1.0 / 255.0 + 1e-6,
                        "{intent:?} {c:?} channel {k}: {g:?} vs {w:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn refuses_missing_and_non_cmyk_profiles() {
        let missing =
            CmykConverter::from_profile(Path::new("/no/such.icc"), RenderingIntent::Perceptual);
        assert!(matches!(missing, Err(ColorError::Profile { .. })));
        let dir = tempfile::tempdir().unwrap();
        let rgb = dir.path().join("srgb.icc");
        std::fs::write(&rgb, Profile::new_srgb().icc().unwrap()).unwrap();
        let not_cmyk = CmykConverter::from_profile(&rgb, RenderingIntent::Perceptual);
        assert!(matches!(not_cmyk, Err(ColorError::NotCmyk { .. })));
        let junk = dir.path().join("junk.icc");
        std::fs::write(&junk, b"not a profile").unwrap();
        assert!(matches!(
            CmykConverter::from_profile(&junk, RenderingIntent::Perceptual),
            Err(ColorError::Profile { .. })
        ));
    }

    /// sRGB test colours: paper white, skin tones, saturated primaries,
    /// greys and black, and a coarse grid over the whole cube.
    fn test_colours() -> Vec<[u16; 3]> {
        let mut c: Vec<[u16; 3]> = [
            [255, 255, 255],
            [230, 190, 170],
            [200, 140, 120],
            [120, 70, 60],
            [60, 90, 200],
            [255, 0, 0],
            [0, 255, 0],
            [128, 128, 128],
            [0, 0, 0],
        ]
        .iter()
        .map(|c| c.map(|v: u16| v * 257))
        .collect();
        let steps = [0u16, 20000, 45000, 65535];
        for r in steps {
            for g in steps {
                for b in steps {
                    c.push([r, g, b]);
                }
            }
        }
        c
    }

    #[test]
    fn the_embedded_profile_matches_a_direct_littlecms_transform_of_its_bytes() {
        let profile = Profile::new_icc(VIRTUAL_PRINTER_PROFILE).unwrap();
        assert_eq!(profile.color_space(), lcms2::ColorSpaceSignature::CmykData);
        let colours = test_colours();
        for (intent, lcms_intent, flags) in intents() {
            let direct: Transform<[u16; 3], [u16; 4]> = Transform::new_flags(
                &Profile::new_srgb(),
                PixelFormat::RGB_16,
                &profile,
                PixelFormat::CMYK_16,
                lcms_intent,
                flags,
            )
            .unwrap();
            let mut want = vec![[0u16; 4]; colours.len()];
            direct.transform_pixels(&colours, &mut want);
            let ours = CmykConverter::virtual_printer(intent);
            assert!(!ours.is_fallback());
            let got = ours.convert(&colours);
            for ((g, w), c) in got.iter().zip(&want).zip(&colours) {
                assert_eq!(*g, w.map(|v| v as f32 / 65535.0), "{intent:?} {c:?}");
            }
            // A printer's profile, not the complement formula: paper white
            // takes no ink, black takes K, and skin tones differ.
            assert!(
                got[0].iter().all(|&v| v < 0.01),
                "{intent:?} white {:?}",
                got[0]
            );
            assert!(got[8][3] > 0.5, "{intent:?} black {:?}", got[8]);
            let skin = fallback_cmyk(colours[1].map(|v| v as f32 / 65535.0));
            let far = (0..4)
                .map(|k| (got[1][k] - skin[k]).abs())
                .fold(0.0, f32::max);
            assert!(far > 0.02, "{intent:?} {:?} vs fallback {skin:?}", got[1]);
        }
    }

    #[test]
    fn the_embedded_profile_is_recorded_like_a_file_profile() {
        let ours = CmykConverter::virtual_printer(RenderingIntent::Relative);
        let info = ours.info();
        assert!(
            info.description.contains("virtual ujf-like printer"),
            "{info:?}"
        );
        assert_eq!(info.path, None);
        assert_eq!(info.intent, RenderingIntent::Relative);
        assert_eq!(
            info.sha256.as_deref(),
            Some(crate::io::sha256_hex(VIRTUAL_PRINTER_PROFILE).as_str())
        );
        assert_eq!(info.md5.as_deref().map(str::len), Some(32));
        // The same bytes read from a file give the same record but the path.
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("v.icc");
        std::fs::write(&file, VIRTUAL_PRINTER_PROFILE).unwrap();
        let from_file = CmykConverter::from_profile(&file, RenderingIntent::Relative).unwrap();
        assert_eq!(
            ProfileInfo {
                path: None,
                ..from_file.info().clone()
            },
            *info
        );
    }

    #[test]
    fn a_profile_is_named_by_path_by_the_fallback_name_or_by_default() {
        let i = RenderingIntent::Perceptual;
        let default = CmykConverter::named(None, i).unwrap();
        assert_eq!(default.info(), CmykConverter::virtual_printer(i).info());
        assert!(
            CmykConverter::named(Some(Path::new(FALLBACK_NAME)), i)
                .unwrap()
                .is_fallback()
        );
        assert!(matches!(
            CmykConverter::named(Some(Path::new("/no/such.icc")), i),
            Err(ColorError::Profile { .. })
        ));
    }

    #[test]
    fn fallback_is_the_documented_formula() {
        assert_eq!(fallback_cmyk([1.0, 1.0, 1.0]), [0.0, 0.0, 0.0, 0.0]);
        assert_eq!(fallback_cmyk([0.0, 0.0, 0.0]), [1.0, 1.0, 1.0, 0.5]);
        let [c, m, y, k] = fallback_cmyk([0.8, 0.6, 0.5]);
        assert!((k - 0.1).abs() < 1e-6);
        // 1 - C' = (1 - C)(1 - K) for each ink.
        for (ink, complement) in [(c, 0.2), (m, 0.4), (y, 0.5)] {
            assert!(((1.0 - ink) * (1.0 - k) - (1.0 - complement)).abs() < 1e-6);
        }
    }
}
