//! Whether an image file is complete: a JPEG or PNG cut short by a few
//! bytes (an interrupted copy) decodes without error in the `image` crate,
//! its last rows silently grey or missing. A chart read from such a photo
//! would be measured wrong, so the file's own end markers are checked first.
//!
//! Hand-written because the decoders do not report it: a JPEG must end its
//! last scan with an EOI marker (ITU-T T.81, B.2.1), a PNG with its IEND
//! chunk (PNG specification, 5.6). TIFF needs no check: its decoder fails on
//! strips that run past the end of the file.

/// `Err` with the reason when `bytes` is a JPEG or PNG that ends early.
pub fn check_complete(bytes: &[u8]) -> Result<(), String> {
    if bytes.starts_with(&[0xFF, 0xD8]) {
        return jpeg(bytes);
    }
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        return png(bytes);
    }
    Ok(())
}

const TRUNCATED_JPEG: &str = "the JPEG ends before its end-of-image marker (the file is cut short)";

/// Walks the marker segments (skipping each by its length, so thumbnails in
/// APP segments are not mistaken for the image's end) and the entropy-coded
/// data after each SOS, until EOI.
fn jpeg(b: &[u8]) -> Result<(), String> {
    let mut i = 2;
    loop {
        // Fill bytes (0xFF) may precede a marker.
        while i < b.len() && b[i] == 0xFF && b.get(i + 1) == Some(&0xFF) {
            i += 1;
        }
        if i + 1 >= b.len() {
            return Err(TRUNCATED_JPEG.into());
        }
        if b[i] != 0xFF {
            return Err(format!("the JPEG is damaged: no marker at byte {i}"));
        }
        let marker = b[i + 1];
        match marker {
            0xD9 => return Ok(()),
            // Standalone markers without a length.
            0x01 | 0xD0..=0xD7 => i += 2,
            _ => {
                if i + 3 >= b.len() {
                    return Err(TRUNCATED_JPEG.into());
                }
                let len = usize::from(u16::from_be_bytes([b[i + 2], b[i + 3]]));
                if len < 2 || i + 2 + len > b.len() {
                    return Err(TRUNCATED_JPEG.into());
                }
                i += 2 + len;
                if marker == 0xDA {
                    i = after_entropy_data(b, i).ok_or_else(|| TRUNCATED_JPEG.to_string())?;
                }
            }
        }
    }
}

/// The index of the first marker after a scan's entropy-coded data (`0xFF`
/// followed by anything but a stuffed `0x00` or a restart marker).
fn after_entropy_data(b: &[u8], mut i: usize) -> Option<usize> {
    while i + 1 < b.len() {
        if b[i] == 0xFF && !matches!(b[i + 1], 0x00 | 0xD0..=0xD7 | 0xFF) {
            return Some(i);
        }
        i += 1;
    }
    None
}

fn png(b: &[u8]) -> Result<(), String> {
    const IEND: [u8; 12] = [0, 0, 0, 0, b'I', b'E', b'N', b'D', 0xAE, 0x42, 0x60, 0x82];
    if b.ends_with(&IEND) {
        Ok(())
    } else {
        Err("the PNG does not end with its IEND chunk (the file is cut short)".into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::{ImageFormat, RgbImage};

    fn encoded(format: ImageFormat) -> Vec<u8> {
        let img = RgbImage::from_fn(64, 48, |x, y| image::Rgb([x as u8 * 4, y as u8 * 5, 90]));
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, format).unwrap();
        out.into_inner()
    }

    #[test]
    fn whole_files_pass_and_any_cut_is_caught() {
        for format in [ImageFormat::Jpeg, ImageFormat::Png] {
            let whole = encoded(format);
            assert_eq!(check_complete(&whole), Ok(()), "{format:?}");
            for cut in [1, 2, 5, 13, whole.len() / 2] {
                assert!(
                    check_complete(&whole[..whole.len() - cut]).is_err(),
                    "{format:?} cut by {cut} bytes passed"
                );
            }
        }
    }

    #[test]
    fn other_files_are_left_to_their_decoder() {
        assert_eq!(check_complete(b"II*\0rest of a tiff"), Ok(()));
        assert_eq!(check_complete(b""), Ok(()));
    }
}
