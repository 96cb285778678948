//! The virtual printer characterised as a vendor characterises a printer:
//! the CMYK chart of [`super::cmyk_chart`] printed, read patch by patch
//! with a spectrophotometer ([`super::spectrophotometer`]), and written as
//! the ArgyllCMS pair `printer-characterisation.ti1` (the device values)
//! and `printer-characterisation.ti3` (device values and measurements, the
//! file `colprof` builds a CMYK output profile from).

use std::path::Path;

use super::cmyk_chart::{CmykChart, patch_set};
use super::print_photo::PrintPhotoOptions;
use super::printer::VirtualPrinter;
use super::spectral::{BANDS, Spectrum, wavelength};
use super::spectrophotometer::Spectrophotometer;
use crate::chart::cgats::{CMYK_XYZ_FIELDS, CgatsHeader, CmykPatch, cgats_document, cmyk_ti1};
use crate::color::colorimetry::{self, xyz_of_reflectance};
use crate::color::expected::ExpectedColour;

/// File name stem of the pair.
pub const FILE_STEM: &str = "printer-characterisation";
/// Inset of the instrument's aperture from each patch edge, mm: the 3 mm
/// patches are read over their central 2 × 2 mm, clear of the halftone's
/// start-up at each patch edge and of the neighbours' light spread.
pub const APERTURE_INSET_MM: f64 = 0.5;

/// A characterisation run.
pub struct Characterisation {
    /// The printer's name.
    pub printer: String,
    /// Seed of the print (its defects) and, offset by one, of the readings.
    pub seed: u64,
    /// The chart.
    pub chart: CmykChart,
    /// Mean spectral reflectance of each patch, 0..1, in patch order.
    pub reflectance: Vec<Spectrum>,
    /// CIE XYZ (1931 2°, D50) of each, a perfect white reflector at Y = 1.
    pub xyz: Vec<[f64; 3]>,
}

/// Prints the chart on `printer` (its defects seeded with `seed`), on the
/// printer's grid (as every print), and reads every patch with the default instrument
/// (its noise seeded with `seed + 1`).
pub fn characterise(printer: &VirtualPrinter, seed: u64) -> Characterisation {
    let chart = CmykChart::new(&patch_set());
    let planes = chart.plates();
    let options = PrintPhotoOptions {
        printer: printer.clone(),
        seed,
        ..Default::default()
    };
    let apertures: Vec<[f64; 4]> = chart
        .patches
        .iter()
        .map(|p| {
            let [x0, y0, x1, y1] = p.rect_mm();
            let i = APERTURE_INSET_MM;
            [x0 + i, y0 + i, x1 - i, y1 - i]
        })
        .collect();
    let reflectance = Spectrophotometer::default().read(
        &chart.sheet,
        &planes,
        &options,
        &apertures,
        seed.wrapping_add(1),
    );
    let xyz = reflectance
        .iter()
        .map(|r| xyz_of_reflectance(r, &colorimetry::D50))
        .collect();
    Characterisation {
        printer: printer.name.clone(),
        seed,
        chart,
        reflectance,
        xyz,
    }
}

/// CMYK (0..1) as ArgyllCMS's percentages.
fn percent(cmyk: &[f64; 4]) -> String {
    cmyk.map(|v| format!("{:.4}", 100.0 * v)).join(" ")
}

impl Characterisation {
    /// `printer-characterisation.ti1`: the chart's device values in
    /// ArgyllCMS's target form (CTI1, `COLOR_REP "CMYK"`, `CMYK_C…K` in %).
    pub fn ti1(&self, originator: &str, created: &str) -> String {
        let patches: Vec<CmykPatch> = self
            .chart
            .patches
            .iter()
            .map(|p| CmykPatch {
                id: p.id,
                location: &p.location,
                cmyk: p.cmyk,
            })
            .collect();
        let descriptor = format!(
            "skincal virtual printer '{}' CMYK characterisation chart: {} patches, one CMYK layer on white",
            self.printer,
            self.chart.patches.len()
        );
        // The expected colours printtarg lays the chart out with: the
        // virtual ujf-like printer's vendor profile (for another printer an
        // approximation, as targen's built-in model is).
        cmyk_ti1(
            &descriptor,
            (originator, created),
            &patches,
            &ExpectedColour::virtual_printer(),
        )
    }

    /// `printer-characterisation.ti3`: the measurements as ArgyllCMS's
    /// `chartread` writes a spectrophotometer's (CTI3, `DEVICE_CLASS
    /// "OUTPUT"`, `COLOR_REP "CMYK_XYZ"`): CMYK (%), XYZ D50 scaled so that
    /// a perfect white reflector has Y = 100 (Argyll's reflective scale: the
    /// paper white reads below 100 and `colprof` takes the media white from
    /// the data), and the spectral reflectance `SPEC_400…SPEC_700` in %.
    pub fn ti3(&self, originator: &str, created: &str) -> String {
        let rows = self
            .chart
            .patches
            .iter()
            .zip(&self.xyz)
            .zip(&self.reflectance)
            .map(|((p, xyz), r)| {
                let xyz = xyz.map(|v| format!("{:.4}", 100.0 * v)).join(" ");
                let spectrum = r
                    .iter()
                    .map(|v| format!("{:.3}", 100.0 * v))
                    .collect::<Vec<_>>()
                    .join(" ");
                format!(
                    "{} \"{}\" {} {xyz} {spectrum}",
                    p.id,
                    p.location,
                    percent(&p.cmyk)
                )
            });
        let descriptor = format!(
            "skincal virtual printer '{}' CMYK characterisation: {} patches read with the virtual spectrophotometer (2 x 2 mm aperture, 45/0, D50, CIE 1931 2 deg), print seed {}",
            self.printer,
            self.chart.patches.len(),
            self.seed
        );
        let bands = BANDS.to_string();
        let (first, last) = (
            format!("{:.6}", wavelength(0)),
            format!("{:.6}", wavelength(BANDS - 1)),
        );
        let header = CgatsHeader {
            kind: "CTI3",
            descriptor: &descriptor,
            originator,
            created,
            extra: &[
                ("DEVICE_CLASS", "OUTPUT"),
                ("COLOR_REP", "CMYK_XYZ"),
                ("SPECTRAL_BANDS", &bands),
                ("SPECTRAL_START_NM", &first),
                ("SPECTRAL_END_NM", &last),
            ],
        };
        let mut fields: Vec<String> = CMYK_XYZ_FIELDS.map(String::from).to_vec();
        fields.extend((0..BANDS).map(|b| format!("SPEC_{:03.0}", wavelength(b))));
        let fields: Vec<&str> = fields.iter().map(String::as_str).collect();
        cgats_document(&header, &fields, &[], rows)
    }

    /// Both files under `dir`, as `(path, bytes)`, for one atomic write.
    pub fn files(
        &self,
        dir: &Path,
        originator: &str,
        created: &str,
    ) -> Vec<(std::path::PathBuf, Vec<u8>)> {
        vec![
            (
                dir.join(format!("{FILE_STEM}.ti1")),
                self.ti1(originator, created).into_bytes(),
            ),
            (
                dir.join(format!("{FILE_STEM}.ti3")),
                self.ti3(originator, created).into_bytes(),
            ),
        ]
    }
}
