//! The report's sections, in the order a calibration engineer reads them.

mod closing;
mod comparison;
pub use comparison::COMPARISON_SECTION;
mod inputs;
mod methods;
mod verification;
pub use verification::VERIFICATION_SECTION;

use std::path::Path;

use super::html::Page;
use super::{PlotFile, Report, ReportError, Sources};

/// The document and the plots collected while writing it.
pub(super) struct Writer {
    pub page: Page,
    pub plots: Vec<PlotFile>,
}

impl Writer {
    /// Adds a plot inline and as its own file `NN-name.svg`.
    pub fn plot(&mut self, name: &str, svg: String, caption: &str) {
        let file = format!("{:02}-{name}.svg", self.plots.len() + 1);
        self.page.plot(&svg, caption, &file);
        self.plots.push(PlotFile { name: file, svg });
    }
}

pub(super) fn build(sources: &Sources) -> Result<Report, ReportError> {
    let mut w = Writer {
        page: Page::default(),
        plots: Vec::new(),
    };
    inputs::inputs(&mut w, sources);
    inputs::chart(&mut w, sources)?;
    inputs::separation(&mut w, sources)?;
    methods::methods(&mut w, sources)?;
    methods::network(&mut w, sources)?;
    methods::statistics(&mut w, sources);
    closing::calibration(&mut w, sources);
    if sources.closed_loop.is_some() {
        closing::closed_loop(&mut w, sources)?;
    }
    comparison::comparison(&mut w, sources)?;
    verification::verification(&mut w, sources);
    let s = &sources.summary;
    let subtitle = format!(
        "{} · fit of {} patches on {} by {} · best method: {}",
        sources.fit_dir.display(),
        s.patches_used,
        s.created,
        s.producer,
        s.best
    );
    Ok(Report {
        html: w.page.finish("skincal calibration report", &subtitle),
        plots: w.plots,
    })
}

/// An image shrunk to at most `max_width` pixels wide, as a JPEG of quality
/// 85 (`None` if unreadable): photographs compress ~8x better than as PNG,
/// which keeps the self-contained report small.
pub(super) fn thumbnail(path: &Path, max_width: u32) -> Option<Vec<u8>> {
    let img = image::open(path).ok()?;
    let img = if img.width() > max_width {
        let h = (img.height() as f64 * max_width as f64 / img.width() as f64).round() as u32;
        img.resize_exact(max_width, h.max(1), image::imageops::FilterType::Triangle)
    } else {
        img
    };
    let mut out = Vec::new();
    let encoder = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 85);
    img.to_rgb8().write_with_encoder(encoder).ok()?;
    Some(out)
}
