//! A rectangle of an image in pixels, and its `X,Y,W,H` text form.
//!
//! Below both `capture` (regions, which re-exports it) and `pigment` (cropped
//! maps), so neither needs the other for it.

use std::fmt;
use std::str::FromStr;

/// A rectangle in pixels: left, top, width, height.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Roi {
    /// Left column (0-based).
    pub x: usize,
    /// Top row (0-based).
    pub y: usize,
    /// Width (≥ 1).
    pub w: usize,
    /// Height (≥ 1).
    pub h: usize,
}

/// Text that is not an `X,Y,W,H` rectangle.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "ROI '{text}' is not X,Y,W,H: give four non-negative integers in pixels, width and height at least 1 (e.g. --roi 100,200,400,300)"
)]
pub struct RoiParseError {
    /// The text as given.
    pub text: String,
}

impl FromStr for Roi {
    type Err = RoiParseError;

    /// Parses `X,Y,W,H` (non-negative integers, W and H ≥ 1).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let parts: Vec<Option<usize>> = s.split(',').map(|p| p.trim().parse().ok()).collect();
        match parts.as_slice() {
            [Some(x), Some(y), Some(w), Some(h)] if *w > 0 && *h > 0 => Ok(Roi {
                x: *x,
                y: *y,
                w: *w,
                h: *h,
            }),
            _ => Err(RoiParseError {
                text: s.to_string(),
            }),
        }
    }
}

impl Roi {
    /// True when the rectangle lies inside a `width × height` image.
    pub fn fits(&self, width: usize, height: usize) -> bool {
        // Checked sums: a rectangle read from a file may hold any numbers.
        self.w > 0
            && self.h > 0
            && self
                .x
                .checked_add(self.w)
                .is_some_and(|right| right <= width)
            && self
                .y
                .checked_add(self.h)
                .is_some_and(|bottom| bottom <= height)
    }

    /// The rectangle's values of a row-major image `width` wide (which it
    /// must fit, see [`Roi::fits`]), row by row.
    pub fn cut<T: Copy>(&self, image: &[T], width: usize) -> Vec<T> {
        (self.y..self.y + self.h)
            .flat_map(|row| image[row * width + self.x..row * width + self.x + self.w].iter())
            .copied()
            .collect()
    }

    /// `[x, y, w, h]`.
    pub fn to_array(self) -> [usize; 4] {
        [self.x, self.y, self.w, self.h]
    }

    /// From `[x, y, w, h]`.
    pub fn from_array([x, y, w, h]: [usize; 4]) -> Self {
        Roi { x, y, w, h }
    }
}

impl fmt::Display for Roi {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{},{},{},{}", self.x, self.y, self.w, self.h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_rejects_rois() {
        assert_eq!(
            "1,2,3,4".parse::<Roi>().unwrap(),
            Roi {
                x: 1,
                y: 2,
                w: 3,
                h: 4
            }
        );
        for bad in ["1,2,3", "a,b,c,d", "1,2,0,4", "-1,2,3,4", ""] {
            assert!(bad.parse::<Roi>().is_err(), "{bad}");
        }
    }

    #[test]
    fn a_bad_roi_says_what_to_give() {
        let e = "1,2,3".parse::<Roi>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "ROI '1,2,3' is not X,Y,W,H: give four non-negative integers in pixels, width and height at least 1 (e.g. --roi 100,200,400,300)"
        );
    }
}
