//! What the user sees while a command runs: a spinner with the current step
//! on a terminal; when stderr is not a terminal (a log file, CI), one line
//! per step and a progress line at most every [`LOG_EVERY`]; nothing under
//! `--quiet`.

use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

/// How often a long step logs its progress when stderr is not a terminal.
pub const LOG_EVERY: Duration = Duration::from_secs(5);

/// Progress display and informational messages of one command.
pub struct Ui {
    /// Whether result lines ([`Ui::say`]) print (false only for [`Ui::silent`]).
    results: bool,
    spinner: Option<ProgressBar>,
    log: Option<LineLog>,
}

/// Progress as plain lines, for a stderr that is not a terminal.
struct LineLog {
    started: Instant,
    /// When the last line was written, and its step.
    last: Mutex<(Instant, String)>,
}

impl LineLog {
    fn line(&self, step: &str, detail: Option<String>, force: bool) {
        let mut last = self.last.lock().unwrap_or_else(|p| p.into_inner());
        let new_step = last.1 != step;
        if new_step || force || last.0.elapsed() >= LOG_EVERY {
            let t = self.started.elapsed().as_secs_f64();
            match detail {
                Some(d) => eprintln!("[{t:7.1} s] {step}: {d}"),
                None => eprintln!("[{t:7.1} s] {step}"),
            }
            *last = (Instant::now(), step.to_string());
        }
    }
}

impl Ui {
    /// A spinner when stderr is a terminal, progress lines when it is not,
    /// neither under `--quiet` (which never hides results).
    pub fn new(quiet: bool) -> Self {
        let terminal = std::io::stderr().is_terminal();
        let spinner = (!quiet && terminal).then(|| {
            let bar = ProgressBar::new_spinner();
            bar.set_style(spinner_style());
            bar.enable_steady_tick(Duration::from_millis(120));
            bar
        });
        let log = (!quiet && !terminal).then(|| LineLog {
            started: Instant::now(),
            last: Mutex::new((Instant::now(), String::new())),
        });
        Self {
            results: true,
            spinner,
            log,
        }
    }

    /// No progress and no result lines (warnings still print): for a stage
    /// the demo runs on the user's behalf and reports itself.
    pub fn silent() -> Self {
        Self {
            results: false,
            spinner: None,
            log: None,
        }
    }

    /// Names the step now running.
    pub fn step(&self, message: &str) {
        if let Some(log) = &self.log {
            log.line(message, None, false);
        }
        if let Some(s) = &self.spinner {
            s.set_style(spinner_style());
            s.set_message(message.to_string());
        }
    }

    /// Shows a progress bar for a step with `total` units of work, `done` so far.
    pub fn progress(&self, message: &str, done: u64, total: u64) {
        if let Some(log) = &self.log {
            let detail = (total > 1).then(|| format!("{done}/{total}"));
            log.line(message, detail, total > 1 && done == total);
        }
        if let Some(s) = &self.spinner {
            if total <= 1 {
                self.step(message);
                return;
            }
            s.set_style(
                ProgressStyle::with_template(
                    "{spinner} {msg} [{bar:30}] {pos}/{len} [{elapsed}, about {eta} left]",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            s.set_message(message.to_string());
            s.set_length(total);
            s.set_position(done);
        }
    }

    /// Prints a result line to stdout (also under `--quiet`).
    pub fn say(&self, line: &str) {
        if self.results {
            self.print(|| println!("{line}"));
        }
    }

    /// Prints a warning to stderr (never suppressed).
    pub fn warn(&self, line: &str) {
        self.print(|| eprintln!("warning: {line}"));
    }

    /// Removes the spinner.
    pub fn clear(&self) {
        if let Some(s) = &self.spinner {
            s.finish_and_clear();
        }
    }

    fn print(&self, f: impl FnOnce()) {
        match &self.spinner {
            Some(s) => s.suspend(f),
            None => f(),
        }
    }
}

fn spinner_style() -> ProgressStyle {
    ProgressStyle::with_template("{spinner} {msg} [{elapsed}]").expect("valid template")
}
