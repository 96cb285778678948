//! The identity a chart or print job prints in its mark frame, so that a
//! photo can be matched with the manifest it is read against.
//!
//! A row of thin solid-K bars along the plate's bottom edge, between the
//! two lower corner fiducials: one bar place for each bit of a 16-bit code
//! and of its 8-bit check, a bar printed for a 1. The code is the first 16
//! bits of the SHA-256 of what the job prints ([`code_of`]); the check is
//! the first byte of the SHA-256 of the code ([`check_byte`]), so a misread
//! bar passes it with a chance of 1 in 256, and a row read blank or solid
//! (a print without a code, a shadow) is no code.
//!
//! The bars are 0.4 of their pitch wide and as tall as a fiducial: an
//! aspect of at least 5, which keeps them out of the registration's search
//! for squares (`capture::registration` takes blobs under 2.5 : 1). Written
//! by hand: the code is read through the registration's homography, not
//! searched for, and a marker crate (ArUco, AprilTag) would add a second,
//! unrelated detector of the same frame.

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// Bits of the code.
pub const CODE_BITS: usize = 16;
/// Bits of its check.
pub const CHECK_BITS: usize = 8;
/// Bar places in the row: the code's bits, most significant first, then the check's.
pub const BAR_PLACES: usize = CODE_BITS + CHECK_BITS;
/// Largest bar pitch, as a share of the fiducial side.
const MAX_PITCH_SHARE: f64 = 0.5;
/// Smallest bar pitch, as a share of the fiducial side: a frame with less
/// room prints no code (its photos are read with a warning, as those of
/// jobs made before the code).
const MIN_PITCH_SHARE: f64 = 0.2;
/// A bar's width as a share of its pitch.
const BAR_SHARE: f64 = 0.4;
/// Space kept free between the row and each corner fiducial, as a share of
/// the fiducial side.
const CLEARANCE_SHARE: f64 = 0.5;

/// Where a plate prints its identity code, and which code. Millimetres
/// from the plate's top-left corner, as the fiducials.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IdentityMark {
    /// The code, four lowercase hex digits (16 bits).
    pub code: String,
    /// Left edge of the first bar place, mm.
    pub x_mm: f64,
    /// Top of the bars, mm.
    pub y_mm: f64,
    /// Distance between bar places, mm.
    pub pitch_mm: f64,
    /// Width of a bar, mm (less than the pitch).
    pub bar_mm: f64,
    /// Height of a bar, mm.
    pub height_mm: f64,
}

/// The identity code of a job whose printed content is described by
/// `content` (the bytes the writer hashes: what it prints, never when).
pub fn code_of(content: &[u8]) -> u16 {
    let digest = Sha256::digest(content);
    u16::from_be_bytes([digest[0], digest[1]])
}

/// The check byte of `code`.
pub fn check_byte(code: u16) -> u8 {
    let mut hasher = Sha256::new();
    hasher.update(b"skincal identity check");
    hasher.update(code.to_be_bytes());
    hasher.finalize()[0]
}

/// The bar places of `code`: true where a bar is printed.
pub fn bits_of(code: u16) -> [bool; BAR_PLACES] {
    let word = (u32::from(code) << CHECK_BITS) | u32::from(check_byte(code));
    std::array::from_fn(|i| (word >> (BAR_PLACES - 1 - i)) & 1 == 1)
}

/// The code that `bits` spell, or `None` when their check fails.
pub fn decode(bits: &[bool; BAR_PLACES]) -> Option<u16> {
    let word = bits.iter().fold(0u32, |w, &b| (w << 1) | u32::from(b));
    let code = (word >> CHECK_BITS) as u16;
    (check_byte(code) == (word & 0xff) as u8).then_some(code)
}

/// `bits` as a string of `0` and `1`, for messages.
pub fn bit_string(bits: &[bool]) -> String {
    bits.iter().map(|&b| if b { '1' } else { '0' }).collect()
}

/// A code as the manifest writes it.
pub fn code_hex(code: u16) -> String {
    format!("{code:04x}")
}

impl IdentityMark {
    /// The row of `code` on a `width × height` mm plate whose corner
    /// fiducials are `fiducial` mm squares `margin` mm in from its edges
    /// (`chart::layout::corner_fiducials`), centred between the lower two;
    /// `None` when the room between them is too small for the code.
    pub fn place(code: u16, width: f64, height: f64, margin: f64, fiducial: f64) -> Option<Self> {
        let clearance = CLEARANCE_SHARE * fiducial;
        let room = width - 2.0 * (margin + fiducial + clearance);
        let pitch = (room / BAR_PLACES as f64).min(MAX_PITCH_SHARE * fiducial);
        if pitch.is_nan() || pitch < MIN_PITCH_SHARE * fiducial {
            return None;
        }
        let bar = BAR_SHARE * pitch;
        let extent = (BAR_PLACES - 1) as f64 * pitch + bar;
        Some(Self {
            code: code_hex(code),
            x_mm: (width - extent) / 2.0,
            y_mm: height - margin - fiducial,
            pitch_mm: pitch,
            bar_mm: bar,
            height_mm: fiducial,
        })
    }

    /// The code as a number, or why the manifest's string is not one.
    pub fn code_value(&self) -> Result<u16, String> {
        let ok = self.code.len() == 4 && self.code.chars().all(|c| c.is_ascii_hexdigit());
        ok.then(|| u16::from_str_radix(&self.code, 16).ok())
            .flatten()
            .ok_or_else(|| {
                format!(
                    "identity.code {:?} is not four hex digits",
                    crate::format::clip_to(&self.code, 40)
                )
            })
    }

    /// Left edge of bar place `i` (0-based), mm.
    pub fn place_x(&self, i: usize) -> f64 {
        self.x_mm + i as f64 * self.pitch_mm
    }

    /// The printed bars, `[x, y, width, height]` mm, in place order.
    pub fn bars(&self) -> Result<Vec<[f64; 4]>, String> {
        let bits = bits_of(self.code_value()?);
        Ok((0..BAR_PLACES)
            .filter(|&i| bits[i])
            .map(|i| [self.place_x(i), self.y_mm, self.bar_mm, self.height_mm])
            .collect())
    }

    /// Checks the mark against a `width × height` mm plate: a code, finite
    /// sizes, bars narrower than their pitch, the whole row on the plate.
    pub fn check(&self, width: f64, height: f64) -> Result<(), String> {
        self.code_value()?;
        let sizes = [
            self.x_mm,
            self.y_mm,
            self.pitch_mm,
            self.bar_mm,
            self.height_mm,
        ];
        let right = self.place_x(BAR_PLACES - 1) + self.bar_mm;
        let fits = sizes.iter().all(|v| v.is_finite())
            && self.bar_mm > 0.0
            && self.bar_mm < self.pitch_mm
            && self.height_mm > 0.0
            && self.x_mm >= 0.0
            && self.y_mm >= 0.0
            && right <= width + 1e-6
            && self.y_mm + self.height_mm <= height + 1e-6;
        if fits {
            Ok(())
        } else {
            Err("identity: its bars are not a row of thin bars on the plate".into())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_code_round_trips_and_blank_or_solid_rows_are_no_code() {
        for code in [0u16, 1, 0x1234, 0xbeef, u16::MAX] {
            assert_eq!(decode(&bits_of(code)), Some(code));
        }
        assert_eq!(decode(&[false; BAR_PLACES]), None);
        assert_eq!(decode(&[true; BAR_PLACES]), None);
        // A flipped bar is caught by this code's check (1 in 256 are not,
        // over all codes).
        let mut bits = bits_of(0x1234);
        bits[3] = !bits[3];
        assert_ne!(decode(&bits), Some(0x1234));
    }

    #[test]
    fn the_row_lies_between_the_lower_fiducials_or_is_left_out() {
        // The demo's 60 mm job: a 73 mm plate, 3 mm fiducials 2 mm in.
        let mark = IdentityMark::place(0xbeef, 73.0, 60.0, 2.0, 3.0).unwrap();
        assert!(mark.x_mm >= 2.0 + 3.0 + 1.5);
        assert!(mark.place_x(BAR_PLACES - 1) + mark.bar_mm <= 73.0 - 6.5 + 1e-9);
        assert_eq!(mark.y_mm, 55.0);
        assert!((mark.pitch_mm - 1.5).abs() < 1e-12);
        assert!(mark.height_mm / mark.bar_mm > 5.0 - 1e-9);
        mark.check(73.0, 60.0).unwrap();
        assert_eq!(
            mark.bars().unwrap().len(),
            bits_of(0xbeef).iter().filter(|b| **b).count()
        );
        // A job's plate is 13 mm wider than its image: from 14.4 mm of
        // image on the 24 bars have their 0.6 mm pitch, below it no room.
        assert!(IdentityMark::place(1, 14.0 + 13.0, 20.0, 2.0, 3.0).is_none());
        assert!(IdentityMark::place(1, 15.0 + 13.0, 20.0, 2.0, 3.0).is_some());
        let bad = IdentityMark {
            code: "xyz1".into(),
            ..mark.clone()
        };
        assert!(bad.check(73.0, 60.0).is_err());
        assert!(mark.check(40.0, 60.0).is_err());
    }
}
