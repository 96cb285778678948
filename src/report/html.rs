//! A small HTML writer: escaping, sections, tables whose numbers carry their
//! exact value, embedded plots and images. Everything is inline (no
//! external assets), so the file opens offline.

use std::fmt::Write;

use base64::Engine;

/// `text` with `&`, `<`, `>` and `"` escaped.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            _ => out.push(c),
        }
    }
    out
}

/// How a number is shown: one format per quantity, so a column reads alike.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Format {
    /// `digits` decimals, always (0.0008, not 8.33e-4).
    Fixed(usize),
    /// A whole number (899, not 899.0).
    Integer,
    /// Scientific with `digits` decimals in the mantissa (4.03e15).
    Scientific(usize),
    /// `digits` significant figures, without exponent (0.00316, 0.167, 15.6):
    /// for quantities spanning decades, such as run times.
    Significant(usize),
    /// A p-value: 4 decimals, below 0.0001 as "< 0.0001".
    PValue,
}

/// A table cell.
pub enum Cell {
    Text(String),
    /// A number shown in `format` and kept exactly in `data-value`; `key`
    /// (`data-key`) names it for tests and scripts.
    Number {
        key: String,
        value: f64,
        format: Format,
    },
    /// A colour swatch (8-bit sRGB), its hex code as the cell's title.
    Swatch([u8; 3]),
    /// Pass (`true`) or fail against a stated tolerance.
    Verdict(bool),
}

impl Cell {
    pub fn text(t: impl Into<String>) -> Self {
        Cell::Text(t.into())
    }

    /// A number to `digits` decimals ([`Format::Fixed`]).
    pub fn number(key: impl Into<String>, value: f64, digits: usize) -> Self {
        Self::formatted(key, value, Format::Fixed(digits))
    }

    /// A number in `format`.
    pub fn formatted(key: impl Into<String>, value: f64, format: Format) -> Self {
        Cell::Number {
            key: key.into(),
            value,
            format,
        }
    }
}

/// How a number is shown in a cell (non-finite values as ∞, −∞ or "n/a").
pub fn shown(value: f64, format: Format) -> String {
    if value.is_nan() {
        return "n/a".into();
    }
    if value.is_infinite() {
        return if value > 0.0 { "∞" } else { "−∞" }.into();
    }
    match format {
        Format::Fixed(digits) => {
            let text = format!("{value:.digits$}");
            // -0.000 reads as a sign without a number.
            if text
                .trim_start_matches('-')
                .chars()
                .all(|c| c == '0' || c == '.')
            {
                text.trim_start_matches('-').to_string()
            } else {
                text
            }
        }
        Format::Integer => format!("{value:.0}"),
        Format::Scientific(digits) => format!("{value:.digits$e}"),
        Format::Significant(figures) => {
            if value == 0.0 {
                return "0".into();
            }
            let magnitude = value.abs().log10().floor() as i32;
            let decimals = (figures as i32 - 1 - magnitude).max(0) as usize;
            format!("{value:.decimals$}")
        }
        Format::PValue => {
            if value < 1e-4 {
                "< 0.0001".into()
            } else {
                format!("{value:.4}")
            }
        }
    }
}

/// The report's HTML body, built section by section.
#[derive(Default)]
pub struct Page {
    body: String,
    toc: Vec<(String, String)>,
}

impl Page {
    /// Starts a section: `<section id>` with a heading and what it shows.
    pub fn section(&mut self, id: &str, title: &str, what: &str) {
        if !self.toc.is_empty() {
            self.body.push_str("</section>\n");
        }
        self.toc.push((id.into(), title.into()));
        let _ = write!(
            self.body,
            "<section id=\"{id}\">\n<h2>{}</h2>\n<p class=\"what\">{}</p>\n",
            escape(title),
            escape(what)
        );
    }

    pub fn heading(&mut self, text: &str) {
        let _ = writeln!(self.body, "<h3>{}</h3>", escape(text));
    }

    pub fn paragraph(&mut self, text: &str) {
        let _ = writeln!(self.body, "<p>{}</p>", escape(text));
    }

    /// A warning box (a changed input, a missing file).
    pub fn warning(&mut self, text: &str) {
        let _ = writeln!(self.body, "<p class=\"warning\">{}</p>", escape(text));
    }

    /// A table with a header row; `id` names it for tests and scripts.
    pub fn table(&mut self, id: &str, header: &[&str], rows: &[Vec<Cell>]) {
        let _ = write!(self.body, "<table id=\"{id}\">\n<thead><tr>");
        for h in header {
            let _ = write!(self.body, "<th>{}</th>", escape(h));
        }
        self.body.push_str("</tr></thead>\n<tbody>\n");
        for row in rows {
            self.body.push_str("<tr>");
            for cell in row {
                match cell {
                    Cell::Text(t) => {
                        let _ = write!(self.body, "<td>{}</td>", escape(t));
                    }
                    Cell::Swatch([r, g, b]) => {
                        let _ = write!(
                            self.body,
                            "<td class=\"swatch\" title=\"#{r:02x}{g:02x}{b:02x}\"><span style=\"background:#{r:02x}{g:02x}{b:02x}\"></span></td>"
                        );
                    }
                    Cell::Verdict(pass) => {
                        let (class, text) = if *pass {
                            ("pass", "pass")
                        } else {
                            ("fail", "FAIL")
                        };
                        let _ = write!(self.body, "<td class=\"{class}\">{text}</td>");
                    }
                    Cell::Number { key, value, format } => {
                        let _ = write!(
                            self.body,
                            "<td class=\"num\" data-key=\"{}\" data-value=\"{value:?}\">{}</td>",
                            escape(key),
                            escape(&shown(*value, *format))
                        );
                    }
                }
            }
            self.body.push_str("</tr>\n");
        }
        self.body.push_str("</tbody>\n</table>\n");
    }

    /// An inline SVG plot with its caption; `file` is the separate SVG's name.
    pub fn plot(&mut self, svg: &str, caption: &str, file: &str) {
        let svg = svg.trim_start_matches(|c| c != '<');
        let svg = svg
            .strip_prefix("<?xml version=\"1.0\" encoding=\"UTF-8\"?>")
            .unwrap_or(svg);
        let _ = write!(
            self.body,
            "<figure class=\"plot\" data-file=\"{}\">\n{}\n<figcaption>{} <span class=\"file\">({})</span></figcaption>\n</figure>\n",
            escape(file),
            svg.trim(),
            escape(caption),
            escape(file)
        );
    }

    /// JPEG images side by side, each with a caption.
    pub fn images(&mut self, images: &[(&[u8], String)]) {
        self.body.push_str("<div class=\"images\">\n");
        for (png, caption) in images {
            let data = base64::engine::general_purpose::STANDARD.encode(png);
            let _ = writeln!(
                self.body,
                "<figure><img alt=\"{0}\" src=\"data:image/jpeg;base64,{data}\"><figcaption>{0}</figcaption></figure>",
                escape(caption)
            );
        }
        self.body.push_str("</div>\n");
    }

    /// A horizontal colour bar: `stops` (sRGB, evenly spaced from `lo` to
    /// `hi`) as a gradient, `ticks` (label, value) under it, and what it
    /// measures.
    pub fn colour_bar(
        &mut self,
        stops: &[[u8; 3]],
        (lo, hi): (f64, f64),
        ticks: &[(String, f64)],
        label: &str,
    ) {
        let n = stops.len().max(2) - 1;
        let gradient: Vec<String> = stops
            .iter()
            .enumerate()
            .map(|(i, [r, g, b])| {
                format!("#{r:02x}{g:02x}{b:02x} {:.1}%", 100.0 * i as f64 / n as f64)
            })
            .collect();
        let _ = write!(
            self.body,
            "<div class=\"colourbar\"><div class=\"ramp\" style=\"background:linear-gradient(to right,{})\"></div><div class=\"ticks\">",
            gradient.join(",")
        );
        for (text, t) in ticks {
            let at = 100.0 * (t - lo) / (hi - lo);
            // The end labels align inside the bar, the others centre on their tick.
            let shift = if at <= 0.0 {
                0.0
            } else if at >= 100.0 {
                -100.0
            } else {
                -50.0
            };
            let _ = write!(
                self.body,
                "<span style=\"left:{at:.1}%;transform:translateX({shift}%)\">{}</span>",
                escape(text)
            );
        }
        let _ = writeln!(self.body, "</div><p>{}</p></div>", escape(label));
    }

    /// The whole document.
    pub fn finish(mut self, title: &str, subtitle: &str) -> String {
        if !self.toc.is_empty() {
            self.body.push_str("</section>\n");
        }
        let mut toc = String::from("<nav><ul>");
        for (id, t) in &self.toc {
            let _ = write!(toc, "<li><a href=\"#{id}\">{}</a></li>", escape(t));
        }
        toc.push_str("</ul></nav>");
        format!(
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
             <title>{t}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n\
             <header><h1>{t}</h1><p>{s}</p></header>\n{toc}\n<main>\n{body}</main>\n</body>\n</html>\n",
            t = escape(title),
            s = escape(subtitle),
            body = self.body
        )
    }
}

const STYLE: &str = "
body{font-family:system-ui,-apple-system,'DejaVu Sans',sans-serif;margin:0 auto;max-width:1100px;padding:0 1.5em 4em;color:#222;line-height:1.45}
header{border-bottom:2px solid #0072b2;margin-bottom:1em}
h1{margin-bottom:.2em}h2{margin-top:2em;border-bottom:1px solid #ccc}
p.what{color:#555;font-style:italic}
p.warning{background:#fff4e5;border-left:4px solid #e69f00;padding:.4em .8em}
nav ul{columns:2;font-size:.95em;list-style:none;padding-left:0}
table{border-collapse:collapse;margin:.8em 0;font-size:.9em}
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:left}
th{background:#f0f4f8}td.num{text-align:right;font-variant-numeric:tabular-nums}
figure{margin:1em 0}figure.plot svg{max-width:100%;height:auto}
figcaption{font-size:.9em;color:#444}span.file{color:#888}
td.num{white-space:nowrap}td.swatch{padding:2px;width:3.2em}td.swatch span{display:block;height:1.6em;border:1px solid #999}
td.pass{color:#006d2c;font-weight:600}td.fail{color:#b30000;font-weight:600}
div.colourbar{margin:.2em 0 1.2em auto;width:calc((100% - 2em) / 3)}div.colourbar div.ramp{height:14px;border:1px solid #999}
div.colourbar div.ticks{position:relative;height:1.3em;font-size:.85em}div.colourbar div.ticks span{position:absolute;white-space:nowrap}
div.colourbar p{margin:0;font-size:.85em;color:#444}
div.images{display:grid;grid-template-columns:repeat(3,1fr);gap:1em;margin:1em 0}div.images figure{margin:0}
div.images img{width:100%;image-rendering:auto;border:1px solid #ccc}
";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_and_numbers() {
        assert_eq!(escape("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;");
        assert_eq!(shown(0.0212489, Format::Fixed(4)), "0.0212");
        assert_eq!(shown(8.33e-4, Format::Fixed(4)), "0.0008");
        assert_eq!(shown(-3.01e-5, Format::Fixed(3)), "0.000");
        assert_eq!(shown(-0.009, Format::Fixed(3)), "-0.009");
        assert_eq!(shown(899.0, Format::Integer), "899");
        assert_eq!(shown(4.0295e15, Format::Scientific(2)), "4.03e15");
        assert_eq!(shown(3.16e-6, Format::Significant(3)), "0.00000316");
        assert_eq!(shown(0.16712, Format::Significant(3)), "0.167");
        assert_eq!(shown(15.609, Format::Significant(3)), "15.6");
        assert_eq!(shown(1234.5, Format::Significant(3)), "1234");
        assert_eq!(shown(4.86e-38, Format::PValue), "< 0.0001");
        assert_eq!(shown(0.29251, Format::PValue), "0.2925");
        assert_eq!(shown(f64::INFINITY, Format::Scientific(2)), "∞");
        assert_eq!(shown(f64::NAN, Format::Fixed(2)), "n/a");
    }

    #[test]
    fn number_cells_keep_the_exact_value() {
        let mut page = Page::default();
        page.section("s", "S", "what");
        let v = 0.1 + 0.2;
        page.table("t", &["x"], &[vec![Cell::number("k", v, 2)]]);
        let html = page.finish("T", "sub");
        let needle = "data-value=\"";
        let at = html.find(needle).unwrap() + needle.len();
        let end = at + html[at..].find('"').unwrap();
        assert_eq!(html[at..end].parse::<f64>().unwrap(), v);
        assert!(html.contains(">0.30</td>"));
        assert!(html.contains("<section id=\"s\">") && html.contains("</section>"));
    }
}
