//! `skincal grey-balance`: the layers' grey balance from two or more
//! measured charts printed with different `--grey-balance`.

use std::path::{Path, PathBuf};

use clap::Args;
use skincal::chart::Manifest;
use skincal::fit::grey_balance::{
    GREY_BALANCE_FORMAT, GREY_BALANCE_SCHEMA_VERSION, GreyBalanceFile, GreyChart, GreyChartRecord,
    GreyPatch, fit_grey_balance, printer_white,
};
use skincal::ingest::IngestRecord;
use skincal::io::{InputFile, write_atomic};
use skincal::table::columns;
use skincal::table::schema::FLAGS;

use super::Failure;
use super::progress::Ui;

/// Fit each layer's grey balance: the neutral density its design colours
/// give up so that the printed chart (and every mockup) carries no shading
/// of its own and prints as light as the skin.
///
/// Give the measurement directories (from `skincal ingest`) of charts that
/// share their levels and differ in `target --grey-balance`; each chart's
/// balance is read from its manifest, found through the directory's
/// ingest.json (and checked against its SHA-256). Per layer, the patches
/// where it is the only ink give the measured shading k against the
/// balance, level by level; the balance written is the one that brings k
/// nearest zero. Print the calibration chart with
/// `skincal target --grey-balance-from grey-balance.json`.
#[derive(Debug, Args)]
#[command(
    after_help = "Example:\n  skincal target --basis basis.json --spec small.toml --grey-balance 0,0 -o grey-a\n  skincal target --basis basis.json --spec small.toml --grey-balance 0.3,0.3 -o grey-b\n  (print, photograph and ingest both into meas-a and meas-b)\n  skincal grey-balance meas-a meas-b -o grey-balance.json\n  skincal target --basis basis.json --grey-balance-from grey-balance.json -o chart"
)]
pub struct GreyBalanceArgs {
    /// Measurement directories (measurements.parquet and ingest.json), two or more.
    #[arg(value_name = "MEAS_DIR", num_args = 2.., required = true)]
    pub measurements: Vec<PathBuf>,
    /// Output file.
    #[arg(short, long, value_name = "grey-balance.json")]
    pub output: PathBuf,
}

/// Runs `skincal grey-balance`.
pub fn run(args: GreyBalanceArgs, ui: &Ui) -> Result<(), Failure> {
    let mut charts = Vec::new();
    let mut records = Vec::new();
    for dir in &args.measurements {
        ui.step(&format!("reading {}", dir.display()));
        let (chart, record) = read_chart(dir)?;
        charts.push(chart);
        records.push(record);
    }
    let [melanin, hemoglobin] =
        fit_grey_balance(&charts).map_err(|e| Failure::user(anyhow::anyhow!(e)))?;
    let file = GreyBalanceFile {
        format: GREY_BALANCE_FORMAT.into(),
        schema_version: GREY_BALANCE_SCHEMA_VERSION.into(),
        created: skincal::io::utc_timestamp(),
        producer: format!("skincal {}", env!("CARGO_PKG_VERSION")),
        grey_balance: [melanin.grey_balance, hemoglobin.grey_balance],
        white: printer_white(&charts),
        melanin,
        hemoglobin,
        charts: records,
    };
    write_atomic(&args.output, file.to_json().as_bytes())?;
    ui.clear();
    for (name, l) in [("melanin", &file.melanin), ("hemoglobin", &file.hemoglobin)] {
        ui.say(&format!(
            "{name:<10} grey balance {:.3} ({} levels; single-layer shading RMS {} measured, {:.3} predicted at the balance)",
            l.grey_balance,
            l.levels_used,
            l.rms_shading_measured
                .iter()
                .map(|v| format!("{v:.3}"))
                .collect::<Vec<_>>()
                .join(" / "),
            l.rms_shading_predicted
        ));
    }
    if let Some(w) = file.white {
        ui.say(&format!(
            "printer white in the charts' basis: c_m {:+.3}, c_h {:+.3}, k {:+.3} (`target --levels-from` counts a skin's levels from it)",
            w[0], w[1], w[2]
        ));
    }
    ui.say(&format!(
        "wrote {}: print the chart with `skincal target --grey-balance-from {}`",
        args.output.display(),
        args.output.display()
    ));
    Ok(())
}

/// A measurement directory's patches and the grey balance of the chart it measured.
fn read_chart(dir: &Path) -> Result<(GreyChart, GreyChartRecord), Failure> {
    let user = |m: String| Failure::user(anyhow::anyhow!(m));
    let table = dir.join("measurements.parquet");
    let record = IngestRecord::read(&dir.join("ingest.json"))?;
    let target = record.inputs.get("target").ok_or_else(|| {
        user(format!(
            "{}: ingest.json names no target manifest",
            dir.display()
        ))
    })?;
    let manifest_path = Path::new(&target.path);
    let sha = skincal::io::sha256_file(manifest_path).map_err(|e| {
        user(format!(
            "{}: the chart's manifest {} (named by its ingest.json): {e}",
            dir.display(),
            manifest_path.display()
        ))
    })?;
    if sha != target.sha256 {
        return Err(user(format!(
            "{}: {} changed since it was ingested (SHA-256 differs): ingest the chart again",
            dir.display(),
            manifest_path.display()
        )));
    }
    let manifest = Manifest::read(manifest_path)?;
    let df = skincal::table::read_measurements(&table)?;
    let column = |name: &str| {
        columns::floats(&df, name).map_err(|e| user(format!("{}: {e}", table.display())))
    };
    let index = |name: &str| {
        columns::ints(&df, name).map_err(|e| user(format!("{}: {e}", table.display())))
    };
    let (mel, hem, shading, c_m, c_h) = (
        index("melanin_index")?,
        index("hemoglobin_index")?,
        column("shading")?,
        column("melanin")?,
        column("hemoglobin")?,
    );
    let flags: Vec<Vec<bool>> = FLAGS
        .iter()
        .map(|f| columns::bools(&df, f).map_err(|e| user(format!("{}: {e}", table.display()))))
        .collect::<Result<_, _>>()?;
    let patches = (0..df.height())
        .map(|i| GreyPatch {
            melanin_index: mel[i].max(0) as usize,
            hemoglobin_index: hem[i].max(0) as usize,
            shading: shading[i],
            pigments: [c_m[i], c_h[i]],
            // The blank patch is always an outlier of its level-space
            // neighbours (the first step off white is the largest), so
            // that flag says nothing about its reading.
            flagged: flags
                .iter()
                .zip(FLAGS)
                .any(|(f, name)| f[i] && !(name == "flag_outlier" && mel[i] == 0 && hem[i] == 0)),
        })
        .collect();
    let grey_balance = manifest.spec.color.grey_balance;
    Ok((
        GreyChart {
            grey_balance,
            levels: [
                manifest.melanin_levels.clone(),
                manifest.hemoglobin_levels.clone(),
            ],
            patches,
        },
        GreyChartRecord {
            measurements: InputFile::hashed(&table)?,
            grey_balance,
        },
    ))
}
