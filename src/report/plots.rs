//! The report's plots, drawn with plotters into SVG strings.
//!
//! Every function returns a complete `<svg>` document. Sizes are in CSS
//! pixels and at most [`MAX_WIDTH`] wide, so that at a 1000 px window the
//! report shows them unscaled and their text at [`TICK_PT`]'s size or more
//! (the HTML only scales them down in a narrower window).

use std::ops::Range;

use plotters::chart::MeshStyle;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::ReportError;
use super::font::{FAMILY, ensure_registered};

/// The widest plot, CSS px: the report's text column in a 1000 px window
/// (1000 px less the body's 1.5 em padding on each side is 952 px).
pub const MAX_WIDTH: u32 = 940;

/// Text sizes in plotters' points. plotters writes an SVG `font-size` of
/// the size / 1.24 (in px), so tick labels at 15 are 12.1 px: above the
/// 11 px the report's readability asks at a 1000 px window.
pub const TICK_PT: u32 = 15;
/// Axis titles and legend entries.
const AXIS_PT: u32 = 16;
/// A panel's title.
const PANEL_PT: u32 = 17;
/// A plot's title.
const TITLE_PT: u32 = 19;
/// Tick labels per axis at most (plotters picks round values up to this many).
const TICKS: usize = 6;

/// Series colours (colour-blind-safe Okabe–Ito palette).
pub const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
];

/// The colour of series number `i`.
pub fn series_colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// A chart on f64 axes, as every plot here draws.
type Chart<'a, 's> = ChartContext<'a, SVGBackend<'s>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The chart's mesh in the report's style (light grid lines, at most
/// [`TICKS`] tick labels an axis at [`TICK_PT`], axis titles at
/// [`AXIS_PT`]), its labels drawn by `ticks` ([`TickLabels::of`] the same
/// chart), for the caller to finish and draw.
fn styled_mesh<'a, 'b, 's>(
    chart: &'b mut Chart<'a, 's>,
    ticks: &'b TickLabels,
) -> MeshStyle<'a, 'b, RangedCoordf64, RangedCoordf64, SVGBackend<'s>> {
    let mut mesh = chart.configure_mesh();
    mesh.light_line_style(RGBColor(242, 242, 242))
        .label_style(font(TICK_PT))
        .axis_desc_style(font(AXIS_PT))
        .x_labels(TICKS)
        .y_labels(TICKS)
        .x_label_formatter(&ticks.x)
        .y_label_formatter(&ticks.y);
    mesh
}

/// Tick label formatters of a chart's two axes: every label of an axis
/// with the same number of decimals, the fewest that show its ticks
/// exactly (0, 5, 10 for epochs and counts; 0.000, 0.005, 0.010 for RMSE).
struct TickLabels {
    x: Box<dyn Fn(&f64) -> String>,
    y: Box<dyn Fn(&f64) -> String>,
}

impl TickLabels {
    fn of(chart: &Chart) -> Self {
        let formatter = |range: Range<f64>| -> Box<dyn Fn(&f64) -> String> {
            let decimals = tick_decimals(range, TICKS);
            Box::new(move |v: &f64| {
                // -0.000 reads as a sign without a number.
                let v = if v.abs() < 0.5 * 10f64.powi(-(decimals as i32)) {
                    0.0
                } else {
                    *v
                };
                format!("{v:.decimals$}")
            })
        };
        Self {
            x: formatter(chart.x_range()),
            y: formatter(chart.y_range()),
        }
    }
}

/// The fewest decimals (up to 6) that show every tick plotters puts on
/// `range` (at most `ticks` of them) exactly.
fn tick_decimals(range: Range<f64>, ticks: usize) -> usize {
    use plotters::coord::ranged1d::Ranged;
    let points = RangedCoordf64::from(range).key_points(ticks);
    (0..=6)
        .find(|&d| {
            let scale = 10f64.powi(d as i32);
            points
                .iter()
                .all(|t| ((t * scale) - (t * scale).round()).abs() < 1e-6)
        })
        .unwrap_or(6)
}

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for ReportError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        ReportError::Plot(e.to_string())
    }
}

/// Draws into a fresh white SVG of `size` (at most [`MAX_WIDTH`] wide) and
/// returns its text.
fn svg(
    size: (u32, u32),
    draw: impl FnOnce(&Area) -> Result<(), ReportError>,
) -> Result<String, ReportError> {
    debug_assert!(size.0 <= MAX_WIDTH, "a plot {} px wide", size.0);
    ensure_registered()?;
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
    }
    Ok(without_default_attributes(&text))
}

/// `svg` drawn without anti-aliasing at shape edges: cells of a heatmap
/// then meet without the light seams a browser draws between adjacent
/// anti-aliased rectangles at fractional scales.
fn crisp(svg: String) -> String {
    svg.replacen("<svg ", "<svg shape-rendering=\"crispEdges\" ", 1)
}

/// The SVG without the attributes plotters writes at their SVG default
/// values (`opacity="1"`, `stroke="none"` and the width of that absent
/// stroke): the same picture in about a quarter less text, most of it from
/// the thousands of scatter points and heatmap cells.
fn without_default_attributes(svg: &str) -> String {
    svg.replace(r#" stroke="none" stroke-width="1""#, "")
        .replace(r#" stroke="none""#, "")
        .replace(r#" opacity="1""#, "")
}

fn font(size: u32) -> TextStyle<'static> {
    (FAMILY, size).into_font().into()
}

/// `[lo, hi]` padded by 5 % (a unit range around a constant).
fn padded(values: impl Iterator<Item = f64>) -> Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let pad = if hi > lo { (hi - lo) * 0.05 } else { 0.5 };
    (lo - pad)..(hi + pad)
}

/// One named set of bars: a value per category.
pub struct BarSeries {
    pub label: String,
    pub values: Vec<f64>,
}

/// A reference mark drawn across one category's bars.
pub struct Reference {
    pub category: usize,
    pub value: f64,
}

/// Grouped bars: one group per category, one bar per series, with dashed
/// reference marks (labelled `reference_label` in the legend).
pub fn grouped_bars(
    title: &str,
    y_desc: &str,
    categories: &[String],
    series: &[BarSeries],
    references: &[Reference],
    reference_label: &str,
) -> Result<String, ReportError> {
    let top = series
        .iter()
        .flat_map(|s| s.values.iter().copied())
        .chain(references.iter().map(|r| r.value))
        .fold(0.0f64, f64::max)
        * 1.15;
    let n = categories.len() as f64;
    let width = 0.8 / series.len().max(1) as f64;
    svg((900, 440), |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, font(TITLE_PT))
            .margin(10)
            .x_label_area_size(44)
            .y_label_area_size(84)
            .build_cartesian_2d(0.0..n, 0.0..top.max(1e-9))?;
        let ticks = TickLabels::of(&chart);
        let label = |x: &f64| {
            let i = x.floor() as usize;
            if (x - i as f64 - 0.5).abs() < 1e-9 {
                categories.get(i).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        };
        styled_mesh(&mut chart, &ticks)
            .disable_x_mesh()
            .x_labels(2 * categories.len() + 1)
            .x_label_formatter(&label)
            .y_desc(y_desc)
            .draw()?;
        for (k, s) in series.iter().enumerate() {
            let colour = series_colour(k);
            chart
                .draw_series(s.values.iter().enumerate().map(|(i, &v)| {
                    let x0 = i as f64 + 0.1 + k as f64 * width;
                    Rectangle::new([(x0, 0.0), (x0 + width * 0.92, v)], colour.filled())
                }))?
                .label(s.label.clone())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 12, y + 5)], colour.filled())
                });
        }
        if !references.is_empty() {
            for (i, r) in references.iter().enumerate() {
                let x0 = r.category as f64 + 0.05;
                let series = chart.draw_series(DashedLineSeries::new(
                    [(x0, r.value), (x0 + 0.9, r.value)],
                    6,
                    4,
                    BLACK.stroke_width(2),
                ))?;
                if i == 0 {
                    series.label(reference_label).legend(|(x, y)| {
                        PathElement::new([(x, y), (x + 12, y)], BLACK.stroke_width(2))
                    });
                }
            }
        }
        chart
            .configure_series_labels()
            .label_font(font(AXIS_PT))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
        Ok(())
    })
}

/// A set of points drawn in one colour.
pub struct PointGroup {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// One panel of a scatter plot.
pub struct ScatterPanel {
    pub title: String,
    pub x_desc: String,
    pub y_desc: String,
    pub groups: Vec<PointGroup>,
    /// Draw the line y = x.
    pub diagonal: bool,
}

/// Scatter panels, two to a row, sharing nothing but the legend labels.
pub fn scatter_panels(title: &str, panels: &[ScatterPanel]) -> Result<String, ReportError> {
    let columns = panels.len().clamp(1, 2) as u32;
    let rows = (panels.len() as u32).div_ceil(columns);
    svg((460 * columns + 20, 340 * rows + 36), |root| {
        let root = root.titled(title, font(TITLE_PT))?;
        let areas = root.split_evenly((rows as usize, columns as usize));
        for (panel, area) in panels.iter().zip(areas.iter()) {
            draw_scatter(area, panel)?;
        }
        Ok(())
    })
}

fn draw_scatter(area: &Area, panel: &ScatterPanel) -> Result<(), ReportError> {
    let all = || panel.groups.iter().flat_map(|g| g.points.iter());
    let mut x = padded(all().map(|p| p.0));
    let mut y = padded(all().map(|p| p.1));
    if panel.diagonal {
        let r = x.start.min(y.start)..x.end.max(y.end);
        (x, y) = (r.clone(), r);
    }
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, font(PANEL_PT))
        .margin(8)
        .x_label_area_size(46)
        .y_label_area_size(70)
        .build_cartesian_2d(x.clone(), y)?;
    let ticks = TickLabels::of(&chart);
    styled_mesh(&mut chart, &ticks)
        .x_desc(panel.x_desc.as_str())
        .y_desc(panel.y_desc.as_str())
        .draw()?;
    if panel.diagonal {
        chart.draw_series(LineSeries::new(
            [(x.start, x.start), (x.end, x.end)],
            RGBColor(120, 120, 120),
        ))?;
    }
    for (k, g) in panel.groups.iter().enumerate() {
        let colour = series_colour(k);
        chart
            .draw_series(
                g.points
                    .iter()
                    .map(|&p| Circle::new(p, 2, colour.mix(0.6).filled())),
            )?
            .label(g.label.clone())
            .legend(move |(x, y)| Circle::new((x + 5, y), 3, colour.filled()));
    }
    if panel.groups.len() > 1 {
        chart
            .configure_series_labels()
            .label_font(font(AXIS_PT))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()?;
    }
    Ok(())
}

/// A point with its own colour (sRGB 0..255).
pub struct ColouredPoint {
    pub x: f64,
    pub y: f64,
    pub rgb: [u8; 3],
}

/// An arrow from the origin, labelled at its tip.
pub struct Arrow {
    pub label: String,
    pub tip: (f64, f64),
}

/// Points in their own colours with arrows from the origin: the
/// density-plane figure, both axes at the same scale so that the angle
/// between the arrows is the angle between the vectors.
pub fn coloured_scatter_with_arrows(
    title: &str,
    x_desc: &str,
    y_desc: &str,
    points: &[ColouredPoint],
    arrows: &[Arrow],
) -> Result<String, ReportError> {
    let xs = points
        .iter()
        .map(|p| p.x)
        .chain(arrows.iter().map(|a| a.tip.0))
        .chain([0.0]);
    let ys = points
        .iter()
        .map(|p| p.y)
        .chain(arrows.iter().map(|a| a.tip.1))
        .chain([0.0]);
    let (x, y) = (padded(xs), padded(ys));
    // Tall enough for the data at one scale on both axes (the plotting
    // area is about 790 px wide), between 320 and 560 px in all.
    let data_px = 790.0 * (y.end - y.start) / (x.end - x.start);
    let height = (data_px + 130.0).clamp(320.0, 560.0) as u32;
    svg((900, height), |root| {
        let root = root.titled(title, font(TITLE_PT))?;
        let builder = || {
            let mut b = ChartBuilder::on(&root);
            b.margin(10).x_label_area_size(50).y_label_area_size(84);
            b
        };
        // The plotting area's size in pixels, from a chart that draws nothing.
        let plot_px = builder()
            .build_cartesian_2d(0.0..1.0, 0.0..1.0)?
            .plotting_area()
            .dim_in_pixel();
        let (x, y) = equal_scale(x, y, plot_px);
        let mut chart = builder().build_cartesian_2d(x, y)?;
        let ticks = TickLabels::of(&chart);
        styled_mesh(&mut chart, &ticks)
            .x_desc(x_desc)
            .y_desc(y_desc)
            .draw()?;
        chart.draw_series(points.iter().map(|p| {
            let [r, g, b] = p.rgb;
            Circle::new((p.x, p.y), 3, RGBColor(r, g, b).filled())
        }))?;
        for (k, a) in arrows.iter().enumerate() {
            let colour = series_colour(k);
            chart.draw_series(LineSeries::new([(0.0, 0.0), a.tip], colour.stroke_width(3)))?;
            chart.draw_series([Circle::new(a.tip, 5, colour.filled())])?;
            // Labelled beside the tip on the side away from the origin's
            // horizontal (above an arrow that rises, below one that does
            // not), where the patches' fan is not.
            let offset = if a.tip.1 > 0.0 { (-24, -28) } else { (6, 10) };
            chart.draw_series([EmptyElement::at(a.tip)
                + Text::new(a.label.clone(), offset, font(AXIS_PT).color(&colour))])?;
        }
        Ok(())
    })
}

/// `x` and `y` widened about their centres to the same data units per
/// pixel on a plotting area of `(width, height)` px.
fn equal_scale(
    x: Range<f64>,
    y: Range<f64>,
    (width, height): (u32, u32),
) -> (Range<f64>, Range<f64>) {
    let per_px =
        ((x.end - x.start) / width.max(1) as f64).max((y.end - y.start) / height.max(1) as f64);
    let around = |r: Range<f64>, px: u32| {
        let (centre, half) = ((r.start + r.end) / 2.0, per_px * px as f64 / 2.0);
        (centre - half)..(centre + half)
    };
    (around(x, width), around(y, height))
}

/// A value per cell of a grid (`None` = no data), row-major.
pub struct Grid {
    pub title: String,
    pub columns: usize,
    pub rows: usize,
    pub values: Vec<Option<f64>>,
}

/// Heatmaps side by side on one colour scale `range`, with a colour bar.
///
/// Columns run along x (`x_desc`), rows along y (`y_desc`), index 0 at the
/// bottom left; cells without data are grey.
pub fn heatmaps(
    title: &str,
    x_desc: &str,
    y_desc: &str,
    grids: &[Grid],
    range: (f64, f64),
    scale_desc: &str,
) -> Result<String, ReportError> {
    let panels = grids.len().max(1) as u32;
    let svg = svg((270 * panels + 120, 360), |root| {
        let root = root.titled(title, font(TITLE_PT))?;
        let (maps, bar) = root.split_horizontally(270 * panels);
        let areas = maps.split_evenly((1, panels as usize));
        for (grid, area) in grids.iter().zip(areas.iter()) {
            draw_heatmap(area, grid, x_desc, y_desc, range)?;
        }
        draw_colour_bar(&bar, range, scale_desc)
    })?;
    Ok(crisp(svg))
}

fn heat_colour(v: f64, (lo, hi): (f64, f64)) -> RGBColor {
    let t = if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
    ViridisRGB.get_color(t.clamp(0.0, 1.0) as f32)
}

fn draw_heatmap(
    area: &Area,
    grid: &Grid,
    x_desc: &str,
    y_desc: &str,
    range: (f64, f64),
) -> Result<(), ReportError> {
    let mut chart = ChartBuilder::on(area)
        .caption(&grid.title, font(PANEL_PT))
        .margin(6)
        .x_label_area_size(44)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..grid.columns as f64, 0.0..grid.rows as f64)?;
    let ticks = TickLabels::of(&chart);
    styled_mesh(&mut chart, &ticks)
        .disable_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .draw()?;
    chart.draw_series(grid.values.iter().enumerate().map(|(i, v)| {
        let (c, r) = ((i % grid.columns) as f64, (i / grid.columns) as f64);
        let colour = v.map_or(RGBColor(200, 200, 200), |v| heat_colour(v, range));
        Rectangle::new([(c, r), (c + 1.0, r + 1.0)], colour.filled())
    }))?;
    Ok(())
}

fn draw_colour_bar(area: &Area, (lo, hi): (f64, f64), desc: &str) -> Result<(), ReportError> {
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, lo + 0.5)
    };
    let mut chart = ChartBuilder::on(area)
        .margin_top(30)
        .margin_bottom(50)
        .margin_right(6)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, lo..hi)?;
    let ticks = TickLabels::of(&chart);
    styled_mesh(&mut chart, &ticks)
        .disable_mesh()
        .disable_x_axis()
        .y_desc(desc)
        .draw()?;
    let steps = 64;
    chart.draw_series((0..steps).map(|i| {
        let a = lo + (hi - lo) * i as f64 / steps as f64;
        let b = lo + (hi - lo) * (i + 1) as f64 / steps as f64;
        Rectangle::new([(0.0, a), (1.0, b)], heat_colour(a, (lo, hi)).filled())
    }))?;
    Ok(())
}

/// A named line, solid or dashed.
pub struct Line {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub dashed: bool,
    /// Index into [`PALETTE`].
    pub colour: usize,
}

/// Line panels side by side (each with its own legend).
pub fn line_panels(
    title: &str,
    x_desc: &str,
    y_desc: &str,
    panels: &[(String, Vec<Line>)],
) -> Result<String, ReportError> {
    let n = panels.len().max(1) as u32;
    svg((460 * n + 20, 380), |root| {
        let root = root.titled(title, font(TITLE_PT))?;
        let areas = root.split_evenly((1, n as usize));
        for ((panel_title, lines), area) in panels.iter().zip(areas.iter()) {
            draw_lines(area, panel_title, x_desc, y_desc, lines)?;
        }
        Ok(())
    })
}

fn draw_lines(
    area: &Area,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    lines: &[Line],
) -> Result<(), ReportError> {
    let all = || lines.iter().flat_map(|l| l.points.iter());
    let x = padded(all().map(|p| p.0));
    let y = padded(all().map(|p| p.1).chain([0.0]));
    let mut chart = ChartBuilder::on(area)
        .caption(title, font(PANEL_PT))
        .margin(8)
        .x_label_area_size(46)
        .y_label_area_size(80)
        .build_cartesian_2d(x, y)?;
    let ticks = TickLabels::of(&chart);
    styled_mesh(&mut chart, &ticks)
        .x_desc(x_desc)
        .y_desc(y_desc)
        .draw()?;
    for line in lines {
        let colour = series_colour(line.colour);
        let style = colour.stroke_width(2);
        let drawn = if line.dashed {
            chart.draw_series(DashedLineSeries::new(line.points.clone(), 6, 4, style))?
        } else {
            chart.draw_series(LineSeries::new(line.points.clone(), style))?
        };
        let dashed = line.dashed;
        drawn.label(line.label.clone()).legend(move |(x, y)| {
            let style = colour.stroke_width(2);
            if dashed {
                PathElement::new([(x, y), (x + 5, y)], style)
            } else {
                PathElement::new([(x, y), (x + 14, y)], style)
            }
        });
    }
    chart
        .configure_series_labels()
        .label_font(font(AXIS_PT))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}

/// Counts of `values` in `bins` equal bins over `[0, max]`, as a step outline.
pub fn histogram_outline(values: &[f64], max: f64, bins: usize) -> Vec<(f64, f64)> {
    let width = max / bins as f64;
    let mut counts = vec![0usize; bins];
    for &v in values.iter().filter(|v| v.is_finite()) {
        let b = ((v / width).floor().max(0.0) as usize).min(bins - 1);
        counts[b] += 1;
    }
    let mut outline = vec![(0.0, 0.0)];
    for (b, &c) in counts.iter().enumerate() {
        let (x0, x1) = (b as f64 * width, (b + 1) as f64 * width);
        outline.extend([(x0, c as f64), (x1, c as f64)]);
    }
    outline.push((max, 0.0));
    outline
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_default_valued_attributes_are_dropped() {
        let svg = r##"<circle cx="64" cy="249" r="2" opacity="0.6" fill="#0072B2" stroke="none" stroke-width="1"/>
<rect x="70" y="283" width="8" height="8" opacity="1" fill="#32648D" stroke="none"/>
<polyline fill="none" opacity="1" stroke="#000000" stroke-width="2" points="1,2 3,4 "/>"##;
        assert_eq!(
            without_default_attributes(svg),
            r##"<circle cx="64" cy="249" r="2" opacity="0.6" fill="#0072B2"/>
<rect x="70" y="283" width="8" height="8" fill="#32648D"/>
<polyline fill="none" stroke="#000000" stroke-width="2" points="1,2 3,4 "/>"##
        );
    }

    #[test]
    fn histogram_outline_counts_every_value_once() {
        let values = [0.0, 0.05, 0.1, 0.15, 0.99, 5.0];
        let outline = histogram_outline(&values, 1.0, 10);
        // Each bin contributes two points at its count; sum one per bin.
        let total: f64 = outline[1..outline.len() - 1]
            .chunks(2)
            .map(|pair| pair[0].1)
            .sum();
        assert_eq!(total, values.len() as f64);
        assert_eq!(outline[1].1, 2.0, "0.0 and 0.05 share the first bin");
        assert_eq!(outline[outline.len() - 2].1, 2.0, "0.99 and 5.0 (clamped)");
    }

    #[test]
    fn ticks_of_an_axis_share_the_fewest_exact_decimals() {
        assert_eq!(tick_decimals(0.0..500.0, TICKS), 0);
        assert_eq!(tick_decimals(0.0..30.0, TICKS), 0);
        assert_eq!(tick_decimals(0.0..0.046, TICKS), 2);
        assert_eq!(tick_decimals(0.0..0.027, TICKS), 3);
        assert_eq!(tick_decimals(-0.3..0.9, TICKS), 1);
    }

    #[test]
    fn equal_scale_gives_both_axes_the_same_units_per_pixel() {
        let (x, y) = equal_scale(-0.5..1.3, -0.06..0.17, (800, 400));
        let per_px = |r: &Range<f64>, px: f64| (r.end - r.start) / px;
        assert!((per_px(&x, 800.0) - per_px(&y, 400.0)).abs() < 1e-12);
        assert!(x.start <= -0.5 && x.end >= 1.3 && y.start <= -0.06 && y.end >= 0.17);
        assert!((x.start + 0.5).abs() < 1e-12, "the wider axis is kept");
    }

    #[test]
    fn plots_fit_the_text_column_and_heatmaps_are_crisp() {
        let grid = |title: &str| Grid {
            title: title.into(),
            columns: 2,
            rows: 2,
            values: vec![Some(0.0), Some(1.0), None, Some(0.5)],
        };
        let svg = heatmaps(
            "t",
            "x",
            "y",
            &[grid("a"), grid("b"), grid("c")],
            (0.0, 1.0),
            "u",
        )
        .unwrap();
        assert!(
            svg.contains("<svg shape-rendering=\"crispEdges\" "),
            "{}",
            &svg[..200]
        );
        let width: u32 = svg
            .split("width=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(width <= MAX_WIDTH);
        let smallest = svg
            .split("font-size=\"")
            .skip(1)
            .map(|t| t.split('"').next().unwrap().parse::<f64>().unwrap())
            .fold(f64::INFINITY, f64::min);
        assert!(smallest >= 12.0, "{smallest} px");
    }

    #[test]
    fn padded_range_covers_the_values() {
        let r = padded([1.0, 3.0, f64::NAN].into_iter());
        assert!(r.start < 1.0 && r.end > 3.0);
        assert_eq!(padded(std::iter::empty()), 0.0..1.0);
        let c = padded([2.0].into_iter());
        assert!(c.start < 2.0 && c.end > 2.0);
    }
}
