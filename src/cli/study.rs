//! `skincal study clear`: the clear-layer study's print jobs, its rating
//! sheet and (with the virtual lab) objective measures per sample.

use std::path::PathBuf;
use std::time::Instant;

use clap::{Args, Subcommand};
use skincal::closed_loop::{Original, record_original};
use skincal::io::{write_all_atomic, write_atomic};
use skincal::render::conventional_converter;
use skincal::sim::lab::measure_samples;
use skincal::study::clear::StudyFile;
use skincal::study::pairs::{paper_pairs, read_pairs_file};
use skincal::study::samples::{ClearStudy, ClearStudySettings, plan_samples, render_study};

use super::Failure;
use super::args::RadiometryArgs;
use super::progress::Ui;
use super::render::load_calibration;
use super::separate::separate;

/// Studies with printed samples.
#[derive(Debug, Args)]
#[command(
    after_help = "Example:\n  skincal study clear --calibration ujf-skin --registry cal --photo hand.tiff --white white.tiff -o study"
)]
pub struct StudyArgs {
    #[command(subcommand)]
    pub command: StudyCommand,
}

#[derive(Debug, Subcommand)]
pub enum StudyCommand {
    Clear(ClearArgs),
}

/// Print one skin photo with every combination of clear layers n2 (between
/// the pigment layers) and n3 (under the hemoglobin layer), as the paper's
/// study, plus its two comparisons: two layers with single clear layers,
/// and the conventional single-layer print.
///
/// Writes samples/<id>/ (a print job per sample, as `skincal render`),
/// study.json (the samples and their stacks) and ratings-template.csv (the
/// rating sheet: a row per subject and sample, a column per adjective pair,
/// scores -5..+5; fill it in and run `skincal evaluate`). With
/// --virtual-lab every sample is printed and photographed by the virtual
/// lab and study.json gains objective measures: the closed-loop pigment-map
/// RMSE and CIEDE2000 against the photo, and the edge spread of a printed
/// hemoglobin edge (translucency).
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  skincal study clear --calibration ujf-skin --registry cal --photo hand.tiff --white white.tiff -o study\n  skincal study clear --calibration cal/ujf-skin/v0002.json --photo hand.tiff --n2 2,6 --n3 2,6 --virtual-lab -o study"
)]
pub struct ClearArgs {
    /// NAME@VERSION (or NAME) in --registry, or a calibration file.
    #[arg(long, value_name = "NAME@VERSION|FILE")]
    pub calibration: String,
    /// The registry directory for NAME@VERSION.
    #[arg(long, value_name = "DIR", env = "SKINCAL_REGISTRY")]
    pub registry: Option<PathBuf>,
    /// The skin photo every sample prints (the old spelling --image is
    /// accepted for one release).
    #[arg(long = "photo", alias = "image", value_name = "SKIN")]
    pub image: PathBuf,
    #[command(flatten)]
    pub radiometry: RadiometryArgs,
    /// Clear layers between the melanin and hemoglobin layers, one sample per value.
    #[arg(long, value_delimiter = ',', default_value = "2,4,6", value_parser = skincal::chart::stack::parse_clear_count)]
    pub n2: Vec<u32>,
    /// Clear layers under the hemoglobin layer, one sample per value.
    #[arg(long, value_delimiter = ',', default_value = "2,4,6", value_parser = skincal::chart::stack::parse_clear_count)]
    pub n3: Vec<u32>,
    /// Printed width of every sample, mm.
    #[arg(long, value_name = "MM", default_value_t = 40.0)]
    pub width_mm: f64,
    /// Print and photograph every sample with the virtual lab and measure it.
    #[arg(long)]
    pub virtual_lab: bool,
    /// The rating sheet's adjective pairs (TOML, see patches/pairs-table2.toml)
    /// [default: the paper's Table 2].
    #[arg(long, value_name = "PAIRS.toml")]
    pub pairs: Option<PathBuf>,
    /// Subjects in the rating sheet template (the paper: nine).
    #[arg(long, value_name = "N", default_value_t = 9, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub subjects: u32,
    /// Seed of the virtual lab's photos.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output directory.
    #[arg(short, long, value_name = "STUDY_DIR")]
    pub output: PathBuf,
}

/// Runs `skincal study`.
pub fn run(args: StudyArgs, ui: &Ui) -> Result<(), Failure> {
    match args.command {
        StudyCommand::Clear(a) => run_clear(a, ui),
    }
}

fn run_clear(args: ClearArgs, ui: &Ui) -> Result<(), Failure> {
    let started = Instant::now();
    if args.n2.is_empty() || args.n3.is_empty() {
        return Err(Failure::user(anyhow::anyhow!(
            "--n2 and --n3 each need at least one clear-layer count"
        )));
    }
    let pairs = match &args.pairs {
        Some(file) => read_pairs_file(file).map_err(Failure::user)?,
        None => paper_pairs(),
    };
    let (calibration, id) = load_calibration(&args.calibration, args.registry.as_ref())?;
    let (image, radiometry, _) = args.radiometry.load(&args.image, ui)?;
    let maps = separate(&image, &radiometry, &calibration.basis, ui)?;
    let (samples, other) = plan_samples(&calibration, &args.n2, &args.n3);
    if !other.is_empty() {
        let held: Vec<String> = calibration
            .stacks_held()
            .iter()
            .map(skincal::calibration::stacks::clear_label)
            .collect();
        let fitted = calibration.device.stack;
        ui.warn(&format!(
            "{id} holds models for clear stack(s) {} only: {} of the samples ({}) print with those of n2 = {}, n3 = {}",
            held.join(" and "),
            other.len(),
            other.join(", "),
            fitted.n2,
            fitted.n3
        ));
    }
    let (converter, warning) = conventional_converter(&calibration);
    if let Some(w) = warning {
        ui.warn(&w);
    }
    let settings = ClearStudySettings {
        n2: args.n2.clone(),
        n3: args.n3.clone(),
        width_mm: args.width_mm,
        pairs,
        subjects: args.subjects as usize,
        source: args.image.display().to_string(),
        calibration_id: id,
        original: record_original(
            &args.radiometry.original_files(&args.image),
            &radiometry,
            args.radiometry.white_smooth,
            None,
        )?,
    };
    let ClearStudy { mut study, files } = render_study(
        samples,
        &maps,
        &image,
        &radiometry,
        &calibration,
        &converter,
        &settings,
        &|step, done, total| ui.progress(step, done, total),
    )?;
    let files: Vec<_> = files
        .into_iter()
        .map(|(name, bytes)| (args.output.join(name), bytes))
        .collect();
    write_all_atomic(&files)?;
    ui.clear();
    ui.say(&format!(
        "{} samples rendered ({} mm wide) into {}/samples/; rating sheet {}/ratings-template.csv ({} adjective pairs, scores -5..+5)",
        study.samples.len(),
        args.width_mm,
        args.output.display(),
        args.output.display(),
        settings.pairs.len()
    ));
    if args.virtual_lab {
        let original = Original::from_photo(&image, &radiometry, &calibration.basis)?;
        study.objective = measure_samples(
            &args.output,
            &study.samples,
            &original,
            args.seed,
            &|step, done, total| ui.progress(step, done, total),
        )?;
        write_atomic(&args.output.join("study.json"), study.to_json().as_bytes())?;
        print_measures(&study, ui);
    }
    ui.say(&format!(
        "wrote {} in {:.1} s",
        args.output.join("study.json").display(),
        started.elapsed().as_secs_f64()
    ));
    Ok(())
}

fn print_measures(study: &StudyFile, ui: &Ui) {
    ui.say("sample              melanin RMSE %  hemoglobin RMSE %  dE00 mean  edge 10-90 % (mm)");
    for m in &study.objective {
        let c = &m.closed_loop;
        ui.say(&format!(
            "{:<20}{:>14.1}{:>19.1}{:>11}{:>19}",
            m.sample,
            c.maps.melanin.rmse_percent_of_range,
            c.maps.hemoglobin.rmse_percent_of_range,
            c.appearance
                .as_ref()
                .map_or("-".into(), |a| format!("{:.2}", a.mean)),
            m.edge_spread
                .as_ref()
                .map_or("-".into(), |e| format!("{:.3}", e.width))
        ));
    }
}
