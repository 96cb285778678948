//! A packed 1-bit plane: 1 = dot (ink), rows padded to whole bytes, the
//! first pixel in the most significant bit (TIFF `FillOrder` 1).

/// A packed bit plane.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BitPlane {
    width: usize,
    height: usize,
    data: Vec<u8>,
}

impl BitPlane {
    /// An all-zero plane.
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            data: vec![0; width.div_ceil(8) * height],
        }
    }

    /// Wraps packed rows; `data.len()` must be `ceil(width / 8) * height`.
    pub fn from_packed(width: usize, height: usize, data: Vec<u8>) -> Option<Self> {
        (data.len() == width.div_ceil(8) * height).then_some(Self {
            width,
            height,
            data,
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Bytes per row.
    pub fn row_bytes(&self) -> usize {
        self.width.div_ceil(8)
    }

    /// The packed rows.
    pub fn as_bytes(&self) -> &[u8] {
        &self.data
    }

    /// Mutable packed row `y`.
    pub fn row_mut(&mut self, y: usize) -> &mut [u8] {
        let rb = self.row_bytes();
        &mut self.data[y * rb..(y + 1) * rb]
    }

    /// Every packed row, mutable, top to bottom (to hand rows to threads).
    pub fn rows_mut(&mut self) -> std::slice::ChunksMut<'_, u8> {
        let rb = self.row_bytes().max(1);
        self.data.chunks_mut(rb)
    }

    /// The dot at (x, y).
    pub fn get(&self, x: usize, y: usize) -> bool {
        self.data[y * self.row_bytes() + x / 8] & (0x80 >> (x % 8)) != 0
    }

    /// Sets the dot at (x, y).
    pub fn set(&mut self, x: usize, y: usize, on: bool) {
        let i = y * self.row_bytes() + x / 8;
        let mask = 0x80 >> (x % 8);
        if on {
            self.data[i] |= mask;
        } else {
            self.data[i] &= !mask;
        }
    }

    /// Share of dots (0..1) in the rectangle `[x0, x1) x [y0, y1)`.
    pub fn coverage(&self, x0: usize, y0: usize, x1: usize, y1: usize) -> f64 {
        let mut on = 0usize;
        for y in y0..y1 {
            for x in x0..x1 {
                on += usize::from(self.get(x, y));
            }
        }
        on as f64 / ((x1 - x0) * (y1 - y0)).max(1) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_are_msb_first_and_rows_padded() {
        let mut p = BitPlane::new(10, 2);
        assert_eq!(p.row_bytes(), 2);
        p.set(0, 0, true);
        p.set(9, 1, true);
        assert_eq!(p.as_bytes(), &[0x80, 0x00, 0x00, 0x40]);
        assert!(p.get(9, 1) && !p.get(8, 1));
        assert!((p.coverage(0, 0, 10, 2) - 0.1).abs() < 1e-12);
        p.set(0, 0, false);
        assert_eq!(p.as_bytes()[0], 0);
        assert!(BitPlane::from_packed(10, 2, vec![0; 3]).is_none());
    }
}
