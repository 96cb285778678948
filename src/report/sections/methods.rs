//! Sections 4–6: the methods' cross-validated errors, the network's curves
//! and the statistics between methods.

use std::collections::BTreeMap;

use crate::fit::{Layer, MethodName};
use crate::report::html::{Cell, Format};
use crate::report::plots::{
    BarSeries, Grid, Line, PointGroup, Reference, ScatterPanel, grouped_bars, heatmaps,
    histogram_outline, line_panels, scatter_panels,
};
use crate::report::sources::LooRow;
use crate::report::{ReportError, Sources};

use super::Writer;

/// The paper's leave-one-out RMSE on its real printer (Nagasawa et al. 2022,
/// J. Imaging 8(3):73): LUT 0.033, regression 0.031, network 0.035.
pub const PAPER_RMSE: [(MethodName, f64); 3] = [
    (MethodName::Lut, 0.033),
    (MethodName::Regression, 0.031),
    (MethodName::Mlp, 0.035),
];

const CHANNELS: [&str; 4] = ["C", "M", "Y", "K"];

/// 4. Methods: RMSE bars, per-channel table, predicted vs target, error maps and distributions.
pub(super) fn methods(w: &mut Writer, sources: &Sources) -> Result<(), ReportError> {
    let s = &sources.summary;
    w.page.section(
        "methods",
        "4. Methods",
        "How well each method predicts the CMYK that printed a patch from the pigments measured on it, held out of its own training (leave-one-out unless the fit used k folds). CMYK on the 0..1 scale.",
    );
    let categories: Vec<String> = s.methods.iter().map(|m| m.method.to_string()).collect();
    let bars = [
        ("melanin layer", 0),
        ("hemoglobin layer", 1),
        ("both layers", 2),
    ]
    .map(|(label, which)| BarSeries {
        label: label.to_string(),
        values: s
            .methods
            .iter()
            .map(|m| match which {
                0 => m.melanin.scores.rmse,
                1 => m.hemoglobin.scores.rmse,
                _ => m.both.rmse,
            })
            .collect(),
    });
    let references: Vec<Reference> = PAPER_RMSE
        .iter()
        .filter_map(|(method, value)| {
            let category = s.methods.iter().position(|m| m.method == *method)?;
            Some(Reference {
                category,
                value: *value,
            })
        })
        .collect();
    let svg = grouped_bars(
        &format!("Cross-validated RMSE ({})", scheme_name(sources)),
        "RMSE (CMYK 0..1)",
        &categories,
        &bars,
        &references,
        "the paper (real printer)",
    )?;
    w.plot(
        "loo-rmse",
        svg,
        "RMSE per method and layer; dashed marks: the paper's leave-one-out RMSE on its real printer (LUT 0.033, regression 0.031, network 0.035).",
    );
    w.page.table(
        "scores-table",
        &[
            "method", "layer", "RMSE", "p95", "max", "C", "M", "Y", "K", "fit s", "CV s",
        ],
        &score_rows(sources),
    );
    w.page.paragraph(&format!(
        "Ranking over both layers: {}. RMSE is over every held-out prediction and channel; p95 and max are of the per-patch error (RMSE over the patch's channels).",
        s.ranking
            .iter()
            .map(|m| m.to_string())
            .collect::<Vec<_>>()
            .join(" < ")
    ));
    regression_diagnostics(w, sources);

    let best = s.best;
    let rows: Vec<&LooRow> = sources.loo.iter().filter(|r| r.method == best).collect();
    let panels: Vec<ScatterPanel> = (0..4)
        .map(|c| ScatterPanel {
            title: format!("{} channel", CHANNELS[c]),
            x_desc: "target (CMYK 0..1)".into(),
            y_desc: "held-out prediction (CMYK 0..1)".into(),
            groups: Layer::BOTH
                .iter()
                .map(|&l| PointGroup {
                    label: l.name().into(),
                    points: rows
                        .iter()
                        .filter(|r| r.layer == l)
                        .map(|r| (r.target[c], r.pred[c]))
                        .collect(),
                })
                .collect(),
            diagonal: true,
        })
        .collect();
    let svg = scatter_panels(
        &format!("{best}: held-out prediction vs target, per channel"),
        &panels,
    )?;
    w.plot(
        "predicted-vs-target",
        svg,
        &format!(
            "The best method ({best}): every patch's held-out CMYK against the CMYK that printed it; grey: y = x."
        ),
    );

    let both = both_layer_errors(&sources.loo);
    let max_error = both
        .values()
        .flat_map(|per_patch| per_patch.values())
        .fold(0.0f64, |a, &v| a.max(v));
    let (columns, grid_rows) = grid_size(&sources.loo);
    let grids: Vec<Grid> = s
        .methods
        .iter()
        .map(|m| {
            let mut values = vec![None; columns * grid_rows];
            if let Some(per_patch) = both.get(&m.method) {
                for (&(mi, hi), &e) in per_patch {
                    values[hi * columns + mi] = Some(e);
                }
            }
            Grid {
                title: m.method.to_string(),
                columns,
                rows: grid_rows,
                values,
            }
        })
        .collect();
    for (i, chunk) in grids.chunks(3).enumerate() {
        let svg = heatmaps(
            "Per-patch error over the level grid (both layers)",
            "melanin level index",
            "hemoglobin level index",
            chunk,
            (0.0, max_error),
            "patch RMSE (CMYK 0..1)",
        )?;
        w.plot(
            &format!("error-maps-{}", i + 1),
            svg,
            "Each patch's held-out error (RMSE over the 8 channels of both layers), placed by its level indices, one colour scale for every method.",
        );
    }
    let lines: Vec<Line> = s
        .methods
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let errors: Vec<f64> = both
                .get(&m.method)
                .map(|p| p.values().copied().collect())
                .unwrap_or_default();
            Line {
                label: m.method.to_string(),
                points: histogram_outline(&errors, max_error.max(1e-9), 30),
                dashed: false,
                colour: k,
            }
        })
        .collect();
    let svg = line_panels(
        "Distribution of the per-patch error (both layers)",
        "patch RMSE (CMYK 0..1)",
        "patches",
        &[(String::new(), lines)],
    )?;
    w.plot(
        "error-distributions",
        svg,
        "Histogram (30 bins) of every patch's held-out error per method.",
    );
    Ok(())
}

fn scheme_name(sources: &Sources) -> String {
    match sources.summary.scheme {
        crate::fit::Scheme::LeaveOneOut => "leave-one-out".into(),
        crate::fit::Scheme::KFold { k, .. } => format!("{k}-fold"),
    }
}

fn score_rows(sources: &Sources) -> Vec<Vec<Cell>> {
    let mut rows = Vec::new();
    for m in &sources.summary.methods {
        let layers = [
            ("melanin", &m.melanin.scores, Some(&m.melanin)),
            ("hemoglobin", &m.hemoglobin.scores, Some(&m.hemoglobin)),
            ("both", &m.both, None),
        ];
        for (layer, scores, figures) in layers {
            let key = |what: &str| format!("{what}/{}/{layer}", m.method);
            let mut row = vec![
                Cell::text(m.method.to_string()),
                Cell::text(layer),
                Cell::number(key("rmse"), scores.rmse, 4),
                Cell::number(key("p95"), scores.p95, 4),
                Cell::number(key("max"), scores.max, 4),
            ];
            for (c, v) in CHANNELS.iter().zip(scores.per_channel_rmse) {
                row.push(Cell::number(
                    format!("channel_rmse/{}/{layer}/{}", m.method, c.to_lowercase()),
                    v,
                    4,
                ));
            }
            match figures {
                Some(f) => {
                    let seconds = Format::Significant(3);
                    row.push(Cell::formatted(key("fit_seconds"), f.fit_seconds, seconds));
                    row.push(Cell::formatted(key("cv_seconds"), f.cv_seconds, seconds));
                }
                None => row.extend([Cell::text(""), Cell::text("")]),
            }
            rows.push(row);
        }
    }
    rows
}

fn regression_diagnostics(w: &mut Writer, sources: &Sources) {
    let d = &sources.summary.regression_diagnostics;
    if d.is_empty() {
        return;
    }
    let mut rows = Vec::new();
    for (method, layers) in d {
        for (layer, diag) in layers {
            let key = |what: &str| format!("{what}/{method}/{}", layer.name());
            rows.push(vec![
                Cell::text(method.to_string()),
                Cell::text(layer.name()),
                Cell::formatted(key("features"), diag.features as f64, Format::Integer),
                Cell::formatted(
                    key("effective_rank"),
                    diag.effective_rank as f64,
                    Format::Integer,
                ),
                Cell::formatted(
                    key("condition_number"),
                    diag.condition_number.unwrap_or(f64::INFINITY),
                    Format::Scientific(2),
                ),
                Cell::formatted(key("lambda"), diag.lambda, Format::Scientific(2)),
            ]);
        }
    }
    w.page.heading("What the regressions saw");
    w.page.paragraph(
        "The log features of one pigment layer are collinear by construction (they are multiples of one concentration), so the design has effective rank 1 and the ridge term decides the split between them. A condition number near 1e15 or above (1/ε of double precision) is singular in floating point, ∞ exactly singular.",
    );
    w.page.table(
        "regression-table",
        &[
            "method",
            "layer",
            "features",
            "effective rank",
            "condition number",
            "ridge λ",
        ],
        &rows,
    );
}

/// Per (melanin, hemoglobin) level index: a value.
type PerPatch<T> = BTreeMap<(usize, usize), T>;

/// Per method: each patch's error over both layers (RMSE over 8 channels),
/// keyed by its (melanin, hemoglobin) level indices.
fn both_layer_errors(loo: &[LooRow]) -> BTreeMap<MethodName, PerPatch<f64>> {
    let mut squares: BTreeMap<MethodName, PerPatch<(f64, usize)>> = BTreeMap::new();
    for r in loo {
        let e = squares
            .entry(r.method)
            .or_default()
            .entry((r.melanin_index, r.hemoglobin_index))
            .or_default();
        e.0 += r.patch_error * r.patch_error;
        e.1 += 1;
    }
    squares
        .into_iter()
        .map(|(m, per)| {
            let per = per
                .into_iter()
                .map(|(k, (sum, n))| (k, (sum / n as f64).sqrt()))
                .collect();
            (m, per)
        })
        .collect()
}

fn grid_size(loo: &[LooRow]) -> (usize, usize) {
    let columns = loo.iter().map(|r| r.melanin_index + 1).max().unwrap_or(1);
    let rows = loo
        .iter()
        .map(|r| r.hemoglobin_index + 1)
        .max()
        .unwrap_or(1);
    (columns, rows)
}

/// 5. The network: train/validation RMSE per epoch and the cross-validated RMSE per epoch.
pub(super) fn network(w: &mut Writer, sources: &Sources) -> Result<(), ReportError> {
    let s = &sources.summary;
    w.page.section(
        "network",
        "5. The network",
        "The 3-20-30-20-4 ReLU network's RMSE after every epoch: one training with a seeded 10 % validation hold-out (train and validation), and the cross-validated RMSE of the held-out predictions (the paper's Fig. 8).",
    );
    let (Some(mlp), Some(figures)) = (
        &s.mlp,
        s.methods.iter().find(|m| m.method == MethodName::Mlp),
    ) else {
        w.page
            .paragraph("The fit did not include the network (mlp).");
        return Ok(());
    };
    let cv_label = format!("{} RMSE", scheme_name(sources));
    let mut panels = Vec::new();
    let mut rows = Vec::new();
    for layer in Layer::BOTH {
        let curve = &mlp.validation[&layer];
        let cv = match layer {
            Layer::Melanin => &figures.melanin.cv_rmse_per_epoch,
            Layer::Hemoglobin => &figures.hemoglobin.cv_rmse_per_epoch,
        };
        let epochs = |v: &[f64]| -> Vec<(f64, f64)> {
            v.iter()
                .enumerate()
                .map(|(i, &y)| ((i + 1) as f64, y))
                .collect()
        };
        panels.push((
            format!("{} layer", layer.name()),
            vec![
                Line {
                    label: "train".into(),
                    points: epochs(&curve.train_rmse),
                    dashed: false,
                    colour: 0,
                },
                Line {
                    label: "validation (10 % hold-out)".into(),
                    points: epochs(&curve.validation_rmse),
                    dashed: true,
                    colour: 1,
                },
                Line {
                    label: cv_label.clone(),
                    points: epochs(cv),
                    dashed: false,
                    colour: 2,
                },
            ],
        ));
        let last = |v: &[f64]| v.last().copied().unwrap_or(f64::NAN);
        let key = |what: &str| format!("mlp/{}/{what}", layer.name());
        rows.push(vec![
            Cell::text(layer.name()),
            Cell::number(key("final_train_rmse"), last(&curve.train_rmse), 4),
            Cell::number(
                key("final_validation_rmse"),
                last(&curve.validation_rmse),
                4,
            ),
            Cell::number(key("final_cv_rmse"), last(cv), 4),
        ]);
    }
    let svg = line_panels(
        "Network RMSE per epoch",
        "epoch",
        "RMSE (CMYK 0..1)",
        &panels,
    )?;
    w.plot(
        "network-curves",
        svg,
        "Train and validation RMSE of one training, and the cross-validated RMSE, after every epoch.",
    );
    let c = &mlp.config;
    w.page.paragraph(&format!(
        "Hidden layers {:?}, {} epochs, batch {}, Adam learning rate {}, seed {}, validation share {}.",
        c.hidden, c.epochs, c.batch, c.learning_rate, c.seed, c.validation_share
    ));
    w.page.table(
        "network-table",
        &[
            "layer",
            "final train RMSE",
            "final validation RMSE",
            "final cross-validated RMSE",
        ],
        &rows,
    );
    Ok(())
}

/// 6. Statistics: the t-test table with Holm-adjusted p and verdicts.
pub(super) fn statistics(w: &mut Writer, sources: &Sources) {
    let t = &sources.summary.t_tests;
    w.page.section(
        "statistics",
        "6. Statistics",
        &format!(
            "Every pair of methods compared by a {} t-test on the per-patch errors, p adjusted by Holm's method within each scope, verdicts at α = {}.",
            match t.kind {
                crate::stats::TTestKind::Paired => "paired",
                crate::stats::TTestKind::Welch => "Welch",
            },
            t.alpha
        ),
    );
    let rows: Vec<Vec<Cell>> = t
        .comparisons
        .iter()
        .map(|c| {
            let key = |what: &str| format!("ttest/{}/{}/{}/{what}", c.scope, c.a, c.b);
            let mut row = vec![
                Cell::text(c.scope.clone()),
                Cell::text(c.a.to_string()),
                Cell::text(c.b.to_string()),
            ];
            match &c.test {
                Some(test) => row.extend([
                    Cell::number(key("mean_difference"), test.mean_difference, 5),
                    Cell::number(key("t"), test.t, 2),
                    Cell::formatted(
                        key("df"),
                        test.df,
                        if test.df.fract() == 0.0 {
                            Format::Integer
                        } else {
                            Format::Fixed(1)
                        },
                    ),
                    Cell::formatted(key("p"), test.p, Format::PValue),
                ]),
                None => row.extend((0..4).map(|_| Cell::text("—"))),
            }
            row.push(match c.p_holm {
                Some(p) => Cell::formatted(key("p_holm"), p, Format::PValue),
                None => Cell::text("—"),
            });
            let verdict = match (&c.better, c.significant) {
                (Some(b), true) => format!("{b} better"),
                _ => c
                    .note
                    .clone()
                    .unwrap_or_else(|| "no significant difference".into()),
            };
            row.push(Cell::text(verdict));
            row
        })
        .collect();
    w.page.table(
        "ttest-table",
        &[
            "scope",
            "a",
            "b",
            "mean error a − b",
            "t",
            "df",
            "p",
            "p (Holm)",
            "verdict",
        ],
        &rows,
    );
}
