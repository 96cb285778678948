//! Camera characterisation: a transform from a camera's linear RGB
//! (relative to a white reference) to CIE XYZ (D50, white Y = 1), fitted on
//! a photographed colour checker with known reference values.
//!
//! Two models, both fitted by least squares in XYZ:
//!
//! - **linear 3×3**: `XYZ = M · (R, G, B)`;
//! - **root-polynomial, degree 2** (G. D. Finlayson, M. Mackiewicz and
//!   A. Hurlbert, "Color correction using root-polynomial regression", IEEE
//!   Trans. Image Processing 24(5):1460–1470, 2015): `XYZ = M · (R, G, B,
//!   √(RG), √(GB), √(RB))`. Each term scales with exposure as RGB does, so
//!   unlike an ordinary polynomial the fit holds at any exposure.
//!
//! Both are scored by CIEDE2000 on the checker's patches: the fit's own
//! error, and the leave-one-out error (each patch predicted by a fit
//! without it), which is what a colour off the checker can expect. The
//! model with the lower leave-one-out mean is selected.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::appearance::delta_e00;
use super::colorimetry::{LabWhite, lab_of_xyz};

/// A camera-RGB → XYZ model's form.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    /// `XYZ = M · RGB`, 3 × 3.
    Linear3x3,
    /// Finlayson et al. (2015) root-polynomial of degree 2, 3 × 6.
    RootPolynomial2,
}

impl ModelKind {
    /// All kinds, in the order they are fitted and listed.
    pub const ALL: [ModelKind; 2] = [ModelKind::Linear3x3, ModelKind::RootPolynomial2];

    /// Number of terms.
    pub fn terms(self) -> usize {
        match self {
            ModelKind::Linear3x3 => 3,
            ModelKind::RootPolynomial2 => 6,
        }
    }

    /// The terms of a linear RGB (negative values are taken as 0 under the roots).
    pub fn expand(self, rgb: [f64; 3]) -> Vec<f64> {
        let [r, g, b] = rgb;
        match self {
            ModelKind::Linear3x3 => vec![r, g, b],
            ModelKind::RootPolynomial2 => {
                let root = |a: f64, b: f64| (a.max(0.0) * b.max(0.0)).sqrt();
                vec![r, g, b, root(r, g), root(g, b), root(r, b)]
            }
        }
    }

    /// Its name in files and messages.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Linear3x3 => "linear-3x3",
            ModelKind::RootPolynomial2 => "root-polynomial-2",
        }
    }
}

/// A fitted transform: `XYZ = matrix · terms(RGB)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CameraTransform {
    /// Its form.
    pub kind: ModelKind,
    /// 3 rows (X, Y, Z) × [`ModelKind::terms`] columns.
    pub matrix: Vec<Vec<f64>>,
}

impl CameraTransform {
    /// XYZ (D50, white Y = 1) of a camera linear RGB relative to white.
    pub fn xyz(&self, rgb: [f64; 3]) -> [f64; 3] {
        let t = self.kind.expand(rgb);
        std::array::from_fn(|c| self.matrix[c].iter().zip(&t).map(|(m, v)| m * v).sum())
    }

    /// CIELAB (D50) of a camera linear RGB relative to white.
    pub fn lab(&self, rgb: [f64; 3]) -> [f64; 3] {
        lab_of_xyz(self.xyz(rgb), LabWhite::D50)
    }

    /// Shape, finiteness and rank: the message names what is wrong. A
    /// singular matrix (rank below 3: zeros, or rows that repeat) maps
    /// different colours to one and is refused.
    pub fn check(&self) -> Result<(), String> {
        let n = self.kind.terms();
        if self.matrix.len() != 3 || self.matrix.iter().any(|r| r.len() != n) {
            return Err(format!(
                "a {} transform has 3 rows of {n} numbers",
                self.kind.name()
            ));
        }
        if self.matrix.iter().flatten().any(|v| !v.is_finite()) {
            return Err("the transform holds a number that is not finite".into());
        }
        let m = DMatrix::from_fn(3, n, |r, c| self.matrix[r][c]);
        let singular = m.singular_values();
        let largest = singular.max();
        if !(largest > 0.0 && singular.min() > largest * SINGULAR_RATIO) {
            return Err(format!(
                "the {} matrix is singular (singular values {:.3e} to {:.3e}): it cannot tell colours apart",
                self.kind.name(),
                singular.min(),
                largest
            ));
        }
        Ok(())
    }
}

/// A transform's smallest singular value over its largest at or below
/// which it counts as singular (the fit refuses a design this degenerate).
pub const SINGULAR_RATIO: f64 = 1e-9;

/// How far a figure re-derived from a camera file's readings may lie from
/// the one the file states, ΔE00: half the last digit of the two decimals
/// skincal prints (the file itself keeps every digit).
pub const DELTA_E00_ROUNDING: f64 = 0.005;

/// [`CameraColorimetry::describe`] of a camera that was never characterised.
pub const APPROXIMATE_COLOUR: &str = "approximate: camera RGB relative to white read as linear sRGB (D65); no camera characterisation";

/// How camera RGB (linear, relative to white) becomes colour in the
/// closed loop's appearance figures.
#[derive(Debug, Clone, PartialEq)]
pub enum CameraColorimetry {
    /// Read as linear sRGB primaries (D65): approximate, for a camera that
    /// was never characterised.
    ApproximateSrgb,
    /// Through a fitted characterisation: XYZ and CIELAB relative to D50.
    Characterised {
        /// The transform.
        transform: CameraTransform,
        /// Its leave-one-out mean ΔE00 on the checker it was fitted on.
        loo_mean_delta_e00: f64,
    },
}

impl CameraColorimetry {
    /// XYZ of a camera RGB, white Y = 1, relative to [`Self::white`].
    pub fn xyz(&self, rgb: [f32; 3]) -> [f64; 3] {
        let c = rgb.map(f64::from);
        match self {
            CameraColorimetry::ApproximateSrgb => {
                use palette::{FromColor, LinSrgb, Xyz, white_point::D65};
                let xyz = Xyz::<D65, f64>::from_color(LinSrgb::new(c[0], c[1], c[2]));
                [xyz.x, xyz.y, xyz.z]
            }
            CameraColorimetry::Characterised { transform, .. } => transform.xyz(c),
        }
    }

    /// XYZ relative to D50 (white Y = 1), the ICC profile connection space
    /// ArgyllCMS's profilers expect: through the characterisation, or the
    /// approximate reading adapted from D65 with the Bradford transform.
    pub fn xyz_d50(&self, rgb: [f32; 3]) -> [f64; 3] {
        match self {
            CameraColorimetry::ApproximateSrgb => super::appearance::xyz_d50_of_linear_rgb(rgb),
            CameraColorimetry::Characterised { transform, .. } => transform.xyz(rgb.map(f64::from)),
        }
    }

    /// The white CIELAB is taken against.
    pub fn white(&self) -> LabWhite {
        match self {
            CameraColorimetry::ApproximateSrgb => LabWhite::D65,
            CameraColorimetry::Characterised { .. } => LabWhite::D50,
        }
    }

    /// One line for files and reports.
    pub fn describe(&self) -> String {
        match self {
            CameraColorimetry::ApproximateSrgb => APPROXIMATE_COLOUR.into(),
            CameraColorimetry::Characterised {
                transform,
                loo_mean_delta_e00,
            } => format!(
                "characterised camera: {} transform to XYZ D50 (leave-one-out mean ΔE00 {loo_mean_delta_e00:.2} on its checker)",
                transform.kind.name()
            ),
        }
    }
}

/// CIEDE2000 of a set of patches: mean and max.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DeltaE00Summary {
    /// Mean ΔE00.
    pub mean: f64,
    /// Largest ΔE00.
    pub max: f64,
}

impl DeltaE00Summary {
    /// Mean and max of `values` (0 for none).
    pub fn of(values: &[f64]) -> Self {
        Self {
            mean: values.iter().sum::<f64>() / values.len().max(1) as f64,
            max: values.iter().copied().fold(0.0, f64::max),
        }
    }
}

/// One model fitted on a checker, with its scores.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FittedModel {
    /// The transform, fitted on every patch.
    pub transform: CameraTransform,
    /// ΔE00 of the fit on the patches it was fitted on.
    pub fit_delta_e00: DeltaE00Summary,
    /// Leave-one-out ΔE00: each patch against the fit without it.
    pub loo_delta_e00: DeltaE00Summary,
    /// Per patch, ΔE00 of the fit (same order as the patches).
    pub patch_delta_e00: Vec<f64>,
}

/// Why a fit is impossible.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// Too few patches, or inputs of different lengths.
    #[error("a camera fit needs at least {need} patches with RGB and reference (got {got})")]
    TooFew {
        /// Patches needed.
        need: usize,
        /// Patches given.
        got: usize,
    },
    /// A value that is not finite.
    #[error("patch {0} has a value that is not a finite number")]
    NotFinite(usize),
    /// The patches do not determine the model (e.g. all grey).
    #[error(
        "the patches' colours do not determine a {0} transform (too few distinct colours): photograph a full colour checker"
    )]
    Degenerate(&'static str),
}

/// Fits `kind` to camera RGBs and reference XYZs (D50, white Y = 1) by
/// least squares (nalgebra's SVD).
pub fn fit_transform(
    kind: ModelKind,
    rgb: &[[f64; 3]],
    xyz: &[[f64; 3]],
) -> Result<CameraTransform, FitError> {
    let n = kind.terms();
    if rgb.len() != xyz.len() || rgb.len() < n + 1 {
        return Err(FitError::TooFew {
            need: n + 1,
            got: rgb.len().min(xyz.len()),
        });
    }
    for (i, (a, b)) in rgb.iter().zip(xyz).enumerate() {
        if a.iter().chain(b).any(|v| !v.is_finite()) {
            return Err(FitError::NotFinite(i + 1));
        }
    }
    let design = DMatrix::from_fn(rgb.len(), n, |r, c| kind.expand(rgb[r])[c]);
    let svd = design.clone().svd(true, true);
    let largest = svd.singular_values.max();
    if svd.singular_values.min() <= largest * SINGULAR_RATIO {
        return Err(FitError::Degenerate(kind.name()));
    }
    let matrix = (0..3)
        .map(|c| {
            let target = DVector::from_fn(rgb.len(), |r, _| xyz[r][c]);
            let solution = svd
                .solve(&target, largest * 1e-12)
                .map_err(|_| FitError::Degenerate(kind.name()))?;
            Ok(solution.iter().copied().collect())
        })
        .collect::<Result<Vec<Vec<f64>>, FitError>>()?;
    Ok(CameraTransform { kind, matrix })
}

/// Fits `kind` and scores it: the fit's ΔE00 and the leave-one-out ΔE00
/// against `reference_lab` (D50), whose XYZ the fit targets.
pub fn fit_and_score(
    kind: ModelKind,
    rgb: &[[f64; 3]],
    reference_lab: &[[f64; 3]],
) -> Result<FittedModel, FitError> {
    let xyz: Vec<[f64; 3]> = reference_lab
        .iter()
        .map(|&lab| super::colorimetry::xyz_of_lab(lab, LabWhite::D50))
        .collect();
    let transform = fit_transform(kind, rgb, &xyz)?;
    let patch_delta_e00: Vec<f64> = rgb
        .iter()
        .zip(reference_lab)
        .map(|(&c, &want)| delta_e00(transform.lab(c), want))
        .collect();
    let loo: Vec<f64> = (0..rgb.len())
        .map(|left_out| {
            let keep = |v: &[[f64; 3]]| -> Vec<[f64; 3]> {
                v.iter()
                    .enumerate()
                    .filter(|&(i, _)| i != left_out)
                    .map(|(_, &c)| c)
                    .collect()
            };
            let t = fit_transform(kind, &keep(rgb), &keep(&xyz))?;
            Ok(delta_e00(t.lab(rgb[left_out]), reference_lab[left_out]))
        })
        .collect::<Result<_, FitError>>()?;
    Ok(FittedModel {
        transform,
        fit_delta_e00: DeltaE00Summary::of(&patch_delta_e00),
        loo_delta_e00: DeltaE00Summary::of(&loo),
        patch_delta_e00,
    })
}

/// Fits every [`ModelKind`] and picks the one with the lowest leave-one-out
/// mean ΔE00: (models in [`ModelKind::ALL`]'s order, index of the selected).
pub fn fit_all(
    rgb: &[[f64; 3]],
    reference_lab: &[[f64; 3]],
) -> Result<(Vec<FittedModel>, usize), FitError> {
    let models = ModelKind::ALL
        .iter()
        .map(|&k| fit_and_score(k, rgb, reference_lab))
        .collect::<Result<Vec<_>, _>>()?;
    let selected = (0..models.len())
        .min_by(|&a, &b| {
            models[a]
                .loo_delta_e00
                .mean
                .total_cmp(&models[b].loo_delta_e00.mean)
        })
        .unwrap_or(0);
    Ok((models, selected))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::checker::{PATCHES, SPECTRA, builtin_reference_lab};
    use crate::color::colorimetry::{D50, D65, Spectrum, xyz_of_reflectance};

    /// A camera whose sensitivities are a linear mix of the CIE observer
    /// (the Luther condition) under D50 light: a 3×3 transform is exact.
    fn luther_rgb(r: &Spectrum) -> [f64; 3] {
        let xyz = xyz_of_reflectance(r, &D50);
        let mix = [[0.9, 0.3, -0.1], [-0.2, 1.1, 0.1], [0.05, -0.1, 1.0]];
        std::array::from_fn(|c| (0..3).map(|k| mix[c][k] * xyz[k]).sum())
    }

    #[test]
    fn a_luther_camera_is_fitted_exactly_by_3x3() {
        let rgb: Vec<[f64; 3]> = SPECTRA.iter().map(luther_rgb).collect();
        let lab = builtin_reference_lab();
        let m = fit_and_score(ModelKind::Linear3x3, &rgb, &lab).unwrap();
        assert!(m.fit_delta_e00.max < 1e-6, "{:?}", m.fit_delta_e00);
        assert!(m.loo_delta_e00.max < 1e-6, "{:?}", m.loo_delta_e00);
    }

    #[test]
    fn root_polynomial_is_exposure_invariant_and_beats_3x3_on_a_non_luther_camera() {
        // Narrow Gaussian sensitivities under D65: no 3×3 maps them to XYZ D50.
        let sens = |centre: f64, width: f64| -> Spectrum {
            std::array::from_fn(|i| {
                let l = crate::color::colorimetry::wavelength(i);
                (-(l - centre).powi(2) / (2.0 * width * width)).exp()
            })
        };
        let s = [sens(610.0, 20.0), sens(540.0, 25.0), sens(450.0, 20.0)];
        let rgb_of = |r: &Spectrum| -> [f64; 3] {
            std::array::from_fn(|c| {
                let num: f64 = (0..31).map(|i| D65[i] * s[c][i] * r[i]).sum();
                let den: f64 = (0..31).map(|i| D65[i] * s[c][i]).sum();
                num / den
            })
        };
        let rgb: Vec<[f64; 3]> = SPECTRA.iter().map(rgb_of).collect();
        let lab = builtin_reference_lab();
        let (models, selected) = fit_all(&rgb, &lab).unwrap();
        let (lin, rp) = (&models[0], &models[1]);
        assert!(
            lin.fit_delta_e00.mean > 0.5,
            "the camera is not colorimetric"
        );
        assert!(rp.fit_delta_e00.mean < lin.fit_delta_e00.mean);
        assert!(lin.loo_delta_e00.mean >= lin.fit_delta_e00.mean);
        assert_eq!(
            selected,
            if rp.loo_delta_e00.mean < lin.loo_delta_e00.mean {
                1
            } else {
                0
            }
        );
        // Halving the exposure halves XYZ: the same chromaticity.
        let c = rgb[1];
        let full = rp.transform.xyz(c);
        let half = rp.transform.xyz(c.map(|v| v / 2.0));
        for k in 0..3 {
            assert!((half[k] - full[k] / 2.0).abs() < 1e-12);
        }
        assert_eq!(rgb.len(), PATCHES);
    }

    #[test]
    fn degenerate_and_short_inputs_are_refused() {
        let grey: Vec<[f64; 3]> = (0..24).map(|i| [i as f64 / 24.0; 3]).collect();
        let lab: Vec<[f64; 3]> = (0..24).map(|i| [i as f64 * 4.0, 0.0, 0.0]).collect();
        assert!(matches!(
            fit_transform(ModelKind::Linear3x3, &grey, &lab),
            Err(FitError::Degenerate(_))
        ));
        assert!(matches!(
            fit_transform(ModelKind::RootPolynomial2, &grey[..5], &lab[..5]),
            Err(FitError::TooFew { .. })
        ));
        let mut bad = grey.clone();
        bad[3][1] = f64::NAN;
        assert!(matches!(
            fit_transform(ModelKind::Linear3x3, &bad, &lab),
            Err(FitError::NotFinite(4))
        ));
    }
}
