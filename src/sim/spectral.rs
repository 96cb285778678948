//! Spectra sampled at 400–700 nm in 10 nm steps (31 bands).

/// Number of bands.
pub const BANDS: usize = 31;
/// First wavelength, nm.
pub const FIRST_NM: f64 = 400.0;
/// Step, nm.
pub const STEP_NM: f64 = 10.0;

/// A spectral quantity (reflectance, transmittance, absorbance, power) per band.
pub type Spectrum = [f64; BANDS];

/// Wavelength of band `i`, nm.
pub fn wavelength(i: usize) -> f64 {
    FIRST_NM + STEP_NM * i as f64
}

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

/// CIE standard illuminant D65, relative spectral power (560 nm = 100),
/// CIE 15:2004 table T.1 sampled at 10 nm. Stands in for the "artificial
/// sunlight" lamps of the paper's capture setup.
pub const D65: Spectrum = [
    82.7549, 91.486, 93.4318, 86.6823, 104.865, 117.008, 117.812, 114.861, 115.923, 108.811,
    109.354, 107.802, 104.790, 107.689, 104.405, 104.046, 100.000, 96.3342, 95.788, 88.6856,
    90.0062, 89.5991, 87.6987, 83.2886, 83.6992, 80.0268, 80.2146, 82.2778, 78.2842, 69.7213,
    71.6091,
];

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
