//! The colour a CMYK value is expected to print, from a CMYK ICC output
//! profile's forward (device → PCS) table through LittleCMS: what
//! ArgyllCMS's `targen` writes beside each patch of a target (`XYZ_X…Z`,
//! and its `APPROX_WHITE_POINT`) and `printtarg` requires, to order
//! patches and pick contrasting spacers for strip readers. An expectation
//! for chart layout, not a measurement: nothing is calibrated from it.

use lcms2::{Intent, PixelFormat, Profile, Transform};

/// A profile's CMYK → XYZ transform (ICC relative colorimetric: the media
/// white maps to the D50 white).
pub struct ExpectedColour {
    transform: Transform<[f64; 4], [f64; 3]>,
}

impl ExpectedColour {
    /// The forward transform of the CMYK profile `bytes`; `None` when they
    /// are not a CMYK profile LittleCMS can build it for.
    pub fn from_profile_bytes(bytes: &[u8]) -> Option<Self> {
        let profile = Profile::new_icc(bytes).ok()?;
        if profile.color_space() != lcms2::ColorSpaceSignature::CmykData {
            return None;
        }
        let transform = Transform::new(
            &profile,
            PixelFormat::CMYK_DBL,
            &Profile::new_xyz(),
            PixelFormat::XYZ_DBL,
            Intent::RelativeColorimetric,
        )
        .ok()?;
        Some(Self { transform })
    }

    /// The embedded virtual printer's vendor profile's expectation
    /// ([`super::icc::VIRTUAL_PRINTER_PROFILE`]).
    pub fn virtual_printer() -> Self {
        Self::from_profile_bytes(super::icc::VIRTUAL_PRINTER_PROFILE)
            .expect("the embedded profile is CMYK with a forward table (tested)")
    }

    /// XYZ (D50, the media white at Y = 100, ArgyllCMS's scale) of CMYK
    /// coverages in percent (0..100 per ink).
    pub fn xyz_of_percent(&self, cmyk_percent: &[[f64; 4]]) -> Vec<[f64; 3]> {
        let mut out = vec![[0.0; 3]; cmyk_percent.len()];
        self.transform.transform_pixels(cmyk_percent, &mut out);
        out.iter().map(|c| c.map(|v| 100.0 * v)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_is_the_d50_white_and_ink_darkens() {
        let e = ExpectedColour::virtual_printer();
        let xyz = e.xyz_of_percent(&[[0.0; 4], [100.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 100.0]]);
        let [x, y, z] = xyz[0];
        assert!((x - 96.42).abs() < 0.5 && (y - 100.0).abs() < 0.5 && (z - 82.49).abs() < 0.5);
        // Cyan absorbs red: X falls more than Z; black takes everything down.
        assert!(xyz[1][0] < 0.6 * x && xyz[1][2] > xyz[1][0]);
        assert!(xyz[2][1] < 15.0, "{:?}", xyz[2]);
    }

    #[test]
    fn an_rgb_profile_has_no_cmyk_expectation() {
        let srgb = Profile::new_srgb().icc().unwrap();
        assert!(ExpectedColour::from_profile_bytes(&srgb).is_none());
    }
}
