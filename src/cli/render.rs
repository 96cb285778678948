//! `skincal render`: a skin photo and a calibration become a print job.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use skincal::calibration::registry::resolve;
use skincal::calibration::{Calibration, CalibrationRef};
use skincal::capture::Roi;
use skincal::chart::spec::StackSpec;
use skincal::closed_loop::record_original;
use skincal::io::write_all_atomic;
use skincal::pigment::PigmentMaps;
use skincal::render::conventional::conventional_stack;
use skincal::render::{
    CONVENTIONAL_SCREEN, MissingStack, RenderSettings, calibration_for_stack,
    conventional_converter, render, render_conventional_job,
};

use super::Failure;
use super::args::RadiometryArgs;
use super::progress::Ui;
use super::separate::separate;

/// Turn a skin photo into print-ready layers with a published calibration.
///
/// Separates the photo with the calibration's basis, predicts per printer
/// dot the CMYK of the melanin and of the hemoglobin layer (the calibration's
/// baked table; concentrations outside the calibrated range are compressed
/// softly into it and counted, see `render::soft_compress`), resamples to the printer's x/y resolution at --width-mm,
/// halftones with Floyd-Steinberg and writes the layer stack as `skincal
/// target` does (1-bit plates, contone CMYK, white/clear masks, manifest.json),
/// so `skincal simulate print-photo` can print and photograph it. Masked
/// pixels (background) get no ink.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  skincal render face.tiff --white white.tiff --calibration ujf-skin@3 --registry /shared/calibrations --width-mm 100 -o print\n  skincal render hand.tiff --calibration cal/ujf-skin/v0001.json --roi 200,100,800,600 --width-mm 60 --clear 1,4,2 -o print\n  skincal render face.tiff --white white.tiff --calibration ujf-skin@3 --registry cal --width-mm 100 --conventional -o conventional"
)]
pub struct RenderArgs {
    /// The skin photo.
    pub image: PathBuf,
    /// NAME@VERSION (or NAME for the latest) in --registry, or a calibration file.
    #[arg(long, value_name = "NAME@VERSION|FILE")]
    pub calibration: String,
    /// The registry directory for NAME@VERSION.
    #[arg(long, value_name = "DIR", env = "SKINCAL_REGISTRY")]
    pub registry: Option<PathBuf>,
    #[command(flatten)]
    pub radiometry: RadiometryArgs,
    /// Print only this rectangle of the photo: X,Y,W,H in pixels.
    #[arg(long, value_name = "X,Y,W,H")]
    pub roi: Option<Roi>,
    /// Printed width in mm; the height follows the photo's (or ROI's) aspect.
    #[arg(long, value_name = "MM")]
    pub width_mm: f64,
    /// Clear layers N1,N2,N3 (top, between the layers, under hemoglobin):
    /// prints with the calibration's models for that stack, refused when it
    /// holds none (the calibration's first stack by default).
    #[arg(long, value_name = "N1,N2,N3", value_parser = skincal::chart::stack::parse_clear)]
    pub clear: Option<[u32; 3]>,
    /// With --clear: print a stack the calibration holds no models for with
    /// its first stack's models (an uncalibrated comparison, as the
    /// clear-layer study's extra samples).
    #[arg(long, requires = "clear")]
    pub any_stack: bool,
    /// The paper's conventional comparison instead, no calibration: the
    /// photo's sRGB through the ICC profile into one CMYK layer (in the
    /// melanin layer's place), no clear layers between or under it (n2 =
    /// n3 = 0). The calibration names the printer: its resolution, top
    /// clear layers, white and ICC profile (used when the file is on this
    /// machine, else the virtual printer's vendor profile, perceptual); the
    /// screen is plain Floyd-Steinberg, as the profile was measured with
    /// (the screen flags override it).
    #[arg(long, conflicts_with_all = ["clear", "any_stack", "roi"])]
    pub conventional: bool,
    #[command(flatten)]
    pub screen: super::args::ScreenArgs,
    /// Output directory.
    #[arg(short, long, value_name = "PRINT_DIR")]
    pub output: PathBuf,
}

/// Loads a calibration named on the command line.
pub fn load_calibration(
    reference: &str,
    registry: Option<&PathBuf>,
) -> Result<(Calibration, String), Failure> {
    match CalibrationRef::parse(reference)? {
        CalibrationRef::File(p) => {
            let c = Calibration::load(&p)?;
            Ok((c, p.display().to_string()))
        }
        CalibrationRef::Registry { name, version } => {
            let registry = registry.ok_or_else(|| {
                Failure::user(anyhow::anyhow!(
                    "--calibration {reference} names a registry entry: pass --registry DIR (or give the file path)"
                ))
            })?;
            let path = resolve(registry, &name, version)?;
            let c = Calibration::load(&path)?;
            let id = c.id();
            Ok((c, id))
        }
    }
}

fn crop(maps: PigmentMaps, roi: Roi) -> Result<PigmentMaps, Failure> {
    maps.crop(&roi).ok_or_else(|| {
        Failure::user(anyhow::anyhow!(
            "--roi {roi} is outside the {}x{} photo",
            maps.width,
            maps.height
        ))
    })
}

/// Runs `skincal render`.
pub fn run(args: RenderArgs, ui: &Ui) -> Result<(), Failure> {
    let started = Instant::now();
    let (calibration, id) = load_calibration(&args.calibration, args.registry.as_ref())?;
    let calibration = match args.clear {
        Some(clear) => {
            let missing = if args.any_stack {
                MissingStack::FirstStack
            } else {
                MissingStack::Refuse
            };
            let (chosen, own) = calibration_for_stack(&calibration, clear, missing)?;
            if !own {
                ui.warn(&format!(
                    "{id} holds no models for clear stack {},{},{}: printing it with those of {} (--any-stack)",
                    clear[0],
                    clear[1],
                    clear[2],
                    skincal::calibration::stacks::clear_label(&calibration.device.stack)
                ));
            }
            chosen
        }
        None => calibration,
    };
    let (image, radiometry, _) = args.radiometry.load(&args.image, ui)?;
    let original = record_original(
        &args.radiometry.original_files(&args.image),
        &radiometry,
        args.radiometry.white_smooth,
        args.roi.map(Roi::to_array),
    )?;
    let job = if args.conventional {
        let (converter, warning) = conventional_converter(&calibration);
        if let Some(w) = warning {
            ui.warn(&w);
        }
        ui.step("converting, resampling and halftoning the conventional layer");
        let settings = RenderSettings {
            width_mm: args.width_mm,
            stack: conventional_stack(calibration.device.stack),
            halftone: args.screen.apply(CONVENTIONAL_SCREEN),
            source: args.image.display().to_string(),
            calibration_id: id.clone(),
            original: Some(original),
        };
        render_conventional_job(&image, &radiometry, &calibration, &converter, &settings)?
    } else {
        let mut maps = separate(&image, &radiometry, &calibration.basis, ui)?;
        if let Some(roi) = args.roi {
            maps = crop(maps, roi)?;
        }
        let stack = match args.clear {
            Some([n1, n2, n3]) => StackSpec {
                n1,
                n2,
                n3,
                ..calibration.device.stack
            },
            None => calibration.device.stack,
        };
        ui.step("predicting, resampling and halftoning the layers");
        let settings = RenderSettings {
            width_mm: args.width_mm,
            stack,
            halftone: args
                .screen
                .apply(skincal::chart::ChartSpec::default_spec().halftone),
            source: args.image.display().to_string(),
            calibration_id: id.clone(),
            original: Some(original),
        };
        render(&maps, &calibration, &settings)?
    };
    ui.step("writing the plates");
    let files: Vec<(PathBuf, Vec<u8>)> = job
        .files
        .into_iter()
        .map(|(name, bytes)| (args.output.join(name), bytes))
        .collect();
    write_all_atomic(&files)?;
    ui.clear();
    let info = job.manifest.render.as_ref().expect("render info");
    let chart = &job.manifest.chart;
    ui.say(&format!(
        "{id} ({}): {:.1} x {:.1} mm, {} x {} dots at {} x {} dpi; {} background dots without ink, {} dots outside the calibrated range (compressed softly into it)",
        info.method,
        chart.width_mm,
        chart.height_mm,
        chart.width_px,
        chart.height_px,
        chart.dpi[0],
        chart.dpi[1],
        info.masked_dots,
        info.clamped_dots
    ));
    let inked = info.dots.saturating_sub(info.masked_dots).max(1);
    let share = info.clamped_dots as f64 / inked as f64;
    if share > OUT_OF_RANGE_WARNING_SHARE {
        ui.warn(&format!(
            "{:.1} % of the inked dots lie outside the calibrated range (darker or lighter than any chart patch) and print compressed: calibrate with a chart whose levels come from this skin (`skincal target --levels-from`)",
            100.0 * share
        ));
    }
    ui.say(&format!(
        "wrote {} in {:.1} s",
        args.output.display(),
        started.elapsed().as_secs_f64()
    ));
    Ok(())
}

/// Share of inked dots outside the calibrated range above which `render` warns.
const OUT_OF_RANGE_WARNING_SHARE: f64 = 0.001;
