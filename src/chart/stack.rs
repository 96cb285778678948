//! The layer stack of a patch, in the order the printer lays it (bottom-up)
//! and as seen from above (top-down).

use serde::{Deserialize, Serialize};

use super::spec::StackSpec;

/// One step of the stack.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct StackStep {
    /// `white`, `clear`, `hemoglobin` or `melanin`.
    pub layer: String,
    /// How many times the plate is printed (clear layers stack up).
    pub passes: u32,
    /// The 1-bit plates printed in this step.
    pub plates: Vec<String>,
    /// The contone CMYK alternative for RIPs that screen themselves.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contone: Option<String>,
}

/// Both orders of one stack.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct StackDescription {
    /// Clear counts and white, as specified.
    pub spec: StackSpec,
    /// Bottom-up: white, clear x n3, hemoglobin, clear x n2, melanin, clear x n1.
    pub print_order: Vec<StackStep>,
    /// The same steps top-down.
    pub top_down: Vec<StackStep>,
}

impl StackDescription {
    /// The stack of `spec`; steps with zero passes are left out.
    pub fn new(spec: StackSpec) -> Self {
        let clear = |n: u32| StackStep {
            layer: "clear".into(),
            passes: n,
            plates: vec!["clear.tiff".into()],
            contone: None,
        };
        let pigment = |name: &str| StackStep {
            layer: name.into(),
            passes: 1,
            plates: ["C", "M", "Y", "K"]
                .iter()
                .map(|k| format!("{name}-{k}.tiff"))
                .collect(),
            contone: Some(format!("{name}-cmyk.tiff")),
        };
        let white = StackStep {
            layer: "white".into(),
            passes: u32::from(spec.white),
            plates: vec!["white.tiff".into()],
            contone: None,
        };
        let print_order: Vec<StackStep> = [
            white,
            clear(spec.n3),
            pigment("hemoglobin"),
            clear(spec.n2),
            pigment("melanin"),
            clear(spec.n1),
        ]
        .into_iter()
        .filter(|s| s.passes > 0)
        .collect();
        let top_down = print_order.iter().rev().cloned().collect();
        Self {
            spec,
            print_order,
            top_down,
        }
    }
}

/// Parses `--clear-series N2LIST x N3LIST`, e.g. `2,4,6x2,4,6`.
pub fn parse_clear_series(s: &str) -> Result<(Vec<u32>, Vec<u32>), String> {
    let (a, b) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("'{s}' is not N2LIST x N3LIST, e.g. 2,4,6x2,4,6"))?;
    let list = |t: &str| -> Result<Vec<u32>, String> {
        t.split(',')
            .map(|v| {
                v.trim()
                    .parse::<u32>()
                    .map_err(|_| format!("'{v}' in '{s}' is not a whole number of clear layers"))
            })
            .collect()
    };
    let (n2, n3) = (list(a)?, list(b)?);
    if n2.is_empty()
        || n3.is_empty()
        || n2
            .iter()
            .chain(&n3)
            .any(|&n| n > super::spec::MAX_CLEAR_LAYERS)
    {
        return Err(format!(
            "'{s}': each count must be 0..={}",
            super::spec::MAX_CLEAR_LAYERS
        ));
    }
    Ok((n2, n3))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn print_order_is_bottom_up_and_skips_empty_steps() {
        let d = StackDescription::new(StackSpec {
            n1: 1,
            n2: 0,
            n3: 4,
            white: true,
        });
        let layers: Vec<(&str, u32)> = d
            .print_order
            .iter()
            .map(|s| (s.layer.as_str(), s.passes))
            .collect();
        assert_eq!(
            layers,
            [
                ("white", 1),
                ("clear", 4),
                ("hemoglobin", 1),
                ("melanin", 1),
                ("clear", 1)
            ]
        );
        assert_eq!(d.top_down.first().unwrap().layer, "clear");
        assert_eq!(d.top_down.last().unwrap().layer, "white");
    }

    #[test]
    fn clear_series_parses_and_rejects() {
        assert_eq!(
            parse_clear_series("2,4,6x2,4,6").unwrap(),
            (vec![2, 4, 6], vec![2, 4, 6])
        );
        assert!(parse_clear_series("2,4,6").is_err());
        assert!(parse_clear_series("2,a x 3").is_err());
        assert!(parse_clear_series("2x999").is_err());
    }
}
