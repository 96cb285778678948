//! `overlay.png`: the photo, downscaled, with the detected fiducials and every
//! sampling window drawn — green where the patch is clean, red where flagged.

use super::CaptureError;
use super::patches::PatchReading;
use crate::color::Transfer;

/// Longest side of the overlay, pixels.
const MAX_SIDE: usize = 1600;

/// Draws the overlay from linear luminance-like RGB (relative to white, 0..1)
/// given per pixel by `pixel(x, y)` of a `width x height` photo.
pub fn render_overlay(
    width: usize,
    height: usize,
    pixel: impl Fn(usize, usize) -> [f32; 3],
    fiducials_px: &[[f64; 2]],
    readings: &[PatchReading],
) -> Result<Vec<u8>, CaptureError> {
    let scale = (width.max(height) as f64 / MAX_SIDE as f64).max(1.0);
    let (w, h) = (
        ((width as f64) / scale) as u32,
        ((height as f64) / scale) as u32,
    );
    let mut img = image::RgbImage::from_fn(w, h, |x, y| {
        let p = pixel(
            ((x as f64 + 0.5) * scale) as usize,
            ((y as f64 + 0.5) * scale) as usize,
        );
        image::Rgb(p.map(|v| {
            (Transfer::Srgb.from_linear(if v.is_finite() {
                v.clamp(0.0, 1.0)
            } else {
                1.0
            }) * 255.0) as u8
        }))
    });
    let to = |p: [f64; 2]| (p[0] / scale, p[1] / scale);
    for r in readings {
        let colour = if r.flags.any() {
            [230, 30, 30]
        } else {
            [30, 200, 60]
        };
        for i in 0..4 {
            line(
                &mut img,
                to(r.window_px[i]),
                to(r.window_px[(i + 1) % 4]),
                colour,
            );
        }
    }
    for f in fiducials_px {
        let (x, y) = to(*f);
        line(&mut img, (x - 8.0, y), (x + 8.0, y), [40, 120, 255]);
        line(&mut img, (x, y - 8.0), (x, y + 8.0), [40, 120, 255]);
    }
    let mut buf = std::io::Cursor::new(Vec::new());
    img.write_to(&mut buf, image::ImageFormat::Png)
        .map_err(|e| CaptureError::Encode {
            what: "overlay PNG".into(),
            reason: e.to_string(),
        })?;
    Ok(buf.into_inner())
}

/// A straight line, sampled at half-pixel steps, clipped to the image.
fn line(img: &mut image::RgbImage, a: (f64, f64), b: (f64, f64), colour: [u8; 3]) {
    let steps = (2.0 * (b.0 - a.0).hypot(b.1 - a.1)).ceil().max(1.0) as usize;
    for i in 0..=steps {
        let t = i as f64 / steps as f64;
        let (x, y) = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
        if x >= 0.0 && y >= 0.0 && (x as u32) < img.width() && (y as u32) < img.height() {
            img.put_pixel(x as u32, y as u32, image::Rgb(colour));
        }
    }
}
