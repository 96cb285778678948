//! What the user sees while a command runs: a spinner with the current step
//! on a terminal, nothing when stderr is not a terminal or under `--quiet`.

use std::io::IsTerminal;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};

/// Progress display and informational messages of one command.
pub struct Ui {
    quiet: bool,
    spinner: Option<ProgressBar>,
}

impl Ui {
    /// A spinner only when stderr is a terminal and not `--quiet`.
    pub fn new(quiet: bool) -> Self {
        let spinner = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let bar = ProgressBar::new_spinner();
            bar.set_style(spinner_style());
            bar.enable_steady_tick(Duration::from_millis(120));
            bar
        });
        Self { quiet, spinner }
    }

    /// Names the step now running.
    pub fn step(&self, message: &str) {
        if let Some(s) = &self.spinner {
            s.set_style(spinner_style());
            s.set_message(message.to_string());
        }
    }

    /// Shows a progress bar for a step with `total` units of work, `done` so far.
    pub fn progress(&self, message: &str, done: u64, total: u64) {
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

    /// Prints a result line to stdout (suppressed by `--quiet`).
    pub fn say(&self, line: &str) {
        if !self.quiet {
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
