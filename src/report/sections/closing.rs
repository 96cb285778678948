//! Section 7 (the calibration) and the closed-loop verification.

use crate::closed_loop::MockupComparison;
use crate::report::html::Cell;
use crate::report::{ReportError, Sources};

use super::{Writer, thumbnail};

/// 7. Calibration: the selected method and, with `--calibration`, the published file.
pub(super) fn calibration(w: &mut Writer, sources: &Sources) {
    let s = &sources.summary;
    w.page.section(
        "calibration",
        "7. Calibration",
        "The method a calibration built from this fit predicts with, and the published calibration when one is named.",
    );
    let mut rows = vec![vec![
        Cell::text("best method of this fit (what `skincal publish` selects by default)"),
        Cell::text(s.best.to_string()),
    ]];
    match &sources.calibration {
        Some((c, source)) => {
            rows.extend([
                vec![Cell::text("calibration"), Cell::text(source.clone())],
                vec![Cell::text("name"), Cell::text(c.calibration.clone())],
                vec![
                    Cell::text("version"),
                    Cell::number("calibration/version", c.version as f64, 0),
                ],
                vec![
                    Cell::text("selected method"),
                    Cell::text(c.selected_method.to_string()),
                ],
                vec![Cell::text("created"), Cell::text(c.created.clone())],
                vec![
                    Cell::text("printer / ink set / clear ink"),
                    Cell::text(format!(
                        "{} / {} / {}",
                        c.device.printer, c.device.ink_set, c.device.clear_ink
                    )),
                ],
                vec![
                    Cell::text("calibrated range c_m"),
                    Cell::text(format!("{:.4} … {:.4}", c.range.c_m[0], c.range.c_m[1])),
                ],
                vec![
                    Cell::text("calibrated range c_h"),
                    Cell::text(format!("{:.4} … {:.4}", c.range.c_h[0], c.range.c_h[1])),
                ],
                vec![
                    Cell::text("out of range"),
                    Cell::text(c.out_of_range.clone()),
                ],
                vec![
                    Cell::text("checksum (SHA-256)"),
                    Cell::text(c.checksum.clone()),
                ],
            ]);
            if let Some(n) = &c.note {
                rows.push(vec![Cell::text("note"), Cell::text(n.clone())]);
            }
        }
        None => rows.push(vec![
            Cell::text("published calibration"),
            Cell::text("none named (pass --calibration NAME[@V] --registry DIR, or a file)"),
        ]),
    }
    w.page.table("calibration-table", &["", "value"], &rows);
}

/// The closed loop: both mockups against the original, figures and images.
pub(super) fn closed_loop(w: &mut Writer, sources: &Sources) -> Result<(), ReportError> {
    let Some(cl) = &sources.closed_loop else {
        return Ok(());
    };
    let f = &cl.file;
    w.page.section(
        crate::report::CLOSED_LOOP_SECTION,
        "8. Closed loop",
        &format!(
            "The skin photo rendered with the calibration ({}) and printed {:.0} mm wide, photographed, found by its registration marks and separated again: its melanin and hemoglobin maps against the original's (the rim where the print's averaging box reaches past the image left out), and its appearance against the original without its shading ({}). Beside it, the conventional single-layer print (the photo's sRGB through a printing ICC profile into one CMYK layer, as the paper's Japan Color 2011 Coated; the demo uses the virtual printer's vendor profile, perceptual), the metric's floor where the file has one: the mockup's photo against a second photo of the same print, what the figures read for a perfect print, and the gamut floor where the file has one: each skin pixel replaced by the nearest colour the calibration's chart printed (as measured) and judged by the same metric, what a perfect calibration of that chart would reach.",
            f.calibration,
            f.mockup_width_mm,
            f.comparison
                .appearance
                .as_ref()
                .and_then(|a| a.method.clone())
                .unwrap_or_else(|| "S-CIELAB CIEDE2000 for the viewing distance in the file".into())
        ),
    );
    let mut prints = vec![
        ("calibrated two-layer mockup", "comparison", &f.comparison),
        (
            "conventional single-layer print",
            "conventional",
            &f.conventional,
        ),
    ];
    if let Some(floor) = &f.floor {
        prints.push((
            "floor: the mockup against a second photo of itself",
            "floor",
            floor,
        ));
    }
    let rows: Vec<Vec<Cell>> = prints
        .iter()
        .flat_map(|(name, key, m)| mockup_rows(name, key, m))
        .collect();
    w.page.table(
        "closed-loop-table",
        &["print", "pigment maps", "melanin", "hemoglobin"],
        &rows,
    );
    let mut rows: Vec<Vec<Cell>> = prints
        .iter()
        .filter_map(|(name, key, m)| appearance_row(name, key, m))
        .collect();
    rows.extend(gamut_floor_row("comparison", &f.comparison));
    w.page.table(
        "appearance-table",
        &["print", "S-CIELAB CIEDE2000 mean", "p95", "max"],
        &rows,
    );
    let img = |name: &str| thumbnail(&cl.images.join(name), 480);
    let mut rows = vec![
        [
            ("original.png", "original skin photo, without its shading"),
            ("mockup.png", "calibrated mockup, as photographed"),
            (
                "mockup-delta-e00.png",
                "its S-CIELAB CIEDE2000 (colour bar below; grey: outside the compared interior)",
            ),
        ],
        [
            ("original.png", "original skin photo, without its shading"),
            ("conventional.png", "conventional print, as photographed"),
            (
                "conventional-delta-e00.png",
                "its S-CIELAB CIEDE2000 (colour bar below; grey: outside the compared interior)",
            ),
        ],
    ];
    if f.comparison.gamut_floor.is_some() {
        rows.push([
            ("original.png", "original skin photo, without its shading"),
            ("mockup.png", "calibrated mockup, as photographed"),
            (
                "mockup-gamut-floor-delta-e00.png",
                "the gamut floor's S-CIELAB CIEDE2000: how near the chart's colours come to the skin",
            ),
        ]);
    }
    for row in rows {
        let images: Vec<(Vec<u8>, String)> = row
            .iter()
            .filter_map(|(file, caption)| Some((img(file)?, caption.to_string())))
            .collect();
        if images.len() < row.len() {
            w.page.warning(&format!(
                "Some side-by-side images were not found in '{}'.",
                cl.images.display()
            ));
        }
        let refs: Vec<(&[u8], String)> = images
            .iter()
            .map(|(p, c)| (p.as_slice(), c.clone()))
            .collect();
        w.page.images(&refs);
        delta_e_colour_bar(w);
    }
    Ok(())
}

/// The colour bar of the ΔE00 maps' PNGs, under the row that shows one.
pub(super) fn delta_e_colour_bar(w: &mut Writer) {
    use crate::closed_loop::images::{DELTA_E_SCALE_MAX, delta_e_scale};
    let ticks: Vec<(String, f64)> = (0..=5)
        .map(|i| {
            let v = DELTA_E_SCALE_MAX * i as f64 / 5.0;
            let text = if i == 5 {
                format!("≥ {v}")
            } else {
                format!("{v}")
            };
            (text, v)
        })
        .collect();
    w.page.colour_bar(
        &delta_e_scale(11),
        (0.0, DELTA_E_SCALE_MAX),
        &ticks,
        "S-CIELAB CIEDE2000 (viridis)",
    );
}

/// A print's appearance figures as a table row (`None` without an interior).
pub(super) fn appearance_row(name: &str, key: &str, m: &MockupComparison) -> Option<Vec<Cell>> {
    let a = m.appearance.as_ref()?;
    let k = |what: &str| format!("closed_loop/{key}/appearance/{what}");
    Some(vec![
        Cell::text(name),
        Cell::number(k("mean"), a.mean, 2),
        Cell::number(k("p95"), a.p95, 2),
        Cell::number(k("max"), a.max, 2),
    ])
}

/// A comparison's gamut floor as a row of the appearance table (`None`
/// where it has none).
pub(super) fn gamut_floor_row(key: &str, m: &MockupComparison) -> Option<Vec<Cell>> {
    let g = m.gamut_floor.as_ref()?;
    let k = |what: &str| format!("closed_loop/{key}/gamut_floor/{what}");
    Some(vec![
        Cell::text(format!(
            "gamut floor: the skin against the nearest colours its chart printed ({:.1} % of the pixels beyond {:.1})",
            100.0 * g.share_beyond,
            g.beyond_delta_e00
        )),
        Cell::number(k("mean"), g.mean, 2),
        Cell::number(k("p95"), g.p95, 2),
        Cell::text("—"),
    ])
}

/// A print's map figures as table rows.
pub(super) fn mockup_rows(name: &str, key: &str, m: &MockupComparison) -> Vec<Vec<Cell>> {
    let pair = |what: &str,
                label: &str,
                digits: usize,
                pick: &dyn Fn(&crate::closed_loop::MapAgreement) -> f64| {
        vec![
            Cell::text(name),
            Cell::text(label),
            Cell::number(
                format!("closed_loop/{key}/melanin/{what}"),
                pick(&m.maps.melanin),
                digits,
            ),
            Cell::number(
                format!("closed_loop/{key}/hemoglobin/{what}"),
                pick(&m.maps.hemoglobin),
                digits,
            ),
        ]
    };
    vec![
        pair(
            "rmse_percent_of_range",
            "map RMSE, % of the original's range",
            1,
            &|a| a.rmse_percent_of_range,
        ),
        pair(
            "mean_difference",
            "mean offset (mockup − original), density",
            3,
            &|a| a.mean_difference,
        ),
        pair("correlation", "correlation r", 3, &|a| a.correlation),
    ]
}
