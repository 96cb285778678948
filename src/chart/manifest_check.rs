//! What a manifest must satisfy before anything prints, photographs or
//! reads a chart from it: sizes and resolutions that a printer bed can
//! hold, clear-layer counts in the range `render --clear` accepts, inks in
//! 0..1, level indices that exist, unique patch ids, patches on the chart.
//! A hand-edited or corrupted manifest is refused here, with the field
//! named, instead of panicking or running forever later.

use super::manifest::{Manifest, OriginalPhoto};
use super::spec::StackSpec;

/// Largest chart side accepted, mm (any printer bed is smaller).
pub const MAX_SIDE_MM: f64 = 10_000.0;
pub use super::spec::MAX_DPI;
/// Largest plate accepted, dots (the render's cap).
pub const MAX_DOTS: usize = 400_000_000;
/// Largest box-filter radius on a white-reference photo, pixels: the
/// bound of `--white-smooth` and of a render job's
/// `render.original.white_smooth_px` alike (re-exported as
/// `capture::photo_set::MAX_WHITE_SMOOTH_PX`). The filter's work and
/// buffers grow with the radius; a flat field needs a few pixels.
pub const MAX_WHITE_SMOOTH_PX: usize = 100;

/// The first problem of `m`, naming the field.
pub fn check_manifest(m: &Manifest) -> Result<(), String> {
    let c = &m.chart;
    for (name, v) in [
        ("chart.width_mm", c.width_mm),
        ("chart.height_mm", c.height_mm),
    ] {
        if !(v.is_finite() && v > 0.0 && v <= MAX_SIDE_MM) {
            return Err(format!(
                "{name} is {v}: it must be a length in (0, {MAX_SIDE_MM}] mm"
            ));
        }
    }
    if c.dpi.iter().any(|&d| d == 0 || d > MAX_DPI) {
        return Err(format!(
            "chart.dpi is {:?}: each resolution must be 1..={MAX_DPI} dpi",
            c.dpi
        ));
    }
    if c.width_px == 0 || c.height_px == 0 || c.width_px.saturating_mul(c.height_px) > MAX_DOTS {
        return Err(format!(
            "chart.width_px x height_px is {} x {}: the plates must have 1..={MAX_DOTS} dots",
            c.width_px, c.height_px
        ));
    }
    m.spec.layout.check().map_err(|e| format!("spec.{e}"))?;
    check_stack("spec.stack", &m.spec.stack)?;
    m.spec.halftone.check().map_err(|e| format!("spec.{e}"))?;
    m.spec.color.check_grey().map_err(|e| format!("spec.{e}"))?;
    check_stack("stack.spec", &m.stack.spec)?;
    check_print_order(m)?;
    for (key, file) in &m.files {
        check_file_name(&format!("files.{}", clip(key)), file)?;
    }
    m.basis.validate().map_err(|e| format!("basis: {e}"))?;
    for (name, levels) in [
        ("melanin_levels", &m.melanin_levels),
        ("hemoglobin_levels", &m.hemoglobin_levels),
    ] {
        if levels.iter().any(|v| !v.is_finite()) {
            return Err(format!("{name} holds a value that is not a finite number"));
        }
    }
    let on_chart = |x: f64, y: f64, size: f64| {
        [x, y, size].iter().all(|v| v.is_finite())
            && size > 0.0
            && x >= 0.0
            && y >= 0.0
            && x + size <= c.width_mm + 1e-6
            && y + size <= c.height_mm + 1e-6
    };
    for f in &m.fiducials {
        if !on_chart(f.x_mm, f.y_mm, f.size_mm) {
            return Err(format!(
                "fiducial {:?} lies outside the chart",
                clip(&f.name)
            ));
        }
    }
    if let Some(mark) = &m.identity {
        mark.check(c.width_mm, c.height_mm)?;
    }
    if let Some(p) = m.render.as_ref().and_then(|r| r.image_mm) {
        let inside = [p.x_mm, p.y_mm, p.width_mm, p.height_mm]
            .iter()
            .all(|v| v.is_finite())
            && p.x_mm >= 0.0
            && p.y_mm >= 0.0
            && p.width_mm > 0.0
            && p.height_mm > 0.0
            && p.x_mm + p.width_mm <= c.width_mm + 1e-6
            && p.y_mm + p.height_mm <= c.height_mm + 1e-6;
        if !inside {
            return Err("render.image_mm is not a rectangle inside the chart".into());
        }
    }
    if let Some(r) = m.render.as_ref().and_then(|r| r.reachable.as_ref()) {
        r.check().map_err(|e| format!("render.reachable: {e}"))?;
    }
    if let Some(o) = m.render.as_ref().and_then(|r| r.original.as_ref()) {
        check_original(o)?;
    }
    // A chart is read patch by patch; a render job (`render` set) has none.
    if m.render.is_none() && (m.patches.is_empty() || m.fiducials.is_empty()) {
        return Err(format!(
            "a chart manifest needs patches and fiducials, this one has {} and {}",
            m.patches.len(),
            m.fiducials.len()
        ));
    }
    let mut ids = std::collections::HashSet::new();
    for p in &m.patches {
        if !ids.insert(p.id) {
            return Err(format!("patch id {} appears more than once", p.id));
        }
        if p.melanin_index >= m.melanin_levels.len()
            || p.hemoglobin_index >= m.hemoglobin_levels.len()
        {
            return Err(format!(
                "patch {}: level indices ({}, {}) but the manifest has {} melanin and {} hemoglobin levels",
                p.id,
                p.melanin_index,
                p.hemoglobin_index,
                m.melanin_levels.len(),
                m.hemoglobin_levels.len()
            ));
        }
        for (layer, ink) in [("melanin", &p.melanin), ("hemoglobin", &p.hemoglobin)] {
            if ink
                .cmyk
                .iter()
                .any(|v| !(v.is_finite() && (0.0..=1.0).contains(v)))
            {
                return Err(format!(
                    "patch {}: {layer} CMYK {:?} must be coverages in 0..1",
                    p.id, ink.cmyk
                ));
            }
        }
        if (p.size_mm - m.spec.layout.patch_mm).abs() > 1e-9 * m.spec.layout.patch_mm {
            return Err(format!(
                "patch {}: size_mm {} differs from spec.layout.patch_mm {}",
                p.id, p.size_mm, m.spec.layout.patch_mm
            ));
        }
        if !on_chart(p.x_mm, p.y_mm, p.size_mm) {
            return Err(format!("patch {} lies outside the chart", p.id));
        }
    }
    Ok(())
}

/// How a render job's original is to be read: every number in the range
/// the flag that set it (`render --white-smooth`, `--white-reflectance`,
/// `--saturation`, `--white-level`, `--roi`) accepts.
fn check_original(o: &OriginalPhoto) -> Result<(), String> {
    if o.white_smooth_px > MAX_WHITE_SMOOTH_PX {
        return Err(format!(
            "render.original.white_smooth_px is {}: it must be 0..={MAX_WHITE_SMOOTH_PX} pixels (the range of --white-smooth)",
            o.white_smooth_px
        ));
    }
    let fraction = |v: f32| v.is_finite() && v > 0.0 && v <= 1.0;
    for (name, v) in [
        ("white_reflectance", o.white_reflectance),
        ("saturation", o.saturation),
    ] {
        if !fraction(v) {
            return Err(format!(
                "render.original.{name} is {v}: it must be a fraction in (0, 1]"
            ));
        }
    }
    if let Some(level) = o.white_level
        && !level.iter().all(|&l| fraction(l))
    {
        return Err(format!(
            "render.original.white_level is {level:?}: each must be a fraction of full scale in (0, 1]"
        ));
    }
    if let Some([x, y, w, h]) = o.roi
        && (w == 0 || h == 0 || x.checked_add(w).is_none() || y.checked_add(h).is_none())
    {
        return Err(format!(
            "render.original.roi is {:?}: expected X, Y, W, H pixels with W and H at least 1",
            [x, y, w, h]
        ));
    }
    Ok(())
}

fn check_stack(name: &str, s: &StackSpec) -> Result<(), String> {
    s.check().map_err(|m| format!("{name}: {m}"))
}

/// Every step a known layer printed 1..=MAX_CLEAR_LAYERS times, its plates
/// inside the chart's directory, and a white step when the stack has white.
fn check_print_order(m: &Manifest) -> Result<(), String> {
    const LAYERS: [&str; 4] = ["white", "clear", "hemoglobin", "melanin"];
    let max = super::spec::MAX_CLEAR_LAYERS;
    for (i, step) in m.stack.print_order.iter().enumerate() {
        let at = format!("stack.print_order[{i}]");
        if !LAYERS.contains(&step.layer.as_str()) {
            return Err(format!(
                "{at}.layer is '{}', expected one of {}",
                clip(&step.layer),
                LAYERS.join(", ")
            ));
        }
        if !(1..=max).contains(&step.passes) {
            return Err(format!(
                "{at}.passes is {}, expected 1..={max}",
                step.passes
            ));
        }
        for plate in step.plates.iter().chain(&step.contone) {
            check_file_name(&format!("{at}.plates"), plate)?;
        }
    }
    let has_white = m.stack.print_order.iter().any(|s| s.layer == "white");
    if m.stack.spec.white && !has_white {
        return Err("stack.print_order has no white layer, but stack.spec.white is true".into());
    }
    Ok(())
}

/// A file named by a manifest must lie inside the manifest's directory: a
/// relative path without `..`, a root or a drive.
fn check_file_name(field: &str, name: &str) -> Result<(), String> {
    use std::path::Component;
    let path = std::path::Path::new(name);
    let inside = !name.is_empty()
        && path
            .components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir));
    if !inside {
        return Err(format!(
            "{field}: '{}' is not a file inside the chart's directory (absolute paths and '..' are refused)",
            clip(name)
        ));
    }
    Ok(())
}

fn clip(s: &str) -> String {
    crate::format::clip_to(s, 60)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chart::{ChartLevels, ChartSpec, build_chart};
    use crate::color::CmykConverter;
    use crate::pigment::PigmentBasis;

    fn manifest() -> Manifest {
        let mut spec = ChartSpec::default_spec();
        spec.layout.dpi = [36, 60];
        let basis = PigmentBasis::new([0.3, 0.5, 0.8], [0.3, 0.9, 0.5], [0.1, 0.2, 0.3]).unwrap();
        build_chart(
            &spec,
            &ChartLevels::from_spec(&spec),
            &basis,
            &CmykConverter::fallback(),
            &[],
        )
        .unwrap()
        .manifest
    }

    #[test]
    fn a_built_chart_passes_and_each_corruption_is_named() {
        let good = manifest();
        assert_eq!(check_manifest(&good), Ok(()));
        let fails = |f: &dyn Fn(&mut Manifest), hint: &str| {
            let mut m = good.clone();
            f(&mut m);
            let e = check_manifest(&m).unwrap_err();
            assert!(e.contains(hint), "expected {hint:?} in {e:?}");
        };
        fails(&|m| m.chart.width_mm = -55.0, "chart.width_mm");
        fails(&|m| m.chart.height_mm = 1e308, "chart.height_mm");
        fails(&|m| m.chart.dpi = [0, 1200], "chart.dpi");
        fails(&|m| m.spec.stack.n2 = 4_000_000_000, "spec.stack");
        fails(&|m| m.stack.spec.n3 = 51, "stack.spec");
        fails(
            &|m| m.patches[3].melanin.cmyk[0] = 3.0,
            "patch 4: melanin CMYK",
        );
        fails(&|m| m.patches[0].hemoglobin_index = 65536, "level indices");
        fails(
            &|m| m.patches[1].id = m.patches[0].id,
            "appears more than once",
        );
        fails(&|m| m.patches[2].x_mm = 1e6, "outside the chart");
        fails(&|m| m.fiducials[0].size_mm = f64::NAN, "fiducial");
        fails(&|m| m.spec.halftone.threshold_noise = 0.9, "spec.halftone");
        fails(&|m| m.spec.color.grey_balance = [-1.2, 0.1], "grey_balance");
        fails(&|m| m.spec.color.grey_offset = [0.0, -0.1], "grey_offset");
    }

    /// A render job's original: each number within its flag's range.
    #[test]
    fn a_render_jobs_original_is_bounded_like_its_flags() {
        use crate::chart::manifest::{OriginalPhoto, RenderInfo};
        let mut job = manifest();
        let original = OriginalPhoto {
            photo: crate::io::InputFile {
                path: "skin.tiff".into(),
                sha256: "0".into(),
            },
            white: None,
            dark: None,
            white_level: Some([1.0; 3]),
            transfer: "linear".into(),
            white_smooth_px: MAX_WHITE_SMOOTH_PX,
            white_reflectance: 1.0,
            saturation: 0.999,
            roi: Some([0, 0, 10, 10]),
        };
        job.render = Some(RenderInfo {
            calibration: "cal@1".into(),
            calibration_checksum: "0".into(),
            method: "regression".into(),
            source: "skin.tiff".into(),
            source_px: [10, 10],
            dots: 100,
            masked_dots: 0,
            clamped_dots: 0,
            image_mm: None,
            original: Some(original),
            reachable: None,
        });
        assert_eq!(check_manifest(&job), Ok(()));
        let fails = |f: &dyn Fn(&mut OriginalPhoto), hint: &str| {
            let mut m = job.clone();
            f(m.render.as_mut().unwrap().original.as_mut().unwrap());
            let e = check_manifest(&m).unwrap_err();
            assert!(e.contains(hint), "expected {hint:?} in {e:?}");
        };
        fails(
            &|o| o.white_smooth_px = MAX_WHITE_SMOOTH_PX + 1,
            "render.original.white_smooth_px",
        );
        fails(
            &|o| o.white_smooth_px = 1_000_000_000,
            "render.original.white_smooth_px",
        );
        fails(&|o| o.white_reflectance = 0.0, "white_reflectance");
        fails(&|o| o.saturation = f32::NAN, "saturation");
        fails(&|o| o.white_level = Some([1.0, 2.0, 1.0]), "white_level");
        fails(
            &|o| o.roi = Some([usize::MAX, 0, 2, 2]),
            "render.original.roi",
        );
        fails(&|o| o.roi = Some([0, 0, 0, 2]), "render.original.roi");
    }
}
