//! `skincal evaluate`: the subjective evaluation of printed samples by the
//! semantic differential method, factor analysis and the "skin-ness" ranking.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use skincal::io::write_all_atomic;
use skincal::stats::factor::{FactorCount, Rotation};
use skincal::study::clear::StudyFile;
use skincal::study::evaluate::RatingEvaluation;
use skincal::study::evaluate::{EvaluateOptions, evaluate_ratings, samples_csv};
use skincal::study::factor_count::{CountBasis, CountData, CountMeasure};
use skincal::study::html::evaluation_html;
use skincal::study::pairs::{check_pairs, paper_pairs, read_pairs_file};
use skincal::study::ratings::{RawTable, pairs_in_header, parse_ratings};
use skincal::study::table3::{
    PAPER_CONVENTIONAL, PAPER_TWO_LAYER, Table3Row, layer_comparison, table3, table3_csv,
};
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
/// sample on every pair. The pairs are the sheet's own (a wide sheet written
/// by `skincal study clear` records them in its header), else --pairs, else
/// the built-in sheet: Table 2 of Nagasawa et al. 2022. Factors are extracted
/// by principal-axis factoring of the pairs' correlations over the
/// individual ratings and rotated by varimax; how many: --factors, or the
/// fewest whose cumulative contribution reaches --cumulative on --count-basis
/// (the paper's "3 factors over 90 %" fits the eigenvalues of the sample
/// means' correlations, the default; every basis is printed). The first
/// factor (most variance) is skin-ness, oriented so that the sheet's
/// orienting pair (Artificial-Natural) loads positively; a sample's
/// evaluation value is the loading-weighted average of its mean scores.
/// Writes evaluation.json, samples.csv, table3.csv (the paper's Table 3
/// layout) and evaluation.html.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  skincal evaluate study/ratings.csv --study study/study.json -o eval\n  skincal evaluate ratings-long.csv --pairs patches/pairs-table2.toml --factors 3 --rotation none -o eval\n  skincal evaluate ratings.csv --count-basis individual-eigenvalues -o eval"
)]
pub struct EvaluateArgs {
    /// The ratings CSV (long or wide form).
    #[arg(value_name = "RATINGS.csv")]
    pub ratings: PathBuf,
    /// study.json of `skincal study clear`: samples must be its samples; the plot uses their n2 and n3.
    #[arg(long, value_name = "study.json")]
    pub study: Option<PathBuf>,
    /// The sheet's adjective pairs (TOML, see patches/pairs-table2.toml), when
    /// the sheet does not record them [default: the paper's Table 2].
    #[arg(long, value_name = "PAIRS.toml")]
    pub pairs: Option<PathBuf>,
    /// Number of factors (default: as many as reach --cumulative).
    #[arg(long, value_name = "N")]
    pub factors: Option<usize>,
    /// What the cumulative contribution of --cumulative is computed on.
    #[arg(long, value_enum, default_value_t = BasisArg::MeansEigenvalues)]
    pub count_basis: BasisArg,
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

/// `--count-basis`.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum BasisArg {
    /// Eigenvalues of the correlation matrix of the samples' mean ratings (the paper's).
    MeansEigenvalues,
    /// Common-factor variance of the samples' mean ratings.
    MeansCommon,
    /// Eigenvalues of the correlation matrix of the individual ratings.
    IndividualEigenvalues,
    /// Common-factor variance of the individual ratings.
    IndividualCommon,
}

impl BasisArg {
    fn basis(self) -> CountBasis {
        let (data, measure) = match self {
            BasisArg::MeansEigenvalues => (CountData::SampleMeans, CountMeasure::Eigenvalues),
            BasisArg::MeansCommon => (CountData::SampleMeans, CountMeasure::CommonFactors),
            BasisArg::IndividualEigenvalues => (CountData::Observations, CountMeasure::Eigenvalues),
            BasisArg::IndividualCommon => (CountData::Observations, CountMeasure::CommonFactors),
        };
        CountBasis { data, measure }
    }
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
    let sheet = |e: &dyn std::fmt::Display| {
        Failure::user(anyhow::anyhow!("{}: {e}", args.ratings.display()))
    };
    let pairs = match (&args.pairs, pairs_in_header(&header)) {
        (Some(file), _) => read_pairs_file(file).map_err(Failure::user)?,
        (None, Some(recorded)) => {
            check_pairs(&recorded).map_err(|e| sheet(&e))?;
            recorded
        }
        (None, None) => paper_pairs(),
    };
    let known: Option<Vec<String>> = study
        .as_ref()
        .map(|s| s.samples.iter().map(|x| x.id.clone()).collect());
    let ratings = parse_ratings(&RawTable { header, rows }, &pairs, known.as_deref())
        .map_err(|e| sheet(&e))?;
    ui.step("factor analysis");
    let options = EvaluateOptions {
        factors: match args.factors {
            Some(k) => FactorCount::Fixed(k),
            None => FactorCount::Cumulative(args.cumulative),
        },
        count_basis: args.count_basis.basis(),
        rotation: match args.rotation {
            RotationArg::Varimax => Rotation::Varimax,
            RotationArg::None => Rotation::None,
        },
        alpha: args.alpha,
    };
    let evaluation = evaluate_ratings(&ratings, &pairs, &options).map_err(|e| sheet(&e))?;
    let (html, svg) = evaluation_html(&evaluation, study.as_ref())?;
    let table = table3(&evaluation, study.as_ref());
    let mut files = vec![
        (
            args.output.join("evaluation.json"),
            serde_json::to_vec_pretty(&evaluation).map_err(Failure::internal)?,
        ),
        (
            args.output.join("samples.csv"),
            samples_csv(&evaluation).into_bytes(),
        ),
        (
            args.output.join("table3.csv"),
            table3_csv(&table).into_bytes(),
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
    print_summary(ui, &evaluation, study.as_ref(), &table);
    ui.say(&format!("wrote {}/", args.output.display()));
    Ok(())
}

/// The factor count on every basis, the ranking, Table 3 and the
/// one-layer vs two-layer comparison, each beside the paper's figures.
fn print_summary(ui: &Ui, e: &RatingEvaluation, study: Option<&StudyFile>, table: &[Table3Row]) {
    let k = e.factor_names.len();
    ui.say(&format!(
        "{} subjects x {} samples x {} pairs; {k} factors ({}); values from '{}'",
        e.subjects.len(),
        e.samples.len(),
        e.analysed_pairs.len(),
        e.factor_names.join(", "),
        e.factor_names[e.value_factor]
    ));
    ui.say("cumulative contribution of the first 1..5 factors (the first basis is the one used):");
    for curve in &e.factor_count_rule {
        let shares: Vec<String> = curve
            .cumulative
            .iter()
            .take(5)
            .map(|c| format!("{:.1} %", 100.0 * c))
            .collect();
        ui.say(&format!(
            "  {:<58} {:<45} -> {}",
            curve.basis.label(),
            shares.join(", "),
            curve
                .factors
                .map_or("never reached".to_string(), |f| format!("{f} factors"))
        ));
    }
    for r in e.ranking() {
        ui.say(&format!("{:>3}. {:<20} {:+.3}", r.rank, r.sample, r.value));
    }
    if !table.is_empty() {
        ui.say("Table 3   n2  n3   value    paper");
        for r in table {
            ui.say(&format!(
                "{:>7}  {:>3} {:>3} {:>+8.4} {:>8}",
                r.number,
                r.n2,
                r.n3,
                r.value,
                r.paper.map_or("-".to_string(), |v| format!("{v:+.4}"))
            ));
        }
    }
    let c = layer_comparison(e, study);
    if c.conventional.is_some() || c.two_layer.is_some() {
        let v = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:+.2}"));
        ui.say(&format!(
            "one layer (conventional) {} vs two layers (single clear layers) {}; the paper: {PAPER_CONVENTIONAL:+.2} vs {PAPER_TWO_LAYER:+.2}",
            v(c.conventional),
            v(c.two_layer)
        ));
    }
}
