//! `skincal simulate profile` through the binary: the vendor ICC profile of
//! the virtual printer is written, LittleCMS, skincal's own converter and
//! ArgyllCMS read it, and bad input is refused with nothing written.

use crate::common;

use std::process::Command;

use common::{assert_user_error, path, skincal, stderr};
use skincal::color::RenderingIntent;
use skincal::color::icc::CmykConverter;

#[test]
fn the_profile_is_written_and_read_by_littlecms_and_argyll() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("printer.icc");
    let o = skincal(&[
        "simulate",
        "profile",
        "--printer",
        "ujf-like",
        "-o",
        path(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let said = String::from_utf8_lossy(&o.stdout).into_owned() + &stderr(&o);
    assert!(said.contains("ink limit 300 %"), "{said}");
    let bytes = std::fs::read(&out).unwrap();
    let p = lcms2::Profile::new_icc(&bytes).unwrap();
    assert_eq!(p.color_space(), lcms2::ColorSpaceSignature::CmykData);
    let desc = p
        .info(lcms2::InfoType::Description, lcms2::Locale::none())
        .unwrap();
    assert!(desc.contains("ujf-like") && desc.contains("n1 1"), "{desc}");
    // skincal's own sRGB -> CMYK converter takes it as a printer profile.
    let conv = CmykConverter::from_profile(&out, RenderingIntent::Perceptual).unwrap();
    assert!(conv.info().description.contains("ujf-like"));

    let iccdump = Command::new("iccdump")
        .args(["-v", "3", path(&out)])
        .output();
    let Ok(iccdump) = iccdump else {
        eprintln!("ArgyllCMS's iccdump is not installed: skipped its check");
        return;
    };
    let text = String::from_utf8_lossy(&iccdump.stdout).into_owned()
        + &String::from_utf8_lossy(&iccdump.stderr);
    assert!(iccdump.status.success(), "{text}");
    for key in [
        "Output", "CMYK", "Lab", "A2B0", "B2A1", "gamt", "wtpt", "Lut16",
    ] {
        assert!(
            text.contains(key),
            "no '{key}' in iccdump's:\n{}",
            &text[..text.len().min(3000)]
        );
    }
    assert!(
        !text.to_lowercase().contains("error"),
        "{}",
        &text[..text.len().min(3000)]
    );
    // xicclu: the paper (CMYK 0) is L* 100 relative colorimetric, and a
    // mid grey back through B2A1 is a CMYK (in %) with some black (the
    // GCR) within the ink limit.
    let lookup = |args: &[&str], input: &str| {
        let mut child = Command::new("xicclu")
            .args(args)
            .arg(path(&out))
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        use std::io::Write;
        child
            .stdin
            .take()
            .unwrap()
            .write_all(input.as_bytes())
            .unwrap();
        let o = child.wait_with_output().unwrap();
        assert!(o.status.success());
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let white = lookup(&["-ir", "-pl", "-ff"], "0 0 0 0\n");
    assert!(
        white.contains("[Lab]") && white.contains("100.0000"),
        "{white}"
    );
    let back = lookup(&["-s", "100", "-ir", "-pl", "-fb"], "50 0 0\n");
    eprintln!("xicclu: {white}{back}");
    let cmyk: Vec<f64> = back
        .lines()
        .find(|l| l.contains("->"))
        .and_then(|l| l.rsplit("->").next())
        .map(|r| {
            r.split_whitespace()
                .take(4)
                .filter_map(|v| v.parse().ok())
                .collect()
        })
        .unwrap_or_default();
    assert_eq!(cmyk.len(), 4, "{back}");
    assert!(cmyk.iter().sum::<f64>() <= 300.5 && cmyk[3] > 0.0, "{back}");
}

#[test]
fn bad_input_is_refused_with_nothing_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("printer.icc");
    let run = |extra: &[&str], output: &str| {
        let mut args = vec!["simulate", "profile"];
        args.extend_from_slice(extra);
        args.extend(["-o", output]);
        skincal(&args)
    };
    let o = run(&["--printer", "epson-like"], path(&out));
    assert_user_error(&o, "use ujf-like or dye-like", &out);
    let o = run(&["--stack", "1,2"], path(&out));
    assert_user_error(&o, "N1,N2,N3", &out);
    let o = run(&["--stack", "1,0,99"], path(&out));
    assert_user_error(&o, "0..=50", &out);
    let o = run(&["--ink-limit", "450"], path(&out));
    assert_user_error(&o, "100..400", &out);
    // Unwritable: under a regular file, and a directory as the file.
    let file = dir.path().join("not-a-dir");
    std::fs::write(&file, b"x").unwrap();
    let under = file.join("printer.icc");
    let o = run(&[], path(&under));
    assert_user_error(&o, "is a file, not a directory", &under);
    let o = run(&[], path(dir.path()));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("is a directory"), "{}", stderr(&o));
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        left,
        vec![std::ffi::OsString::from("not-a-dir")],
        "{left:?}"
    );
}
