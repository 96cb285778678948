//! Arguments shared by the commands that read photos.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use clap::Args;
use skincal::capture::radiometry::box_filter;
use skincal::capture::{Radiometry, RgbImage, WhiteReference, load_rgb};
use skincal::color::Transfer;

use super::Failure;
use super::progress::Ui;

/// How to turn a photo's code values into light relative to white.
#[derive(Debug, Clone, Args)]
pub struct RadiometryArgs {
    /// Photo of a uniform diffuse white reflector, same camera, light, exposure and size.
    #[arg(long, value_name = "FILE", conflicts_with = "white_level")]
    pub white: Option<PathBuf>,

    /// Dark frame (lens capped, same exposure), subtracted from the photo and the white reference.
    #[arg(long, value_name = "FILE")]
    pub dark: Option<PathBuf>,

    /// Linear value of white as a fraction of full scale, one number or R,G,B [default: 1].
    #[arg(long, value_name = "L|R,G,B", value_parser = parse_white_level)]
    pub white_level: Option<[f32; 3]>,

    /// Transfer curve of the files: linear, srgb or gamma:G
    /// [default: linear for 16-bit and float files, srgb for 8-bit files].
    #[arg(long, value_name = "CURVE")]
    pub transfer: Option<Transfer>,

    /// Reflectance factor of the white reference (0..1]: results become relative to a perfect white.
    #[arg(long, value_name = "FACTOR", default_value_t = 1.0, value_parser = parse_fraction)]
    pub white_reflectance: f32,

    /// Radius in pixels of the box filter that removes the white reference photo's noise
    /// (0 = off; at most 100).
    #[arg(long, value_name = "PX", default_value_t = skincal::capture::photo_set::WHITE_SMOOTH_PX, value_parser = parse_white_smooth)]
    pub white_smooth: usize,

    /// Code values at or above this fraction of full scale are saturated and masked.
    #[arg(long, value_name = "FRACTION", default_value_t = 0.999, value_parser = parse_fraction)]
    pub saturation: f32,
}

impl RadiometryArgs {
    /// The photo `image` with the white reference and dark frame given here.
    pub fn original_files(&self, image: &Path) -> skincal::closed_loop::OriginalFiles {
        skincal::closed_loop::OriginalFiles {
            photo: image.to_path_buf(),
            white: self.white.clone(),
            dark: self.dark.clone(),
        }
    }

    /// Loads the photo and its references and assembles the radiometry,
    /// warning where the transfer choice looks wrong. Also returns the
    /// provenance entries to record in output files.
    pub fn load(
        &self,
        image_path: &Path,
        ui: &Ui,
    ) -> Result<(RgbImage, Radiometry, BTreeMap<String, String>), Failure> {
        ui.step(&format!(
            "reading {} and its references",
            image_path.display()
        ));
        // The three files decode side by side (a 20 Mpx TIFF takes ~0.3 s).
        let optional =
            |p: &Option<PathBuf>, what| p.as_deref().map(|p| load_rgb(p, what)).transpose();
        let (image, (white, dark)) = rayon::join(
            || load_rgb(image_path, "image"),
            || {
                rayon::join(
                    || optional(&self.white, "white reference"),
                    || optional(&self.dark, "dark frame"),
                )
            },
        );
        let (image, white, dark) = (image?, white?, dark?);
        let transfer = self.transfer.unwrap_or_else(|| image.default_transfer());
        if image.file_bits() == 8 && transfer == Transfer::Linear {
            ui.warn(&format!(
                "{} is an 8-bit file, which is almost always sRGB-encoded, but it is being read as LINEAR light: \
                 densities and pigment vectors will be wrong. Use --transfer srgb unless you know the file is linear.",
                image_path.display()
            ));
        } else if self.transfer.is_none() && image.file_bits() == 8 {
            ui.say(&format!(
                "note: {} is 8-bit; reading it as sRGB (override with --transfer)",
                image_path.display()
            ));
        }
        let mut radiometry = Radiometry::new(transfer);
        radiometry.saturation = self.saturation;
        radiometry.white_reflectance = self.white_reflectance;
        let mut provenance = BTreeMap::from([
            ("image".to_string(), image_path.display().to_string()),
            ("transfer".to_string(), transfer.to_string()),
        ]);
        if let Some(level) = self.white_level {
            radiometry.white = WhiteReference::Level(level);
            provenance.insert(
                "white_level".into(),
                format!("{},{},{}", level[0], level[1], level[2]),
            );
        }
        if let (Some(path), Some(white)) = (&self.white, white) {
            let white = if self.white_smooth > 0 {
                box_filter(&white, self.white_smooth)
            } else {
                white
            };
            radiometry.white = WhiteReference::Image(white);
            provenance.insert("white".into(), path.display().to_string());
            provenance.insert("white_smooth_px".into(), self.white_smooth.to_string());
        }
        if let (Some(path), Some(dark)) = (&self.dark, dark) {
            radiometry.dark = Some(dark);
            provenance.insert("dark".into(), path.display().to_string());
        }
        Ok((image, radiometry, provenance))
    }
}

fn parse_white_level(s: &str) -> Result<[f32; 3], String> {
    let values: Vec<f32> = s
        .split(',')
        .map(|p| p.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("'{s}' is not a number or R,G,B"))?;
    let level = match values.as_slice() {
        [l] => [*l; 3],
        [r, g, b] => [*r, *g, *b],
        _ => return Err(format!("'{s}': give one number or three (R,G,B)")),
    };
    if level.iter().all(|l| l.is_finite() && *l > 0.0 && *l <= 1.0) {
        Ok(level)
    } else {
        Err(format!(
            "'{s}': each level must be a fraction of full scale, 0 < level <= 1"
        ))
    }
}

/// `--white-smooth`: 0..=[`MAX_WHITE_SMOOTH_PX`] pixels, the bound a job's
/// manifest is checked against too.
///
/// [`MAX_WHITE_SMOOTH_PX`]: skincal::capture::photo_set::MAX_WHITE_SMOOTH_PX
pub fn parse_white_smooth(s: &str) -> Result<usize, String> {
    let max = skincal::capture::photo_set::MAX_WHITE_SMOOTH_PX;
    match s.trim().parse::<usize>() {
        Ok(px) if px <= max => Ok(px),
        _ => Err(format!(
            "'{s}' is not a radius in pixels 0..={max} (the box filter's work grows with it; a white reference needs a few pixels)"
        )),
    }
}

fn parse_fraction(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(f) if f > 0.0 && f <= 1.0 => Ok(f),
        _ => Err(format!(
            "'{s}' must be a fraction of full scale, 0 < f <= 1"
        )),
    }
}

/// How the plates are screened: `skincal target` (over the spec's
/// `[halftone]`) and `skincal render` (over the default spec's). The same
/// values give the same plates, byte for byte.
#[derive(Debug, Clone, Args)]
pub struct ScreenArgs {
    /// Serpentine error diffusion instead of raster order.
    #[arg(long)]
    pub serpentine: bool,
    /// Seed of the plates' threshold noise (each plate derives its own).
    #[arg(long, value_name = "N")]
    pub screen_seed: Option<u64>,
    /// Half-width of each plate's threshold noise, a fraction of full
    /// coverage (0..=0.5; 0 = one plain Floyd-Steinberg screen shared by
    /// every plate, whose dots then coincide where tones match).
    #[arg(long, value_name = "F", value_parser = parse_threshold_noise)]
    pub threshold_noise: Option<f64>,
}

impl ScreenArgs {
    /// `base` with these overrides.
    pub fn apply(
        &self,
        mut base: skincal::chart::spec::HalftoneSpec,
    ) -> skincal::chart::spec::HalftoneSpec {
        if self.serpentine {
            base.scan = skincal::halftone::Scan::Serpentine;
        }
        if let Some(seed) = self.screen_seed {
            base.seed = seed;
        }
        if let Some(noise) = self.threshold_noise {
            base.threshold_noise = noise;
        }
        base
    }
}

fn parse_threshold_noise(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if (0.0..=skincal::chart::spec::MAX_THRESHOLD_NOISE).contains(&v) => Ok(v),
        _ => Err(format!(
            "{s:?} is not a threshold noise: give a fraction of full coverage 0..={} (default {})",
            skincal::chart::spec::MAX_THRESHOLD_NOISE,
            skincal::chart::spec::DEFAULT_THRESHOLD_NOISE
        )),
    }
}
