//! The `skincal` command line. All logic lives in the library; this binary
//! parses arguments, shows progress and maps errors to exit codes.

mod cli;

/// mimalloc instead of the system allocator: the network's training
/// allocates and frees ~0.5 MB tensors thousands of times a second, and
/// glibc's malloc returns them to the kernel each time (measured: a third of
/// the fit's CPU time in page faults; 20 % slower leave-one-out).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> std::process::ExitCode {
    cli::main()
}
