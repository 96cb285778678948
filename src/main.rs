//! The `skincal` command line. All logic lives in the library; this binary
//! parses arguments, shows progress and maps errors to exit codes.

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
