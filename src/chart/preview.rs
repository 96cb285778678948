//! `preview.png`: the chart as it should look, small and in sRGB — each
//! patch the product of its two layer colours over white (both layers
//! transmit; Tsumura's model adds their densities), fiducials black.

use super::ChartError;
use super::inks::LayerInk;
use super::layout::Layout;
use crate::color::Transfer;

/// Preview resolution, pixels per millimetre.
pub const PREVIEW_PX_PER_MM: f64 = 3.0;

/// Encodes the preview PNG.
pub fn render_preview(
    layout: &Layout,
    melanin: &[LayerInk],
    hemoglobin: &[LayerInk],
) -> Result<Vec<u8>, ChartError> {
    let s = PREVIEW_PX_PER_MM;
    let (w, h) = (
        (layout.width_mm * s).ceil() as u32,
        (layout.height_mm * s).ceil() as u32,
    );
    let mut img = image::RgbImage::from_pixel(w, h, image::Rgb([255, 255, 255]));
    let mut fill_rect = |[x_mm, y_mm, w_mm, h_mm]: [f64; 4], rgb: [u8; 3]| {
        let (x0, y0) = ((x_mm * s).round() as u32, (y_mm * s).round() as u32);
        let (x1, y1) = (
            ((x_mm + w_mm) * s).round() as u32,
            ((y_mm + h_mm) * s).round() as u32,
        );
        for y in y0..y1.min(h) {
            for x in x0..x1.min(w) {
                img.put_pixel(x, y, image::Rgb(rgb));
            }
        }
    };
    for p in &layout.patches {
        let (m, hb) = (&melanin[p.melanin_index], &hemoglobin[p.hemoglobin_index]);
        let rgb = [0, 1, 2].map(|k| {
            let linear = (m.linear_rgb[k] * hb.linear_rgb[k]) as f32;
            (Transfer::Srgb.from_linear(linear.clamp(0.0, 1.0)) * 255.0).round() as u8
        });
        fill_rect([p.x_mm, p.y_mm, p.size_mm, p.size_mm], rgb);
    }
    for f in &layout.fiducials {
        fill_rect([f.x_mm, f.y_mm, f.size_mm, f.size_mm], [0, 0, 0]);
    }
    let bars = layout.identity.as_ref().and_then(|m| m.bars().ok());
    for bar in bars.unwrap_or_default() {
        fill_rect(bar, [0, 0, 0]);
    }
    let mut buf = std::io::Cursor::new(Vec::new());
    img.write_to(&mut buf, image::ImageFormat::Png)
        .map_err(|e| ChartError::Encode(format!("preview PNG: {e}")))?;
    Ok(buf.into_inner())
}
