//! The clear-layer study's run (`skincal study clear`): every sample's
//! print job (and a two-layer sample's edge test print), `study.json` and
//! the rating sheet. The virtual lab's measurement of the samples is
//! `sim::lab::measure_samples` (production code does not depend on the lab).

use std::path::{Path, PathBuf};

use super::clear::{STUDY_FORMAT, STUDY_SCHEMA_VERSION, SampleKind, StudyFile, StudySample, plan};
use super::pairs::AdjectivePair;
use super::ratings::template_csv;
use crate::calibration::Calibration;
use crate::capture::{Radiometry, RgbImage};
use crate::chart::ChartSpec;
use crate::chart::manifest::OriginalPhoto;
use crate::color::CmykConverter;
use crate::pigment::PigmentMaps;
use crate::render::{
    CONVENTIONAL_SCREEN, MissingStack, PrintJob, RenderError, RenderSettings,
    calibration_for_stack, render, render_conventional_job, render_edge_test,
};

/// Width of the edge test print, mm.
pub const EDGE_PRINT_MM: f64 = 10.0;

/// How to run a clear-layer study.
#[derive(Clone, Debug)]
pub struct ClearStudySettings {
    /// Clear layers between the pigment layers, one sample per value (0..=50).
    pub n2: Vec<u32>,
    /// Clear layers under the hemoglobin layer, one sample per value (0..=50).
    pub n3: Vec<u32>,
    /// Printed width of every sample, mm.
    pub width_mm: f64,
    /// The rating sheet's adjective pairs.
    pub pairs: Vec<AdjectivePair>,
    /// Subjects in the rating sheet template.
    pub subjects: usize,
    /// How the files name the skin photo.
    pub source: String,
    /// How the files name the calibration.
    pub calibration_id: String,
    /// The skin photo as every sample's manifest records it (for `compare`).
    pub original: OriginalPhoto,
}

/// A rendered study: `study.json` (without objective measures) and every
/// file to write, relative to the study directory (`samples/<id>/...`,
/// `ratings-template.csv`, `study.json`).
pub struct ClearStudy {
    pub study: StudyFile,
    pub files: Vec<(PathBuf, Vec<u8>)>,
}

impl StudyFile {
    /// The file's JSON text, pretty-printed.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a study file serialises")
    }
}

/// The study's samples ([`plan`] on the calibration's first stack) and the
/// ids of the two-layer samples whose stack the calibration holds no
/// models for (they print with its first stack's: [`MissingStack::FirstStack`]).
pub fn plan_samples(
    calibration: &Calibration,
    n2: &[u32],
    n3: &[u32],
) -> (Vec<StudySample>, Vec<String>) {
    let samples = plan(n2, n3, calibration.device.stack);
    let without: Vec<String> = samples
        .iter()
        .filter(|s| {
            s.kind == SampleKind::TwoLayer
                && !calibration.holds_stack([s.stack.n1, s.stack.n2, s.stack.n3])
        })
        .map(|s| s.id.clone())
        .collect();
    (samples, without)
}

/// Renders every sample of `samples` (from [`plan_samples`]): a two-layer
/// sample from `maps` (the photo separated with the calibration's basis)
/// with its stack's models ([`calibration_for_stack`], the first stack's
/// where the calibration lacks it), beside an edge test print of its
/// stack; the conventional sample from the photo (`image`, `radiometry`)
/// through `converter`. `progress(step, done, total)` is told each sample.
#[allow(clippy::too_many_arguments)]
pub fn render_study(
    samples: Vec<StudySample>,
    maps: &PigmentMaps,
    image: &RgbImage,
    radiometry: &Radiometry,
    calibration: &Calibration,
    converter: &CmykConverter,
    settings: &ClearStudySettings,
    progress: &dyn Fn(&str, u64, u64),
) -> Result<ClearStudy, RenderError> {
    let render_settings = |stack, what: &str| RenderSettings {
        width_mm: settings.width_mm,
        stack,
        halftone: ChartSpec::default_spec().halftone,
        source: what.to_string(),
        calibration_id: settings.calibration_id.clone(),
        original: Some(settings.original.clone()),
    };
    let mut files = Vec::new();
    let push = |files: &mut Vec<(PathBuf, Vec<u8>)>, dir: &Path, job: PrintJob| {
        files.extend(job.files.into_iter().map(|(n, b)| (dir.join(n), b)));
    };
    for (i, sample) in samples.iter().enumerate() {
        progress(
            &format!("rendering sample {}", sample.id),
            i as u64,
            samples.len() as u64,
        );
        let dir = PathBuf::from(&sample.dir);
        let job = match sample.kind {
            SampleKind::TwoLayer => {
                let clear = [sample.stack.n1, sample.stack.n2, sample.stack.n3];
                let (own, _) = calibration_for_stack(calibration, clear, MissingStack::FirstStack)?;
                render(maps, &own, &render_settings(sample.stack, &settings.source))?
            }
            SampleKind::Conventional => render_conventional_job(
                image,
                radiometry,
                calibration,
                converter,
                &RenderSettings {
                    halftone: CONVENTIONAL_SCREEN,
                    ..render_settings(sample.stack, &settings.source)
                },
            )?,
        };
        push(&mut files, &dir, job);
        if sample.kind == SampleKind::TwoLayer {
            let mut s = render_settings(sample.stack, "edge test print (solid hemoglobin layer)");
            s.width_mm = EDGE_PRINT_MM;
            let job = render_edge_test(
                &s,
                calibration.device.dpi,
                calibration.basis,
                calibration.device.profile.clone(),
            )?;
            push(&mut files, &dir.join("edge"), job);
        }
    }
    let study = StudyFile {
        format: STUDY_FORMAT.into(),
        schema_version: STUDY_SCHEMA_VERSION.into(),
        created: crate::io::utc_timestamp(),
        producer: format!("skincal {}", env!("CARGO_PKG_VERSION")),
        source: settings.source.clone(),
        calibration: settings.calibration_id.clone(),
        width_mm: settings.width_mm,
        samples,
        pairs: settings.pairs.iter().map(|p| p.id.clone()).collect(),
        objective: Vec::new(),
    };
    let ids: Vec<String> = study.samples.iter().map(|s| s.id.clone()).collect();
    files.push((
        PathBuf::from("ratings-template.csv"),
        template_csv(&ids, &settings.pairs, settings.subjects).into_bytes(),
    ));
    files.push((PathBuf::from("study.json"), study.to_json().into_bytes()));
    Ok(ClearStudy { study, files })
}
