//! `skincal study clear`: the clear-layer study's print jobs, its rating
//! sheet and (with the virtual lab) objective measures per sample.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, Subcommand};
use skincal::calibration::Calibration;
use skincal::closed_loop::{Original, record_original, reflectance};
use skincal::color::{CmykConverter, RenderingIntent};
use skincal::io::{utc_timestamp, write_all_atomic};
use skincal::render::{
    CONVENTIONAL_SCREEN, PrintJob, RenderSettings, render, render_conventional, render_edge_test,
};
use skincal::sim::lab;
use skincal::study::clear::{
    ObjectiveMeasures, STUDY_FORMAT, STUDY_SCHEMA_VERSION, SampleKind, StudyFile, StudySample, plan,
};
use skincal::study::pairs::{paper_pairs, read_pairs_file};
use skincal::study::ratings::template_csv;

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
    let samples = plan(&args.n2, &args.n3, calibration.device.stack);
    // Each two-layer sample prints with its own stack's models where the
    // calibration holds them; the others with the first stack's (their
    // colour differs from the prediction), named in a warning.
    let fitted = calibration.device.stack;
    let other: Vec<String> = samples
        .iter()
        .filter(|s| {
            s.kind == SampleKind::TwoLayer
                && !calibration.holds_stack([s.stack.n1, s.stack.n2, s.stack.n3])
        })
        .map(|s| s.id.clone())
        .collect();
    if !other.is_empty() {
        let held: Vec<String> = calibration
            .stacks_held()
            .iter()
            .map(skincal::calibration::stacks::clear_label)
            .collect();
        ui.warn(&format!(
            "{id} holds models for clear stack(s) {} only: {} of the samples ({}) print with those of n2 = {}, n3 = {}",
            held.join(" and "),
            other.len(),
            other.join(", "),
            fitted.n2,
            fitted.n3
        ));
    }
    let converter = conventional_converter(&calibration, ui);
    let original_record = record_original(
        &args.radiometry.original_files(&args.image),
        &radiometry,
        args.radiometry.white_smooth,
        None,
    )?;
    let settings = |stack, what: &str| RenderSettings {
        width_mm: args.width_mm,
        stack,
        halftone: skincal::chart::ChartSpec::default_spec().halftone,
        source: what.to_string(),
        calibration_id: id.clone(),
        original: Some(original_record.clone()),
    };
    let source = args.image.display().to_string();
    let photo_rgb = reflectance(&image, &radiometry)?;
    let mut files = Vec::new();
    for (i, sample) in samples.iter().enumerate() {
        ui.progress(
            &format!("rendering sample {}", sample.id),
            i as u64,
            samples.len() as u64,
        );
        let dir = args.output.join(&sample.dir);
        let job = match sample.kind {
            SampleKind::TwoLayer => {
                let own = calibration
                    .for_stack([sample.stack.n1, sample.stack.n2, sample.stack.n3])
                    .unwrap_or_else(|_| calibration.clone());
                render(&maps, &own, &settings(sample.stack, &source))?
            }
            SampleKind::Conventional => render_conventional(
                &photo_rgb,
                image.width,
                image.height,
                &converter,
                calibration.basis,
                calibration.device.dpi,
                &RenderSettings {
                    halftone: CONVENTIONAL_SCREEN,
                    ..settings(sample.stack, &source)
                },
            )?,
        };
        push_job(&mut files, &dir, job);
        if sample.kind == SampleKind::TwoLayer {
            let mut s = settings(sample.stack, "edge test print (solid hemoglobin layer)");
            s.width_mm = EDGE_PRINT_MM;
            let job = render_edge_test(
                &s,
                calibration.device.dpi,
                calibration.basis,
                calibration.device.profile.clone(),
            )?;
            push_job(&mut files, &dir.join("edge"), job);
        }
    }
    let mut study = StudyFile {
        format: STUDY_FORMAT.into(),
        schema_version: STUDY_SCHEMA_VERSION.into(),
        created: utc_timestamp(),
        producer: format!("skincal {}", env!("CARGO_PKG_VERSION")),
        source,
        calibration: id,
        width_mm: args.width_mm,
        samples,
        pairs: pairs.iter().map(|p| p.id.clone()).collect(),
        objective: Vec::new(),
    };
    let ids: Vec<String> = study.samples.iter().map(|s| s.id.clone()).collect();
    files.push((
        args.output.join("ratings-template.csv"),
        template_csv(&ids, &pairs, args.subjects as usize).into_bytes(),
    ));
    files.push((args.output.join("study.json"), study_json(&study)?));
    write_all_atomic(&files)?;
    ui.clear();
    ui.say(&format!(
        "{} samples rendered ({} mm wide) into {}/samples/; rating sheet {}/ratings-template.csv ({} adjective pairs, scores -5..+5)",
        study.samples.len(),
        args.width_mm,
        args.output.display(),
        args.output.display(),
        pairs.len()
    ));
    if args.virtual_lab {
        let original = Original::from_photo(&image, &radiometry, &calibration.basis)?;
        study.objective = measure(&args, &study.samples, &original, ui)?;
        write_all_atomic(&[(args.output.join("study.json"), study_json(&study)?)])?;
        print_measures(&study, ui);
    }
    ui.say(&format!(
        "wrote {} in {:.1} s",
        args.output.join("study.json").display(),
        started.elapsed().as_secs_f64()
    ));
    Ok(())
}

/// Width of the edge test print, mm.
const EDGE_PRINT_MM: f64 = 10.0;

fn push_job(files: &mut Vec<(PathBuf, Vec<u8>)>, dir: &Path, job: PrintJob) {
    files.extend(job.files.into_iter().map(|(n, b)| (dir.join(n), b)));
}

fn study_json(study: &StudyFile) -> Result<Vec<u8>, Failure> {
    serde_json::to_vec_pretty(study).map_err(Failure::internal)
}

/// The conventional sample's conversion, the paper's (the photo's sRGB
/// through the chart's printing profile): the calibration's ICC profile
/// file when it is on this machine (with its intent), else the virtual
/// printer's vendor profile, perceptual (with a warning when the
/// calibration names a file that is not here or cannot be used).
fn conventional_converter(calibration: &Calibration, ui: &Ui) -> CmykConverter {
    let profile = &calibration.device.profile;
    let embedded = || CmykConverter::virtual_printer(RenderingIntent::Perceptual);
    match &profile.path {
        Some(p) if p.is_file() => {
            CmykConverter::from_profile(p, profile.intent).unwrap_or_else(|e| {
                ui.warn(&format!(
                    "the conventional sample uses the virtual printer's vendor profile: {e}"
                ));
                embedded()
            })
        }
        Some(p) => {
            ui.warn(&format!(
                "the calibration's ICC profile {} is not on this machine: the conventional sample uses the virtual printer's vendor profile",
                p.display()
            ));
            embedded()
        }
        None => embedded(),
    }
}

/// Prints and photographs every sample (and its edge print) with the virtual lab.
fn measure(
    args: &ClearArgs,
    samples: &[StudySample],
    original: &Original,
    ui: &Ui,
) -> Result<Vec<ObjectiveMeasures>, Failure> {
    let root = args.output.join("samples");
    let mut out = Vec::new();
    for (i, sample) in samples.iter().enumerate() {
        ui.progress(
            &format!("printing and photographing sample {}", sample.id),
            i as u64,
            samples.len() as u64,
        );
        let (print, photo) = (
            root.join(&sample.id),
            root.join(format!("{}-photo", sample.id)),
        );
        lab::photograph_job(&print, &photo, &lab::mockup_photo_options(args.seed))?;
        let (compared, _) = lab::compare_photographed(&print, &photo, original)?;
        let edge_spread = match sample.kind {
            SampleKind::TwoLayer => {
                let edge = print.join("edge");
                let edge_photo = root.join(format!("{}-edge-photo", sample.id));
                lab::photograph_job(&edge, &edge_photo, &lab::edge_photo_options(args.seed))?;
                lab::measure_edge_photo(&edge, &edge_photo)?
            }
            SampleKind::Conventional => None,
        };
        out.push(ObjectiveMeasures {
            sample: sample.id.clone(),
            closed_loop: compared.compared.comparison,
            edge_spread,
        });
    }
    Ok(out)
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
