//! `skincal refine`: a calibration's next version, corrected from a
//! photographed print of it.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use skincal::calibration::registry::{self, publish, resolve};
use skincal::calibration::{Calibration, CalibrationRef};
use skincal::closed_loop::refine::{DEFAULT_DAMPING, refine, reopen};

use super::Failure;
use super::progress::Ui;

/// Correct a calibration from a photo of a mockup printed with it, and
/// publish the correction as the calibration's next version.
///
/// Reads the comparison.json of `skincal compare` (a photo of a print job
/// against its original skin photo) and makes the comparison again from the
/// files it recorded, each checked against its SHA-256. On every pixel whose
/// target lay inside the calibrated range it fits the print's response —
/// the concentrations the photo separates to, as a quadratic in the
/// concentrations the pixel asked for — and inverts it: the target shift
/// that would bring the print onto the original, damped by --damping and
/// bounded to a quarter of the calibrated range. The next version applies
/// the shift before its models (its baked table is baked through it) and
/// records the comparison, job and photo it came from (see
/// docs/calibration-format.md, `refinements`). Print the next version,
/// photograph and compare it, and refine again until the figures stop
/// improving; keep the version whose mockup compares best (a shift that
/// makes the maps more faithful can make the colour less so:
/// docs/results.md measures both).
///
/// Refused (exit code 2, nothing published): a comparison with a second
/// photo of the print, one whose photo was not confirmed to be of the job
/// or whose registration residual exceeds 1 px, files changed since the
/// comparison, a job printed with another calibration or version than
/// --calibration, a version that is not the latest.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  skincal refine cmp --calibration ujf-skin@3 --registry cal\n  skincal refine cmp/comparison.json --calibration ujf-skin --registry cal --damping 0.5 --note 'after the first mockup'"
)]
pub struct RefineArgs {
    /// The comparison: `skincal compare`'s output directory or its comparison.json.
    #[arg(value_name = "CMP_DIR|comparison.json")]
    pub comparison: PathBuf,
    /// The calibration the compared job was printed with, NAME@VERSION (or
    /// NAME for the latest) in --registry; it must be the latest version.
    #[arg(long, value_name = "NAME@VERSION")]
    pub calibration: String,
    /// The registry to read it from and publish the next version in.
    #[arg(long, value_name = "DIR", env = "SKINCAL_REGISTRY")]
    pub registry: PathBuf,
    /// Share of the measured correction to apply, 0 < F <= 1.
    #[arg(long, value_name = "F", default_value_t = DEFAULT_DAMPING, value_parser = parse_damping)]
    pub damping: f64,
    /// A note stored in the new version [default: the refined version's note].
    #[arg(long)]
    pub note: Option<String>,
}

fn parse_damping(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(d) if d > 0.0 && d <= 1.0 => Ok(d),
        _ => Err(format!(
            "'{s}' must be a share of the correction, 0 < F <= 1"
        )),
    }
}

/// The latest version of `reference`'s name in `registry`, refused when
/// `reference` names an older one or a file.
fn latest(registry: &std::path::Path, reference: &str) -> Result<(String, Calibration), Failure> {
    let CalibrationRef::Registry { name, version } = CalibrationRef::parse(reference)? else {
        return Err(Failure::user(anyhow::anyhow!(
            "--calibration {reference}: refine publishes the next version of a registry calibration; give NAME@VERSION in --registry"
        )));
    };
    let newest = *registry::versions(&registry.join(&name))?
        .last()
        .ok_or_else(|| {
            Failure::user(anyhow::anyhow!(
                "no calibration named '{name}' in registry '{}'",
                registry.display()
            ))
        })?;
    if let Some(v) = version
        && v != newest
    {
        return Err(Failure::user(anyhow::anyhow!(
            "{name}@{v} is not the latest version ({name}@{newest}): refine from a comparison of a print of the latest"
        )));
    }
    let calibration = Calibration::load(&resolve(registry, &name, Some(newest))?)?;
    Ok((name, calibration))
}

/// Runs `skincal refine`.
pub fn run(args: RefineArgs, ui: &Ui) -> Result<(), Failure> {
    let started = Instant::now();
    let (name, calibration) = latest(&args.registry, &args.calibration)?;
    let path = if args.comparison.is_dir() {
        args.comparison.join("comparison.json")
    } else {
        args.comparison.clone()
    };
    ui.step(&format!(
        "making the comparison {} again from its files",
        path.display()
    ));
    let reopened = reopen(&path)?;
    ui.step("fitting the print's response and its correction");
    let (mut refined, report) = refine(&calibration, &reopened, args.damping)?;
    if let Some(note) = &args.note {
        refined.note = Some(note.clone());
    }
    ui.step("publishing");
    let published = publish(&args.registry, &name, refined)?;
    ui.clear();
    for repair in &published.repairs {
        eprintln!("repaired: {repair}");
    }
    let c = &published.calibration;
    let r = c.refinements.last().expect("just added");
    let appearance = r
        .measured
        .delta_e00_mean
        .map_or(String::new(), |d| format!(", ΔE00 mean {d:.2}"));
    ui.say(&format!(
        "measured {} printed with {}: melanin RMSE {:.1} %, hemoglobin {:.1} % of the original's range{appearance}",
        path.display(),
        calibration.id(),
        r.measured.melanin_rmse_percent,
        r.measured.hemoglobin_rmse_percent
    ));
    let (g, t, p) = (report.gain, report.centre, report.printed_at_centre);
    ui.say(&format!(
        "response fitted on {} of {} pixels (the others' targets lie at or beyond the calibrated range's knee), residual RMS melanin {:.4}, hemoglobin {:.4}, shading {:.4}",
        report.fitted_pixels,
        report.compared_pixels,
        r.response_rms[0],
        r.response_rms[1],
        r.response_rms[2]
    ));
    ui.say(&format!(
        "at the mean target (melanin {:.3}, hemoglobin {:.3}) the print shows melanin {:.3}, hemoglobin {:.3}, shading {:+.4} (0 = the skin's lightness); gain melanin {:.3} (hemoglobin into it {:+.3}), hemoglobin {:.3} (melanin into it {:+.3})",
        t[0], t[1], p[0], p[1], p[2], g[0][0], g[0][1], g[1][1], g[1][0]
    ));
    let [dm, dh] = r.shift.largest();
    ui.say(&format!(
        "target shift up to {dm:.4} melanin, {dh:.4} hemoglobin (damping {:.2}{})",
        r.damping,
        if report.bounded_nodes > 0 {
            format!(
                "; {} of {} nodes held at the bound of a quarter of the range",
                report.bounded_nodes,
                r.shift.values.len()
            )
        } else {
            String::new()
        }
    ));
    ui.say(&format!(
        "published {} ({}) -> {} in {:.1} s: render, print and compare it to measure the correction",
        c.id(),
        &c.checksum[..12],
        published.file.display(),
        started.elapsed().as_secs_f64()
    ));
    Ok(())
}
