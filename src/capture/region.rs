//! The pixels a basis is estimated from: an optional rectangle and an optional mask.

use super::CaptureError;
use crate::roi::Roi;

/// The pixels of an image selected by an optional ROI and an optional mask.
#[derive(Debug, Clone)]
pub struct Region {
    width: usize,
    roi: Roi,
    mask: Option<Vec<bool>>,
}

impl Region {
    /// Validates the ROI against the image size and the mask's size.
    pub fn new(
        width: usize,
        height: usize,
        roi: Option<Roi>,
        mask: Option<(usize, usize, Vec<bool>)>,
    ) -> Result<Self, CaptureError> {
        let roi = roi.unwrap_or(Roi {
            x: 0,
            y: 0,
            w: width,
            h: height,
        });
        let right = roi.x.checked_add(roi.w);
        let bottom = roi.y.checked_add(roi.h);
        if right.is_none_or(|r| r > width) || bottom.is_none_or(|b| b > height) {
            return Err(CaptureError::Region(format!(
                "ROI {roi} (x,y,w,h) reaches outside the {width}x{height} image: it must end at column < {width} and row < {height}"
            )));
        }
        let mask = match mask {
            None => None,
            Some((mw, mh, m)) if (mw, mh) == (width, height) => Some(m),
            Some((mw, mh, _)) => {
                return Err(CaptureError::SizeMismatch {
                    what: "the mask",
                    found_w: mw,
                    found_h: mh,
                    want_w: width,
                    want_h: height,
                });
            }
        };
        Ok(Self { width, roi, mask })
    }

    /// The rectangle (the whole image when none was given).
    pub fn roi(&self) -> Roi {
        self.roi
    }

    /// Row-major pixel indices inside the ROI and the mask.
    pub fn indices(&self) -> impl Iterator<Item = usize> + '_ {
        let r = self.roi;
        (r.y..r.y + r.h)
            .flat_map(move |y| (r.x..r.x + r.w).map(move |x| y * self.width + x))
            .filter(|&i| self.mask.as_ref().is_none_or(|m| m[i]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn selects_roi_and_mask_and_checks_bounds() {
        let mask = (4, 3, (0..12).map(|i| i % 2 == 0).collect());
        let r = Region::new(
            4,
            3,
            Some(Roi {
                x: 1,
                y: 1,
                w: 2,
                h: 2,
            }),
            Some(mask),
        )
        .unwrap();
        assert_eq!(r.indices().collect::<Vec<_>>(), vec![6, 10]);
        assert!(
            Region::new(
                4,
                3,
                Some(Roi {
                    x: 3,
                    y: 0,
                    w: 2,
                    h: 1
                }),
                None
            )
            .is_err()
        );
        assert!(Region::new(4, 3, None, Some((3, 3, vec![true; 9]))).is_err());
    }
}
