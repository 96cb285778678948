//! The inner loops of Floyd–Steinberg error diffusion (see
//! [`super::error_diffusion`] for the algorithm and its sources).
//!
//! Hand-written for speed; the only serial dependency of a row is the error
//! carried to the next pixel (add, compare, select, three shifted shares).
//! The errors for the row below stay in registers until they are final, so
//! a pixel makes one plain store and no read-modify-write of memory, and the
//! dots are packed into a byte in a register. [`pair_span`] diffuses two rows
//! in one loop, the lower two pixels behind the upper (the last pixel whose
//! error reaches it): two independent dependency chains keep the core busy,
//! and the error row between them never touches memory. Every kernel gives
//! the textbook pass's result bit for bit (tested in `error_diffusion`).

use std::ops::Range;
use std::sync::atomic::{AtomicI32, Ordering};

/// Full coverage in the fixed-point scale.
const FULL: i32 = 65535;
/// The threshold: a dot is set at or above half coverage.
const HALF: i32 = 32768;

/// Splits an error into its 7/16, 3/16, 5/16 and 1/16 shares, exactly.
#[inline(always)]
fn shares(e: i32) -> (i32, i32, i32, i32) {
    let behind = (e * 3) >> 4;
    let below = (e * 5) >> 4;
    let ahead_below = e >> 4;
    (e - behind - below - ahead_below, behind, below, ahead_below)
}

/// The dot (0 or 1) and the quantisation error of a value against the
/// threshold `HALF + offset`, without a branch. The error is the value's
/// distance from the dot set, whatever the threshold: the threshold moves
/// where a dot falls, never how much ink the plane gets.
#[inline(always)]
fn quantise(v: i32, offset: i32) -> (i32, i32) {
    let dot = i32::from(v >= HALF + offset);
    (dot, v - (FULL & -dot))
}

/// The threshold's offsets along one row: white noise from a xorshift64
/// generator (Marsaglia 2003, "Xorshift RNGs", J. Stat. Softw. 8(14)),
/// uniform in ±`amplitude`, one draw a pixel in the order the row is
/// diffused. Amplitude 0 is plain Floyd–Steinberg.
#[derive(Debug, Clone, Copy)]
pub(super) struct ThresholdNoise {
    state: u64,
    /// Half-width of the offsets, fixed point (65535 = full coverage).
    amplitude: i32,
}

impl Default for ThresholdNoise {
    fn default() -> Self {
        Self {
            state: 1,
            amplitude: 0,
        }
    }
}

impl ThresholdNoise {
    /// The noise of row `y` of the plane keyed `key` (the plane's seed).
    pub(super) fn for_row(key: u64, y: usize, amplitude: i32) -> Self {
        Self {
            state: super::error_diffusion::mix(
                key ^ (y as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15),
            ) | 1,
            amplitude,
        }
    }

    /// The next pixel's offset (0 without drawing when the amplitude is 0:
    /// the plain screen keeps its speed, 415–440 Mpx/s on one core, where
    /// drawing costs it a third).
    #[inline(always)]
    pub(super) fn next(&mut self) -> i32 {
        if self.amplitude == 0 {
            return 0;
        }
        self.state ^= self.state << 13;
        self.state ^= self.state >> 7;
        self.state ^= self.state << 17;
        let centred = (self.state >> 48) as i32 - 32768;
        (centred * self.amplitude) >> 15
    }
}

/// An error row the kernels read: cell `x + 1` belongs to pixel `x` (cells
/// 0 and `width + 1` are guards).
pub(super) trait ErrorsIn {
    fn cell(&self, index: usize) -> i32;
}

impl ErrorsIn for [i32] {
    #[inline(always)]
    fn cell(&self, index: usize) -> i32 {
        self[index]
    }
}

/// A row shared between threads (the wavefront): plain loads on x86 and ARM.
impl ErrorsIn for [AtomicI32] {
    #[inline(always)]
    fn cell(&self, index: usize) -> i32 {
        self[index].load(Ordering::Relaxed)
    }
}

/// An error row the kernels write, each cell once, in the layout of [`ErrorsIn`].
pub(super) trait ErrorsOut {
    fn set(&mut self, index: usize, value: i32);
}

impl ErrorsOut for [i32] {
    #[inline(always)]
    fn set(&mut self, index: usize, value: i32) {
        self[index] = value;
    }
}

impl ErrorsOut for &[AtomicI32] {
    #[inline(always)]
    fn set(&mut self, index: usize, value: i32) {
        self[index].store(value, Ordering::Relaxed);
    }
}

/// What a left-to-right row carries from one pixel to the next, so that a
/// row can be diffused in spans with the result of one pass.
#[derive(Debug, Default, Clone, Copy)]
pub(super) struct ForwardRow {
    /// Error going to the next pixel of this row (7/16).
    carry: i32,
    /// Error collected so far for the cell below the previous pixel.
    below_behind: i32,
    /// Error collected so far for the cell below this pixel.
    below_here: i32,
    /// Dots of the byte being packed, most significant first.
    byte: u32,
    /// The row's threshold offsets.
    noise: ThresholdNoise,
}

impl ForwardRow {
    /// A row whose threshold is modulated by `noise`.
    pub(super) fn new(noise: ThresholdNoise) -> Self {
        Self {
            noise,
            ..Self::default()
        }
    }

    /// Diffuses pixel `x` (`value` its coverage, `error` what the row above
    /// sent it) and returns the final error of the cell below pixel `x - 1`
    /// (cell `x`).
    #[inline(always)]
    fn step(&mut self, x: usize, value: u16, error: i32, bits: &mut [u8]) -> i32 {
        let (dot, e) = quantise(value as i32 + error + self.carry, self.noise.next());
        let (next, behind, below, ahead_below) = shares(e);
        let done = self.below_behind + behind;
        self.below_behind = self.below_here + below;
        self.below_here = ahead_below;
        self.carry = next;
        self.byte = (self.byte << 1) | dot as u32;
        if x % 8 == 7 {
            bits[x / 8] = self.byte as u8;
        }
        done
    }

    /// Ends a row of `width` pixels: stores its partly filled last byte and
    /// returns the final error of the cell below its last pixel (cell `width`).
    fn finish(&self, width: usize, bits: &mut [u8]) -> i32 {
        if !width.is_multiple_of(8) {
            bits[width / 8] = (self.byte << (8 - width % 8)) as u8;
        }
        self.below_behind
    }
}

/// Diffuses pixels `span` of one row left to right. Cells `..span.end` of
/// `below` are final afterwards (and cell `width` too when the span ends the
/// row).
#[inline(always)]
pub(super) fn forward_span<I: ErrorsIn + ?Sized, O: ErrorsOut + ?Sized>(
    row: &[u16],
    span: Range<usize>,
    above: &I,
    below: &mut O,
    bits: &mut [u8],
    state: &mut ForwardRow,
) {
    let width = row.len();
    for x in span.clone() {
        let done = state.step(x, row[x], above.cell(x + 1), bits);
        below.set(x, done);
    }
    if span.end == width {
        below.set(width, state.finish(width, bits));
    }
}

/// Two rows diffused left to right in one loop: iteration `i` diffuses
/// pixel `i` of the upper row and pixel `i - 2` of the lower row.
#[derive(Debug, Default, Clone, Copy)]
pub(super) struct PairRows {
    upper: ForwardRow,
    lower: ForwardRow,
    /// The upper row's final cell below pixel `i - 2`, for the lower row.
    handover: i32,
}

impl PairRows {
    /// Two rows whose thresholds are modulated by `noise` (upper, lower).
    pub(super) fn new([upper, lower]: [ThresholdNoise; 2]) -> Self {
        Self {
            upper: ForwardRow::new(upper),
            lower: ForwardRow::new(lower),
            handover: 0,
        }
    }

    /// Pixels of the lower row done after iterations `..end` of a row of
    /// `width` (`width` once the pair is finished).
    pub(super) fn lower_done(end: usize, width: usize) -> usize {
        if end == width {
            width
        } else {
            end.saturating_sub(2)
        }
    }
}

/// Runs iterations `span` of a pair of rows (`rows[0]` above `rows[1]`,
/// `width ≥ 2`): `above` is the error row the upper row reads, `below` the
/// one the lower row writes. Afterwards cells `..PairRows::lower_done(end)`
/// of `below` are final.
#[inline(always)]
pub(super) fn pair_span<I: ErrorsIn + ?Sized, O: ErrorsOut + ?Sized>(
    rows: [&[u16]; 2],
    span: Range<usize>,
    above: &I,
    below: &mut O,
    [bits_upper, bits_lower]: [&mut [u8]; 2],
    state: &mut PairRows,
) {
    let [upper, lower] = rows;
    let width = upper.len();
    debug_assert!(width >= 2 && lower.len() == width);
    // The first two pixels of the upper row run alone; the cell below pixel
    // -1 (a guard) is dropped.
    let prologue = span.start..span.end.min(2);
    for (i, &value) in upper
        .iter()
        .enumerate()
        .take(prologue.end)
        .skip(prologue.start)
    {
        state.handover = state.upper.step(i, value, above.cell(i + 1), bits_upper);
    }
    for i in span.start.max(2)..span.end {
        let handover = state.upper.step(i, upper[i], above.cell(i + 1), bits_upper);
        let done = state
            .lower
            .step(i - 2, lower[i - 2], state.handover, bits_lower);
        below.set(i - 2, done);
        state.handover = handover;
    }
    if span.end == width {
        let last = state.upper.finish(width, bits_upper);
        let done = state
            .lower
            .step(width - 2, lower[width - 2], state.handover, bits_lower);
        below.set(width - 2, done);
        let done = state
            .lower
            .step(width - 1, lower[width - 1], last, bits_lower);
        below.set(width - 1, done);
        below.set(width, state.lower.finish(width, bits_lower));
    }
}

/// Diffuses one whole row right to left (the odd rows of a serpentine scan),
/// the weights mirrored: "behind" is now to the right, "ahead" to the left.
pub(super) fn backward_row(
    row: &[u16],
    above: &[i32],
    below: &mut [i32],
    bits: &mut [u8],
    mut noise: ThresholdNoise,
) {
    let width = row.len();
    let mut carry = 0i32;
    let mut below_behind = 0i32;
    let mut below_here = 0i32;
    let mut byte = 0u32;
    for x in (0..width).rev() {
        let (dot, e) = quantise(row[x] as i32 + carry + above[x + 1], noise.next());
        let (next, behind, below_share, ahead_below) = shares(e);
        below[x + 2] = below_behind + behind;
        below_behind = below_here + below_share;
        below_here = ahead_below;
        carry = next;
        // The first pixel of a byte (most significant bit) comes last.
        byte = (byte >> 1) | ((dot as u32) << 7);
        if x % 8 == 0 {
            bits[x / 8] = byte as u8;
            byte = 0;
        }
    }
    below[1] = below_behind;
}
