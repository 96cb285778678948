//! The layer stack of a patch, in the order the printer lays it (bottom-up)
//! and as seen from above (top-down).

use serde::{Deserialize, Serialize};

use super::spec::{MAX_CLEAR_LAYERS, StackSpec};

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

/// Parses one clear-layer count, a whole number `0..=MAX_CLEAR_LAYERS`
/// (`study clear --n2 2,4,6` takes a list of them).
pub fn parse_clear_count(s: &str) -> Result<u32, String> {
    match s.trim().parse::<u32>() {
        Ok(n) if n <= MAX_CLEAR_LAYERS => Ok(n),
        _ => Err(format!(
            // The wording `0..50` (inclusive) is what `study clear` has
            // always said; tests look for it.
            "'{s}': a clear-layer count is a whole number 0..{MAX_CLEAR_LAYERS}, both included"
        )),
    }
}

/// Parses the clear layers of one stack, `N1,N2,N3` (top, between the
/// pigment layers, under the hemoglobin layer), each `0..=MAX_CLEAR_LAYERS`:
/// `target --clear`, `render --clear`, `demo --clear`, `simulate profile --stack`.
pub fn parse_clear(s: &str) -> Result<[u32; 3], String> {
    let bad = || {
        format!(
            "'{s}': expected N1,N2,N3, three whole numbers of clear layers, each 0..={MAX_CLEAR_LAYERS}, e.g. 1,4,2"
        )
    };
    let v: Vec<u32> = s
        .split(',')
        .map(|p| p.trim().parse::<u32>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad())?;
    match v.as_slice() {
        [a, b, c] if [a, b, c].iter().all(|&&n| n <= MAX_CLEAR_LAYERS) => Ok([*a, *b, *c]),
        _ => Err(bad()),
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
    if n2.is_empty() || n3.is_empty() || n2.iter().chain(&n3).any(|&n| n > MAX_CLEAR_LAYERS) {
        return Err(format!("'{s}': each count must be 0..={MAX_CLEAR_LAYERS}"));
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

    #[test]
    fn clear_stacks_and_counts_parse_within_the_one_limit() {
        assert_eq!(parse_clear("1, 4,2").unwrap(), [1, 4, 2]);
        assert_eq!(parse_clear("0,0,50").unwrap(), [0, 0, 50]);
        for bad in ["1,2", "1,2,3,4", "1,a,2", "1,51,2", "-1,0,0"] {
            let e = parse_clear(bad).unwrap_err();
            assert!(e.contains("0..=50"), "{bad}: {e}");
        }
        assert_eq!(parse_clear_count(" 6").unwrap(), 6);
        assert!(parse_clear_count("51").unwrap_err().contains("0..50"));
        assert!(parse_clear_count("x").is_err());
    }
}
