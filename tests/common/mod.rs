//! Helpers shared by the command-line tests. Each test crate uses a subset.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use skincal::pigment::BasisFile;

/// Runs the `skincal` binary with `args`.
pub fn skincal(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skincal"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// The process's stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A temp path as `&str` for the command line.
pub fn path(p: &Path) -> &str {
    p.to_str().expect("utf-8 temp path")
}

/// Writes the reference basis (Tsumura's vectors) to `dir/basis.json`.
pub fn write_basis(dir: &Path) -> PathBuf {
    let p = dir.join("basis.json");
    let b = skincal::sim::skin::reference_basis();
    std::fs::write(&p, BasisFile::new(b, None, Default::default()).to_json()).unwrap();
    p
}

/// Asserts exit code 2, a message containing `hint`, no panic, and that
/// `output` was not created.
pub fn assert_user_error(o: &Output, hint: &str, output: &Path) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert!(err.contains(hint), "expected '{hint}' in: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!output.exists(), "{} was created", output.display());
}
