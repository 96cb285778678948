//! The names of the fitting methods, as the command line and every output
//! file spell them.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// The methods `skincal fit` knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum MethodName {
    /// Nearest-neighbour lookup table (paper 5.1).
    #[serde(rename = "lut")]
    Lut,
    /// Multiple regression on the log component RGB (paper 5.2, Eq. 1-2).
    #[serde(rename = "regression")]
    Regression,
    /// The 3-20-30-20-4 ReLU network trained with Adam (paper 5.3).
    #[serde(rename = "mlp")]
    Mlp,
    /// Inverse-distance interpolation over the k nearest patches.
    #[serde(rename = "lut-idw")]
    LutIdw,
    /// Regression on both pigments' log RGB with cross terms.
    #[serde(rename = "regression-joint")]
    RegressionJoint,
    /// A forward model from both layers' CMYK to both measured pigments,
    /// inverted on the chart's design (`fit::joint`).
    #[serde(rename = "joint-inversion")]
    JointInversion,
}

impl MethodName {
    /// All methods, in the order the paper introduces them, then the variants.
    pub const ALL: [MethodName; 6] = [
        MethodName::Lut,
        MethodName::Regression,
        MethodName::Mlp,
        MethodName::LutIdw,
        MethodName::RegressionJoint,
        MethodName::JointInversion,
    ];

    /// The name used on the command line and in every output file.
    pub fn as_str(self) -> &'static str {
        match self {
            MethodName::Lut => "lut",
            MethodName::Regression => "regression",
            MethodName::Mlp => "mlp",
            MethodName::LutIdw => "lut-idw",
            MethodName::RegressionJoint => "regression-joint",
            MethodName::JointInversion => "joint-inversion",
        }
    }
}

impl fmt::Display for MethodName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for MethodName {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        MethodName::ALL
            .into_iter()
            .find(|m| m.as_str() == s)
            .ok_or_else(|| {
                let known: Vec<&str> = MethodName::ALL.iter().map(|m| m.as_str()).collect();
                format!("unknown method '{s}' (known: {})", known.join(", "))
            })
    }
}
