//! The lateral light spread of a print, measured on a photo of its edge test
//! print (`render::render_edge_test`: a solid hemoglobin layer over the left
//! half): the 10–90 % width of the green reflectance across the edge.

use crate::capture::edge::{EdgeSpread, edge_spread};

/// Step of the sampled profile across the edge, mm.
const STEP_MM: f64 = 0.005;
/// Rows averaged along the edge (over the middle 40 % of its height).
const ROWS: usize = 60;

/// The 10–90 % width (mm) of the edge print's green reflectance across its
/// vertical edge, averaged over the middle 40 % of its height.
///
/// `reflectance` is the photo's linear RGB relative to white (row-major,
/// `width × height`, NaN where masked); `print_mm` the edge print's size;
/// `mm_to_photo` maps print millimetres to photo pixel coordinates (pixel
/// centres at `i + 0.5`). `None` when no edge is found.
pub fn measure_edge(
    reflectance: &[[f32; 3]],
    width: usize,
    height: usize,
    print_mm: [f64; 2],
    mm_to_photo: impl Fn(f64, f64) -> [f64; 2],
) -> Option<EdgeSpread> {
    let [w, h] = print_mm;
    let green = |u: f64, v: f64| -> f64 {
        let (x, y) = (u.floor() as isize, v.floor() as isize);
        if x < 0 || y < 0 || x as usize + 1 >= width || y as usize + 1 >= height {
            return f64::NAN;
        }
        let (fx, fy) = (u - x as f64, v - y as f64);
        let at = |dx: usize, dy: usize| {
            reflectance[(y as usize + dy) * width + x as usize + dx][1] as f64
        };
        (1.0 - fy) * ((1.0 - fx) * at(0, 0) + fx * at(1, 0))
            + fy * ((1.0 - fx) * at(0, 1) + fx * at(1, 1))
    };
    let xs = ((0.5 * w) / STEP_MM) as usize;
    let profile: Vec<f64> = (0..xs)
        .map(|i| {
            let x_mm = 0.25 * w + i as f64 * STEP_MM;
            let values: Vec<f64> = (0..ROWS)
                .map(|r| {
                    let y_mm = h * (0.3 + 0.4 * r as f64 / (ROWS - 1) as f64);
                    let [u, v] = mm_to_photo(x_mm, y_mm);
                    green(u - 0.5, v - 0.5)
                })
                .filter(|v| v.is_finite())
                .collect();
            values.iter().sum::<f64>() / values.len().max(1) as f64
        })
        .collect();
    // Solid ink has no halftone ripple; 3 samples (0.015 mm) of smoothing
    // only take the camera noise off the crossings.
    edge_spread(&profile, STEP_MM, 0.15, 3)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_blurred_step_has_the_width_of_its_ramp() {
        // A 20 × 10 mm print photographed at 10 px/mm: dark left half, a
        // linear ramp of 1 mm (10-90 % = 0.8 mm) at the middle.
        let (w, h) = (200usize, 100usize);
        let rgb: Vec<[f32; 3]> = (0..w * h)
            .map(|i| {
                let x_mm = ((i % w) as f64 + 0.5) / 10.0;
                let t = ((x_mm - 9.5) / 1.0).clamp(0.0, 1.0);
                [0.0, (0.2 + 0.6 * t) as f32, 0.0]
            })
            .collect();
        let e = measure_edge(&rgb, w, h, [20.0, 10.0], |x, y| [10.0 * x, 10.0 * y]).unwrap();
        assert!((e.width - 0.8).abs() < 0.05, "{e:?}");
    }
}
