//! Sections 1–3: what went in, the chart as measured, and the separation.

use crate::fit::Layer;
use crate::report::html::Cell;
use crate::report::plots::{Arrow, ColouredPoint, Grid, coloured_scatter_with_arrows, heatmaps};
use crate::report::{ReportError, Sources};

use super::{Writer, thumbnail};

fn text_row(what: &str, value: impl Into<String>) -> Vec<Cell> {
    vec![Cell::text(what), Cell::text(value)]
}

fn number_row(what: &str, key: &str, value: f64, digits: usize) -> Vec<Cell> {
    vec![Cell::text(what), Cell::number(key, value, digits)]
}

fn vector(v: [f64; 3]) -> String {
    format!("({:.4}, {:.4}, {:.4})", v[0], v[1], v[2])
}

fn changed_warning(w: &mut Writer, what: &str, unchanged: Option<bool>, path: &std::path::Path) {
    if unchanged == Some(false) {
        w.page.warning(&format!(
            "{what} '{}' has changed since the fit (its SHA-256 differs from the one summary.json records): the figures below may not describe this fit.",
            path.display()
        ));
    }
}

/// The levels a chart printed (`levels`, the manifest's, density units):
/// how many, the lowest and highest, the spacing, and where they came from
/// when the spec took them from a skin photo, through a measured chart's
/// response when it was designed through one (`target --measured-chart`).
fn printed_levels(levels: &[f64], spec: &crate::chart::spec::LevelsSpec) -> String {
    let (lo, hi) = match (levels.first(), levels.last()) {
        (Some(lo), Some(hi)) => (*lo, *hi),
        _ => return "none".into(),
    };
    let from = spec.from_image.as_ref().map_or(String::new(), |f| {
        let through = f.design_response.as_ref().map_or(String::new(), |r| {
            let [gm, gh] = r.own_gains();
            format!(
                ", designed through the measured chart {} (a unit of design measured {gm:.3} melanin, {gh:.3} hemoglobin)",
                r.measurements.path
            )
        });
        format!(
            ", from the skin photo {} (p{} … p{}, widened {} %){through}",
            f.image.display(),
            f.percentiles[0],
            f.percentiles[1],
            100.0 * f.margin
        )
    });
    format!(
        "{} levels, {lo:.3} … {hi:.3} density units, {:?} spacing{from}",
        levels.len(),
        spec.spacing
    )
}

/// 1. Inputs: target, photos, basis, flagged patches.
pub(super) fn inputs(w: &mut Writer, sources: &Sources) {
    let s = &sources.summary;
    w.page.section(
        "inputs",
        "1. Inputs",
        "The chart design, the photos it was read from, the pigment basis and how many patches the fit used.",
    );
    for m in &sources.missing {
        w.page.warning(&format!("Not found: {m}."));
    }
    let mut rows = Vec::new();
    if let Some(t) = &sources.target {
        let m = &t.manifest;
        changed_warning(
            w,
            "The target manifest",
            t.manifest_path.unchanged,
            &t.manifest_path.path,
        );
        rows.push(text_row(
            "target manifest",
            t.manifest_path.path.display().to_string(),
        ));
        for (name, levels) in [
            ("melanin", &m.melanin_levels),
            ("hemoglobin", &m.hemoglobin_levels),
        ] {
            rows.push(text_row(
                &format!("{name} levels"),
                printed_levels(levels, &m.spec.levels),
            ));
        }
        let st = &m.stack.spec;
        let order: Vec<String> = m
            .stack
            .print_order
            .iter()
            .map(|step| format!("{} ×{}", step.layer, step.passes))
            .collect();
        rows.push(text_row(
            "stack",
            format!(
                "n1 = {}, n2 = {}, n3 = {}, white {}; printed bottom-up: {}",
                st.n1,
                st.n2,
                st.n3,
                if st.white { "yes" } else { "no" },
                order.join(" → ")
            ),
        ));
        rows.push(text_row("layer colours", layer_colours(&m.spec.color)));
        rows.push(text_row(
            "ICC profile",
            format!(
                "{} (intent {:?}{})",
                m.profile.description,
                m.profile.intent,
                m.profile
                    .sha256
                    .as_ref()
                    .map(|h| format!(", SHA-256 {}", &h[..12.min(h.len())]))
                    .unwrap_or_default()
            ),
        ));
        rows.push(text_row(
            "chart",
            format!(
                "{} patches, {:.0} × {:.0} mm, plates at {} × {} dpi",
                m.patches.len(),
                m.chart.width_mm,
                m.chart.height_mm,
                m.chart.dpi[0],
                m.chart.dpi[1]
            ),
        ));
    }
    if let Some(ingest) = &s.ingest_inputs {
        for (i, p) in ingest.photos.iter().enumerate() {
            rows.push(text_row(&format!("photo {}", i + 1), p.path.clone()));
        }
        for (what, key) in [("white reference", "white"), ("dark frame", "dark")] {
            if let Some(p) = ingest.inputs.get(key) {
                rows.push(text_row(what, p.path.clone()));
            }
        }
    }
    if let Some(m) = &sources.measurements {
        changed_warning(w, "The measurement table", m.table.unchanged, &m.table.path);
        rows.push(text_row(
            "measurement table",
            m.table.path.display().to_string(),
        ));
    }
    if let Some(b) = &sources.basis {
        rows.push(text_row("melanin vector", vector(b.melanin)));
        rows.push(text_row("hemoglobin vector", vector(b.hemoglobin)));
        rows.push(text_row("origin", vector(b.origin)));
        rows.push(number_row(
            "angle between the vectors, degrees",
            "basis/angle_deg",
            b.angle_deg(),
            2,
        ));
    }
    rows.push(number_row(
        "patches used by the fit",
        "patches_used",
        s.patches_used as f64,
        0,
    ));
    rows.push(number_row(
        "patches excluded",
        "patches_excluded",
        s.excluded.len() as f64,
        0,
    ));
    let ingest = sources
        .measurements
        .as_ref()
        .and_then(|m| m.ingest.as_ref());
    if let Some(ingest) = ingest {
        for (flag, n) in &ingest.flag_counts {
            rows.push(number_row(
                &format!("patches flagged {flag}"),
                &format!("flag/{flag}"),
                *n as f64,
                0,
            ));
        }
    }
    w.page.table("inputs-table", &["input", "value"], &rows);
    if !s.excluded.is_empty() {
        let rows: Vec<Vec<Cell>> = s
            .excluded
            .iter()
            .map(|e| {
                vec![
                    Cell::text(e.id.to_string()),
                    Cell::text(e.reasons.join(", ")),
                ]
            })
            .collect();
        w.page.heading("Excluded patches");
        w.page
            .table("excluded-table", &["patch id", "flags"], &rows);
    }
}

/// 2. The chart: preview, ingest overlay, design vs measured concentrations.
pub(super) fn chart(w: &mut Writer, sources: &Sources) -> Result<(), ReportError> {
    w.page.section(
        "chart",
        "2. The chart",
        "The chart as designed and as photographed (with the patch windows ingest read), and each patch's designed and measured pigment concentration on the 30 × 30 level grid.",
    );
    let mut images = Vec::new();
    if let Some(png) = sources
        .target
        .as_ref()
        .and_then(|t| t.preview_png.as_ref())
        .and_then(|p| thumbnail(p, 420))
    {
        images.push((png, "target preview (preview.png)".to_string()));
    }
    if let Some(png) = sources
        .measurements
        .as_ref()
        .and_then(|m| m.overlay_png.as_ref())
        .and_then(|p| thumbnail(p, 560))
    {
        images.push((
            png,
            "ingest overlay: fiducials and patch windows (overlay.png)".to_string(),
        ));
    }
    if !images.is_empty() {
        let refs: Vec<(&[u8], String)> = images
            .iter()
            .map(|(p, c)| (p.as_slice(), c.clone()))
            .collect();
        w.page.images(&refs);
    }
    let range_rows: Vec<Vec<Cell>> = Layer::BOTH
        .iter()
        .map(|&l| {
            let [lo, hi] = sources.summary.measured_range[&l];
            vec![
                Cell::text(l.name()),
                Cell::number(format!("measured_range/{}/min", l.name()), lo, 4),
                Cell::number(format!("measured_range/{}/max", l.name()), hi, 4),
            ]
        })
        .collect();
    w.page.paragraph(
        "The measured concentration range over the usable patches is where the models are calibrated; a skin photo outside it is clamped.",
    );
    w.page.table(
        "measured-range-table",
        &[
            "pigment",
            "measured min (density)",
            "measured max (density)",
        ],
        &range_rows,
    );
    let Some(m) = &sources.measurements else {
        return Ok(());
    };
    let columns = m
        .patches
        .iter()
        .map(|p| p.melanin_index + 1)
        .max()
        .unwrap_or(0);
    let rows = m
        .patches
        .iter()
        .map(|p| p.hemoglobin_index + 1)
        .max()
        .unwrap_or(0);
    for (k, pigment) in ["melanin", "hemoglobin"].iter().enumerate() {
        let grid = |title: &str, pick: &dyn Fn(&crate::report::sources::MeasuredPatch) -> f64| {
            let mut values = vec![None; columns * rows];
            for p in &m.patches {
                let v = pick(p);
                if v.is_finite() {
                    values[p.hemoglobin_index * columns + p.melanin_index] = Some(v);
                }
            }
            Grid {
                title: title.to_string(),
                columns,
                rows,
                values,
            }
        };
        let design = grid(&format!("design c_{}", &pigment[..1]), &|p| p.design[k]);
        let measured = grid(&format!("measured c_{}", &pigment[..1]), &|p| p.measured[k]);
        let all = design.values.iter().chain(&measured.values).flatten();
        let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
        let svg = heatmaps(
            &format!("{pigment}: designed vs measured concentration"),
            "melanin level index",
            "hemoglobin level index",
            &[design, measured],
            (lo, hi),
            "density units",
        )?;
        w.plot(
            &format!("{pigment}-design-vs-measured"),
            svg,
            &format!(
                "Designed (left) and measured (right) {pigment} concentration of every patch, placed by its level indices; grey = not measured."
            ),
        );
    }
    Ok(())
}

/// 3. Separation: the density-plane scatter with the two pigment vectors.
pub(super) fn separation(w: &mut Writer, sources: &Sources) -> Result<(), ReportError> {
    w.page.section(
        "separation",
        "3. Separation",
        "Every patch's optical density with shading removed (projected along (1, 1, 1) onto the plane of the two pigment vectors), drawn in the patch's own colour, with the melanin and hemoglobin vectors: the classic figure of Tsumura's method.",
    );
    let (Some(m), Some(b)) = (&sources.measurements, &sources.basis) else {
        w.page
            .paragraph("Needs the measurement table and the basis (pass --meas).");
        return Ok(());
    };
    // Orthonormal axes of the pigment plane: e1 along s_m, e2 the part of
    // s_h orthogonal to it. A patch's shading-free density is
    // c_m s_m + c_h s_h (Tsumura et al. 2003), so its coordinates are
    // (c_m + c_h cos θ, c_h sin θ) with θ the angle between the vectors.
    let cos = b
        .melanin
        .iter()
        .zip(&b.hemoglobin)
        .map(|(a, c)| a * c)
        .sum::<f64>();
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    let srgb = |v: f64| {
        let v = v.clamp(0.0, 1.0);
        let e = if v <= 0.003_130_8 {
            12.92 * v
        } else {
            1.055 * v.powf(1.0 / 2.4) - 0.055
        };
        (e * 255.0).round() as u8
    };
    let points: Vec<ColouredPoint> = m
        .patches
        .iter()
        .filter(|p| p.measured.iter().all(|v| v.is_finite()))
        .map(|p| {
            let [cm, ch] = p.measured;
            ColouredPoint {
                x: cm + ch * cos,
                y: ch * sin,
                rgb: p.rgb.map(srgb),
            }
        })
        .collect();
    let length = m
        .patches
        .iter()
        .flat_map(|p| p.measured)
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max)
        .max(0.1);
    let arrows = [
        Arrow {
            label: "melanin s_m".into(),
            tip: (length, 0.0),
        },
        Arrow {
            label: "hemoglobin s_h".into(),
            tip: (length * cos, length * sin),
        },
    ];
    let svg = coloured_scatter_with_arrows(
        "Patches in the pigment plane",
        "along the melanin vector (density units)",
        "orthogonal, in the plane (density units)",
        &points,
        &arrows,
    )?;
    w.plot(
        "density-plane",
        svg,
        &format!(
            "{} patches; angle between the vectors {:.1}°. Patches off the fan spanned by the vectors are where the print's colours leave the two-pigment model.",
            points.len(),
            b.angle_deg()
        ),
    );
    Ok(())
}

/// The design colours' grey balance and the melanin layer's base, as the
/// chart printed them (`chart::inks`), for the inputs table.
fn layer_colours(colour: &crate::chart::spec::ColorSpec) -> String {
    let [gm, gh] = colour.grey_balance;
    let mut text = format!("grey balance melanin {gm:.3}, hemoglobin {gh:.3}");
    let [om, oh] = colour.grey_offset;
    match colour.grey_offset_tint {
        Some(t) => {
            text += &format!(
                "; melanin base: grey offset {om:.3} tinted like the skin's origin ({:.3}, {:.3}, {:.3})",
                t[0], t[1], t[2]
            )
        }
        None if om > 0.0 || oh > 0.0 => {
            text += &format!("; neutral grey offset melanin {om:.3}, hemoglobin {oh:.3}")
        }
        None => {}
    }
    if let Some(limit) = colour.ink_limit_percent {
        text += &format!("; ink limit {limit:.0} % a layer");
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chart::spec::{FromImage, Spacing};

    #[test]
    fn the_levels_row_states_the_printed_levels_not_the_specs_range() {
        let mut spec = crate::chart::ChartSpec::default_spec().levels;
        let linear: Vec<f64> = (0..30).map(|i| 0.9 * i as f64 / 29.0).collect();
        assert_eq!(
            printed_levels(&linear, &spec),
            "30 levels, 0.000 … 0.900 density units, Linear spacing"
        );
        // A chart whose levels came from the skin (the demo's): the spec's
        // 0 … 0.9 stays in the spec, the manifest holds what was printed.
        spec.spacing = Spacing::Skin;
        spec.from_image = Some(FromImage::skin("skin.tiff".into(), None, None, None));
        let skin = [0.012, 0.05, 0.4, 2.159];
        assert_eq!(
            printed_levels(&skin, &spec),
            "4 levels, 0.012 … 2.159 density units, Skin spacing, from the skin photo skin.tiff (p0.5 … p99.9, widened 5 %)"
        );
        // Designed through a measured chart: its table and gains named.
        if let Some(from) = spec.from_image.as_mut() {
            from.design_response = Some(crate::chart::design_response::DesignResponse {
                measurements: crate::io::InputFile {
                    path: "meas-skin-3/measurements.parquet".into(),
                    sha256: "0".repeat(64),
                },
                coefficients: [[0.23, 0.521, -0.058], [0.16, 0.203, 0.08]],
                patches: 36,
                rms: [0.01, 0.006],
            });
        }
        assert!(
            printed_levels(&skin, &spec).ends_with(
                "widened 5 %), designed through the measured chart meas-skin-3/measurements.parquet (a unit of design measured 0.521 melanin, 0.080 hemoglobin)"
            ),
            "{}",
            printed_levels(&skin, &spec)
        );
        assert_eq!(printed_levels(&[], &spec), "none");
    }

    #[test]
    fn the_layer_colours_name_the_balance_and_a_tinted_base() {
        let mut colour = crate::chart::spec::ColorSpec {
            grey_balance: [0.195, 0.269],
            grey_offset: [0.057, 0.0],
            ..Default::default()
        };
        let neutral = layer_colours(&colour);
        assert!(
            neutral.contains("0.195") && neutral.contains("neutral grey offset melanin 0.057"),
            "{neutral}"
        );
        colour.grey_offset = [1.646, 0.0];
        colour.grey_offset_tint = Some([0.815, 1.022, 1.163]);
        colour.ink_limit_percent = Some(300.0);
        let tinted = layer_colours(&colour);
        assert!(
            tinted.contains("tinted like the skin's origin (0.815, 1.022, 1.163)"),
            "{tinted}"
        );
        assert!(tinted.contains("ink limit 300 %"), "{tinted}");
    }
}
