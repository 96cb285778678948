//! Transfer curves between encoded code values and linear light.
//!
//! All values are normalised to 0..1 (code value / full scale).

use std::fmt;
use std::str::FromStr;

use super::ColorError;

/// How an image file's code values relate to linear light.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase", tag = "kind", content = "gamma")]
pub enum Transfer {
    /// Code values are proportional to light (raw camera data, 16-bit linear TIFF).
    Linear,
    /// The sRGB curve of IEC 61966-2-1:1999 (linear segment below 0.04045).
    Srgb,
    /// A pure power law `linear = encoded^gamma`, gamma in 0.1..10.
    Gamma(f32),
}

impl Transfer {
    /// Encoded value (0..1) to linear light (0..1).
    #[inline]
    pub fn to_linear(self, encoded: f32) -> f32 {
        match self {
            Transfer::Linear => encoded,
            Transfer::Srgb => {
                // IEC 61966-2-1:1999, section 5.2.
                if encoded <= 0.04045 {
                    encoded / 12.92
                } else {
                    ((encoded + 0.055) / 1.055).powf(2.4)
                }
            }
            Transfer::Gamma(g) => encoded.max(0.0).powf(g),
        }
    }

    /// Linear light (0..1) to encoded value (0..1); inverse of [`Transfer::to_linear`].
    #[inline]
    pub fn from_linear(self, linear: f32) -> f32 {
        match self {
            Transfer::Linear => linear,
            Transfer::Srgb => {
                // IEC 61966-2-1:1999, section 5.3.
                if linear <= 0.003_130_8 {
                    linear * 12.92
                } else {
                    1.055 * linear.powf(1.0 / 2.4) - 0.055
                }
            }
            Transfer::Gamma(g) => linear.max(0.0).powf(1.0 / g),
        }
    }
}

impl FromStr for Transfer {
    type Err = ColorError;

    /// Parses `linear`, `srgb` or `gamma:G` (case-insensitive).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let lower = s.trim().to_ascii_lowercase();
        match lower.as_str() {
            "linear" => Ok(Transfer::Linear),
            "srgb" => Ok(Transfer::Srgb),
            other => {
                let gamma = other
                    .strip_prefix("gamma:")
                    .and_then(|g| g.parse::<f32>().ok())
                    .filter(|g| g.is_finite() && (0.1..=10.0).contains(g));
                gamma
                    .map(Transfer::Gamma)
                    .ok_or_else(|| ColorError::UnknownTransfer(s.to_string()))
            }
        }
    }
}

impl fmt::Display for Transfer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Transfer::Linear => write!(f, "linear"),
            Transfer::Srgb => write!(f, "srgb"),
            Transfer::Gamma(g) => write!(f, "gamma:{g}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_all_forms_and_rejects_garbage() {
        assert_eq!("linear".parse::<Transfer>().unwrap(), Transfer::Linear);
        assert_eq!("sRGB".parse::<Transfer>().unwrap(), Transfer::Srgb);
        assert_eq!(
            "gamma:2.2".parse::<Transfer>().unwrap(),
            Transfer::Gamma(2.2)
        );
        for bad in [
            "",
            "gamma",
            "gamma:",
            "gamma:x",
            "gamma:0",
            "gamma:100",
            "log",
        ] {
            assert!(bad.parse::<Transfer>().is_err(), "{bad} accepted");
        }
    }

    #[test]
    fn srgb_round_trips_and_hits_known_points() {
        // 50 % encoded sRGB is 21.4 % linear light (IEC 61966-2-1).
        assert!((Transfer::Srgb.to_linear(0.5) - 0.214_041).abs() < 1e-5);
        for t in [Transfer::Linear, Transfer::Srgb, Transfer::Gamma(2.2)] {
            for i in 0..=100 {
                let x = i as f32 / 100.0;
                let back = t.from_linear(t.to_linear(x));
                assert!((back - x).abs() < 1e-5, "{t}: {x} -> {back}");
            }
        }
    }
}
