//! The evaluation of a study as an HTML page (`evaluation.html`): the
//! factors' loadings and contributions, each sample's evaluation value, the
//! paired comparisons, and (with the study) the values against n2 and n3.

use crate::report::ReportError;
use crate::report::html::{Cell, Page};
use crate::report::plots::{Line, line_panels};
use crate::study::clear::{SampleKind, StudyFile};
use crate::study::evaluate::RatingEvaluation;

/// The evaluation as an HTML section: loadings, contributions, values,
/// comparisons and (with a study) values against n2 and n3.
pub fn evaluation_html(
    e: &RatingEvaluation,
    study: Option<&StudyFile>,
) -> Result<(String, Option<String>), ReportError> {
    let mut page = Page::default();
    page.section(
        "evaluation",
        "Subjective evaluation",
        "Semantic-differential ratings (−5 … +5 per adjective pair) factor-analysed (principal axis on the pairs' correlations), the factors' loadings and contributions, and each sample's evaluation value: the loading-weighted average of its mean scores on the skin-ness factor.",
    );
    for w in &e.warnings {
        page.warning(w);
    }
    let s = &e.factor_solution;
    let mut header: Vec<&str> = vec!["adjective pair"];
    header.extend(e.factor_names.iter().map(String::as_str));
    header.push("communality");
    let rows: Vec<Vec<Cell>> = e
        .analysed_pairs
        .iter()
        .enumerate()
        .map(|(j, id)| {
            let pair = e.pairs.iter().find(|p| &p.id == id);
            let label = pair.map_or(id.clone(), |p| format!("{} – {}", p.left, p.right));
            let mut row = vec![Cell::text(label)];
            row.extend(
                s.loadings[j]
                    .iter()
                    .enumerate()
                    .map(|(k, v)| Cell::number(format!("loading/{id}/{}", k + 1), *v, 3)),
            );
            row.push(Cell::number(
                format!("communality/{id}"),
                s.communalities[j],
                3,
            ));
            row
        })
        .collect();
    page.heading("Loadings");
    page.table("loadings-table", &header, &rows);
    let rows: Vec<Vec<Cell>> = e
        .factor_names
        .iter()
        .enumerate()
        .map(|(k, name)| {
            vec![
                Cell::text(name.clone()),
                Cell::number(format!("ss_loadings/{}", k + 1), s.ss_loadings[k], 3),
                Cell::number(format!("contribution/{}", k + 1), s.contribution[k], 3),
                Cell::number(
                    format!("cumulative/{}", k + 1),
                    s.cumulative_contribution[k],
                    3,
                ),
            ]
        })
        .collect();
    page.heading("Contribution rates");
    page.table(
        "contribution-table",
        &[
            "factor",
            "sum of squared loadings",
            "contribution",
            "cumulative",
        ],
        &rows,
    );
    // The factor-count rule on every basis (the first is the one used).
    let most = e
        .factor_count_rule
        .iter()
        .map(|c| c.cumulative.len())
        .max()
        .unwrap_or(0)
        .min(6);
    let rows: Vec<Vec<Cell>> = e
        .factor_count_rule
        .iter()
        .enumerate()
        .map(|(b, c)| {
            let mut row = vec![Cell::text(c.basis.label())];
            row.extend((0..most).map(|k| match c.cumulative.get(k) {
                Some(v) => Cell::number(format!("rule/{b}/{}", k + 1), *v, 3),
                None => Cell::text(""),
            }));
            row.push(Cell::text(
                c.factors.map_or("never".to_string(), |f| f.to_string()),
            ));
            row
        })
        .collect();
    let mut header = vec!["basis (the first is used)".to_string()];
    header.extend((1..=most).map(|k| format!("{k} factor(s)")));
    header.push("factors at the threshold".to_string());
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    page.heading("How many factors: cumulative contribution on each basis");
    page.table("factor-count-table", &header, &rows);
    let stack = |id: &str| study.and_then(|st| st.samples.iter().find(|x| x.id == id));
    let rows: Vec<Vec<Cell>> = e
        .ranking()
        .into_iter()
        .map(|r| {
            let (n2, n3) = stack(&r.sample).map_or((String::new(), String::new()), |x| {
                (x.stack.n2.to_string(), x.stack.n3.to_string())
            });
            vec![
                Cell::number(format!("rank/{}", r.sample), r.rank as f64, 0),
                Cell::text(r.sample.clone()),
                Cell::number(format!("value/{}", r.sample), r.value, 3),
                Cell::text(n2),
                Cell::text(n3),
            ]
        })
        .collect();
    page.heading("Evaluation values");
    page.table(
        "values-table",
        &["rank", "sample", "value", "n2", "n3"],
        &rows,
    );
    let svg = match study {
        Some(st) => {
            let svg = values_plot(e, st)?;
            page.plot(
                &svg,
                "Evaluation value against n2 (one line per n3) and against n3 (one line per n2); the comparison samples are listed in the table.",
                "values.svg",
            );
            Some(svg)
        }
        None => None,
    };
    let rows: Vec<Vec<Cell>> = e
        .comparisons
        .iter()
        .map(|c| {
            let key = |w: &str| format!("comparison/{}/{}/{w}", c.a, c.b);
            vec![
                Cell::text(c.a.clone()),
                Cell::text(c.b.clone()),
                Cell::number(key("mean_difference"), c.mean_difference, 3),
                c.t.map_or(Cell::text("—"), |t| Cell::number(key("t"), t, 2)),
                Cell::number(key("p"), c.p, 4),
                Cell::number(key("p_holm"), c.p_holm, 4),
                Cell::text(match (&c.better, c.significant) {
                    (Some(b), true) => format!("{b} higher"),
                    _ => "no significant difference".into(),
                }),
            ]
        })
        .collect();
    page.heading("Paired comparisons (per-subject values, Holm-adjusted)");
    page.table(
        "comparisons-table",
        &["a", "b", "mean a − b", "t", "p", "p (Holm)", "verdict"],
        &rows,
    );
    let subtitle = format!(
        "{} subjects, {} samples, {} adjective pairs",
        e.subjects.len(),
        e.samples.len(),
        e.analysed_pairs.len()
    );
    Ok((page.finish("skincal evaluation", &subtitle), svg))
}

fn values_plot(e: &RatingEvaluation, study: &StudyFile) -> Result<String, ReportError> {
    let value = |id: &str| {
        e.sample_results
            .iter()
            .find(|r| r.sample == id)
            .map(|r| r.value)
    };
    let two_layer: Vec<(u32, u32, f64)> = study
        .samples
        .iter()
        .filter(|x| x.kind == SampleKind::TwoLayer && x.id.starts_with("n2-"))
        .filter_map(|x| Some((x.stack.n2, x.stack.n3, value(&x.id)?)))
        .collect();
    let lines = |by_n3: bool| -> Vec<Line> {
        let mut keys: Vec<u32> = two_layer
            .iter()
            .map(|t| if by_n3 { t.1 } else { t.0 })
            .collect();
        keys.sort_unstable();
        keys.dedup();
        keys.iter()
            .enumerate()
            .map(|(k, &key)| {
                let mut points: Vec<(f64, f64)> = two_layer
                    .iter()
                    .filter(|t| (if by_n3 { t.1 } else { t.0 }) == key)
                    .map(|t| (if by_n3 { t.0 } else { t.1 } as f64, t.2))
                    .collect();
                points.sort_by(|a, b| a.0.total_cmp(&b.0));
                Line {
                    label: format!("{} = {key}", if by_n3 { "n3" } else { "n2" }),
                    points,
                    dashed: false,
                    colour: k,
                }
            })
            .collect()
    };
    line_panels(
        "Evaluation value of the two-layer samples",
        "clear layers",
        "evaluation value",
        &[
            ("against n2".to_string(), lines(true)),
            ("against n3".to_string(), lines(false)),
        ],
    )
}
