//! The closed loop's pictures for people: the original without its
//! shading, the photographed print in the original's geometry, and the
//! S-CIELAB ΔE00 map in a perceptual colour map (viridis) with a colour
//! bar.

use base64::Engine;
use plotters::style::colors::colormaps::{ColorMap, ViridisRGB};

use crate::capture::image_file::encode_srgb_preview_png;

use super::photo::{ClosedLoopError, ComparedPrint, Original};

/// ΔE00 at the top of the maps' colour scale.
pub const DELTA_E_SCALE_MAX: f64 = 10.0;

/// sRGB of the pixels a ΔE00 map leaves out (the rim within the filter's
/// support, masked pixels): light grey, which viridis never shows.
const OUTSIDE_INTERIOR: [u8; 3] = [200, 200, 200];

/// Viridis sRGB of `delta_e` on `0..=DELTA_E_SCALE_MAX`; grey when not finite.
fn delta_e_colour(delta_e: f32) -> [u8; 3] {
    if !delta_e.is_finite() {
        return OUTSIDE_INTERIOR;
    }
    let c = ViridisRGB.get_color((delta_e as f64 / DELTA_E_SCALE_MAX).clamp(0.0, 1.0) as f32);
    [c.0, c.1, c.2]
}

/// `n` (≥ 2) evenly spaced colours of the ΔE00 maps' scale, from 0 to
/// [`DELTA_E_SCALE_MAX`]: the stops of its colour bar.
pub fn delta_e_scale(n: usize) -> Vec<[u8; 3]> {
    let n = n.max(2);
    (0..n)
        .map(|i| delta_e_colour((DELTA_E_SCALE_MAX * i as f64 / (n - 1) as f64) as f32))
        .collect()
}

/// A `width × height` ΔE00 map as a PNG in viridis (0 dark purple,
/// [`DELTA_E_SCALE_MAX`] and more yellow, grey outside the interior).
pub fn delta_e_png(
    delta_e: &[f32],
    width: usize,
    height: usize,
) -> Result<Vec<u8>, ClosedLoopError> {
    let bytes: Vec<u8> = delta_e.iter().flat_map(|&d| delta_e_colour(d)).collect();
    let image = image::RgbImage::from_raw(width as u32, height as u32, bytes)
        .ok_or_else(|| ClosedLoopError::Encode("ΔE map size does not match its pixels".into()))?;
    let mut out = std::io::Cursor::new(Vec::new());
    image
        .write_to(&mut out, image::ImageFormat::Png)
        .map_err(|e| ClosedLoopError::Encode(e.to_string()))?;
    Ok(out.into_inner())
}

/// An SVG of the ΔE00 map (its PNG embedded) with a labelled colour bar,
/// for a browser: the map at its pixel size, the bar to its right with
/// ticks every 2 ΔE00, the grey of the left-out pixels explained below.
pub fn delta_e_svg(map_png: &[u8], width: usize, height: usize, title: &str) -> String {
    let (bar_x, bar_w, top) = (width + 24, 20, 40);
    let bar_h = height.max(120);
    let steps = 64;
    let mut bar = String::new();
    for i in 0..steps {
        // Top of the bar = the scale's maximum.
        let v = DELTA_E_SCALE_MAX * (steps - 1 - i) as f64 / (steps - 1) as f64;
        let [r, g, b] = delta_e_colour(v as f32);
        let y0 = top + i * bar_h / steps;
        let y1 = top + (i + 1) * bar_h / steps;
        bar.push_str(&format!(
            r#"<rect x="{bar_x}" y="{y0}" width="{bar_w}" height="{}" fill="rgb({r},{g},{b})"/>"#,
            y1 - y0
        ));
    }
    let mut ticks = String::new();
    for t in (0..=DELTA_E_SCALE_MAX as usize).step_by(2) {
        let y = top as f64 + bar_h as f64 * (1.0 - t as f64 / DELTA_E_SCALE_MAX);
        let label = if t == DELTA_E_SCALE_MAX as usize {
            format!("≥ {t}")
        } else {
            t.to_string()
        };
        ticks.push_str(&format!(
            r#"<line x1="{}" y1="{y:.1}" x2="{}" y2="{y:.1}" stroke="black"/><text x="{}" y="{:.1}" font-size="13">{label}</text>"#,
            bar_x + bar_w,
            bar_x + bar_w + 5,
            bar_x + bar_w + 8,
            y + 4.5
        ));
    }
    let data = base64::engine::general_purpose::STANDARD.encode(map_png);
    let total_w = bar_x + bar_w + 60;
    let total_h = top + bar_h.max(height) + 36;
    let [gr, gg, gb] = OUTSIDE_INTERIOR;
    format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{total_w}" height="{total_h}" font-family="sans-serif">
<title>{title}</title>
<text x="0" y="22" font-size="15">{title}</text>
<image x="0" y="{top}" width="{width}" height="{height}" href="data:image/png;base64,{data}"/>
{bar}{ticks}<text x="{bar_x}" y="{}" font-size="13">ΔE00</text>
<rect x="0" y="{}" width="14" height="14" fill="rgb({gr},{gg},{gb})"/><text x="20" y="{}" font-size="13">not compared (the rim within the S-CIELAB filter's support, masked pixels)</text>
</svg>
"#,
        top - 14,
        top + bar_h.max(height) + 12,
        top + bar_h.max(height) + 24,
    )
}

/// Side-by-side images for people, as `(file name, bytes)`:
/// `original.png` (the original without its shading, what the print is
/// compared with), `{name}.png` (the photographed print in the original's
/// geometry), `{name}-delta-e00.png` (S-CIELAB CIEDE2000 in viridis, see
/// [`delta_e_png`]) and `{name}-delta-e00.svg` (the same with a colour bar);
/// where the comparison holds the gamut floor, `gamut-floor-delta-e00.png`
/// and `.svg` too (the floor's map on the same scale).
pub fn side_by_side_images(
    original: &Original,
    compared: &ComparedPrint,
    name: &str,
) -> Result<Vec<(String, Vec<u8>)>, ClosedLoopError> {
    let (w, h) = (original.maps.width, original.maps.height);
    let png = |rgb: &[[f32; 3]]| {
        encode_srgb_preview_png(w, h, rgb).map_err(|e| ClosedLoopError::Encode(e.to_string()))
    };
    let delta = delta_e_png(&compared.delta_e00, w, h)?;
    let svg = delta_e_svg(
        &delta,
        w,
        h,
        &format!("{name}: S-CIELAB CIEDE2000 against the original without its shading"),
    );
    let mut images = vec![
        ("original.png".to_string(), png(&original.flat_reflectance)?),
        (format!("{name}.png"), png(&compared.warped)?),
        (format!("{name}-delta-e00.png"), delta),
        (format!("{name}-delta-e00.svg"), svg.into_bytes()),
    ];
    if let Some(floor) = &compared.gamut_floor_delta_e00 {
        let delta = delta_e_png(floor, w, h)?;
        let svg = delta_e_svg(
            &delta,
            w,
            h,
            "gamut floor: S-CIELAB CIEDE2000 of the nearest colours the calibration's chart printed",
        );
        images.push(("gamut-floor-delta-e00.png".to_string(), delta));
        images.push(("gamut-floor-delta-e00.svg".to_string(), svg.into_bytes()));
    }
    Ok(images)
}
