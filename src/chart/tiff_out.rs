//! TIFF encoders for printer plates: 1-bit halftone planes and masks, and
//! 8-bit contone CMYK, with the x and y resolutions in the TIFF tags.
//!
//! The `tiff` crate has no 1-bit colour type; the bilevel directory is
//! written tag by tag (TIFF 6.0, section 3: bilevel images).

use std::io::Cursor;

use tiff::encoder::{Rational, TiffEncoder, colortype};
use tiff::tags::{ResolutionUnit, Tag};

use super::ChartError;
use crate::halftone::BitPlane;

fn encode_error(what: &str) -> impl Fn(tiff::TiffError) -> ChartError + '_ {
    move |e| ChartError::Encode(format!("{what}: {e}"))
}

/// A 1-bit TIFF (uncompressed, `WhiteIsZero`: bit 1 = ink) at `dpi` (x, y).
pub fn encode_bilevel(plane: &BitPlane, dpi: [u32; 2]) -> Result<Vec<u8>, ChartError> {
    let err = encode_error("1-bit TIFF");
    let mut buf = Cursor::new(Vec::new());
    {
        let mut tiff = TiffEncoder::new(&mut buf).map_err(&err)?;
        let mut dir = tiff.image_directory().map_err(&err)?;
        let offset = dir.write_data(plane.as_bytes()).map_err(&err)?;
        let (w, h) = (plane.width() as u32, plane.height() as u32);
        dir.write_tag(Tag::ImageWidth, w).map_err(&err)?;
        dir.write_tag(Tag::ImageLength, h).map_err(&err)?;
        dir.write_tag(Tag::BitsPerSample, 1u16).map_err(&err)?;
        dir.write_tag(Tag::Compression, 1u16).map_err(&err)?;
        dir.write_tag(Tag::PhotometricInterpretation, 0u16)
            .map_err(&err)?;
        dir.write_tag(Tag::StripOffsets, offset as u32)
            .map_err(&err)?;
        dir.write_tag(Tag::SamplesPerPixel, 1u16).map_err(&err)?;
        dir.write_tag(Tag::RowsPerStrip, h).map_err(&err)?;
        dir.write_tag(Tag::StripByteCounts, plane.as_bytes().len() as u32)
            .map_err(&err)?;
        dir.write_tag(Tag::XResolution, Rational { n: dpi[0], d: 1 })
            .map_err(&err)?;
        dir.write_tag(Tag::YResolution, Rational { n: dpi[1], d: 1 })
            .map_err(&err)?;
        dir.write_tag(Tag::ResolutionUnit, ResolutionUnit::Inch.to_u16())
            .map_err(&err)?;
        dir.finish().map_err(&err)?;
    }
    Ok(buf.into_inner())
}

/// An 8-bit CMYK TIFF (Deflate, fastest level: the flat patches of a chart
/// shrink to about 1 % of 212 MB) whose rows come from `fill_row(y, row)`
/// (`row` is `width * 4` bytes, C M Y K per pixel, 255 = full ink).
pub fn encode_cmyk8<F: FnMut(usize, &mut [u8])>(
    width: usize,
    height: usize,
    dpi: [u32; 2],
    mut fill_row: F,
) -> Result<Vec<u8>, ChartError> {
    let err = encode_error("CMYK TIFF");
    let mut buf = Cursor::new(Vec::new());
    {
        let mut tiff = TiffEncoder::new(&mut buf).map_err(&err)?.with_compression(
            tiff::encoder::Compression::Deflate(tiff::encoder::DeflateLevel::Fast),
        );
        let mut image = tiff
            .new_image::<colortype::CMYK8>(width as u32, height as u32)
            .map_err(&err)?;
        image.x_resolution(Rational { n: dpi[0], d: 1 });
        image.y_resolution(Rational { n: dpi[1], d: 1 });
        image.resolution_unit(ResolutionUnit::Inch);
        // tiff 0.11 compresses only through `write_data` (its `write_strip`
        // alone writes the strips uncompressed but tags them compressed), so
        // the whole plate is assembled first: width * height * 4 bytes.
        let mut data = vec![0u8; width * height * 4];
        for (y, row) in data.chunks_mut(width * 4).enumerate() {
            fill_row(y, row);
        }
        image.write_data(&data).map_err(&err)?;
    }
    Ok(buf.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;
    use tiff::decoder::{Decoder, DecodingResult};

    #[test]
    fn bilevel_reads_back_with_its_resolution() {
        let mut plane = BitPlane::new(13, 5);
        plane.set(0, 0, true);
        plane.set(12, 4, true);
        let bytes = encode_bilevel(&plane, [720, 1200]).unwrap();
        let mut dec = Decoder::new(Cursor::new(&bytes)).unwrap();
        assert_eq!(dec.dimensions().unwrap(), (13, 5));
        assert_eq!(dec.get_tag_u32(Tag::BitsPerSample).unwrap(), 1);
        let xres = dec.get_tag_u32_vec(Tag::XResolution).unwrap();
        let yres = dec.get_tag_u32_vec(Tag::YResolution).unwrap();
        assert_eq!((xres[0] / xres[1], yres[0] / yres[1]), (720, 1200));
        // The `image` crate decodes it too (as 8-bit grey, 0 = ink for WhiteIsZero).
        let img = image::load_from_memory(&bytes).unwrap().to_luma8();
        assert_eq!(img.get_pixel(0, 0).0[0], 0);
        assert_eq!(img.get_pixel(1, 0).0[0], 255);
        assert_eq!(img.get_pixel(12, 4).0[0], 0);
    }

    #[test]
    fn cmyk_reads_back() {
        let bytes = encode_cmyk8(3, 130, [360, 600], |y, row| {
            for (x, px) in row.chunks_mut(4).enumerate() {
                px.copy_from_slice(&[x as u8, y as u8, 7, 255]);
            }
        })
        .unwrap();
        let mut dec = Decoder::new(Cursor::new(&bytes)).unwrap();
        assert_eq!(dec.dimensions().unwrap(), (3, 130));
        match dec.read_image().unwrap() {
            DecodingResult::U8(v) => {
                assert_eq!(&v[..4], &[0, 0, 7, 255]);
                let last = (129 * 3 + 2) * 4;
                assert_eq!(&v[last..last + 4], &[2, 129, 7, 255]);
            }
            _ => panic!("not 8-bit"),
        }
    }
}
