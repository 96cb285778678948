//! The patch list as CGATS text (`target.ti1`), the interchange format of
//! ArgyllCMS and other colour tools (ANSI CGATS.17; ArgyllCMS "CGATS file
//! format" notes): a header of keywords, a data format line and one line per
//! patch. Non-standard fields are declared with `KEYWORD` as the format asks.

use super::inks::LayerInk;
use super::layout::Layout;
use crate::color::expected::ExpectedColour;

/// Fields of each data line, in order.
pub const FIELDS: [&str; 12] = [
    "SAMPLE_ID",
    "SAMPLE_LOC",
    "MEL_CMYK_C",
    "MEL_CMYK_M",
    "MEL_CMYK_Y",
    "MEL_CMYK_K",
    "HEM_CMYK_C",
    "HEM_CMYK_M",
    "HEM_CMYK_Y",
    "HEM_CMYK_K",
    "MELANIN",
    "HEMOGLOBIN",
];

/// CGATS text: CMYK as percentages (0..100) of each layer, concentrations in
/// density units.
pub fn write_ti1(
    layout: &Layout,
    melanin: &[LayerInk],
    hemoglobin: &[LayerInk],
    originator: &str,
    created: &str,
) -> String {
    let rows = layout.patches.iter().map(|p| {
        let (m, h) = (&melanin[p.melanin_index], &hemoglobin[p.hemoglobin_index]);
        format!(
            "{} \"{}\" {} {} {:.6} {:.6}",
            p.id,
            p.location,
            percent(&m.cmyk),
            percent(&h.cmyk),
            m.concentration,
            h.concentration
        )
    });
    let header = CgatsHeader {
        kind: "CTI1",
        descriptor: "skincal two-layer skin chart: melanin-layer and hemoglobin-layer CMYK of each patch",
        originator,
        created,
        extra: &[("COLOR_REP", "CMYK")],
    };
    cgats_document(&header, &FIELDS, &FIELDS[2..], rows)
}

/// `target-{layer}.ti1`: one layer's CMYK (%) of the patches where the
/// other layer is at its first level, in ArgyllCMS's target form
/// ([`cmyk_ti1`]: one device value set per patch, which a two-layer patch
/// does not have), the patches that `measurements-{layer}.ti3` holds after
/// ingest. `layer` is `melanin` or `hemoglobin`; `expected` is the colour
/// the layer's inks are expected to print alone on white.
pub fn write_layer_ti1(
    layout: &Layout,
    melanin: &[LayerInk],
    hemoglobin: &[LayerInk],
    layer: &str,
    expected: &ExpectedColour,
    stamp: (&str, &str),
) -> String {
    let is_melanin = layer == "melanin";
    let patches: Vec<CmykPatch> = layout
        .patches
        .iter()
        .filter(|p| on_layer_axis(layer, p.melanin_index, p.hemoglobin_index))
        .map(|p| {
            let ink = if is_melanin {
                &melanin[p.melanin_index]
            } else {
                &hemoglobin[p.hemoglobin_index]
            };
            CmykPatch {
                id: p.id,
                location: &p.location,
                cmyk: ink.cmyk.map(f64::from),
            }
        })
        .collect();
    let descriptor = format!(
        "skincal {layer}-layer target: the patches with the other layer at its first level"
    );
    cmyk_ti1(&descriptor, stamp, &patches, expected)
}

/// The leading data fields of a CMYK target and of a CMYK → XYZ
/// measurement in ArgyllCMS's form (the target's XYZ expected, the
/// measurement's measured; `COLOR_REP "CMYK"` and `"CMYK_XYZ"`); further
/// fields may follow in a measurement.
pub const CMYK_XYZ_FIELDS: [&str; 9] = [
    "SAMPLE_ID",
    "SAMPLE_LOC",
    "CMYK_C",
    "CMYK_M",
    "CMYK_Y",
    "CMYK_K",
    "XYZ_X",
    "XYZ_Y",
    "XYZ_Z",
];

/// One patch of a CMYK target.
pub struct CmykPatch<'a> {
    /// `SAMPLE_ID`.
    pub id: usize,
    /// `SAMPLE_LOC`, e.g. `A1`.
    pub location: &'a str,
    /// Ink coverages, 0..1.
    pub cmyk: [f64; 4],
}

/// The device values of a CMYK target's second table (ArgyllCMS's
/// `DENSITY_EXTREME_VALUES`, 8 rows): paper, each ink solid and the three
/// two-colour overprints. `targen` searches its device model for these;
/// the solids and overprints are the extremes of a four-ink printer.
const DENSITY_EXTREMES: [[f64; 4]; 8] = [
    [0.0, 0.0, 0.0, 0.0],
    [100.0, 0.0, 0.0, 0.0],
    [0.0, 100.0, 0.0, 0.0],
    [0.0, 0.0, 100.0, 0.0],
    [0.0, 0.0, 0.0, 100.0],
    [100.0, 100.0, 0.0, 0.0],
    [0.0, 100.0, 100.0, 0.0],
    [100.0, 0.0, 100.0, 0.0],
];

/// The device values of a CMYK target's third table (ArgyllCMS's
/// `DEVICE_COMBINATION_VALUES`, 9 rows), as `targen -d 4` writes them:
/// paper, the CMY combinations, all four inks solid and a 50 % CMY grey.
const DEVICE_COMBINATIONS: [[f64; 4]; 9] = [
    [0.0, 0.0, 0.0, 0.0],
    [100.0, 0.0, 0.0, 0.0],
    [0.0, 100.0, 0.0, 0.0],
    [100.0, 100.0, 0.0, 0.0],
    [0.0, 0.0, 100.0, 0.0],
    [100.0, 0.0, 100.0, 0.0],
    [0.0, 100.0, 100.0, 0.0],
    [100.0, 100.0, 100.0, 100.0],
    [50.0, 50.0, 50.0, 0.0],
];

/// A CMYK target in ArgyllCMS's form, as `targen` writes it and
/// `printtarg` and `fakeread` take it: a CTI1 of `COLOR_REP "CMYK"` with
/// `APPROX_WHITE_POINT`, each row `ID "LOC" C M Y K X Y Z` (inks in
/// percent, the XYZ `expected` of them, D50 with paper white at Y = 100),
/// followed by the density-extreme and device-combination tables.
/// `stamp` is `(originator, created)`.
pub fn cmyk_ti1(
    descriptor: &str,
    (originator, created): (&str, &str),
    patches: &[CmykPatch],
    expected: &ExpectedColour,
) -> String {
    let percent_of = |cmyk: &[f64; 4]| cmyk.map(|v| 100.0 * v);
    let device: Vec<[f64; 4]> = patches.iter().map(|p| percent_of(&p.cmyk)).collect();
    let xyz = expected.xyz_of_percent(&device);
    let white = expected.xyz_of_percent(&[[0.0; 4]])[0];
    let white = format!("{:.6} {:.6} {:.6}", white[0], white[1], white[2]);
    let rows =
        patches.iter().zip(&device).zip(&xyz).map(|((p, d), x)| {
            format!("{} \"{}\" {} {}", p.id, p.location, numbers(d), numbers(x))
        });
    let header = CgatsHeader {
        kind: "CTI1",
        descriptor,
        originator,
        created,
        extra: &[
            ("APPROX_WHITE_POINT", white.as_str()),
            ("COLOR_REP", "CMYK"),
        ],
    };
    let mut out = cgats_document(&header, &CMYK_XYZ_FIELDS, &[], rows);
    for (keyword, values) in [
        ("DENSITY_EXTREME_VALUES", &DENSITY_EXTREMES[..]),
        ("DEVICE_COMBINATION_VALUES", &DEVICE_COMBINATIONS[..]),
    ] {
        let xyz = expected.xyz_of_percent(values);
        let rows = values
            .iter()
            .zip(&xyz)
            .enumerate()
            .map(|(i, (d, x))| format!("{i} {} {}", numbers(d), numbers(x)));
        let count = values.len().to_string();
        let header = CgatsHeader {
            kind: "CTI1",
            descriptor,
            originator,
            created,
            extra: &[(keyword, count.as_str())],
        };
        let mut fields = vec!["INDEX"];
        fields.extend_from_slice(&CMYK_XYZ_FIELDS[2..]);
        out.push_str(&cgats_document(&header, &fields, &[], rows));
    }
    out
}

/// Values to 4 decimals, space-separated.
fn numbers(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| format!("{v:.4}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// True for a patch of levels `(melanin_index, hemoglobin_index)` whose
/// other layer than `layer` (`melanin` or `hemoglobin`) is at its first
/// level: the patches of the per-layer Argyll files.
pub fn on_layer_axis(layer: &str, melanin_index: usize, hemoglobin_index: usize) -> bool {
    if layer == "melanin" {
        hemoglobin_index == 0
    } else {
        melanin_index == 0
    }
}

/// CMYK coverages (0..1) as space-separated percentages.
pub fn percent(cmyk: &[f32; 4]) -> String {
    cmyk.map(|v| format!("{:.4}", 100.0 * v)).join(" ")
}

/// The keywords at the top of a CGATS file.
pub struct CgatsHeader<'a> {
    /// File signature, e.g. `CTI1` (target) or `CTI3` (measurements).
    pub kind: &'a str,
    /// `DESCRIPTOR`.
    pub descriptor: &'a str,
    /// `ORIGINATOR`.
    pub originator: &'a str,
    /// `CREATED`.
    pub created: &'a str,
    /// Further keyword/value pairs.
    pub extra: &'a [(&'a str, &'a str)],
}

/// A whole CGATS document: header, `KEYWORD` declarations of the
/// non-standard `declared` fields, the data format and one line per row
/// (`rows` already formatted, fields space-separated).
pub fn cgats_document(
    header: &CgatsHeader,
    fields: &[&str],
    declared: &[&str],
    rows: impl Iterator<Item = String>,
) -> String {
    let mut out = format!("{}\n\n", header.kind);
    out.push_str(&format!("DESCRIPTOR \"{}\"\n", header.descriptor));
    out.push_str(&format!("ORIGINATOR \"{}\"\n", header.originator));
    out.push_str(&format!("CREATED \"{}\"\n", header.created));
    for (k, v) in header.extra {
        out.push_str(&format!("{k} \"{v}\"\n"));
    }
    for field in declared {
        out.push_str(&format!("KEYWORD \"{field}\"\n"));
    }
    out.push_str(&format!(
        "\nNUMBER_OF_FIELDS {}\nBEGIN_DATA_FORMAT\n{}\nEND_DATA_FORMAT\n\n",
        fields.len(),
        fields.join(" ")
    ));
    let rows: Vec<String> = rows.collect();
    out.push_str(&format!("NUMBER_OF_SETS {}\nBEGIN_DATA\n", rows.len()));
    for r in rows {
        out.push_str(&r);
        out.push('\n');
    }
    out.push_str("END_DATA\n");
    out
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use std::collections::BTreeMap;

    /// A small CGATS reader: header keywords, field names and data rows.
    pub(crate) struct Cgats {
        pub header: BTreeMap<String, String>,
        pub fields: Vec<String>,
        pub rows: Vec<Vec<String>>,
    }

    pub(crate) fn read_cgats(text: &str) -> Cgats {
        let mut header = BTreeMap::new();
        let (mut fields, mut rows) = (Vec::new(), Vec::new());
        let mut lines = text.lines();
        assert!(lines.next().unwrap().starts_with("CTI1"));
        let mut section = "";
        let split = |l: &str| -> Vec<String> {
            let mut out = Vec::new();
            let mut quoted = false;
            let mut cur = String::new();
            for ch in l.chars() {
                match ch {
                    '"' => quoted = !quoted,
                    c if c.is_whitespace() && !quoted => {
                        if !cur.is_empty() {
                            out.push(std::mem::take(&mut cur));
                        }
                    }
                    c => cur.push(c),
                }
            }
            if !cur.is_empty() {
                out.push(cur);
            }
            out
        };
        for line in lines {
            let t = line.trim();
            match (section, t) {
                (_, "") => {}
                (_, "BEGIN_DATA_FORMAT") => section = "format",
                (_, "END_DATA_FORMAT") | (_, "END_DATA") => section = "",
                (_, "BEGIN_DATA") => section = "data",
                ("format", _) => fields.extend(split(t)),
                ("data", _) => rows.push(split(t)),
                _ => {
                    let parts = split(t);
                    if parts[0] != "KEYWORD" {
                        header.insert(parts[0].clone(), parts.get(1).cloned().unwrap_or_default());
                    }
                }
            }
        }
        Cgats {
            header,
            fields,
            rows,
        }
    }

    /// The default 30 × 30 layout with both layers' inks through the
    /// fallback conversion (levels 0 to 0.87 density units).
    fn test_chart() -> (
        Layout,
        Vec<LayerInk>,
        Vec<LayerInk>,
        crate::color::CmykConverter,
    ) {
        use crate::chart::inks::layer_inks;
        use crate::chart::spec::ChartSpec;
        let spec = ChartSpec::default_spec();
        let layout = Layout::new(&spec.layout, 30, 30).unwrap();
        let levels: Vec<f64> = (0..30).map(|i| i as f64 * 0.03).collect();
        let conv = crate::color::CmykConverter::fallback();
        let mel = layer_inks(&levels, [0.4143, 0.357, 0.8372], 0.0, &conv);
        let hem = layer_inks(&levels, [0.2988, 0.6838, 0.6657], 0.0, &conv);
        (layout, mel, hem, conv)
    }

    #[test]
    fn parses_back_with_the_right_counts() {
        let (layout, mel, hem, _) = test_chart();
        let text = write_ti1(&layout, &mel, &hem, "skincal test", "2026-12-12T00:00:00Z");
        let c = read_cgats(&text);
        assert_eq!(c.header["NUMBER_OF_SETS"], "900");
        assert_eq!(c.header["NUMBER_OF_FIELDS"], "12");
        assert_eq!(c.header["ORIGINATOR"], "skincal test");
        assert_eq!(c.fields, FIELDS);
        assert_eq!(c.rows.len(), 900);
        assert!(c.rows.iter().all(|r| r.len() == 12));
        let p = &layout.patches[899];
        let row = &c.rows[899];
        assert_eq!(
            (row[0].as_str(), row[1].as_str()),
            ("900", p.location.as_str())
        );
        let mel_y: f64 = row[4].parse().unwrap();
        assert!((mel_y - 100.0 * mel[29].cmyk[2] as f64).abs() < 1e-3);
    }

    #[test]
    fn a_layer_target_has_argylls_three_tables_and_expected_colours() {
        let (layout, mel, hem, conv) = test_chart();
        let stamp = ("skincal test", "2026-12-12T00:00:00Z");
        let text = write_layer_ti1(&layout, &mel, &hem, "melanin", conv.expected(), stamp);
        assert_eq!(text.matches("CTI1\n").count(), 3, "{text}");
        for key in [
            "APPROX_WHITE_POINT \"96.4",
            "DENSITY_EXTREME_VALUES \"8\"",
            "DEVICE_COMBINATION_VALUES \"9\"",
            "NUMBER_OF_SETS 30\n",
        ] {
            assert!(text.contains(key), "{key}");
        }
        let first = read_cgats(text.split("END_DATA\n").next().unwrap());
        assert_eq!(first.fields, CMYK_XYZ_FIELDS);
        // The first level prints no ink: paper, the white point; darker after.
        let y = |row: &Vec<String>| row[7].parse::<f64>().unwrap();
        let by_id = |id: usize| first.rows.iter().find(|r| r[0] == id.to_string()).unwrap();
        assert!((y(by_id(1)) - 100.0).abs() < 0.5);
        assert!(y(by_id(29 * 30 + 1)) < y(by_id(1)) - 10.0);
    }
}
