//! The section of one `skincal compare` run (`--comparison comparison.json`):
//! a printed job against its original — what was printed, how the photo
//! was registered, the closed-loop figures and the images beside the file.

use crate::report::html::Cell;
use crate::report::{ReportError, Sources};

use super::closing::{appearance_row, delta_e_colour_bar, gamut_floor_row, mockup_rows};
use super::{Writer, thumbnail};

/// The id of the comparison section.
pub const COMPARISON_SECTION: &str = "comparison";

/// The `--comparison` section, when one was given.
pub(super) fn comparison(w: &mut Writer, sources: &Sources) -> Result<(), ReportError> {
    let Some(c) = &sources.comparison else {
        return Ok(());
    };
    let f = &c.file;
    w.page.section(
        COMPARISON_SECTION,
        "9. A printed job against its original",
        &format!(
            "`skincal compare` of a photo of the job printed with {} ({}) against {}: the job found by its own registration marks, the photographed image mapped into the original's pixel grid and separated with the job's basis. Colour: {}.",
            f.print.calibration, f.print.method, f.against, f.colour
        ),
    );
    let r = &f.registration;
    let mut rows = vec![
        vec![
            Cell::text("comparison"),
            Cell::text(c.path.display().to_string()),
        ],
        vec![Cell::text("created"), Cell::text(f.created.clone())],
        vec![
            Cell::text("printed image, mm (x, y, width, height)"),
            Cell::text(format!(
                "{:.1}, {:.1}, {:.1} × {:.1}",
                f.print.image_mm.x_mm,
                f.print.image_mm.y_mm,
                f.print.image_mm.width_mm,
                f.print.image_mm.height_mm
            )),
        ],
        vec![
            Cell::text("registration marks found"),
            Cell::number("comparison/marks", r.residuals_px.len() as f64, 0),
        ],
        vec![
            Cell::text("largest mark residual, px"),
            Cell::number("comparison/max_residual_px", r.max_residual_px, 2),
        ],
    ];
    for (role, input) in &f.inputs {
        rows.push(vec![
            Cell::text(format!("input: {role}")),
            Cell::text(format!(
                "{} (SHA-256 {}…)",
                input.path,
                &input.sha256[..12.min(input.sha256.len())]
            )),
        ]);
    }
    w.page.table("comparison-inputs", &["", "value"], &rows);
    w.page.table(
        "comparison-table",
        &["print", "pigment maps", "melanin", "hemoglobin"],
        &mockup_rows("the print", "comparison_file", &f.comparison),
    );
    let rows: Vec<Vec<Cell>> = appearance_row("the print", "comparison_file", &f.comparison)
        .into_iter()
        .chain(gamut_floor_row("comparison_file", &f.comparison))
        .collect();
    if !rows.is_empty() {
        w.page.table(
            "comparison-appearance",
            &["print", "S-CIELAB CIEDE2000 mean", "p95", "max"],
            &rows,
        );
    }
    let dir = c.path.parent().unwrap_or(std::path::Path::new("."));
    let wanted = [
        ("original.png", "original, without its shading"),
        (
            "print.png",
            "the print, as photographed, in the original's geometry",
        ),
        (
            "print-delta-e00.png",
            "its S-CIELAB CIEDE2000 (colour bar below; grey: outside the compared interior)",
        ),
    ];
    let images: Vec<(Vec<u8>, String)> = wanted
        .iter()
        .filter_map(|(file, caption)| Some((thumbnail(&dir.join(file), 480)?, caption.to_string())))
        .collect();
    if images.len() < wanted.len() {
        w.page.warning(&format!(
            "Some of original.png, print.png, print-delta-e00.png were not found beside '{}'.",
            c.path.display()
        ));
    }
    let refs: Vec<(&[u8], String)> = images
        .iter()
        .map(|(p, s)| (p.as_slice(), s.clone()))
        .collect();
    w.page.images(&refs);
    let floor = (f.comparison.gamut_floor.is_some())
        .then(|| thumbnail(&dir.join("gamut-floor-delta-e00.png"), 480))
        .flatten();
    if let Some(png) = floor {
        w.page.images(&[(
            png.as_slice(),
            "the gamut floor's S-CIELAB CIEDE2000: how near the colours the calibration's chart printed come to the original".to_string(),
        )]);
    }
    delta_e_colour_bar(w);
    Ok(())
}
