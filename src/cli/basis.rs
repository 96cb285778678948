//! `skincal basis`: estimate the melanin/hemoglobin basis of a skin region.

use std::path::PathBuf;

use clap::Args;
use skincal::capture::Radiometry;
use skincal::capture::image_file::load_mask;
use skincal::capture::radiometry::densities;
use skincal::capture::{Region, RgbImage, Roi};
use skincal::io::write_atomic;
use skincal::pigment::shading_zero::{
    BEST_LIT_PERCENTILE, SMOOTHING_SHARE, best_lit_shading, shift_shading_zero,
};
use skincal::pigment::{
    BasisFile, Decomposer, EstimationOptions, EstimationReport, PigmentBasis, ShadingZero,
    estimate_basis,
};

use super::Failure;
use super::args::RadiometryArgs;
use super::progress::Ui;

/// Estimate the pigment basis (melanin and hemoglobin vectors) from a skin photo.
///
/// PCA of the optical densities gives the skin-colour plane, shading is
/// removed along (1,1,1), FastICA finds the two pigment directions
/// (Tsumura et al. 1999, 2003). Choose a region of skin with visible
/// variation in both pigments (freckles, redness) and little specular shine.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  skincal basis face.tiff -o basis.json\n  skincal basis face.tiff --roi 800,600,1200,900 --white white.tiff --dark dark.tiff -o basis.json\n  skincal basis phone.jpg --transfer srgb --mask cheek.png -o basis.json"
)]
pub struct BasisArgs {
    /// Skin photo: PNG or TIFF (8 or 16 bit, or 32-bit float TIFF), or 8-bit JPEG.
    pub image: PathBuf,

    /// Region to estimate from, in pixels: left,top,width,height [default: whole image].
    #[arg(long, value_name = "X,Y,W,H")]
    pub roi: Option<Roi>,

    /// Mask image of the same size: pixels with non-zero value are used.
    #[arg(long, value_name = "MASK.png")]
    pub mask: Option<PathBuf>,

    #[command(flatten)]
    pub radiometry: RadiometryArgs,

    /// Percentile (0..50) of each concentration that becomes zero.
    #[arg(long, value_name = "P", default_value_t = 1.0, value_parser = parse_origin_percentile)]
    pub origin_percentile: f64,

    /// Where the shading is zero: `best-lit`, the region's best-lit part
    /// (the 2nd percentile of the shading smoothed over 5 % of the image's
    /// shorter side: a curved skin is unshaded where it faces the light), or
    /// `median`, the region's median shading (Tsumura's origin; a curved
    /// skin's mean darkening then stays in the skin's colour).
    #[arg(long, value_enum, default_value_t = ShadingZero::BestLit)]
    pub shading_zero: ShadingZero,

    /// Keep the directions found in the PCA plane, without the regression refinement.
    #[arg(long)]
    pub no_refine: bool,

    /// Seed of FastICA's start and pixel subset.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,

    /// Output basis file (JSON).
    #[arg(short, long, value_name = "basis.json")]
    pub output: PathBuf,
}

/// Runs `skincal basis`.
pub fn run(args: BasisArgs, ui: &Ui) -> Result<(), Failure> {
    let (image, radiometry, mut provenance) = args.radiometry.load(&args.image, ui)?;
    let mask = args.mask.as_deref().map(load_mask).transpose()?;
    let region = Region::new(image.width, image.height, args.roi, mask)?;
    if let Some(roi) = args.roi {
        provenance.insert("roi".into(), roi.to_string());
    }
    if let Some(mask) = &args.mask {
        provenance.insert("mask".into(), mask.display().to_string());
    }
    let options = EstimationOptions {
        origin_percentile: args.origin_percentile,
        refine: !args.no_refine,
        seed: args.seed,
        ..Default::default()
    };
    let (basis, report) = estimate(&image, &radiometry, &region, &options, ui)?;
    let basis = match args.shading_zero {
        ShadingZero::Median => basis,
        ShadingZero::BestLit => {
            let (moved, k0) = zero_at_best_lit(&image, &radiometry, &region, &basis)?;
            ui.say(&format!(
                "shading   zero at the best-lit part of the region (percentile {BEST_LIT_PERCENTILE} of the shading smoothed over {:.0} % of the shorter side): the median pixel is shaded {:+.3} density",
                100.0 * SMOOTHING_SHARE,
                -k0
            ));
            provenance.insert(
                "shading_zero".into(),
                format!("best-lit: median shading {:+.4} density", -k0),
            );
            moved
        }
    };
    let file = BasisFile::new(basis, Some(report.clone()), provenance);
    ui.clear();
    print_basis(ui, &basis, &report);
    write_atomic(&args.output, file.to_json().as_bytes())?;
    ui.say(&format!("wrote {}", args.output.display()));
    Ok(())
}

/// Densities of the region's usable pixels, then the estimation.
pub fn estimate(
    image: &RgbImage,
    radiometry: &Radiometry,
    region: &Region,
    options: &EstimationOptions,
    ui: &Ui,
) -> Result<(PigmentBasis, EstimationReport), Failure> {
    ui.step("computing optical densities");
    let samples = densities(image, radiometry)?.sample(region);
    ui.step(&format!(
        "estimating the basis from {} pixels (PCA + FastICA)",
        samples.len()
    ));
    let (basis, report) = estimate_basis(&samples, options)?;
    if !report.ica.converged {
        ui.warn(&format!(
            "FastICA did not fully converge (residual {:.1e}, tolerance {:.0e}): the vectors may be imprecise; try a larger region or another --seed",
            report.ica.residual, report.ica.tolerance
        ));
    }
    if report.naming_ambiguous {
        ui.warn(
            "the B-vs-G naming rule did not hold cleanly (melanin should have B > G, hemoglobin G >= B): check the transfer curve and white reference",
        );
    }
    Ok((basis, report))
}

/// `basis` with its shading's zero moved to the region's best-lit part
/// ([`skincal::pigment::shading_zero`]), and the shift `k0` (the best-lit
/// part's shading on the median-zero scale, ≤ 0).
fn zero_at_best_lit(
    image: &RgbImage,
    radiometry: &Radiometry,
    region: &Region,
    basis: &PigmentBasis,
) -> Result<(PigmentBasis, f64), Failure> {
    let (w, h) = (image.width, image.height);
    let maps = densities(image, radiometry)?.decompose(&Decomposer::new(basis), w, h);
    let mut usable = vec![false; w * h];
    region.indices().for_each(|i| usable[i] = true);
    let k0 = best_lit_shading(&maps.shading, w, h, &usable)
        .ok_or_else(|| {
        Failure::user(anyhow::anyhow!(
            "no usable pixel is left in the region to place the shading's zero: enlarge the ROI or mask"
        ))
    })?;
    Ok((shift_shading_zero(basis, k0)?, k0))
}

/// Prints the vectors, their angle, the plane's explained variance and the ICA diagnostics.
pub fn print_basis(ui: &Ui, basis: &PigmentBasis, report: &EstimationReport) {
    let v = |x: [f64; 3]| format!("({:.4}, {:.4}, {:.4})", x[0], x[1], x[2]);
    let lines = [
        format!("melanin     {}", v(basis.melanin)),
        format!("hemoglobin  {}", v(basis.hemoglobin)),
        format!("angle       {:.2}°", basis.angle_deg()),
        format!("origin      {}", v(basis.origin)),
        format!(
            "plane       {:.2} % of the density variance (eigenvalues {:.2e}, {:.2e}, {:.2e})",
            100.0 * report.plane_explained_variance,
            report.eigenvalues[0],
            report.eigenvalues[1],
            report.eigenvalues[2]
        ),
        format!(
            "ICA         {} (fixed-point residual {:.1e}, tolerance {:.0e}) on {} of {} pixels; non-Gaussianity z = {:.0}, {:.0}",
            if report.ica.converged {
                "converged"
            } else {
                "NOT converged"
            },
            report.ica.residual,
            report.ica.tolerance,
            report.ica.samples,
            report.pixels,
            report.ica.non_gaussianity_z[0],
            report.ica.non_gaussianity_z[1]
        ),
        format!(
            "refinement  moved melanin {:.2}°, hemoglobin {:.2}°",
            report.refinement_shift_deg[0], report.refinement_shift_deg[1]
        ),
    ];
    for line in &lines {
        ui.say(line);
    }
}

fn parse_origin_percentile(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(p) if (0.0..50.0).contains(&p) => Ok(p),
        _ => Err(format!(
            "'{s}' must be a percentile from 0 up to (not including) 50"
        )),
    }
}
