//! `skincal completions SHELL` and `skincal man`: shell completion scripts
//! (clap_complete) and manual pages (clap_mangen), both generated from the
//! same command definitions as `--help`, so they never disagree with it.

use std::path::PathBuf;

use clap::{Args, CommandFactory};

use super::Failure;
use super::progress::Ui;

/// Print a shell completion script for skincal to stdout.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  skincal completions bash > ~/.local/share/bash-completion/completions/skincal\n  skincal completions zsh > ~/.zfunc/_skincal\n  skincal completions fish > ~/.config/fish/completions/skincal.fish"
)]
pub struct CompletionsArgs {
    /// The shell: bash, zsh, fish, elvish or powershell.
    #[arg(value_name = "SHELL")]
    pub shell: clap_complete::Shell,
}

/// Runs `skincal completions`.
pub fn run_completions(args: CompletionsArgs, _ui: &Ui) -> Result<(), Failure> {
    let mut cmd = super::Cli::command();
    // Generated into memory first: clap_complete panics on a failed write,
    // and a reader that stops early (`| head`) is no error of ours.
    let mut script = Vec::new();
    clap_complete::generate(args.shell, &mut cmd, "skincal", &mut script);
    match std::io::Write::write_all(&mut std::io::stdout().lock(), &script) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(Failure::internal(e)),
        _ => Ok(()),
    }
}

/// Write the manual pages: skincal.1 and one page per command
/// (skincal-fit.1, skincal-calibrations-list.1, ...).
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  skincal man -o man && man -l man/skincal.1\n  sudo skincal man -o /usr/local/share/man/man1"
)]
pub struct ManArgs {
    /// Output directory (created if absent).
    #[arg(short, long, value_name = "DIR")]
    pub output: PathBuf,
}

/// Every page of `cmd` and its subcommands (not `help`), as (file name, roff).
fn pages(cmd: clap::Command, prefix: &str) -> Result<Vec<(String, Vec<u8>)>, std::io::Error> {
    let name = if prefix.is_empty() {
        cmd.get_name().to_string()
    } else {
        format!("{prefix}-{}", cmd.get_name())
    };
    let mut out = Vec::new();
    for sub in cmd.get_subcommands().filter(|s| !s.is_hide_set()) {
        if sub.get_name() != "help" {
            out.extend(pages(sub.clone(), &name)?);
        }
    }
    let mut roff = Vec::new();
    let page = cmd.display_name(name.clone());
    clap_mangen::Man::new(page).render(&mut roff)?;
    out.push((format!("{name}.1"), roff));
    Ok(out)
}

/// Runs `skincal man`.
pub fn run_man(args: ManArgs, ui: &Ui) -> Result<(), Failure> {
    let mut cmd = super::Cli::command();
    cmd.build();
    let pages = pages(cmd, "").map_err(|e| Failure::internal(anyhow::anyhow!(e)))?;
    let files: Vec<skincal::io::OutputFile> = pages
        .into_iter()
        .map(|(name, roff)| (args.output.join(name), roff))
        .collect();
    skincal::io::write_all_atomic(&files)?;
    ui.say(&format!(
        "wrote {} manual pages to {} (skincal.1 first: man -l {}/skincal.1)",
        files.len(),
        args.output.display(),
        args.output.display()
    ));
    Ok(())
}
