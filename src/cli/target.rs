//! `skincal target`: the printable 900-patch chart.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;
use skincal::capture::photo_set::separate_levels_photo;
use skincal::chart::levels::levels_from_maps;
use skincal::chart::spec::{DEFAULT_SPEC_TOML, FromImage, Spacing};
use skincal::chart::stack::parse_clear_series;
use skincal::chart::{ChartError, ChartLevels, ChartSpec, build_chart};
use skincal::color::icc::{FALLBACK_NAME, VIRTUAL_PRINTER_NAME};
use skincal::color::{CmykConverter, RenderingIntent};
use skincal::io::{read_text, write_all_atomic};
use skincal::pigment::PigmentBasis;

use super::Failure;
use super::progress::Ui;
use super::separate::load_basis;

/// Make the printable pigment chart: plates, manifest, CGATS list, preview.
///
/// Each patch stacks a melanin layer over a hemoglobin layer between clear
/// layers on white. Layer colours exp(-c s) come from the basis and are
/// converted to printer CMYK through the ICC profile, then halftoned with
/// Floyd-Steinberg at printer resolution.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  skincal target --basis basis.json --profile printer.icc -o chart\n  skincal target --basis basis.json --profile builtin-fallback -o chart-approximate\n  skincal target --spec patches/skin-30x30.toml --basis basis.json --dpi 360,600 --clear-series 2,4,6x2,4,6 -o chart"
)]
pub struct TargetArgs {
    /// Chart spec (TOML, see patches/README.md) [default: the built-in patches/skin-30x30.toml].
    #[arg(long, value_name = "SPEC.toml")]
    pub spec: Option<PathBuf>,

    /// Basis file written by `skincal basis`: the pigment vectors of the layer colours.
    #[arg(long, value_name = "basis.json")]
    pub basis: PathBuf,

    /// The printer's CMYK ICC output profile (overrides the spec's)
    /// [default: the built-in vendor profile of skincal's virtual ujf-like
    /// printer, patches/virtual-printer-ujf.icc, with a warning;
    /// `virtual-printer` names it without one]; `builtin-fallback` for the
    /// approximate complement formula that ignores the inks.
    #[arg(long, value_name = "P.icc")]
    pub profile: Option<PathBuf>,

    /// Rendering intent (overrides the spec's): perceptual, relative or relative-bpc.
    #[arg(long, value_name = "INTENT", value_parser = parse_intent)]
    pub intent: Option<RenderingIntent>,

    /// Printer resolution x,y in dpi (overrides the spec's), e.g. 720,1200.
    #[arg(long, value_name = "X,Y", value_parser = parse_dpi)]
    pub dpi: Option<[u32; 2]>,

    /// Seed of the patch scramble (overrides the spec's).
    #[arg(long)]
    pub seed: Option<u64>,

    /// Place patches in level order instead of scrambling them.
    #[arg(long)]
    pub no_scramble: bool,

    /// Grey balance of the melanin and hemoglobin layers' design colours,
    /// GM,GH: neutral density taken out per unit concentration (-1..1,
    /// negative adds it; overrides the spec's `color.grey_balance`).
    #[arg(long, value_name = "GM,GH", value_parser = parse_grey_balance, conflicts_with = "grey_balance_from")]
    pub grey_balance: Option<[f64; 2]>,

    /// The grey balance fitted by `skincal grey-balance` (grey-balance.json).
    #[arg(long, value_name = "grey-balance.json")]
    pub grey_balance_from: Option<PathBuf>,

    /// The most ink either layer may lay down at a patch, C + M + Y + K in
    /// percent (e.g. 300; overrides the spec's `color.ink_limit_percent`):
    /// a design with a level over it is refused before anything is written.
    #[arg(long, value_name = "PERCENT")]
    pub ink_limit: Option<f64>,

    /// Choose each pigment's levels from this skin photo's concentrations
    /// (separated with --basis): its p0.5..p99.9 range widened by 5 %, the
    /// levels denser where the skin has most pixels (`spacing = "skin"`),
    /// counted from the printer's white that --grey-balance-from measured,
    /// or from the chart's tinted base it recorded (else from the skin's
    /// origin). Recorded in the manifest's `spec.levels`.
    #[arg(long, value_name = "SKIN.tiff")]
    pub levels_from: Option<PathBuf>,

    /// White reference photo of --levels-from (smoothed by a 3-pixel box
    /// filter, as `basis` and `separate` smooth theirs by default).
    #[arg(long, value_name = "WHITE.tiff", requires = "levels_from")]
    pub white: Option<PathBuf>,

    /// Dark frame of --levels-from.
    #[arg(long, value_name = "DARK.tiff", requires = "levels_from")]
    pub dark: Option<PathBuf>,

    /// A chart printed before, with this basis, colour conversion and grey
    /// balance (another balance: a warning), and measured (`skincal
    /// ingest`'s directory): the levels of --levels-from become the designs
    /// each skin pixel needs through that chart's measured response to its
    /// design (a plane in both levels, fitted on its patches) instead of
    /// counting from the printer's white or the chart's base. Print a small
    /// chart with this chart's --grey-balance-from, measure it, and design
    /// this one where the skin lies through it.
    #[arg(long, value_name = "MEAS_DIR", requires = "levels_from")]
    pub measured_chart: Option<PathBuf>,

    /// The plates' screen (overrides the spec's `[halftone]`).
    #[command(flatten)]
    pub screen: super::args::ScreenArgs,

    /// Clear layers N1,N2,N3 the chart is printed with (overrides the
    /// spec's `[stack]`): one chart per stack makes a stack-aware
    /// calibration (`skincal publish FIT_DIR...`, one fit per stack).
    #[arg(long, value_name = "N1,N2,N3", value_parser = skincal::chart::stack::parse_clear)]
    pub clear: Option<[u32; 3]>,

    /// Stack variants for the clear-layer study: N2LIST x N3LIST, e.g. 2,4,6x2,4,6.
    #[arg(long, value_name = "N2S x N3S", value_parser = parse_clear_series)]
    pub clear_series: Option<(Vec<u32>, Vec<u32>)>,

    /// Output directory.
    #[arg(short, long, value_name = "TARGET_DIR")]
    pub output: PathBuf,
}

/// Runs `skincal target`.
pub fn run(args: TargetArgs, ui: &Ui) -> Result<(), Failure> {
    let started = Instant::now();
    let (mut spec, spec_dir) = match &args.spec {
        Some(path) => (
            ChartSpec::from_toml(&read_text(path)?, &path.display().to_string())?,
            path.parent().map(Path::to_path_buf).unwrap_or_default(),
        ),
        None => (
            ChartSpec::from_toml(DEFAULT_SPEC_TOML, "built-in patches/skin-30x30.toml")?,
            PathBuf::new(),
        ),
    };
    apply_overrides(&mut spec, &args, &spec_dir)?;
    spec.validate()?;
    let basis = load_basis(&args.basis)?;
    let converter = CmykConverter::named(spec.color.profile.as_deref(), spec.color.intent)
        .map_err(ChartError::from)?;
    if spec.color.profile.is_none() {
        ui.warn(&format!(
            "no ICC profile given: using the built-in vendor profile of skincal's virtual ujf-like printer; pass --profile with your printer's CMYK profile for a real print (--profile {VIRTUAL_PRINTER_NAME} asks for this one by name, --profile {FALLBACK_NAME} for the approximate conversion)"
        ));
    }
    if let (Some(dir), Some(from)) = (&args.measured_chart, spec.levels.from_image.as_mut()) {
        from.design_response = Some(design_response(
            dir,
            &basis,
            converter.info(),
            &spec.color,
            ui,
        )?);
    }
    let chart_levels = match spec.levels.from_image.clone() {
        Some(from) => levels_from_image(&spec, &from, &spec_dir, &basis, ui)?,
        None => ChartLevels::from_spec(&spec),
    };
    let series: Vec<(u32, u32)> = args
        .clear_series
        .as_ref()
        .map(|(n2s, n3s)| {
            n2s.iter()
                .flat_map(|&a| n3s.iter().map(move |&b| (a, b)))
                .collect()
        })
        .unwrap_or_default();
    ui.step(&format!(
        "rendering plates at {} x {} dpi",
        spec.layout.dpi[0], spec.layout.dpi[1]
    ));
    let target = build_chart(&spec, &chart_levels, &basis, &converter, &series)?;
    ui.step("writing");
    let files: Vec<_> = target
        .files
        .into_iter()
        .map(|(name, bytes)| (args.output.join(name), bytes))
        .collect();
    let total: usize = files.iter().map(|(_, b)| b.len()).sum();
    write_all_atomic(&files)?;
    ui.clear();
    let m = &target.manifest;
    ui.say(&format!(
        "chart {:.1} x {:.1} mm, {} patches ({} melanin x {} hemoglobin levels), plates {} x {} px at {} x {} dpi",
        m.chart.width_mm,
        m.chart.height_mm,
        m.patches.len(),
        m.melanin_levels.len(),
        m.hemoglobin_levels.len(),
        m.chart.width_px,
        m.chart.height_px,
        m.chart.dpi[0],
        m.chart.dpi[1]
    ));
    ui.say(&format!(
        "colour: {} ({:?})",
        m.profile.description, m.profile.intent
    ));
    let steps: Vec<String> = m
        .stack
        .print_order
        .iter()
        .map(|s| format!("{} x{}", s.layer, s.passes))
        .collect();
    ui.say(&format!("print order (bottom-up): {}", steps.join(", ")));
    if !m.clear_series.is_empty() {
        ui.say(&format!(
            "clear series: {} stack variants in manifest.json",
            m.clear_series.len()
        ));
    }
    ui.say(&format!(
        "wrote {} files ({:.1} MB) to {} in {:.1} s",
        files.len(),
        total as f64 / 1e6,
        args.output.display(),
        started.elapsed().as_secs_f64()
    ));
    Ok(())
}

fn apply_overrides(
    spec: &mut ChartSpec,
    args: &TargetArgs,
    spec_dir: &Path,
) -> Result<(), Failure> {
    if let Some(p) = &args.profile {
        spec.color.profile = Some(p.clone());
    } else if let Some(p) = &spec.color.profile
        && p != Path::new(FALLBACK_NAME)
        && p != Path::new(VIRTUAL_PRINTER_NAME)
    {
        spec.color.profile = Some(spec_dir.join(p));
    }
    if let Some(i) = args.intent {
        spec.color.intent = i;
    }
    if let Some(d) = args.dpi {
        spec.layout.dpi = d;
    }
    if let Some(s) = args.seed {
        spec.layout.seed = s;
    }
    if args.no_scramble {
        spec.layout.scramble = false;
    }
    if let Some([n1, n2, n3]) = args.clear {
        spec.stack.n1 = n1;
        spec.stack.n2 = n2;
        spec.stack.n3 = n3;
    }
    spec.halftone = args.screen.apply(spec.halftone);
    if let Some(image) = &args.levels_from {
        // Paths as given on the command line, not relative to the spec.
        let absolute = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
        spec.levels.from_image = Some(FromImage::skin(
            absolute(image),
            args.white.as_deref().map(absolute),
            args.dark.as_deref().map(absolute),
            None,
        ));
        spec.levels.spacing = Spacing::Skin;
    }
    if let Some(g) = args.grey_balance {
        spec.color.grey_balance = g;
    }
    if let Some(limit) = args.ink_limit {
        spec.color.ink_limit_percent = Some(limit);
    }
    if let Some(path) = &args.grey_balance_from {
        let file = skincal::fit::grey_balance::GreyBalanceFile::read(path)?;
        spec.color.grey_balance = file.grey_balance;
        spec.color.grey_offset = file.grey_offset;
        spec.color.grey_offset_tint = file.grey_offset_tint;
        // A tinted offset moves the chart's blank off the printer's white:
        // the levels count from that base.
        let base = file.base.or(file.white.map(|w| [w[0], w[1]]));
        if let (Some(from), Some(base)) = (spec.levels.from_image.as_mut(), base) {
            from.printer_white = Some(base);
        }
    }
    Ok(())
}

/// The response to its design of the chart measured in `dir`, which must
/// have been printed with `basis` and the colour conversion `profile`.
fn design_response(
    dir: &Path,
    basis: &PigmentBasis,
    profile: &skincal::color::ProfileInfo,
    color: &skincal::chart::spec::ColorSpec,
    ui: &Ui,
) -> Result<skincal::chart::design_response::DesignResponse, Failure> {
    ui.step(&format!("reading the measured chart {}", dir.display()));
    let mut custody = skincal::io::Custody::new("target", &[])?;
    let (response, measured) = skincal::fit::grey_chart::read_design_response(dir, &mut custody)?;
    for w in &custody.warnings {
        ui.warn(w);
    }
    let refuse = |what: String| {
        Failure::user(anyhow::anyhow!(
            "--measured-chart {}: {what}: its response says nothing of this chart's; measure a chart printed like this one",
            dir.display()
        ))
    };
    if measured.basis != *basis {
        return Err(refuse("that chart was designed with another basis".into()));
    }
    let (a, b) = (&measured.profile, profile);
    if a.sha256 != b.sha256 || a.description != b.description || a.intent != b.intent {
        return Err(refuse(format!(
            "that chart's colours went through {} ({:?}), this one's through {} ({:?})",
            a.description, a.intent, b.description, b.intent
        )));
    }
    if let Some(differs) = layer_colours_differ(&measured.spec.color, color) {
        ui.warn(&format!(
            "--measured-chart {}: that chart was printed with {differs}: its response is that of another design, and the levels designed through it may miss the skin; measure a chart printed with this one's grey balance",
            dir.display()
        ));
    }
    let c = &response.coefficients;
    ui.say(&format!(
        "measured chart: melanin {:+.3} {:+.3}·design {:+.3}·design hemoglobin, hemoglobin {:+.3} {:+.3}·design melanin {:+.3}·design (RMS {:.4}, {:.4} over {} patches)",
        c[0][0], c[0][1], c[0][2], c[1][0], c[1][1], c[1][2], response.rms[0], response.rms[1], response.patches
    ));
    Ok(response)
}

/// How a measured chart's layer colours (grey balance, grey offset, its
/// tint) differ from this chart's, in words; `None` when they agree
/// (within 1e-9: both read from the same `grey-balance.json`).
fn layer_colours_differ(
    measured: &skincal::chart::spec::ColorSpec,
    this: &skincal::chart::spec::ColorSpec,
) -> Option<String> {
    let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-9);
    let tint = |t: Option<[f64; 3]>| t.unwrap_or([1.0; 3]);
    let same = close(&measured.grey_balance, &this.grey_balance)
        && close(&measured.grey_offset, &this.grey_offset)
        && close(
            &tint(measured.grey_offset_tint),
            &tint(this.grey_offset_tint),
        );
    (!same).then(|| {
        let describe = |c: &skincal::chart::spec::ColorSpec| {
            let t = tint(c.grey_offset_tint);
            format!(
                "grey balance {:.3}, {:.3}, grey offset {:.3}, {:.3}, tint {:.3}, {:.3}, {:.3}",
                c.grey_balance[0],
                c.grey_balance[1],
                c.grey_offset[0],
                c.grey_offset[1],
                t[0],
                t[1],
                t[2]
            )
        };
        format!("{} (this chart: {})", describe(measured), describe(this))
    })
}

/// The `from_image` rule: separate the photo with the basis and take the
/// levels from its maps (`chart::levels::levels_from_maps`).
fn levels_from_image(
    spec: &ChartSpec,
    from: &FromImage,
    spec_dir: &Path,
    basis: &PigmentBasis,
    ui: &Ui,
) -> Result<ChartLevels, Failure> {
    let path = spec_dir.join(&from.image);
    ui.step(&format!(
        "separating {} for the level ranges",
        path.display()
    ));
    let maps = separate_levels_photo(from, spec_dir, basis)?;
    let skin =
        levels_from_maps(&spec.levels, from, &maps.melanin, &maps.hemoglobin).ok_or_else(|| {
            Failure::user(ChartError::Spec(format!(
                "levels.from_image: every pixel of {} is masked",
                path.display()
            )))
        })?;
    let [lo, hi] = from.percentiles;
    let above = if spec.color.grey_offset_tint.is_some() {
        "above the chart's tinted base"
    } else {
        "above the printer's white"
    };
    for (name, levels, q) in [
        ("melanin", &skin.levels.melanin, skin.quantiles[0]),
        ("hemoglobin", &skin.levels.hemoglobin, skin.quantiles[1]),
    ] {
        ui.say(&format!(
            "{name} levels from the image: {:.4} .. {:.4} (p{lo} {:.4}, p{hi} {:.4} {above}, {:?} spacing)",
            levels[0],
            levels[levels.len() - 1],
            q[0],
            q[1],
            spec.levels.spacing
        ));
    }
    Ok(skin.levels)
}

fn parse_intent(s: &str) -> Result<RenderingIntent, String> {
    match s.trim().to_ascii_lowercase().as_str() {
        "perceptual" => Ok(RenderingIntent::Perceptual),
        "relative" => Ok(RenderingIntent::Relative),
        "relative-bpc" => Ok(RenderingIntent::RelativeBpc),
        _ => Err(format!(
            "'{s}' is not an intent: use perceptual, relative or relative-bpc"
        )),
    }
}

fn parse_dpi(s: &str) -> Result<[u32; 2], String> {
    let v: Vec<u32> = s
        .split(',')
        .map(|p| p.trim().parse::<u32>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("'{s}' is not X,Y dpi"))?;
    let max = skincal::chart::spec::MAX_DPI;
    let ok = |d: u32| (1..=max).contains(&d);
    match v.as_slice() {
        [x, y] if ok(*x) && ok(*y) => Ok([*x, *y]),
        [d] if ok(*d) => Ok([*d, *d]),
        _ => Err(format!(
            "'{s}': give X,Y dpi (e.g. 720,1200), each 1..={max}"
        )),
    }
}

fn parse_grey_balance(s: &str) -> Result<[f64; 2], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("{s:?} is not a grey balance: give GM,GH, e.g. 0.18,0.2"))?;
    match v[..] {
        [m, h]
            if [m, h]
                .iter()
                .all(|g| g.abs() <= skincal::chart::inks::GREY_BALANCE_LIMIT) =>
        {
            Ok([m, h])
        }
        _ => Err(format!(
            "{s:?} is not a grey balance: give two numbers GM,GH in -1..1, e.g. 0.18,0.2"
        )),
    }
}
