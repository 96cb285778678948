//! The skin photo a print job was rendered from, as the job's manifest
//! records it (`render.original`): its files with their SHA-256 and how
//! they were read, so that `skincal compare` rebuilds the same
//! [`Original`] the render saw.

use std::path::{Path, PathBuf};

use crate::capture::photo_set::{WHITE_SMOOTH_PX, radiometry_from_frames};
use crate::capture::{CaptureError, Radiometry, RgbImage, Roi, WhiteReference, load_rgb};
use crate::chart::manifest::OriginalPhoto;
use crate::io::{InputFile, IoError};
use crate::pigment::PigmentBasis;

use super::photo::Original;

/// The files of a skin photo as given to a command.
#[derive(Clone, Debug, Default)]
pub struct OriginalFiles {
    /// The photo.
    pub photo: PathBuf,
    /// Its white-reference photo.
    pub white: Option<PathBuf>,
    /// Its dark frame.
    pub dark: Option<PathBuf>,
}

impl OriginalFiles {
    /// `dir/{photo}` with `dir/white.tiff` and `dir/dark.tiff`, as a photo
    /// session hands them over (see [`crate::capture::photo_set`]).
    pub fn in_photo_set(dir: &Path, photo: &str) -> Self {
        OriginalFiles {
            photo: dir.join(photo),
            white: Some(dir.join("white.tiff")),
            dark: Some(dir.join("dark.tiff")),
        }
    }
}

/// `path` made absolute (against the working directory) with its SHA-256.
fn absolute_hashed(path: &Path) -> Result<InputFile, IoError> {
    let hashed = InputFile::hashed(path)?;
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    Ok(InputFile {
        path: absolute.display().to_string(),
        ..hashed
    })
}

/// The manifest's record of a skin photo read with `radiometry` (whose
/// white photo was smoothed by `white_smooth_px`), of which the rectangle
/// `roi` (`[x, y, w, h]` pixels) was printed.
pub fn record_original(
    files: &OriginalFiles,
    radiometry: &Radiometry,
    white_smooth_px: usize,
    roi: Option<[usize; 4]>,
) -> Result<OriginalPhoto, IoError> {
    let hashed = |p: &Option<PathBuf>| p.as_deref().map(absolute_hashed).transpose();
    Ok(OriginalPhoto {
        photo: absolute_hashed(&files.photo)?,
        white: hashed(&files.white)?,
        dark: hashed(&files.dark)?,
        white_level: match radiometry.white {
            WhiteReference::Level(l) if files.white.is_none() => Some(l),
            _ => None,
        },
        transfer: radiometry.transfer.to_string(),
        white_smooth_px,
        white_reflectance: radiometry.white_reflectance,
        saturation: radiometry.saturation,
        roi,
    })
}

/// Why a job's original cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum OriginalError {
    /// The job does not name its original.
    #[error(
        "the print job does not record its original skin photo (made before skincal recorded it, or not by `skincal render`): pass --original"
    )]
    NotRecorded,
    /// A recorded file is gone or differs from the one the job was rendered from.
    #[error(
        "the job's {role} {path} {problem}: pass --{flag} with the file the job was rendered from"
    )]
    Changed {
        /// `original photo`, `original white reference`, …
        role: &'static str,
        /// The recorded path.
        path: String,
        /// `is missing` or `has changed since the render (SHA-256 differs)`.
        problem: &'static str,
        /// The flag that overrides it.
        flag: &'static str,
    },
    /// The recorded transfer curve does not parse.
    #[error("the job's original transfer curve {0:?} is not one skincal knows")]
    Transfer(String),
    /// The recorded rectangle is not inside the photo.
    #[error("the job's original was cropped to {roi:?}, outside the {width}x{height} photo")]
    Roi {
        /// `[x, y, w, h]`.
        roi: [usize; 4],
        /// The photo's size.
        width: usize,
        height: usize,
    },
    #[error(transparent)]
    Capture(#[from] CaptureError),
    #[error(transparent)]
    Io(#[from] IoError),
}

impl OriginalError {
    /// True when the user can fix it (every case but an internal I/O fault).
    pub fn is_user_error(&self) -> bool {
        match self {
            OriginalError::Capture(e) => e.is_user_error(),
            _ => true,
        }
    }
}

/// The recorded file `recorded`, or `given` instead; a recorded file must
/// still be there with the same SHA-256.
fn pick(
    recorded: Option<&InputFile>,
    given: Option<&Path>,
    role: &'static str,
    flag: &'static str,
) -> Result<Option<PathBuf>, OriginalError> {
    if let Some(p) = given {
        return Ok(Some(p.to_path_buf()));
    }
    let Some(file) = recorded else {
        return Ok(None);
    };
    let path = PathBuf::from(&file.path);
    let changed = |problem| OriginalError::Changed {
        role,
        path: file.path.clone(),
        problem,
        flag,
    };
    if !path.is_file() {
        return Err(changed("is missing"));
    }
    if crate::io::sha256_file(&path)? != file.sha256 {
        return Err(changed("has changed since the render (SHA-256 differs)"));
    }
    Ok(Some(path))
}

/// Loads the original of a job as `record` names it, each file replaced by
/// the one in `overrides` where given (a photo given there comes with only
/// the frames given there), and builds the [`Original`] the
/// closed loop compares with (cropped to the printed rectangle). Returns
/// it with the files used.
pub fn load_original(
    record: Option<&OriginalPhoto>,
    overrides: &OriginalFiles,
    basis: &PigmentBasis,
) -> Result<(Original, OriginalFiles), OriginalError> {
    let photo_given =
        (!overrides.photo.as_os_str().is_empty()).then_some(overrides.photo.as_path());
    // The recorded frames belong to the recorded photo: another photo
    // takes only the frames given with it.
    let recorded_frame = |frame: fn(&OriginalPhoto) -> Option<&InputFile>| {
        record.filter(|_| photo_given.is_none()).and_then(frame)
    };
    let files = OriginalFiles {
        photo: pick(
            record.map(|r| &r.photo),
            photo_given,
            "original photo",
            "original",
        )?
        .ok_or(OriginalError::NotRecorded)?,
        white: pick(
            recorded_frame(|r| r.white.as_ref()),
            overrides.white.as_deref(),
            "original white reference",
            "original-white",
        )?,
        dark: pick(
            recorded_frame(|r| r.dark.as_ref()),
            overrides.dark.as_deref(),
            "original dark frame",
            "original-dark",
        )?,
    };
    let image = load_rgb(&files.photo, "original skin photo")?;
    let radiometry = original_radiometry(record, &files, &image)?;
    let original = Original::from_photo(&image, &radiometry, basis)?;
    let original = match record.and_then(|r| r.roi) {
        Some(roi) => crop(original, Roi::from_array(roi)).ok_or(OriginalError::Roi {
            roi,
            width: image.width,
            height: image.height,
        })?,
        None => original,
    };
    Ok((original, files))
}

/// The radiometry `record` describes (without one: `render`'s defaults
/// and the file's own transfer curve), with the frames of `files`.
pub(super) fn original_radiometry(
    record: Option<&OriginalPhoto>,
    files: &OriginalFiles,
    image: &RgbImage,
) -> Result<Radiometry, OriginalError> {
    let dark = files
        .dark
        .as_deref()
        .map(|p| load_rgb(p, "original dark frame"))
        .transpose()?;
    let mut radiometry = match &files.white {
        Some(p) => radiometry_from_frames(
            &load_rgb(p, "original white reference")?,
            dark,
            record.map_or(WHITE_SMOOTH_PX, |r| r.white_smooth_px),
        ),
        None => {
            let mut r = Radiometry::new(crate::color::Transfer::Linear);
            let level = record.and_then(|r| r.white_level).unwrap_or([1.0; 3]);
            r.white = WhiteReference::Level(level);
            r.dark = dark;
            r
        }
    };
    radiometry.transfer = image.default_transfer();
    if let Some(r) = record {
        radiometry.transfer = r
            .transfer
            .parse()
            .map_err(|_| OriginalError::Transfer(r.transfer.clone()))?;
        radiometry.saturation = r.saturation;
        radiometry.white_reflectance = r.white_reflectance;
    }
    Ok(radiometry)
}

/// The rectangle `roi` of an original; `None` if it is not inside.
pub fn crop(original: Original, roi: Roi) -> Option<Original> {
    let width = original.maps.width;
    Some(Original {
        maps: original.maps.crop(&roi)?,
        reflectance: roi.cut(&original.reflectance, width),
        flat_reflectance: roi.cut(&original.flat_reflectance, width),
    })
}
