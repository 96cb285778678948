//! Image files in and out: 8/16-bit PNG and TIFF, 8-bit JPEG and 32-bit
//! float TIFF in; float TIFF maps, 16-bit TIFF photos and 8-bit PNG previews out.

use std::io::Cursor;
use std::path::Path;

use image::{DynamicImage, ImageFormat, ImageReader};

use super::CaptureError;
use crate::color::Transfer;

/// Code values of an RGB image, interleaved R, G, B, row-major.
#[derive(Debug, Clone)]
pub enum Samples {
    /// Integer code values widened to 16 bits (8-bit `x` becomes `x * 257`).
    U16 {
        /// Interleaved RGB, 0..=65535.
        data: Vec<u16>,
        /// Bit depth of the file (8 or 16).
        file_bits: u8,
    },
    /// Floating-point values, 1.0 = full scale (32-bit float TIFF).
    F32(Vec<f32>),
}

/// An RGB image as read from a file, before any transfer or reference correction.
#[derive(Debug, Clone)]
pub struct RgbImage {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Code values.
    pub samples: Samples,
}

impl RgbImage {
    /// Number of pixels.
    pub fn pixel_count(&self) -> usize {
        self.width * self.height
    }

    /// Bit depth of the source file (8, 16, or 32 for float).
    pub fn file_bits(&self) -> u8 {
        match &self.samples {
            Samples::U16 { file_bits, .. } => *file_bits,
            Samples::F32(_) => 32,
        }
    }

    /// The transfer to assume when the user gives none: sRGB for 8-bit files
    /// (almost always sRGB-encoded), linear for 16-bit and float files.
    pub fn default_transfer(&self) -> Transfer {
        if self.file_bits() == 8 {
            Transfer::Srgb
        } else {
            Transfer::Linear
        }
    }

    /// Value of sample `i` (interleaved index) as a fraction of full scale.
    #[inline]
    pub fn normalised(&self, i: usize) -> f32 {
        match &self.samples {
            Samples::U16 { data, .. } => data[i] as f32 / 65535.0,
            Samples::F32(data) => data[i],
        }
    }
}

/// Loads an RGB image. `what` names the file's role in error messages.
/// Alpha channels are dropped; greyscale images are refused.
pub fn load_rgb(path: &Path, what: &'static str) -> Result<RgbImage, CaptureError> {
    let img = decode(path, what)?;
    let (width, height) = (img.width() as usize, img.height() as usize);
    let samples = match img {
        DynamicImage::ImageLuma8(_)
        | DynamicImage::ImageLumaA8(_)
        | DynamicImage::ImageLuma16(_)
        | DynamicImage::ImageLumaA16(_) => {
            return Err(CaptureError::NotRgb {
                what,
                path: path.to_path_buf(),
            });
        }
        DynamicImage::ImageRgb8(_) | DynamicImage::ImageRgba8(_) => Samples::U16 {
            data: img
                .to_rgb8()
                .into_raw()
                .into_iter()
                .map(|v| v as u16 * 257)
                .collect(),
            file_bits: 8,
        },
        // Moved, not copied (`to_rgb16` clones: 120 MB for a 20 Mpx photo).
        DynamicImage::ImageRgb16(buffer) => Samples::U16 {
            data: buffer.into_raw(),
            file_bits: 16,
        },
        DynamicImage::ImageRgba16(_) => Samples::U16 {
            data: img.to_rgb16().into_raw(),
            file_bits: 16,
        },
        other => Samples::F32(other.to_rgb32f().into_raw()),
    };
    Ok(RgbImage {
        width,
        height,
        samples,
    })
}

/// Loads a single-channel 32-bit float TIFF (a pigment map as
/// [`encode_f32_tiff`] writes it, NaN kept): width, height and values. Read
/// with the `tiff` crate: `image` decodes no single-channel float images.
pub fn load_map(path: &Path, what: &'static str) -> Result<(usize, usize, Vec<f32>), CaptureError> {
    use tiff::decoder::{Decoder, DecodingResult};
    let decode_error = |reason: String| CaptureError::Decode {
        what,
        path: path.to_path_buf(),
        reason: crate::format::clip(&reason),
    };
    let bytes = std::fs::read(path).map_err(|e| CaptureError::Open {
        what,
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    super::complete::check_complete(&bytes).map_err(decode_error)?;
    let read = || -> Result<(usize, usize, Vec<f32>), String> {
        let mut decoder = Decoder::new(Cursor::new(&bytes)).map_err(|e| e.to_string())?;
        let (w, h) = decoder.dimensions().map_err(|e| e.to_string())?;
        if decoder.colortype().map_err(|e| e.to_string())? != tiff::ColorType::Gray(32) {
            return Err("not a single-channel 32-bit float TIFF".into());
        }
        match decoder.read_image().map_err(|e| e.to_string())? {
            DecodingResult::F32(v) if v.len() == w as usize * h as usize => {
                Ok((w as usize, h as usize, v))
            }
            _ => Err("not a single-channel 32-bit float TIFF".into()),
        }
    };
    crate::io::contain_panic(read)
        .map_err(|what| decode_error(format!("the decoder failed: {what}")))?
        .map_err(decode_error)
}

/// Loads a mask image (any format, any channels): true where the luminance is non-zero.
pub fn load_mask(path: &Path) -> Result<(usize, usize, Vec<bool>), CaptureError> {
    let img = decode(path, "mask")?;
    let luma = img.to_luma16();
    Ok((
        luma.width() as usize,
        luma.height() as usize,
        luma.into_raw().into_iter().map(|v| v > 0).collect(),
    ))
}

/// Opens and decodes any PNG, TIFF or JPEG, naming its role in errors.
fn decode(path: &Path, what: &'static str) -> Result<DynamicImage, CaptureError> {
    let open_error = |e: std::io::Error| CaptureError::Open {
        what,
        path: path.to_path_buf(),
        reason: e.to_string(),
    };
    let decode_error = |reason: String| CaptureError::Decode {
        what,
        path: path.to_path_buf(),
        reason: crate::format::clip(&reason),
    };
    let bytes = std::fs::read(path).map_err(open_error)?;
    super::complete::check_complete(&bytes).map_err(decode_error)?;
    let reader = ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(open_error)?;
    crate::io::contain_panic(|| reader.decode())
        .map_err(|what| decode_error(format!("the decoder failed: {what}")))?
        .map_err(|e| decode_error(e.to_string()))
}

/// Encodes a single-channel 32-bit float TIFF (NaN kept as NaN).
pub fn encode_f32_tiff(width: usize, height: usize, data: &[f32]) -> Result<Vec<u8>, CaptureError> {
    encode_tiff::<tiff::encoder::colortype::Gray32Float>(width, height, data, "float TIFF")
}

/// Encodes an interleaved 16-bit RGB TIFF.
pub fn encode_rgb16_tiff(
    width: usize,
    height: usize,
    data: &[u16],
) -> Result<Vec<u8>, CaptureError> {
    encode_tiff::<tiff::encoder::colortype::RGB16>(width, height, data, "16-bit TIFF")
}

fn encode_tiff<C: tiff::encoder::colortype::ColorType>(
    width: usize,
    height: usize,
    data: &[C::Inner],
    what: &str,
) -> Result<Vec<u8>, CaptureError>
where
    [C::Inner]: tiff::encoder::TiffValue,
{
    let mut buf = Cursor::new(Vec::new());
    let enc = |e: tiff::TiffError| CaptureError::Encode {
        what: what.into(),
        reason: e.to_string(),
    };
    tiff::encoder::TiffEncoder::new(&mut buf)
        .map_err(enc)?
        .write_image::<C>(width as u32, height as u32, data)
        .map_err(enc)?;
    Ok(buf.into_inner())
}

/// Encodes linear RGB relative to white (1 = white) as an 8-bit sRGB PNG
/// preview; values are clipped to 0..1 and NaN (masked) becomes black.
pub fn encode_srgb_preview_png(
    width: usize,
    height: usize,
    linear: &[[f32; 3]],
) -> Result<Vec<u8>, CaptureError> {
    let bytes: Vec<u8> = linear
        .iter()
        .flat_map(|px| {
            px.map(|v| {
                let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
                (Transfer::Srgb.from_linear(v) * 255.0).round() as u8
            })
        })
        .collect();
    let img = image::RgbImage::from_raw(width as u32, height as u32, bytes).ok_or_else(|| {
        CaptureError::Encode {
            what: "PNG preview".into(),
            reason: "pixel count does not match the size".into(),
        }
    })?;
    let mut buf = Cursor::new(Vec::new());
    img.write_to(&mut buf, ImageFormat::Png)
        .map_err(|e| CaptureError::Encode {
            what: "PNG preview".into(),
            reason: e.to_string(),
        })?;
    Ok(buf.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sixteen_bit_tiff_round_trips_through_load() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.tiff");
        let data: Vec<u16> = (0..2 * 3 * 3).map(|i| (i * 3000) as u16).collect();
        std::fs::write(&path, encode_rgb16_tiff(2, 3, &data).unwrap()).unwrap();
        let img = load_rgb(&path, "image").unwrap();
        assert_eq!((img.width, img.height, img.file_bits()), (2, 3, 16));
        match img.samples {
            Samples::U16 { data: back, .. } => assert_eq!(back, data),
            Samples::F32(_) => panic!("float"),
        }
    }

    #[test]
    fn sixteen_bit_png_keeps_full_precision() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.png");
        let img = image::ImageBuffer::<image::Rgb<u16>, _>::from_fn(3, 2, |x, y| {
            image::Rgb([x as u16 * 1001 + 7, y as u16 * 30011, 65534])
        });
        img.save(&path).unwrap();
        let back = load_rgb(&path, "image").unwrap();
        assert_eq!(back.file_bits(), 16);
        assert_eq!(back.default_transfer(), Transfer::Linear);
        match back.samples {
            Samples::U16 { data, .. } => assert_eq!(data, img.into_raw()),
            Samples::F32(_) => panic!("float"),
        }
    }

    #[test]
    fn float_rgb_tiff_loads_as_linear_floats() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.tiff");
        let data = [0.5f32, 0.25, 0.125, 1.0, 0.0, 0.75];
        let mut buf = Cursor::new(Vec::new());
        tiff::encoder::TiffEncoder::new(&mut buf)
            .unwrap()
            .write_image::<tiff::encoder::colortype::RGB32Float>(2, 1, &data)
            .unwrap();
        std::fs::write(&path, buf.into_inner()).unwrap();
        let img = load_rgb(&path, "image").unwrap();
        assert_eq!(
            (img.file_bits(), img.default_transfer()),
            (32, Transfer::Linear)
        );
        let back: Vec<f32> = (0..6).map(|i| img.normalised(i)).collect();
        assert_eq!(back, data);
    }

    #[test]
    fn a_written_map_loads_back_and_an_rgb_photo_is_not_a_map() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.tiff");
        let data = [0.25f32, f32::NAN, -1.5, 3.0, 7.0, 0.0];
        std::fs::write(&path, encode_f32_tiff(3, 2, &data).unwrap()).unwrap();
        let (w, h, back) = load_map(&path, "map").unwrap();
        assert_eq!((w, h), (3, 2));
        assert!(back[1].is_nan());
        assert_eq!(
            [back[0], back[2], back[3], back[4], back[5]],
            [0.25, -1.5, 3.0, 7.0, 0.0]
        );
        let rgb = dir.path().join("rgb.tiff");
        std::fs::write(&rgb, encode_rgb16_tiff(1, 1, &[1, 2, 3]).unwrap()).unwrap();
        assert!(load_map(&rgb, "map").is_err());
    }

    #[test]
    fn float_tiff_keeps_values_and_nan() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.tiff");
        let data = [0.25f32, f32::NAN, -1.5, 3.0];
        std::fs::write(&path, encode_f32_tiff(2, 2, &data).unwrap()).unwrap();
        let mut dec = tiff::decoder::Decoder::new(std::fs::File::open(&path).unwrap()).unwrap();
        match dec.read_image().unwrap() {
            tiff::decoder::DecodingResult::F32(v) => {
                assert_eq!(v[0], 0.25);
                assert!(v[1].is_nan());
                assert_eq!(&v[2..], &[-1.5, 3.0]);
            }
            _ => panic!("not f32"),
        }
    }

    #[test]
    fn eight_bit_png_defaults_to_srgb_and_greyscale_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let rgb = dir.path().join("rgb.png");
        image::RgbImage::from_pixel(4, 4, image::Rgb([10, 20, 30]))
            .save(&rgb)
            .unwrap();
        let img = load_rgb(&rgb, "image").unwrap();
        assert_eq!(img.default_transfer(), Transfer::Srgb);
        assert!((img.normalised(0) - 10.0 / 255.0).abs() < 1e-6);
        let grey = dir.path().join("grey.png");
        image::GrayImage::from_pixel(4, 4, image::Luma([9]))
            .save(&grey)
            .unwrap();
        assert!(matches!(
            load_rgb(&grey, "image"),
            Err(CaptureError::NotRgb { .. })
        ));
    }
}
