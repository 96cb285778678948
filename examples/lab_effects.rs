//! What each optical effect of the virtual printer does to a mid-tone
//! patch and to an edge, one effect turned off at a time: the table in
//! docs/virtual-lab.md. Run: `cargo run --release --example lab_effects`.
//!
//! The patch: 50 % magenta, error-diffused at 720 × 1200 dpi, in the
//! hemoglobin layer of the default stack (n1, n2, n3 = 1, 2, 4); its
//! reflectance at 540 nm (magenta's band) over its inner 3 × 3 mm. The
//! edge: solid magenta beside white in the same layer; its 10–90 % width
//! at 540 nm along a row.

use skincal::chart::ChartSpec;
use skincal::halftone::{Scan, diffuse_f32};
use skincal::sim::optics::Surface;
use skincal::sim::print_photo::{LayerPlanes, PrintPhotoOptions, Sheet, print_reflectance};
use skincal::sim::printer::{PrinterDefects, VirtualPrinter};

const DPI: [u32; 2] = [720, 1200];
const BAND: usize = 14; // 540 nm

fn plates(w_mm: f64, h_mm: f64, dots: impl Fn(usize, usize) -> u8) -> LayerPlanes {
    let (w, h) = (
        (w_mm * DPI[0] as f64 / 25.4).round() as usize,
        (h_mm * DPI[1] as f64 / 25.4).round() as usize,
    );
    let magenta: Vec<u8> = (0..w * h).map(|i| dots(i % w, i / w)).collect();
    let empty = vec![0u8; w * h];
    LayerPlanes {
        width: w,
        height: h,
        dots: [
            std::array::from_fn(|_| empty.clone()),
            [empty.clone(), magenta, empty.clone(), empty],
        ],
    }
}

fn sheet(w_mm: f64, h_mm: f64) -> Sheet {
    Sheet {
        width_mm: w_mm,
        height_mm: h_mm,
        dpi: DPI,
        stack: ChartSpec::default_spec().stack,
    }
}

fn band_rows(
    printer: &VirtualPrinter,
    sheet: &Sheet,
    planes: &LayerPlanes,
) -> (f64, Vec<Vec<f64>>) {
    let options = PrintPhotoOptions {
        printer: printer.clone(),
        ..Default::default()
    };
    let (grid, rows) = print_reflectance(sheet, planes, &options, |_, r| {
        r.iter().map(|s| s[BAND]).collect::<Vec<f64>>()
    });
    (grid.cell_mm, rows)
}

fn patch_tone(printer: &VirtualPrinter) -> f64 {
    let (w_mm, h_mm) = (5.0, 5.0);
    let probe = plates(w_mm, h_mm, |_, _| 0);
    let (w, h) = (probe.width, probe.height);
    let dots = diffuse_f32(&vec![0.5; w * h], w, h, Scan::Serpentine);
    let planes = plates(w_mm, h_mm, |x, y| dots.get(x, y) as u8);
    let (cell, rows) = band_rows(printer, &sheet(w_mm, h_mm), &planes);
    let k = (1.0 / cell).round() as usize;
    let inner: Vec<f64> = rows[k..rows.len() - k]
        .iter()
        .flat_map(|r| r[k..r.len() - k].iter().copied())
        .collect();
    inner.iter().sum::<f64>() / inner.len() as f64
}

fn edge_width_mm(printer: &VirtualPrinter) -> f64 {
    let (w_mm, h_mm) = (8.0, 2.0);
    let half = (w_mm / 2.0 * DPI[0] as f64 / 25.4) as usize;
    let planes = plates(w_mm, h_mm, |x, _| (x < half) as u8);
    let (cell, rows) = band_rows(printer, &sheet(w_mm, h_mm), &planes);
    let p = &rows[rows.len() / 2];
    let (dark, light) = (p[10], p[p.len() - 11]);
    let at = |level: f64| {
        let v = dark + level * (light - dark);
        let i = 10
            + p[10..]
                .iter()
                .position(|&q| q >= v)
                .expect("the edge rises");
        (i as f64 - 1.0 + (v - p[i - 1]) / (p[i] - p[i - 1])) * cell
    };
    at(0.9) - at(0.1)
}

fn main() {
    let full = VirtualPrinter {
        defects: PrinterDefects::none(),
        ..VirtualPrinter::ujf_like()
    };
    let white = full.white_reflectance[BAND];
    let solid = {
        let (cell, rows) = band_rows(&full, &sheet(3.0, 3.0), &plates(3.0, 3.0, |_, _| 1));
        let k = (1.0 / cell).round() as usize;
        rows[rows.len() / 2][k]
    };
    println!(
        "white {white:.4}, solid magenta {solid:.4} at 540 nm (default stack 1/2/4); their area mean (Murray-Davies) {:.4}",
        0.5 * (white + solid)
    );
    let mut variants: Vec<(&str, VirtualPrinter)> = vec![("every effect (the lab)", full.clone())];
    // Without the white ink's spread nothing mixes the light among a
    // cell's dots either: Yule–Nielsen n = 1/2 in the single-pass
    // convention (each dot's light goes down and up through that dot).
    let mut p = full.clone();
    p.white_ink.scatter_sigma_mm = 0.0;
    p.yule_nielsen_n = 0.5;
    variants.push(("no scattering in the white ink (nor within a cell)", p));
    let mut p = full.clone();
    p.clear_layer_mm = 1e-9;
    variants.push(("no spread in the clear layers", p));
    let mut p = full.clone();
    p.surface = Surface {
        specular: p.surface.specular,
        internal: 0.0,
    };
    variants.push(("no internal reflection at the top surface", p));
    let mut p = full.clone();
    p.white_ink.scatter_sigma_mm = 0.0;
    p.yule_nielsen_n = 0.5;
    p.clear_layer_mm = 1e-9;
    p.surface.internal = 0.0;
    variants.push(("no lateral transport at all", p));
    println!("| printer | 50 % magenta patch, R(540 nm) | edge 10-90 %, mm |");
    println!("| --- | --- | --- |");
    for (name, p) in &variants {
        println!(
            "| {name} | {:.4} | {:.3} |",
            patch_tone(p),
            edge_width_mm(p)
        );
    }
}
