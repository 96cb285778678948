//! `camera.json`: a camera characterised from a photographed colour checker
//! (`skincal camera`) — the files it came from, where the checker was
//! found, every model fitted with its CIEDE2000 scores, the one selected,
//! and each patch's reading against its reference.
//!
//! The reference is the checker's CIELAB (D50): built in (the ColorChecker
//! Classic from published spectra, [`crate::color::checker`]) or read from
//! a CGATS file as X-Rite and ArgyllCMS ship them (`SAMPLE_ID` or
//! `SAMPLE_NAME` A1..D6, and `LAB_L LAB_A LAB_B` or `XYZ_X XYZ_Y XYZ_Z`
//! with white Y = 100), e.g. ArgyllCMS's `ref/ColorChecker.cie`.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::checker::CheckerReading;
use crate::color::appearance::delta_e00;
use crate::color::camera_model::{
    CameraColorimetry, DELTA_E00_ROUNDING, DeltaE00Summary, FittedModel, ModelKind, fit_and_score,
};
use crate::color::checker::{self, PATCHES};
use crate::color::colorimetry::{LabWhite, lab_of_xyz};
use crate::format::{FileFormat, FormatError, SelfCheck};
use crate::io::InputFile;

/// The format name of `camera.json`.
pub const CAMERA_FORMAT: &str = "skincal.camera";
/// Version of the `camera.json` schema.
/// 1.1.0: the file carries its own seal (`checksum`, see [`crate::record_seal`]).
pub const CAMERA_SCHEMA_VERSION: &str = "1.1.0";
/// The first schema whose files carry their own seal.
pub const CAMERA_SEALED_SINCE: &str = "1.1.0";
/// `camera.json`'s format, for [`crate::format`]'s check.
pub const CAMERA: FileFormat = FileFormat {
    name: CAMERA_FORMAT,
    version: CAMERA_SCHEMA_VERSION,
    file: "camera.json",
    written_by: "`skincal camera`",
};

/// The built-in reference's description.
pub const BUILTIN_REFERENCE: &str = "built-in: ColorChecker Classic, CIELAB D50 (CIE 1931 2°) of Ohta's (1997) spectra at 400-700 nm";

/// What the checker's patches should read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CheckerReference {
    /// Where the values come from ([`BUILTIN_REFERENCE`] or the file read).
    pub source: String,
    /// CIELAB (D50) of each patch, row-major from A1 (dark skin).
    pub lab_d50: Vec<[f64; 3]>,
}

impl CheckerReference {
    /// The built-in reference.
    pub fn builtin() -> Self {
        Self {
            source: BUILTIN_REFERENCE.into(),
            lab_d50: checker::builtin_reference_lab().to_vec(),
        }
    }

    /// Reads a CGATS reference file (see the module's notes). The message
    /// names the file and what is missing.
    pub fn read(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            format!(
                "cannot read the checker reference '{}': {e}",
                path.display()
            )
        })?;
        let lab = parse_cgats_reference(&text)
            .map_err(|e| format!("checker reference '{}': {e}", path.display()))?;
        Ok(Self {
            source: path.display().to_string(),
            lab_d50: lab.to_vec(),
        })
    }

    /// The values as a fixed array.
    pub fn lab_array(&self) -> [[f64; 3]; PATCHES] {
        std::array::from_fn(|i| self.lab_d50[i])
    }
}

/// The 24 patches' CIELAB (D50) of a CGATS reference file.
///
/// Hand-written: the one CGATS crate on crates.io is a small single-author
/// project, and reading one table of numbers needs a few lines.
fn parse_cgats_reference(text: &str) -> Result<[[f64; 3]; PATCHES], String> {
    let tokens: Vec<&str> = text
        .lines()
        .map(|l| l.split('#').next().unwrap_or(""))
        .flat_map(str::split_whitespace)
        .collect();
    let between = |start: &str, end: &str| -> Option<&[&str]> {
        let a = tokens.iter().position(|t| *t == start)?;
        let b = a + tokens[a..].iter().position(|t| *t == end)?;
        Some(&tokens[a + 1..b])
    };
    let fields = between("BEGIN_DATA_FORMAT", "END_DATA_FORMAT")
        .ok_or("no BEGIN_DATA_FORMAT ... END_DATA_FORMAT block")?;
    let data = between("BEGIN_DATA", "END_DATA").ok_or("no BEGIN_DATA ... END_DATA block")?;
    let field = |name: &str| fields.iter().position(|f| f.eq_ignore_ascii_case(name));
    let id = field("SAMPLE_ID").or_else(|| field("SAMPLE_NAME"));
    let (columns, xyz) = match (field("LAB_L"), field("LAB_A"), field("LAB_B")) {
        (Some(l), Some(a), Some(b)) => ([l, a, b], false),
        _ => match (field("XYZ_X"), field("XYZ_Y"), field("XYZ_Z")) {
            (Some(x), Some(y), Some(z)) => ([x, y, z], true),
            _ => {
                return Err("it has neither LAB_L LAB_A LAB_B nor XYZ_X XYZ_Y XYZ_Z fields".into());
            }
        },
    };
    let n = fields.len();
    if data.len() % n != 0 {
        return Err(format!(
            "its data has {} values, not a whole number of {n}-field rows",
            data.len()
        ));
    }
    let rows = data.len() / n;
    if rows != PATCHES {
        return Err(format!(
            "it has {rows} patches; a ColorChecker Classic has {PATCHES}"
        ));
    }
    let mut lab: [Option<[f64; 3]>; PATCHES] = [None; PATCHES];
    for (r, row) in data.chunks(n).enumerate() {
        let index = match id {
            Some(k) => {
                let name = row[k].trim_matches('"');
                checker::index_of_label(name)
                    .ok_or_else(|| format!("row {}: '{name}' is not a patch label A1..D6", r + 1))?
            }
            None => r,
        };
        let mut v = [0.0; 3];
        for (c, &k) in columns.iter().enumerate() {
            v[c] = row[k]
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("row {}: '{}' is not a number", r + 1, row[k]))?;
        }
        let value = if xyz {
            lab_of_xyz(v.map(|x| x / 100.0), LabWhite::D50)
        } else {
            v
        };
        if lab[index].replace(value).is_some() {
            return Err(format!("patch {} appears twice", checker::label(index)));
        }
    }
    Ok(std::array::from_fn(|i| {
        lab[i].expect("24 distinct rows fill every patch")
    }))
}

/// One patch of the checker as read and fitted.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PatchRecord {
    /// A1..D6.
    pub label: String,
    /// Its name.
    pub name: String,
    /// Camera linear RGB relative to white.
    pub camera_rgb: [f64; 3],
    /// Relative standard deviation in its window.
    pub relative_std: f64,
    /// Reference CIELAB (D50).
    pub reference_lab: [f64; 3],
    /// CIELAB (D50) through the selected model.
    pub fitted_lab: [f64; 3],
    /// Their CIEDE2000.
    pub delta_e00: f64,
}

/// `camera.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CameraFile {
    /// [`CAMERA_FORMAT`].
    pub format: String,
    /// [`CAMERA_SCHEMA_VERSION`].
    pub schema_version: String,
    /// Files read, by role (photo, white, dark, reference), with SHA-256.
    pub inputs: BTreeMap<String, InputFile>,
    /// The reference's source.
    pub reference: String,
    /// Where the checker was found: photo pixels of its corners (A1's first, clockwise).
    pub corners_px: [[f64; 2]; 4],
    /// Correlation of the read colours with the reference (orientation check).
    pub correlation: f64,
    /// Every model fitted.
    pub models: Vec<FittedModel>,
    /// The model used: the lowest leave-one-out mean ΔE00.
    pub selected: ModelKind,
    /// The patches, A1..D6.
    pub patches: Vec<PatchRecord>,
}

impl CameraFile {
    /// The file for a reading, its reference and fitted models.
    pub fn new(
        reading: &CheckerReading,
        reference: &CheckerReference,
        models: Vec<FittedModel>,
        selected: usize,
        inputs: BTreeMap<String, InputFile>,
    ) -> Self {
        let chosen = &models[selected];
        let patches = (0..PATCHES)
            .map(|i| PatchRecord {
                label: checker::label(i),
                name: checker::NAMES[i].into(),
                camera_rgb: reading.patches[i].rgb,
                relative_std: reading.patches[i].relative_std,
                reference_lab: reference.lab_d50[i],
                fitted_lab: chosen.transform.lab(reading.patches[i].rgb),
                delta_e00: chosen.patch_delta_e00[i],
            })
            .collect();
        Self {
            format: CAMERA_FORMAT.into(),
            schema_version: CAMERA_SCHEMA_VERSION.into(),
            inputs,
            reference: reference.source.clone(),
            corners_px: reading.corners_px,
            correlation: reading.correlation,
            selected: chosen.transform.kind,
            models,
            patches,
        }
    }

    /// Reads and checks `path`: its header, its own seal, then its
    /// figures against the readings it keeps.
    pub fn read(path: &Path) -> Result<Self, FormatError> {
        let text = crate::format::read_to_string(path)?;
        let file: CameraFile = CAMERA.parse_json(path, &text)?;
        crate::record_seal::check_seal(&CAMERA, path, &text, CAMERA_SEALED_SINCE)?;
        CAMERA.self_check(path, file)
    }

    /// The file's text with its own seal.
    pub fn to_json(&self) -> String {
        crate::record_seal::sealed_json(self).expect("a camera file serialises")
    }

    /// The selected model.
    pub fn selected_model(&self) -> &FittedModel {
        self.models
            .iter()
            .find(|m| m.transform.kind == self.selected)
            .expect("checked on reading: the selected model is in the file")
    }

    /// The colorimetry the closed loop uses with this camera.
    pub fn colorimetry(&self) -> CameraColorimetry {
        let m = self.selected_model();
        CameraColorimetry::Characterised {
            transform: m.transform.clone(),
            loo_mean_delta_e00: m.loo_delta_e00.mean,
        }
    }
}

impl SelfCheck for CameraFile {
    fn self_check(&self) -> Result<(), String> {
        if self.models.is_empty() {
            return Err("models is empty".into());
        }
        for (i, m) in self.models.iter().enumerate() {
            m.transform
                .check()
                .map_err(|e| format!("models[{i}]: {e}"))?;
            for (what, s) in [
                ("fit_delta_e00", m.fit_delta_e00),
                ("loo_delta_e00", m.loo_delta_e00),
            ] {
                if !(s.mean.is_finite() && s.mean >= 0.0 && s.max >= s.mean) {
                    return Err(format!(
                        "models[{i}].{what} is mean {} max {}, expected 0 <= mean <= max",
                        s.mean, s.max
                    ));
                }
            }
        }
        if !self
            .models
            .iter()
            .any(|m| m.transform.kind == self.selected)
        {
            return Err(format!(
                "selected is {}, which is not among the models",
                self.selected.name()
            ));
        }
        if self.patches.len() != PATCHES {
            return Err(format!(
                "patches has {} entries, expected {PATCHES}",
                self.patches.len()
            ));
        }
        if !(-1.0..=1.0).contains(&self.correlation) {
            return Err(format!(
                "correlation is {}, expected -1..1",
                self.correlation
            ));
        }
        self.check_figures()
    }
}

impl CameraFile {
    /// Re-derives every model's figures from the checker readings the file
    /// keeps (`patches`: camera RGB and reference CIELAB) and refuses a
    /// file whose figures are not its readings': the stated fit ΔE00 must
    /// be what the stored matrix gives on the readings, the matrix must be
    /// the readings' own least-squares fit (same fit ΔE00 as a refit), the
    /// stated leave-one-out ΔE00 what a refit gives, and the selected
    /// model the one with the lowest leave-one-out mean — each within
    /// [`DELTA_E00_ROUNDING`]. 24 patches: a few dozen 24 × 6 solves.
    fn check_figures(&self) -> Result<(), String> {
        for (i, p) in self.patches.iter().enumerate() {
            if p.camera_rgb
                .iter()
                .chain(&p.reference_lab)
                .any(|v| !v.is_finite())
            {
                return Err(format!(
                    "patches[{i}] holds a camera_rgb or reference_lab that is not a finite number"
                ));
            }
        }
        let rgb: Vec<[f64; 3]> = self.patches.iter().map(|p| p.camera_rgb).collect();
        let lab: Vec<[f64; 3]> = self.patches.iter().map(|p| p.reference_lab).collect();
        let mut loo_means = Vec::with_capacity(self.models.len());
        for (i, m) in self.models.iter().enumerate() {
            let at = format!("models[{i}] ({})", m.transform.kind.name());
            if m.patch_delta_e00.len() != PATCHES {
                return Err(format!(
                    "{at}.patch_delta_e00 has {} entries, expected {PATCHES}",
                    m.patch_delta_e00.len()
                ));
            }
            let own: Vec<f64> = rgb
                .iter()
                .zip(&lab)
                .map(|(&c, &want)| delta_e00(m.transform.lab(c), want))
                .collect();
            let own = DeltaE00Summary::of(&own);
            agree(
                &at,
                "fit_delta_e00",
                "the stored matrix gives on the stored readings",
                own,
                m.fit_delta_e00,
            )?;
            let refit = fit_and_score(m.transform.kind, &rgb, &lab)
                .map_err(|e| format!("{at}: the stored readings cannot be refitted: {e}"))?;
            agree(
                &at,
                "matrix",
                "a refit of the stored readings gives",
                refit.fit_delta_e00,
                own,
            )?;
            agree(
                &at,
                "loo_delta_e00",
                "a refit of the stored readings gives",
                refit.loo_delta_e00,
                m.loo_delta_e00,
            )?;
            loo_means.push((m.transform.kind, refit.loo_delta_e00.mean));
        }
        let selected = loo_means
            .iter()
            .find(|(k, _)| *k == self.selected)
            .map_or(f64::NAN, |(_, v)| *v);
        if let Some((best, mean)) = loo_means
            .iter()
            .find(|(_, v)| *v < selected - DELTA_E00_ROUNDING)
        {
            return Err(format!(
                "selected is {} (leave-one-out mean ΔE00 {selected:.3}), but {} has the lower {mean:.3} on the stored readings",
                self.selected.name(),
                best.name()
            ));
        }
        Ok(())
    }
}

/// `stated` within [`DELTA_E00_ROUNDING`] of `derived` (mean and max), or
/// an error naming the model, the figure and both values.
fn agree(
    at: &str,
    field: &str,
    how: &str,
    derived: DeltaE00Summary,
    stated: DeltaE00Summary,
) -> Result<(), String> {
    let close = |a: f64, b: f64| (a - b).abs() <= DELTA_E00_ROUNDING;
    if close(derived.mean, stated.mean) && close(derived.max, stated.max) {
        return Ok(());
    }
    let (what, stated_as) = if field == "matrix" {
        (
            "the stored matrix is not the least-squares fit of the stored readings",
            "the matrix gives",
        )
    } else {
        (
            "it does not belong to the stored readings",
            "the file states",
        )
    };
    Err(format!(
        "{at}.{field}: {what} — ΔE00 mean / max {} {:.3} / {:.3}, {stated_as} {:.3} / {:.3}",
        how, derived.mean, derived.max, stated.mean, stated.max
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A camera file fitted on a non-colorimetric camera's readings of the
    /// built-in checker: a cross-talk mix of XYZ, bent per patch.
    fn camera_file() -> CameraFile {
        let reference = CheckerReference::builtin();
        let mix = [[0.9, 0.3, -0.1], [-0.2, 1.1, 0.1], [0.05, -0.1, 1.0]];
        let patches = reference
            .lab_d50
            .iter()
            .enumerate()
            .map(|(i, &lab)| {
                let xyz = crate::color::colorimetry::xyz_of_lab(lab, LabWhite::D50);
                let bend = 1.0 + 0.03 * (i as f64 * 1.7).sin();
                super::super::checker::PatchReading {
                    rgb: std::array::from_fn(|c| {
                        bend * (0..3).map(|k| mix[c][k] * xyz[k]).sum::<f64>()
                    }),
                    pixels: 100,
                    relative_std: 0.01,
                }
            })
            .collect();
        let reading = CheckerReading {
            corners_px: [[0.0, 0.0], [10.0, 0.0], [10.0, 7.0], [0.0, 7.0]],
            correlation: 0.99,
            patches,
        };
        let rgb: Vec<[f64; 3]> = reading.patches.iter().map(|p| p.rgb).collect();
        let (models, selected) =
            crate::color::camera_model::fit_all(&rgb, &reference.lab_d50).unwrap();
        CameraFile::new(&reading, &reference, models, selected, BTreeMap::new())
    }

    #[test]
    fn a_camera_file_checks_its_figures_against_its_readings() {
        let good = camera_file();
        assert!(good.models[0].fit_delta_e00.mean > 0.1, "not a perfect fit");
        assert_eq!(good.self_check(), Ok(()));
        // Through a file: every digit survives, the check passes.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("camera.json");
        std::fs::write(&path, good.to_json()).unwrap();
        assert_eq!(CameraFile::read(&path).unwrap(), good);
        // Changed after writing: refused by its seal.
        let text = good.to_json().replacen("0.", "1.", 1);
        std::fs::write(&path, text).unwrap();
        let e = CameraFile::read(&path).unwrap_err().to_string();
        assert!(e.contains("re-run `skincal camera`"), "{e}");
        let selected = good
            .models
            .iter()
            .position(|m| m.transform.kind == good.selected)
            .unwrap();
        let fails = |f: &dyn Fn(&mut CameraFile), hint: &str| {
            let mut file = good.clone();
            f(&mut file);
            let e = file.self_check().unwrap_err();
            assert!(e.contains(hint), "expected {hint:?} in {e:?}");
            // Through a file too, where JSON can hold the edit (not NaN or ∞).
            // Resealed, as a hand editor would: the figures are refused.
            let text = file.to_json();
            if !text.contains("null") {
                std::fs::write(&path, text).unwrap();
                let e = CameraFile::read(&path).unwrap_err().to_string();
                assert!(e.contains("camera.json") && e.contains(hint), "{e}");
            }
        };
        let matrix = |f: fn(f64) -> f64| {
            move |file: &mut CameraFile| {
                for row in &mut file.models[selected].transform.matrix {
                    row.iter_mut().for_each(|v| *v = f(*v));
                }
            }
        };
        fails(&matrix(|_| 0.0), "singular");
        fails(&matrix(|v| -v), "fit_delta_e00");
        fails(&matrix(|v| 2.0 * v), "fit_delta_e00");
        fails(&matrix(|v| v * 1.05), "fit_delta_e00");
        fails(
            &|f| {
                f.models[selected].transform.matrix[1] =
                    f.models[selected].transform.matrix[0].clone()
            },
            "singular",
        );
        fails(
            &|f| f.models[selected].transform.matrix[0][0] = f64::NAN,
            "not finite",
        );
        fails(
            &|f| f.models[selected].loo_delta_e00.mean *= 0.5,
            "loo_delta_e00",
        );
        fails(
            &|f| f.models[selected].fit_delta_e00.mean += 0.1,
            "fit_delta_e00",
        );
        // The matrix changed with its stated figure to match: not the fit of the readings.
        fails(
            &|f| {
                let m = &mut f.models[selected];
                m.transform.matrix[0][0] *= 1.05;
                let rgb: Vec<[f64; 3]> = f.patches.iter().map(|p| p.camera_rgb).collect();
                let lab: Vec<[f64; 3]> = f.patches.iter().map(|p| p.reference_lab).collect();
                let own: Vec<f64> = rgb
                    .iter()
                    .zip(&lab)
                    .map(|(&c, &w)| delta_e00(m.transform.lab(c), w))
                    .collect();
                m.fit_delta_e00 = DeltaE00Summary::of(&own);
            },
            "least-squares fit",
        );
        fails(
            &|f| f.patches[4].camera_rgb[2] = f64::INFINITY,
            "patches[4]",
        );
        fails(&|f| f.patches[4].camera_rgb[2] *= 1.5, "does not belong");
        let other = good.models[1 - selected].transform.kind;
        let worse = good.models[1 - selected].loo_delta_e00.mean
            > good.models[selected].loo_delta_e00.mean + DELTA_E00_ROUNDING;
        if worse {
            fails(&|f| f.selected = other, "selected is");
        }
    }

    #[test]
    fn reads_argyll_and_xrite_style_references() {
        let mut text = String::from(
            "CGATS.17\nNUMBER_OF_FIELDS 4\nBEGIN_DATA_FORMAT\nSAMPLE_ID LAB_L LAB_A LAB_B\nEND_DATA_FORMAT\nNUMBER_OF_SETS 24\nBEGIN_DATA\n",
        );
        // Rows in reverse order, Argyll's A01 spelling: the labels place them.
        for i in (0..PATCHES).rev() {
            let l = checker::label(i);
            let argyll = format!("{}{:02}", &l[..1], &l[1..].parse::<usize>().unwrap());
            text += &format!("{argyll} {} {} {}\n", 10.0 + i as f64, i as f64 - 5.0, 0.5);
        }
        text += "END_DATA\n";
        let lab = parse_cgats_reference(&text).unwrap();
        for (i, v) in lab.iter().enumerate() {
            assert_eq!(*v, [10.0 + i as f64, i as f64 - 5.0, 0.5]);
        }
        let xyz = "BEGIN_DATA_FORMAT\nSAMPLE_NAME XYZ_X XYZ_Y XYZ_Z\nEND_DATA_FORMAT\nBEGIN_DATA\n"
            .to_string()
            + &(0..PATCHES)
                .map(|i| format!("\"{}\" 96.422 100 82.521\n", checker::label(i)))
                .collect::<String>()
            + "END_DATA\n";
        let lab = parse_cgats_reference(&xyz).unwrap();
        assert!((lab[3][0] - 100.0).abs() < 1e-6 && lab[3][1].abs() < 1e-3);
    }

    #[test]
    fn refuses_broken_references_naming_the_problem() {
        let head = "BEGIN_DATA_FORMAT\nSAMPLE_ID LAB_L LAB_A LAB_B\nEND_DATA_FORMAT\nBEGIN_DATA\n";
        let rows = |n: usize| -> String {
            (0..n)
                .map(|i| format!("{} 50 0 0\n", checker::label(i)))
                .collect()
        };
        let cases = [
            (format!("{head}{}END_DATA\n", rows(23)), "23 patches"),
            (
                format!("{head}{}A1 50 0 0\nEND_DATA\n", rows(23)),
                "appears twice",
            ),
            (
                format!("{head}{}Z9 50 0 0\nEND_DATA\n", rows(23)),
                "not a patch label",
            ),
            (
                format!("{head}{}D6 x 0 0\nEND_DATA\n", rows(23)),
                "not a number",
            ),
            (
                "BEGIN_DATA_FORMAT\nSAMPLE_ID RGB_R\nEND_DATA_FORMAT\nBEGIN_DATA\nEND_DATA\n"
                    .to_string(),
                "neither",
            ),
            ("hello".to_string(), "BEGIN_DATA_FORMAT"),
        ];
        for (text, want) in cases {
            let e = parse_cgats_reference(&text).unwrap_err();
            assert!(e.contains(want), "{e} (wanted {want})");
        }
    }
}
