//! Spectra sampled at 400–700 nm in 10 nm steps (31 bands): the grid of
//! [`crate::color::colorimetry`], with the lab's spectrum helpers.

pub use crate::color::colorimetry::{BANDS, FIRST_NM, STEP_NM, Spectrum, wavelength};

/// A spectrum from a function of wavelength (nm).
pub fn from_fn(f: impl Fn(f64) -> f64) -> Spectrum {
    std::array::from_fn(|i| f(wavelength(i)))
}

/// A Gaussian band: `height * exp(-(λ - centre)² / (2 width²))`.
pub fn gaussian(centre_nm: f64, width_nm: f64, height: f64) -> Spectrum {
    from_fn(|l| height * (-(l - centre_nm).powi(2) / (2.0 * width_nm * width_nm)).exp())
}

/// Band-wise sum of spectra.
pub fn add(a: &Spectrum, b: &Spectrum) -> Spectrum {
    std::array::from_fn(|i| a[i] + b[i])
}

/// A constant spectrum.
pub fn flat(v: f64) -> Spectrum {
    [v; BANDS]
}

/// CIE standard illuminant D65 (from [`crate::color::colorimetry`]): stands in
/// for the "artificial sunlight" lamps of the paper's capture setup.
pub use crate::color::colorimetry::D65;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_and_shapes() {
        assert_eq!(wavelength(0), 400.0);
        assert_eq!(wavelength(BANDS - 1), 700.0);
        let g = gaussian(550.0, 20.0, 2.0);
        assert_eq!(g[15], 2.0);
        assert!(g[0] < 1e-6 && g[30] < 1e-6);
        assert_eq!(D65[16], 100.0);
    }
}
