//! `skincal evaluate`: the subjective evaluation of printed samples by the
//! semantic differential method, factor analysis and the "skin-ness" ranking.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use skincal::io::write_all_atomic;
use skincal::stats::factor::{FactorCount, Rotation};
use skincal::study::clear::StudyFile;
use skincal::study::evaluate::{EvaluateOptions, evaluate_ratings, samples_csv};
use skincal::study::html::evaluation_html;
use skincal::study::ratings::{DEFAULT_PAIRS, RawTable, parse_ratings};
use skincal::table::columns::read_text_csv;

use super::Failure;
use super::progress::Ui;

/// Evaluate rating sheets: factor analysis of the adjective pairs, the
/// "skin-ness" factor, each sample's evaluation value and ranking, and
/// paired comparisons between samples.
///
/// RATINGS is a CSV in long form (subject, sample, pair, score) or wide form
/// (subject, sample, then one column per adjective pair, as
/// `skincal study clear` writes ratings-template.csv); scores are whole
/// numbers -5..+5 (left adjective -5, right +5) and every subject rates every
/// sample on every pair. Factors are extracted by principal-axis factoring of
/// the pairs' correlations (as many as reach --cumulative of the variance,
/// or --factors), rotated by varimax; a factor on which "not skin-like -
/// skin-like" loads most is named skin-ness. A sample's evaluation value is
/// the loading-weighted average of its mean scores. Writes evaluation.json,
/// samples.csv and evaluation.html.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  skincal evaluate study/ratings.csv --study study/study.json -o eval\n  skincal evaluate ratings-long.csv --factors 3 --rotation none -o eval"
)]
pub struct EvaluateArgs {
    /// The ratings CSV (long or wide form).
    #[arg(value_name = "RATINGS.csv")]
    pub ratings: PathBuf,
    /// study.json of `skincal study clear`: samples must be its samples; the plot uses their n2 and n3.
    #[arg(long, value_name = "study.json")]
    pub study: Option<PathBuf>,
    /// Number of factors (default: as many as reach --cumulative).
    #[arg(long, value_name = "N")]
    pub factors: Option<usize>,
    /// Cumulative contribution the factors must reach (the paper: 3 factors, over 90 %).
    #[arg(long, default_value_t = 0.9)]
    pub cumulative: f64,
    /// Rotation of the factors.
    #[arg(long, value_enum, default_value_t = RotationArg::Varimax)]
    pub rotation: RotationArg,
    /// Significance level of the paired comparisons (Holm-adjusted).
    #[arg(long, default_value_t = 0.05)]
    pub alpha: f64,
    /// Output directory.
    #[arg(short, long, value_name = "EVAL_DIR")]
    pub output: PathBuf,
}

/// `--rotation`.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum RotationArg {
    Varimax,
    None,
}

/// Runs `skincal evaluate`.
pub fn run(args: EvaluateArgs, ui: &Ui) -> Result<(), Failure> {
    let study = match &args.study {
        Some(p) => Some(StudyFile::read(p).map_err(Failure::user)?),
        None => None,
    };
    let (header, rows) =
        read_text_csv(&args.ratings).map_err(|e| Failure::user(anyhow::anyhow!(e)))?;
    let known: Option<Vec<String>> = study
        .as_ref()
        .map(|s| s.samples.iter().map(|x| x.id.clone()).collect());
    let ratings = parse_ratings(&RawTable { header, rows }, &DEFAULT_PAIRS, known.as_deref())
        .map_err(|e| Failure::user(anyhow::anyhow!("{}: {e}", args.ratings.display())))?;
    ui.step("factor analysis");
    let options = EvaluateOptions {
        factors: match args.factors {
            Some(k) => FactorCount::Fixed(k),
            None => FactorCount::Cumulative(args.cumulative),
        },
        rotation: match args.rotation {
            RotationArg::Varimax => Rotation::Varimax,
            RotationArg::None => Rotation::None,
        },
        alpha: args.alpha,
    };
    let evaluation = evaluate_ratings(&ratings, &DEFAULT_PAIRS, &options)
        .map_err(|e| Failure::user(anyhow::anyhow!("{}: {e}", args.ratings.display())))?;
    let (html, svg) = evaluation_html(&evaluation, study.as_ref())?;
    let mut files = vec![
        (
            args.output.join("evaluation.json"),
            serde_json::to_vec_pretty(&evaluation).map_err(Failure::internal)?,
        ),
        (
            args.output.join("samples.csv"),
            samples_csv(&evaluation).into_bytes(),
        ),
        (args.output.join("evaluation.html"), html.into_bytes()),
    ];
    if let Some(svg) = svg {
        files.push((args.output.join("values.svg"), svg.into_bytes()));
    }
    write_all_atomic(&files)?;
    ui.clear();
    for w in &evaluation.warnings {
        ui.warn(w);
    }
    let s = &evaluation.factor_solution;
    let k = evaluation.factor_names.len();
    let p = s.eigenvalues.len().max(1) as f64;
    ui.say(&format!(
        "{} subjects x {} samples x {} pairs; {k} factors ({}): their eigenvalues of the correlation matrix hold {:.1} % of the variance, the extracted common factors {:.1} %; values from '{}'",
        evaluation.subjects.len(),
        evaluation.samples.len(),
        evaluation.analysed_pairs.len(),
        evaluation.factor_names.join(", "),
        100.0 * s.eigenvalues.iter().take(k).sum::<f64>() / p,
        100.0 * s.cumulative_contribution.last().copied().unwrap_or(f64::NAN),
        evaluation.factor_names[evaluation.value_factor]
    ));
    for r in evaluation.ranked() {
        ui.say(&format!("{:>3}. {:<20} {:+.3}", r.rank, r.sample, r.value));
    }
    ui.say(&format!("wrote {}/", args.output.display()));
    Ok(())
}
