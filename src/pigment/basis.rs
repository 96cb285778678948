//! The pigment basis: two unit pigment vectors and the origin, in optical
//! density space (natural-log units), and its `basis.json` file form.

use std::collections::BTreeMap;

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::PigmentError;
use super::estimate::EstimationReport;

/// The `format` field of every `basis.json`.
pub const BASIS_FORMAT: &str = "skincal.pigment-basis";
/// Semver of the basis file format this build writes and reads (major 1).
pub const BASIS_SCHEMA_VERSION: &str = "1.0.0";
/// The basis file's format, for [`crate::format`]'s check.
pub const BASIS: crate::format::FileFormat = crate::format::FileFormat {
    name: BASIS_FORMAT,
    version: BASIS_SCHEMA_VERSION,
    file: "basis.json",
    written_by: "`skincal basis`",
};

/// Smallest accepted angle between the two pigment vectors (degrees).
pub const MIN_ANGLE_DEG: f64 = 5.0;
/// Largest accepted 2-norm condition number of `M = [s_m s_h (1,1,1)]`.
pub const MAX_CONDITION: f64 = 1.0e3;
/// Tolerance on `|s| = 1` when a basis is loaded; accepted vectors are renormalised.
pub const UNIT_TOLERANCE: f64 = 1.0e-4;

/// Melanin and hemoglobin density vectors and the origin of the pigment plane.
///
/// All three are in optical-density space (natural-log units per RGB
/// channel). `melanin` and `hemoglobin` are unit vectors; concentrations are
/// measured along them in density units.
///
/// ```
/// use skincal::pigment::{Decomposer, PigmentBasis};
///
/// // Melanin absorbs most in the blue, hemoglobin in the green.
/// let basis = PigmentBasis::new([0.3, 0.5, 0.8], [0.3, 0.9, 0.5], [0.1, 0.2, 0.3]).unwrap();
/// assert!(basis.angle_deg() > 20.0);
/// // A pixel of 0.2 melanin, 0.1 hemoglobin and no shading over the origin…
/// let d: [f64; 3] = std::array::from_fn(|i| {
///     basis.origin[i] + 0.2 * basis.melanin[i] + 0.1 * basis.hemoglobin[i]
/// });
/// // …decomposes back into those concentrations.
/// let [c_m, c_h, k] = Decomposer::new(&basis).concentrations_f64(d);
/// assert!((c_m - 0.2).abs() < 1e-9 && (c_h - 0.1).abs() < 1e-9 && k.abs() < 1e-9);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PigmentBasis {
    /// Unit melanin vector (R, G, B); melanin absorbs more in B than in G.
    pub melanin: [f64; 3],
    /// Unit hemoglobin vector (R, G, B); hemoglobin absorbs G at least as much as B.
    pub hemoglobin: [f64; 3],
    /// Density of zero pigment and zero shading (R, G, B), natural-log units.
    pub origin: [f64; 3],
}

impl PigmentBasis {
    /// Builds a basis, normalising the two vectors, and validates it.
    pub fn new(
        melanin: [f64; 3],
        hemoglobin: [f64; 3],
        origin: [f64; 3],
    ) -> Result<Self, PigmentError> {
        let unit = |v: [f64; 3], name: &str| {
            let n = Vector3::from(v).norm();
            if !n.is_finite() || n < 1e-12 {
                return Err(PigmentError::InvalidBasis(format!(
                    "the {name} vector is zero or not finite"
                )));
            }
            Ok((Vector3::from(v) / n).into())
        };
        let basis = Self {
            melanin: unit(melanin, "melanin")?,
            hemoglobin: unit(hemoglobin, "hemoglobin")?,
            origin,
        };
        basis.validate()?;
        Ok(basis)
    }

    /// Checks that every number is finite, both vectors have unit length
    /// (within [`UNIT_TOLERANCE`]), they are more than [`MIN_ANGLE_DEG`] apart,
    /// and `M = [s_m s_h (1,1,1)]` has a condition number below [`MAX_CONDITION`].
    pub fn validate(&self) -> Result<(), PigmentError> {
        let all = self
            .melanin
            .iter()
            .chain(&self.hemoglobin)
            .chain(&self.origin);
        if all.clone().any(|x| !x.is_finite()) {
            return Err(PigmentError::InvalidBasis(
                "it contains a NaN or infinite number".into(),
            ));
        }
        for (name, v) in [("melanin", self.melanin), ("hemoglobin", self.hemoglobin)] {
            let n = Vector3::from(v).norm();
            if (n - 1.0).abs() > UNIT_TOLERANCE {
                return Err(PigmentError::InvalidBasis(format!(
                    "the {name} vector has length {n:.6}, expected 1 (unit vector)"
                )));
            }
        }
        let angle = self.angle_deg();
        if angle <= MIN_ANGLE_DEG {
            return Err(PigmentError::InvalidBasis(format!(
                "melanin and hemoglobin vectors are {angle:.2}° apart, at least {MIN_ANGLE_DEG}° is needed to separate them"
            )));
        }
        let cond = self.condition_number();
        if cond.is_nan() || cond >= MAX_CONDITION {
            return Err(PigmentError::InvalidBasis(format!(
                "the matrix [s_m s_h (1,1,1)] is ill-conditioned (condition number {cond:.1}, limit {MAX_CONDITION}): one vector is nearly a mix of the other and the shading direction"
            )));
        }
        Ok(())
    }

    /// Angle between the melanin and hemoglobin vectors, degrees (0..180).
    pub fn angle_deg(&self) -> f64 {
        let a = Vector3::from(self.melanin).normalize();
        let b = Vector3::from(self.hemoglobin).normalize();
        a.dot(&b).clamp(-1.0, 1.0).acos().to_degrees()
    }

    /// The mixing matrix `M = [s_m s_h (1,1,1)]` (columns).
    pub fn mixing_matrix(&self) -> Matrix3<f64> {
        Matrix3::from_columns(&[
            Vector3::from(self.melanin),
            Vector3::from(self.hemoglobin),
            Vector3::new(1.0, 1.0, 1.0),
        ])
    }

    /// 2-norm condition number of [`Self::mixing_matrix`] (∞ when singular).
    pub fn condition_number(&self) -> f64 {
        let s = self.mixing_matrix().singular_values();
        let (max, min) = (s.max(), s.min());
        if min > 0.0 { max / min } else { f64::INFINITY }
    }
}

/// The contents of a `basis.json` file.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BasisFile {
    /// Always [`BASIS_FORMAT`].
    pub format: String,
    /// Semver of the file format, see [`BASIS_SCHEMA_VERSION`].
    pub schema_version: String,
    /// The basis itself.
    #[serde(flatten)]
    pub basis: PigmentBasis,
    /// Derived, for readers: angle between the vectors (degrees).
    #[serde(default)]
    pub angle_deg: f64,
    /// How the basis was estimated, when it was.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimation: Option<EstimationReport>,
    /// Where it came from: input image, region, transfer curve, etc.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub provenance: BTreeMap<String, String>,
}

impl BasisFile {
    /// Wraps a basis for writing.
    pub fn new(
        basis: PigmentBasis,
        estimation: Option<EstimationReport>,
        provenance: BTreeMap<String, String>,
    ) -> Self {
        Self {
            format: BASIS_FORMAT.into(),
            schema_version: BASIS_SCHEMA_VERSION.into(),
            angle_deg: basis.angle_deg(),
            basis,
            estimation,
            provenance,
        }
    }

    /// Pretty JSON text of the file.
    pub fn to_json(&self) -> String {
        // Serialising plain numbers and strings cannot fail.
        serde_json::to_string_pretty(self).expect("basis serialises") + "\n"
    }

    /// Parses and validates `basis.json` text: the format tag, a schema major
    /// version this build knows, and the basis numbers. Vectors within
    /// [`UNIT_TOLERANCE`] of unit length are renormalised.
    pub fn from_json(text: &str) -> Result<Self, PigmentError> {
        let mut file: BasisFile = BASIS
            .parse_json_text(text)
            .map_err(|e| PigmentError::BasisFormat(e.to_string()))?;
        file.basis.validate()?;
        // Renormalise only vectors that are not unit to rounding, so that a
        // written basis reads back bit for bit.
        for v in [&mut file.basis.melanin, &mut file.basis.hemoglobin] {
            let n = Vector3::from(*v).norm();
            if (n - 1.0).abs() > 4.0 * f64::EPSILON {
                *v = (Vector3::from(*v) / n).into();
            }
        }
        file.angle_deg = file.basis.angle_deg();
        Ok(file)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Tsumura-style vectors used across the tests (normalised on construction).
    pub(crate) fn reference_basis() -> PigmentBasis {
        PigmentBasis::new(
            [0.4143, 0.3570, 0.8372],
            [0.2988, 0.6838, 0.6657],
            [0.1, 0.2, 0.3],
        )
        .unwrap()
    }

    #[test]
    fn reference_vectors_are_valid_and_well_conditioned() {
        let b = reference_basis();
        assert!((b.angle_deg() - 22.3).abs() < 0.5, "{}", b.angle_deg());
        assert!(b.condition_number() < 100.0, "{}", b.condition_number());
    }

    #[test]
    fn json_round_trip_preserves_the_basis() {
        let b = reference_basis();
        let text = BasisFile::new(b, None, BTreeMap::new()).to_json();
        let back = BasisFile::from_json(&text).unwrap();
        assert_eq!(back.basis, b);
    }

    #[test]
    fn rejects_bad_bases_with_reasons() {
        let parallel = PigmentBasis::new([1.0, 0.5, 0.2], [1.0, 0.52, 0.2], [0.0; 3]);
        assert!(matches!(parallel, Err(PigmentError::InvalidBasis(m)) if m.contains("apart")));
        // Hemoglobin = melanin mixed with shading: 10° apart but M is singular.
        let m = Vector3::new(0.2, 0.3, 0.9).normalize();
        let h = (m + Vector3::new(0.3, 0.3, 0.3)).normalize();
        let singular = PigmentBasis::new(m.into(), h.into(), [0.0; 3]);
        assert!(
            matches!(singular, Err(PigmentError::InvalidBasis(m)) if m.contains("ill-conditioned"))
        );
        let nan = PigmentBasis::new([f64::NAN, 0.0, 1.0], [0.0, 1.0, 0.0], [0.0; 3]);
        assert!(nan.is_err());
    }

    #[test]
    fn rejects_wrong_files() {
        let b = reference_basis();
        let good = BasisFile::new(b, None, BTreeMap::new()).to_json();
        assert!(BasisFile::from_json("{").is_err());
        assert!(BasisFile::from_json(&good.replace(BASIS_FORMAT, "other")).is_err());
        assert!(BasisFile::from_json(&good.replace("\"1.0.0\"", "\"2.0.0\"")).is_err());
        let long = good.replacen(&format!("{}", b.melanin[0]), "0.9", 1);
        assert!(
            matches!(BasisFile::from_json(&long), Err(PigmentError::InvalidBasis(m)) if m.contains("length"))
        );
    }
}
