//! Argument parsing (clap), progress, exit codes: 0 success, 1 internal
//! failure, 2 a user mistake (bad argument, unreadable or wrong input file).

mod args;
mod basis;
mod calibrations;
mod camera;
mod compare;
mod demo;
mod demo_loop;
mod demo_refine;
mod evaluate;
mod failure;
mod fit;
mod grey_balance;
mod ingest;
mod progress;
mod refine;
mod render;
mod report;
mod separate;
mod shell;
mod simulate;
mod study;
mod target;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

pub use failure::Failure;

/// skincal — calibrate a layered UV inkjet printer to print human skin.
///
/// Separates melanin and hemoglobin from skin photos (Tsumura's PCA + ICA
/// method with shading removal), makes the printable two-layer pigment chart,
/// simulates printing and photographing it, reads photos of the printed
/// chart, fits and compares the models from pigments to CMYK, publishes
/// versioned calibration files and renders skin photos into print-ready
/// layers. Start with `skincal demo`.
#[derive(Debug, Parser)]
#[command(name = "skincal", version, about, long_about, propagate_version = true)]
#[command(
    after_help = "Examples:\n  skincal demo -o demo-out\n  skincal basis face.tiff --roi 800,600,1200,900 -o basis.json\n  skincal separate face.tiff --basis basis.json -o face-maps\n  skincal target --basis basis.json --profile printer.icc -o chart\n  skincal simulate print-photo --target chart/manifest.json -o photos\n  skincal ingest --target chart/manifest.json --basis basis.json --photo photos/chart.tiff --white photos/white.tiff -o meas\n  skincal grey-balance meas-a meas-b -o grey-balance.json\n  skincal fit meas/measurements.parquet -o fit\n  skincal publish fit --registry cal --name ujf-skin\n  skincal render face.tiff --calibration ujf-skin@1 --registry cal --width-mm 100 -o print\n  skincal camera --photo checker.tiff --white white.tiff -o camera\n  skincal compare --job print/manifest.json --photo print.tiff --white white.tiff --camera camera/camera.json -o cmp\n  skincal refine cmp --calibration ujf-skin@1 --registry cal\n  skincal report fit --calibration ujf-skin --registry cal -o report.html\n  skincal study clear --calibration ujf-skin --registry cal --photo hand.tiff -o study\n  skincal evaluate study/ratings.csv --study study/study.json -o eval"
)]
struct Cli {
    /// No progress display (results, warnings and errors still print).
    #[arg(short, long, global = true)]
    quiet: bool,

    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    Basis(basis::BasisArgs),
    Separate(separate::SeparateArgs),
    Target(target::TargetArgs),
    Simulate(simulate::SimulateArgs),
    Ingest(ingest::IngestArgs),
    Fit(fit::FitArgs),
    GreyBalance(grey_balance::GreyBalanceArgs),
    Publish(calibrations::PublishArgs),
    Verify(calibrations::VerifyArgs),
    Calibrations(calibrations::CalibrationsArgs),
    Render(render::RenderArgs),
    Camera(camera::CameraArgs),
    Compare(compare::CompareArgs),
    Refine(refine::RefineArgs),
    Report(report::ReportArgs),
    Study(study::StudyArgs),
    Evaluate(evaluate::EvaluateArgs),
    Demo(demo::DemoArgs),
    Completions(shell::CompletionsArgs),
    Man(shell::ManArgs),
}

fn dispatch(command: Command, ui: &progress::Ui) -> Result<(), Failure> {
    match command {
        Command::Basis(a) => basis::run(a, ui),
        Command::Separate(a) => separate::run(a, ui),
        Command::Target(a) => target::run(a, ui),
        Command::Simulate(a) => simulate::run(a, ui),
        Command::Ingest(a) => ingest::run(a, ui),
        Command::Fit(a) => fit::run(a, ui),
        Command::GreyBalance(a) => grey_balance::run(a, ui),
        Command::Publish(a) => calibrations::run_publish(a, ui),
        Command::Verify(a) => calibrations::run_verify(a, ui),
        Command::Calibrations(a) => calibrations::run_calibrations(a, ui),
        Command::Render(a) => render::run(a, ui),
        Command::Camera(a) => camera::run(a, ui),
        Command::Compare(a) => compare::run(a, ui),
        Command::Refine(a) => refine::run(a, ui),
        Command::Report(a) => report::run(a, ui),
        Command::Study(a) => study::run(a, ui),
        Command::Evaluate(a) => evaluate::run(a, ui),
        Command::Demo(a) => demo::run(a, ui),
        Command::Completions(a) => shell::run_completions(a, ui),
        Command::Man(a) => shell::run_man(a, ui),
    }
}

/// Runs one skincal command line (without the program name) as `skincal`
/// would, quietly: how the demo chains the stages a user would run by hand.
pub(crate) fn run_line(args: &[String]) -> Result<(), Failure> {
    let argv = std::iter::once("skincal".to_string()).chain(args.iter().cloned());
    let cli = Cli::try_parse_from(argv).map_err(|e| {
        Failure::internal(anyhow::anyhow!(
            "demo stage `skincal {}`: {e}",
            args.join(" ")
        ))
    })?;
    dispatch(cli.command, &progress::Ui::silent())
}

/// Parses the command line, runs the command, and returns its exit code.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let ui = progress::Ui::new(cli.quiet);
    // A panic anywhere (a bug here or in a dependency, also in a worker
    // thread) ends the command with exit code 1 and one short message
    // instead of a backtrace; outputs are written atomically at the end of
    // each command, so nothing is left half-written.
    static PANICKED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
    std::panic::set_hook(Box::new(|info| {
        if skincal::io::panic_is_contained() {
            return;
        }
        PANICKED.store(true, std::sync::atomic::Ordering::SeqCst);
        let what = skincal::io::panic_message(info.payload());
        let place = info
            .location()
            .map_or(String::new(), |l| format!(" at {}:{}", l.file(), l.line()));
        eprintln!(
            "error: internal failure ({what}{place}); nothing was written. This is a bug: please report it with the command line"
        );
    }));
    let result =
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| dispatch(cli.command, &ui)));
    // A panic on a thread that nobody joined still fails the command.
    let panicked = PANICKED.load(std::sync::atomic::Ordering::SeqCst);
    match result {
        Ok(Ok(())) if panicked => ExitCode::from(failure::INTERNAL_ERROR),
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(failure)) => {
            ui.clear();
            eprintln!("error: {:#}", failure.error);
            ExitCode::from(failure.code)
        }
        Err(_) => {
            ui.clear();
            ExitCode::from(failure::INTERNAL_ERROR)
        }
    }
}
