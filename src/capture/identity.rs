//! Reads the identity code a chart or print job prints along its bottom
//! edge (`chart::identity`) from a registered photo, and holds it against
//! the manifest's, so that a photo of another chart or job is refused
//! instead of measured.

use super::homography::PlaneHomography;
use crate::chart::identity::{BAR_PLACES, IdentityMark, bit_string, code_hex, decode};

/// A bar place reads as printed where it returns less than this share of
/// the light of the white gaps beside it: solid K returns under 5 % of
/// white, a bar blurred over half its width still under 40 %.
const DARK_SHARE: f32 = 0.5;
/// The gaps beside a place must return at least this share of white (the
/// flat field's 1) for the place to be read at all: a shadow or a dark
/// table under the row is no reading.
const MIN_WHITE: f32 = 0.2;
/// Samples across and along each region read (a grid of this side).
const SAMPLES: usize = 5;

/// Why a photo's identity code does not confirm its manifest.
#[derive(Debug, thiserror::Error)]
pub enum IdentityError {
    /// The photo shows another chart's or job's code.
    #[error(
        "the photo shows identity code {found}, but this manifest is of {expected}: it is a photo of another chart or print job. Read it with that job's manifest, or photograph the print made from this one"
    )]
    OtherJob {
        /// The manifest's code.
        expected: String,
        /// The code read from the photo.
        found: String,
    },
    /// No valid code where the manifest says one is printed.
    #[error(
        "the photo shows no readable identity code where this manifest's print carries {expected} along its bottom edge (its bars read {bits}): it is a photo of another print, or of one made before manifest 1.3.0, or that edge is shadowed or out of focus (photograph it again)"
    )]
    Unreadable {
        /// The manifest's code.
        expected: String,
        /// The bar places as read, `1` = a bar, `?` = no reading.
        bits: String,
    },
    /// The manifest's mark is not one (checked on loading; here for a mark built by hand).
    #[error("the manifest's identity: {0}")]
    Invalid(String),
}

/// Reads the bar places of `mark` in `luminance` (flat-fielded, 1 = white,
/// row-major `width × height`) through `homography` (plate mm to photo
/// pixels): `Some(true)` for a bar, `None` where the place or the gaps
/// beside it are off the photo or too dark to read.
pub fn read_bars(
    luminance: &[f32],
    [width, height]: [usize; 2],
    homography: &PlaneHomography,
    mark: &IdentityMark,
) -> [Option<bool>; BAR_PLACES] {
    let mean_over = |[x0, x1]: [f64; 2], [y0, y1]: [f64; 2]| -> Option<f32> {
        let (mut sum, mut n) = (0.0f32, 0usize);
        for j in 0..SAMPLES {
            for i in 0..SAMPLES {
                let at = |a: f64, b: f64, k: usize| a + (b - a) * (k as f64 + 0.5) / SAMPLES as f64;
                let [px, py] = homography.apply([at(x0, x1, i), at(y0, y1, j)]);
                let (x, y) = (px.round(), py.round());
                if x >= 0.0 && y >= 0.0 && (x as usize) < width && (y as usize) < height {
                    let v = luminance[y as usize * width + x as usize];
                    if v.is_finite() {
                        sum += v;
                        n += 1;
                    }
                }
            }
        }
        (n > 0).then(|| sum / n as f32)
    };
    let gap = mark.pitch_mm - mark.bar_mm;
    let rows = [
        mark.y_mm + 0.25 * mark.height_mm,
        mark.y_mm + 0.75 * mark.height_mm,
    ];
    // The inner half of the white space left of each place, and right of
    // the last (the clearance at either end is as white as a gap).
    let whites: Vec<Option<f32>> = (0..=BAR_PLACES)
        .map(|i| {
            let right = mark.place_x(i);
            mean_over([right - 0.75 * gap, right - 0.25 * gap], rows)
        })
        .collect();
    std::array::from_fn(|i| {
        let x = mark.place_x(i);
        let bar = mean_over([x + 0.25 * mark.bar_mm, x + 0.75 * mark.bar_mm], rows)?;
        let white = 0.5 * (whites[i]? + whites[i + 1]?);
        (white >= MIN_WHITE).then_some(bar < DARK_SHARE * white)
    })
}

/// Confirms that the photo shows `mark`'s code: `Ok` with the code read,
/// or why not.
pub fn confirm(
    luminance: &[f32],
    size: [usize; 2],
    homography: &PlaneHomography,
    mark: &IdentityMark,
) -> Result<String, IdentityError> {
    let expected = mark.code_value().map_err(IdentityError::Invalid)?;
    let read = read_bars(luminance, size, homography, mark);
    let unreadable = || IdentityError::Unreadable {
        expected: code_hex(expected),
        bits: read
            .iter()
            .map(|b| match b {
                Some(true) => '1',
                Some(false) => '0',
                None => '?',
            })
            .collect(),
    };
    let bits: Option<Vec<bool>> = read.iter().copied().collect();
    let bits: [bool; BAR_PLACES] = bits
        .and_then(|b| b.try_into().ok())
        .ok_or_else(unreadable)?;
    match decode(&bits) {
        Some(code) if code == expected => Ok(code_hex(code)),
        Some(code) => Err(IdentityError::OtherJob {
            expected: code_hex(expected),
            found: code_hex(code),
        }),
        None => Err(IdentityError::Unreadable {
            expected: code_hex(expected),
            bits: bit_string(&bits),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chart::identity::bits_of;

    /// A flat-fielded photo of a plate at `px_per_mm` (no perspective) with
    /// the bars of `code` printed under `mark`'s geometry, blurred by a 3 x 3 box.
    fn photo(
        mark: &IdentityMark,
        code: u16,
        px_per_mm: f64,
    ) -> (Vec<f32>, [usize; 2], PlaneHomography) {
        let (w, h) = ((80.0 * px_per_mm) as usize, (60.0 * px_per_mm) as usize);
        let bits = bits_of(code);
        let lum: Vec<f32> = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f64 / px_per_mm, (i / w) as f64 / px_per_mm);
                let in_bar = (0..BAR_PLACES).any(|k| {
                    bits[k]
                        && (mark.place_x(k)..mark.place_x(k) + mark.bar_mm).contains(&x)
                        && (mark.y_mm..mark.y_mm + mark.height_mm).contains(&y)
                });
                if in_bar { 0.03 } else { 0.85 }
            })
            .collect();
        let plane = [[0.0, 0.0], [80.0, 0.0], [80.0, 60.0], [0.0, 60.0]];
        let image = plane.map(|[x, y]| [x * px_per_mm - 0.5, y * px_per_mm - 0.5]);
        (lum, [w, h], PlaneHomography::fit(&plane, &image).unwrap())
    }

    #[test]
    fn the_printed_code_is_confirmed_and_another_jobs_named() {
        let mark = IdentityMark::place(0xbeef, 73.0, 60.0, 2.0, 3.0).unwrap();
        let (lum, size, h) = photo(&mark, 0xbeef, 8.0);
        assert_eq!(confirm(&lum, size, &h, &mark).unwrap(), "beef");
        let (other, size, h) = photo(&mark, 0x1234, 8.0);
        let e = confirm(&other, size, &h, &mark).unwrap_err().to_string();
        assert!(e.contains("1234") && e.contains("beef"), "{e}");
        // A print without a code: a blank row is no code.
        let blank = vec![0.85f32; size[0] * size[1]];
        let e = confirm(&blank, size, &h, &mark).unwrap_err();
        assert!(matches!(e, IdentityError::Unreadable { .. }), "{e}");
        // A shadow over the row is no reading either.
        let dark = vec![0.05f32; size[0] * size[1]];
        let e = confirm(&dark, size, &h, &mark).unwrap_err().to_string();
        assert!(e.contains('?'), "{e}");
    }
}
