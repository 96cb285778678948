//! `skincal grey-balance`: the layers' grey balance from two or more
//! measured charts printed with different `--grey-balance`.

use std::path::PathBuf;

use clap::Args;
use skincal::fit::grey_balance::{
    GREY_BALANCE_FORMAT, GREY_BALANCE_SCHEMA_VERSION, GreyBalanceFile, fit_grey_balance,
    printer_white, refine_grey_balance,
};
use skincal::fit::grey_chart::read_grey_chart;
use skincal::io::{Custody, write_atomic};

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
///
/// The small charts' single-layer patches miss the skin's higher levels and
/// both layers inked at once, so the balance they give still prints darker
/// than the skin. Close the loop where the skin lies: print a chart at the
/// skin's levels with that balance (`target --levels-from SKIN
/// --grey-balance-from grey-balance.json`), measure it, and give it with
/// `--chart`; the balance is then refined on all its patches, with a grey
/// offset of the melanin layer (neutral density at every level, written as
/// `grey_offset`) for a skin darker than the printer's white along the grey
/// axis. Where a neutral offset of 1 is not enough (dark skin), the offset
/// is tinted like the skin's origin (`grey_offset_tint`) and the file
/// records the chart's base at it (`base`), which `target --levels-from`
/// counts the levels from.
/// Give two or more such charts at different balances to measure the
/// balance's effect on them too.
#[derive(Debug, Args)]
#[command(
    after_help = "Example:\n  skincal target --basis basis.json --spec small.toml --grey-balance 0,0 -o grey-a\n  skincal target --basis basis.json --spec small.toml --grey-balance 0.3,0.3 -o grey-b\n  (print, photograph and ingest both into meas-a and meas-b)\n  skincal grey-balance meas-a meas-b -o grey-balance.json\n  skincal target --basis basis.json --spec small.toml --levels-from skin.tiff --grey-balance-from grey-balance.json -o first\n  (print, photograph and ingest it into first-meas)\n  skincal grey-balance meas-a meas-b --chart first-meas -o grey-balance-2.json\n  skincal target --basis basis.json --levels-from skin.tiff --grey-balance-from grey-balance-2.json -o chart"
)]
pub struct GreyBalanceArgs {
    /// Measurement directories (measurements.parquet and ingest.json), two or more.
    #[arg(value_name = "MEAS_DIR", num_args = 2.., required = true)]
    pub measurements: Vec<PathBuf>,
    /// A measurement directory of a chart printed at the skin's levels
    /// (`target --levels-from`) on which to refine the balance; repeat for
    /// several (at different balances, they measure its effect).
    #[arg(long = "chart", value_name = "MEAS_DIR")]
    pub charts: Vec<PathBuf>,
    /// Use this measurement table although it differs from what `skincal
    /// ingest` recorded of it in ingest.json (a table you changed on
    /// purpose); it is recorded in grey-balance.json's `accepted_modified`.
    /// Repeat for several files.
    #[arg(long, value_name = "FILE")]
    pub accept_modified: Vec<PathBuf>,
    /// Output file.
    #[arg(short, long, value_name = "grey-balance.json")]
    pub output: PathBuf,
}

/// The tint the refinement may give the offset: the skin's origin of the
/// basis the `--chart` charts were designed with, which must be one
/// (an offset tinted like one skin says nothing of another's).
fn skin_origin_tint(
    charts: &[skincal::fit::grey_balance::GreyChart],
    dirs: &[PathBuf],
) -> Result<Option<skincal::fit::grey_balance::OffsetTint>, Failure> {
    let first = &charts[0].basis;
    if let Some(i) = charts.iter().position(|c| c.basis != *first) {
        return Err(Failure::user(anyhow::anyhow!(
            "--chart {} was designed with another basis than --chart {}: refine on charts of one skin",
            dirs[i].display(),
            dirs[0].display()
        )));
    }
    Ok(skincal::fit::grey_balance::origin_tint(first))
}

/// Runs `skincal grey-balance`.
pub fn run(args: GreyBalanceArgs, ui: &Ui) -> Result<(), Failure> {
    let mut charts = Vec::new();
    let mut records = Vec::new();
    let mut custody = Custody::new("grey-balance", &args.accept_modified)?;
    for dir in &args.measurements {
        ui.step(&format!("reading {}", dir.display()));
        let (chart, record) = read_grey_chart(dir, &mut custody)?;
        charts.push(chart);
        records.push(record);
    }
    let mut skin_charts = Vec::new();
    let mut skin_records = Vec::new();
    for dir in &args.charts {
        ui.step(&format!("reading {}", dir.display()));
        let (chart, record) = read_grey_chart(dir, &mut custody)?;
        skin_charts.push(chart);
        skin_records.push(record);
    }
    custody.finish()?;
    for w in &custody.warnings {
        ui.warn(w);
    }
    let user = |e: String| Failure::user(anyhow::anyhow!(e));
    let [melanin, hemoglobin] = fit_grey_balance(&charts).map_err(user)?;
    let mut balance = [melanin.grey_balance, hemoglobin.grey_balance];
    let mut offset = [0.0; 2];
    let refined = if skin_charts.is_empty() {
        None
    } else {
        let tint = skin_origin_tint(&skin_charts, &args.charts)?;
        let (refined, mut record) =
            refine_grey_balance(&[melanin.clone(), hemoglobin.clone()], &skin_charts, tint)
                .map_err(user)?;
        record.charts = skin_records;
        balance = refined;
        offset[0] = record.grey_offset;
        Some(record)
    };
    let file = GreyBalanceFile {
        format: GREY_BALANCE_FORMAT.into(),
        schema_version: GREY_BALANCE_SCHEMA_VERSION.into(),
        created: skincal::io::utc_timestamp(),
        producer: format!("skincal {}", env!("CARGO_PKG_VERSION")),
        grey_balance: balance,
        grey_offset: offset,
        grey_offset_tint: refined.as_ref().and_then(|r| r.grey_offset_tint),
        base: refined.as_ref().and_then(|r| r.base),
        white: printer_white(&charts),
        melanin,
        hemoglobin,
        charts: records,
        accepted_modified: custody.accepted,
        refined,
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
    if let Some(r) = &file.refined {
        let measured: Vec<String> = r
            .measured_mean
            .iter()
            .zip(&r.measured_rms)
            .map(|(m, q)| format!("{m:+.3} (RMS {q:.3})"))
            .collect();
        ui.say(&format!(
            "refined on {} patch(es) at the skin's levels: melanin {:.3}, hemoglobin {:.3} (from {:.3}, {:.3}), melanin grey offset {:.3}{}; their shading {} measured, {:+.3} (RMS {:.3}) predicted at the refined balance; slope per level {:.2}, {:.2} ({})",
            r.patches,
            file.grey_balance[0],
            file.grey_balance[1],
            r.single_layer_balance[0],
            r.single_layer_balance[1],
            r.grey_offset,
            match r.grey_offset_tint {
                Some(t) => format!(" tinted like the skin's origin ({:.3}, {:.3}, {:.3})", t[0], t[1], t[2]),
                None => String::new(),
            },
            measured.join(" / "),
            r.predicted_mean,
            r.predicted_rms,
            r.slope_per_level[0],
            r.slope_per_level[1],
            if r.slope_measured {
                "its scale measured on the charts"
            } else {
                "from the grey charts"
            }
        ));
    }
    if let Some(w) = file.white {
        ui.say(&format!(
            "printer white in the charts' basis: c_m {:+.3}, c_h {:+.3}, k {:+.3}{}",
            w[0],
            w[1],
            w[2],
            if file.base.is_none() {
                " (`target --levels-from` counts a skin's levels from it)"
            } else {
                ""
            }
        ));
    }
    if let Some(b) = file.base {
        ui.say(&format!(
            "the chart's base at the tinted offset: c_m {:+.3}, c_h {:+.3} (`target --levels-from` counts a skin's levels from it)",
            b[0], b[1]
        ));
    }
    ui.say(&format!(
        "wrote {}: print the chart with `skincal target --grey-balance-from {}`",
        args.output.display(),
        args.output.display()
    ));
    Ok(())
}
