//! `skincal separate`: melanin, hemoglobin and shading maps of a photo.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use clap::Args;
use skincal::capture::image_file::{encode_f32_tiff, encode_srgb_preview_png};
use skincal::capture::radiometry::densities;
use skincal::capture::{Radiometry, RgbImage};
use skincal::io::{OutputFile, read_text, write_all_atomic};
use skincal::pigment::{
    BasisFile, Component, Decomposer, PigmentBasis, PigmentMaps, SeparationSummary,
};

use super::Failure;
use super::args::RadiometryArgs;
use super::progress::Ui;

/// Separate a photo into melanin, hemoglobin and shading maps with a basis.
///
/// Writes melanin.tiff, hemoglobin.tiff and shading.tiff (32-bit float,
/// density units, NaN where masked), PNG previews of the three component
/// images (melanin only, hemoglobin only, shading; relative to white) and
/// separation.json (basis, value ranges, percentiles, masked pixel count).
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  skincal separate face.tiff --basis basis.json -o face-maps\n  skincal separate face.tiff --basis basis.json --white white.tiff --dark dark.tiff -o face-maps"
)]
pub struct SeparateArgs {
    /// Photo to separate: PNG or TIFF (8 or 16 bit, or 32-bit float TIFF), or 8-bit JPEG.
    pub image: PathBuf,

    /// Basis file written by `skincal basis`.
    #[arg(long, value_name = "basis.json")]
    pub basis: PathBuf,

    #[command(flatten)]
    pub radiometry: RadiometryArgs,

    /// Output directory (created; existing files of the same names are replaced).
    #[arg(short, long, value_name = "OUTDIR")]
    pub output: PathBuf,
}

/// Runs `skincal separate`.
pub fn run(args: SeparateArgs, ui: &Ui) -> Result<(), Failure> {
    let basis = load_basis(&args.basis)?;
    let (image, radiometry, mut provenance) = args.radiometry.load(&args.image, ui)?;
    provenance.insert("basis".into(), args.basis.display().to_string());
    let maps = separate(&image, &radiometry, &basis, ui)?;
    let (files, summary) = separation_outputs(&args.output, &maps, &basis, provenance)?;
    ui.step("writing outputs");
    write_all_atomic(&files)?;
    ui.clear();
    print_summary(ui, &summary, &args.output);
    Ok(())
}

/// Reads and validates a basis file.
pub fn load_basis(path: &Path) -> Result<PigmentBasis, Failure> {
    let text = read_text(path)?;
    BasisFile::from_json(&text)
        .map(|f| f.basis)
        .map_err(|e| Failure::user(anyhow::anyhow!("{}: {e}", path.display())))
}

/// Decomposes every pixel of a photo.
pub fn separate(
    image: &RgbImage,
    radiometry: &Radiometry,
    basis: &PigmentBasis,
    ui: &Ui,
) -> Result<PigmentMaps, Failure> {
    ui.step("computing optical densities");
    let dens = densities(image, radiometry)?;
    ui.step(&format!("decomposing {} pixels", image.pixel_count()));
    Ok(dens.decompose(&Decomposer::new(basis), image.width, image.height))
}

/// Encodes the maps, previews and `separation.json` for `dir` (nothing is written yet).
pub fn separation_outputs(
    dir: &Path,
    maps: &PigmentMaps,
    basis: &PigmentBasis,
    provenance: BTreeMap<String, String>,
) -> Result<(Vec<OutputFile>, SeparationSummary), Failure> {
    let (w, h) = (maps.width, maps.height);
    let mut files = Vec::new();
    let mut names = BTreeMap::new();
    let layers = [
        ("melanin", &maps.melanin, Component::Melanin),
        ("hemoglobin", &maps.hemoglobin, Component::Hemoglobin),
        ("shading", &maps.shading, Component::Shading),
    ];
    for (name, map, component) in layers {
        files.push((
            dir.join(format!("{name}.tiff")),
            encode_f32_tiff(w, h, map)?,
        ));
        names.insert(format!("{name}_map"), format!("{name}.tiff"));
        let preview = encode_srgb_preview_png(w, h, &maps.component_image(basis, component))?;
        files.push((dir.join(format!("{name}.png")), preview));
        names.insert(format!("{name}_component"), format!("{name}.png"));
    }
    names.insert("summary".into(), "separation.json".into());
    let summary = SeparationSummary::new(maps, basis, names, provenance);
    files.push((dir.join("separation.json"), summary.to_json().into_bytes()));
    Ok((files, summary))
}

fn print_summary(ui: &Ui, s: &SeparationSummary, dir: &Path) {
    ui.say(&format!(
        "{}x{} pixels, {} masked ({:.2} %)",
        s.width,
        s.height,
        s.masked_pixels,
        100.0 * s.masked_pixels as f64 / (s.width * s.height).max(1) as f64
    ));
    for (name, summary) in [
        ("melanin", &s.melanin),
        ("hemoglobin", &s.hemoglobin),
        ("shading", &s.shading),
    ] {
        match summary {
            Some(m) => ui.say(&format!(
                "{name:<11} p1 {:7.4}  median {:7.4}  p99 {:7.4}  (min {:.4}, max {:.4})",
                m.p1, m.p50, m.p99, m.min, m.max
            )),
            None => ui.say(&format!("{name:<11} every pixel masked")),
        }
    }
    ui.say(&format!(
        "wrote {}/{{melanin,hemoglobin,shading}}.{{tiff,png}} and separation.json",
        dir.display()
    ));
}
