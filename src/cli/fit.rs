//! `skincal fit`: fit and compare the models from measured pigments to CMYK.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use skincal::fit::summary::{FitSummary, InputFile, SummaryContext};
use skincal::fit::tables::fit_files;
use skincal::fit::{FitPlan, Layer, MethodEvaluation, MethodName, Scheme, evaluate_methods};
use skincal::ingest::table_seal;
use skincal::io::{Custody, write_all_atomic};
use skincal::stats::TTestKind;

use super::Failure;
use super::progress::Ui;

/// Fit and compare the models from measured pigments to the CMYK that printed them.
///
/// Methods: lut (nearest patch), regression (log-RGB least squares), mlp (the
/// 3-20-30-20-4 network, Adam, 30 epochs), lut-idw (inverse-distance
/// interpolation), regression-joint (both pigments with cross terms) and
/// joint-inversion (a forward model from both layers' CMYK to both measured
/// pigments, inverted on the chart's design), one model per layer. Each is scored by exact leave-one-out (or --folds K) and
/// every pair is compared by a paired t-test on the per-patch errors with
/// Holm's correction. Writes summary.json, loo.parquet + loo.csv (every
/// held-out prediction), curves.csv (the network's RMSE per epoch) and
/// models/ (each method fitted on all patches, JSON).
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  skincal fit meas/measurements.parquet -o fit\n  skincal fit meas --methods lut,regression --folds 10 -o quick-fit\n  skincal fit meas/measurements.csv --exclude-flagged --seed 7 -o fit\n  skincal fit meas --accept-modified meas/measurements.parquet -o fit"
)]
pub struct FitArgs {
    /// measurements.parquet (or .csv) written by `skincal ingest`, or its directory.
    #[arg(value_name = "MEASUREMENTS")]
    pub table: PathBuf,

    /// Methods to fit, comma-separated (joint-inversion only when named:
    /// its leave-one-out error is the lowest, but measured through the
    /// closed loop it prints the skin worse than regression-joint; README).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "lut,regression,mlp,lut-idw,regression-joint"
    )]
    pub methods: Vec<MethodName>,

    /// Leave out every flagged patch (patches flagged missing are always left out).
    #[arg(long)]
    pub exclude_flagged: bool,

    /// K-fold cross-validation for a quick look instead of leave-one-out.
    #[arg(long, value_name = "K")]
    pub folds: Option<usize>,

    /// Seeds the network's initial weights and batch order, the validation hold-out and the folds.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,

    /// Network epochs (the paper's 30; 1..=10000).
    #[arg(long, default_value_t = 30, value_parser = parse_epochs)]
    pub epochs: usize,

    /// The t-test between methods: paired (same patches) or welch.
    #[arg(long, default_value = "paired", value_parser = parse_test)]
    pub test: TTestKind,

    /// Significance level of the verdicts (Holm-adjusted p below it = significant).
    #[arg(long, default_value_t = 0.05)]
    pub alpha: f64,

    /// Use this input although it differs from what `skincal ingest`
    /// recorded of it in ingest.json (a table you changed on purpose); it
    /// is recorded, with its SHA-256, in summary.json's `accepted_modified`.
    /// Repeat for several files.
    #[arg(long, value_name = "FILE")]
    pub accept_modified: Vec<PathBuf>,

    /// Output directory.
    #[arg(short, long, value_name = "FIT_DIR")]
    pub output: PathBuf,
}

/// Runs `skincal fit`.
pub fn run(args: FitArgs, ui: &Ui) -> Result<(), Failure> {
    let started = Instant::now();
    let table = if args.table.is_dir() {
        args.table.join("measurements.parquet")
    } else {
        args.table.clone()
    };
    let mut methods: Vec<MethodName> = Vec::new();
    for m in &args.methods {
        if !methods.contains(m) {
            methods.push(*m);
        }
    }
    let plan = FitPlan {
        methods,
        scheme: match args.folds {
            None => Scheme::LeaveOneOut,
            Some(k) => Scheme::KFold { k, seed: args.seed },
        },
        mlp: skincal::fit::mlp::MlpConfig {
            epochs: args.epochs,
            seed: args.seed,
            ..Default::default()
        },
        test: args.test,
        alpha: args.alpha,
        ..Default::default()
    };
    ui.step(&format!("reading {}", table.display()));
    // The table's custody: checked against ingest.json's seal, from the
    // very bytes the fit reads.
    let bytes = skincal::io::read_bytes(&table)?;
    let mut custody = Custody::new("fit", &args.accept_modified)?;
    let (seal, record) = table_seal(&table).map_err(Failure::user)?;
    custody.check(&table, &bytes, &seal)?;
    custody.finish()?;
    let rows = skincal::table::read_measurements_bytes(&table, &bytes)?;
    let data = skincal::fit::fit_data(&rows, args.exclude_flagged)?;
    plan.validate(data.len())?;
    for w in &custody.warnings {
        ui.warn(w);
    }
    let evaluation = evaluate_methods(&data, &plan, &|stage, done, total| {
        ui.progress(&format!("fitting {stage}"), done, total)
    })?;

    ui.step("writing the results");
    let mut inputs = BTreeMap::new();
    inputs.insert(
        "measurements".to_string(),
        InputFile {
            path: table.display().to_string(),
            sha256: skincal::io::sha256_hex(&bytes),
        },
    );
    let ingest_json = table.with_file_name("ingest.json");
    let mut ingest_inputs = None;
    if let Some(record) = record {
        inputs.insert("ingest".to_string(), InputFile::hashed(&ingest_json)?);
        ingest_inputs = Some(record.provenance());
    }
    let mut summary = FitSummary::new(
        &evaluation,
        &data,
        &plan,
        SummaryContext {
            created: skincal::io::utc_timestamp(),
            producer: format!("skincal {}", env!("CARGO_PKG_VERSION")),
            inputs,
            ingest_inputs,
            exclude_flagged: args.exclude_flagged,
            seconds_total: started.elapsed().as_secs_f64(),
            shading: skincal::fit::grey_chart::chart_shading(&rows),
            accepted_modified: custody.accepted.clone(),
        },
    );
    let files = fit_files(&args.output, &evaluation, &data, &mut summary)?;
    write_all_atomic(&files)?;
    ui.clear();
    print_table(ui, &summary, &evaluation);
    ui.say(&format!(
        "wrote {} (summary.json, loo.parquet, loo.csv, curves.csv, models/) in {:.1} s",
        args.output.display(),
        started.elapsed().as_secs_f64()
    ));
    Ok(())
}

fn print_table(ui: &Ui, summary: &FitSummary, evaluation: &MethodEvaluation) {
    let scheme = match summary.scheme {
        Scheme::LeaveOneOut => "leave-one-out".to_string(),
        Scheme::KFold { k, .. } => format!("{k}-fold"),
    };
    ui.say(&format!(
        "{scheme} RMSE (CMYK 0..1) on {} patches ({} excluded):",
        summary.patches_used,
        summary.excluded.len()
    ));
    ui.say(&format!(
        "  {:<17} {:>9} {:>11} {:>8} {:>8} {:>8}  {}",
        "method", "melanin", "hemoglobin", "both", "p95", "max", "vs best (paired t, Holm)"
    ));
    let best = summary.best;
    for m in &summary.ranking {
        let f = summary
            .methods
            .iter()
            .find(|f| f.method == *m)
            .expect("ranked");
        let verdict = if *m == best {
            "best".to_string()
        } else {
            verdict(evaluation, best, *m, summary.t_tests.alpha)
        };
        ui.say(&format!(
            "  {:<17} {:>9.4} {:>11.4} {:>8.4} {:>8.4} {:>8.4}  {verdict}",
            m.as_str(),
            f.melanin.scores.rmse,
            f.hemoglobin.scores.rmse,
            f.both.rmse,
            f.both.p95,
            f.both.max
        ));
    }
    for l in Layer::BOTH {
        if let Some(r) = evaluation.result(MethodName::Regression, l)
            && let skincal::fit::FittedModel::Regression(m) = &r.model
        {
            let c = m
                .diagnostics
                .condition_number
                .map_or("infinite".to_string(), |c| format!("{c:.3e}"));
            ui.say(&format!(
                "  regression {}: rank {} of {} log features, condition number {c}",
                l.name(),
                m.diagnostics.effective_rank,
                m.diagnostics.features
            ));
        }
    }
    for (l, f) in &summary.joint_forward {
        ui.say(&format!(
            "  joint-inversion {}: forward model's leave-one-out RMSE {:.4} (own pigment) and {:.4} (other), ln component colour",
            l.name(),
            f.rmse_own,
            f.rmse_other
        ));
    }
}

fn verdict(
    evaluation: &MethodEvaluation,
    best: MethodName,
    other: MethodName,
    alpha: f64,
) -> String {
    let c = evaluation.comparisons.iter().find(|c| {
        c.scope == "both" && ((c.a == best && c.b == other) || (c.a == other && c.b == best))
    });
    match c {
        Some(c) => match c.p_holm {
            Some(p) if c.significant => format!("worse, p = {p:.2e}"),
            Some(p) => format!("not significantly different at alpha {alpha} (p = {p:.3})"),
            None => c.note.clone().unwrap_or_default(),
        },
        None => String::new(),
    }
}

fn parse_test(s: &str) -> Result<TTestKind, String> {
    match s {
        "paired" => Ok(TTestKind::Paired),
        "welch" => Ok(TTestKind::Welch),
        _ => Err(format!("unknown t-test '{s}': paired or welch")),
    }
}

/// `--epochs`: 1..=[`skincal::fit::mlp::MAX_EPOCHS`], the bound a stated
/// network configuration is checked against too.
fn parse_epochs(s: &str) -> Result<usize, String> {
    let max = skincal::fit::mlp::MAX_EPOCHS;
    match s.trim().parse::<usize>() {
        Ok(n) if (1..=max).contains(&n) => Ok(n),
        _ => Err(format!("epochs must be 1..={max}, not '{s}'")),
    }
}
