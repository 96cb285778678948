//! Dust, hair or a scratch over a patch, found spatially: a compact region
//! of the window darker than the patch's own texture.
//!
//! The level-space outlier rule compares a patch with its neighbours on the
//! chart and misses a speck that moves the mean little (a dark patch under
//! dark dust); the spread rule compares whole-window spreads. This test looks
//! inside the window: the luminance is box-averaged over [`BOX_RADIUS_PX`]
//! (so the sensor noise and most of the halftone texture average out), and
//! the patch is flagged when at least [`MIN_DUST_PX`] averaged pixels are
//! darker than [`MAX_DUST_SHARE`] of the window's upper quartile. The upper
//! quartile is the patch's own clean level even when a speck covers a
//! third of a small window (a median or a two-sided MAD would not be). On
//! the virtual lab the darkest 3 x 3 average of a clean patch is at least
//! 0.70 of its median, a 6 x 6 px speck at a quarter of the brightness
//! reaches 0.25-0.28: the threshold sits between, and 9 pixels asks for a
//! dark region of at least 5 x 5 px, larger than any halftone cluster
//! (`tests/registration.rs` checks the three darkest and three mid-tone
//! patches, and that a clean photo flags none).

/// Half-width of the averaging box, pixels (a 3 x 3 box).
pub const BOX_RADIUS_PX: usize = 1;
/// An averaged pixel darker than this share of the window's upper
/// quartile counts as dust.
pub const MAX_DUST_SHARE: f64 = 0.5;
/// Averaged pixels that must be that dark.
pub const MIN_DUST_PX: usize = 9;

/// Whether the window (`w x h` luminance relative to white, row-major, NaN
/// outside the window or masked) holds a dust-like dark region.
pub fn has_dust(lum: &[f64], w: usize, h: usize) -> bool {
    let r = BOX_RADIUS_PX;
    if w <= 2 * r || h <= 2 * r {
        return false;
    }
    let full = ((2 * r + 1) * (2 * r + 1)) as f64;
    let mut averaged = Vec::with_capacity(w * h);
    for y in r..h - r {
        for x in r..w - r {
            let (mut sum, mut n) = (0.0, 0usize);
            for yy in y - r..=y + r {
                for v in &lum[yy * w + x - r..=yy * w + x + r] {
                    if v.is_finite() {
                        sum += v;
                        n += 1;
                    }
                }
            }
            // Only boxes (nearly) all inside the window: its rim mixes in
            // the neighbouring patches.
            if n as f64 >= 0.9 * full {
                averaged.push(sum / n as f64);
            }
        }
    }
    if averaged.len() < 3 * MIN_DUST_PX {
        return false;
    }
    averaged.sort_unstable_by(f64::total_cmp);
    let upper_quartile = averaged[averaged.len() * 3 / 4];
    let dark = averaged.partition_point(|&v| v < MAX_DUST_SHARE * upper_quartile);
    dark >= MIN_DUST_PX
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A noisy, dotted window of `level`, with a dark `speck` x `speck`
    /// square at `factor` of the brightness in its middle.
    fn window(level: f64, speck: usize, factor: f64) -> (Vec<f64>, usize, usize) {
        let (w, h) = (24, 22);
        let mut state = 12345u64;
        let mut noise = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) as f64 / (1u64 << 31) as f64 - 0.5
        };
        let mut v: Vec<f64> = (0..w * h)
            .map(|i| {
                let dot = if (i % 3 == 0) ^ (i / w % 2 == 0) {
                    0.85
                } else {
                    1.1
                };
                level * dot * (1.0 + 0.1 * noise())
            })
            .collect();
        let (x0, y0) = (w / 2 - speck / 2, h / 2 - speck / 2);
        for y in y0..y0 + speck {
            for x in x0..x0 + speck {
                v[y * w + x] *= factor;
            }
        }
        (v, w, h)
    }

    #[test]
    fn a_dark_speck_is_found_on_light_mid_and_dark_patches() {
        for level in [0.8, 0.3, 0.04] {
            let (v, w, h) = window(level, 6, 0.25);
            assert!(has_dust(&v, w, h), "level {level}");
        }
    }

    #[test]
    fn clean_textured_windows_and_faint_marks_are_not_flagged() {
        for level in [0.8, 0.3, 0.04] {
            let (v, w, h) = window(level, 0, 1.0);
            assert!(!has_dust(&v, w, h), "clean, level {level}");
            let (v, w, h) = window(level, 6, 0.9);
            assert!(!has_dust(&v, w, h), "10 % mark, level {level}");
        }
        // Outside-the-window pixels (NaN) do not count.
        let (mut v, w, h) = window(0.5, 0, 1.0);
        for x in v.iter_mut().take(3 * 24) {
            *x = f64::NAN;
        }
        assert!(!has_dust(&v, w, h));
    }
}
