use super::*;
use crate::color::appearance::delta_e00;

/// A toy printer: Beer–Lambert in X, Y, Z with a power-law dot gain, on a
/// slightly yellow media.
fn toy(cmyk: [f64; 4]) -> [f64; 3] {
    const D: [[f64; 3]; 4] = [
        [1.3, 0.7, 0.2],
        [0.6, 1.3, 0.35],
        [0.05, 0.1, 1.6],
        [1.7, 1.7, 1.7],
    ];
    const MEDIA: [f64; 3] = [0.84, 0.87, 0.69];
    std::array::from_fn(|ch| {
        let density: f64 = (0..4).map(|i| D[i][ch] * cmyk[i].powf(0.8)).sum();
        MEDIA[ch] * (-density).exp()
    })
}

fn small_spec() -> CmykProfileSpec {
    CmykProfileSpec {
        a2b_points: 9,
        b2a_points: 17,
        ..CmykProfileSpec::new("toy printer", "no copyright")
    }
}

#[test]
fn the_profile_is_a_cmyk_output_profile_with_its_tags() {
    let built = build_cmyk_profile(toy, &small_spec()).unwrap();
    let p = Profile::new_icc(&built.icc).unwrap();
    assert_eq!(p.device_class(), ProfileClassSignature::OutputClass);
    assert_eq!(p.color_space(), ColorSpaceSignature::CmykData);
    assert_eq!(p.pcs(), ColorSpaceSignature::LabData);
    assert!((p.version() - 2.4).abs() < 1e-6, "{}", p.version());
    for sig in [
        TagSignature::ProfileDescriptionTag,
        TagSignature::CopyrightTag,
        TagSignature::MediaWhitePointTag,
        TagSignature::AToB0Tag,
        TagSignature::AToB1Tag,
        TagSignature::AToB2Tag,
        TagSignature::BToA0Tag,
        TagSignature::BToA1Tag,
        TagSignature::BToA2Tag,
        TagSignature::GamutTag,
    ] {
        assert!(p.has_tag(sig), "{sig:?}");
    }
    assert_eq!(
        p.info(lcms2::InfoType::Description, Locale::none())
            .as_deref(),
        Some("toy printer")
    );
    let Tag::CIEXYZ(w) = p.read_tag(TagSignature::MediaWhitePointTag) else {
        panic!("no wtpt")
    };
    let want = toy([0.0; 4]);
    assert!(
        (w.X - want[0]).abs() < 1e-4
            && (w.Y - want[1]).abs() < 1e-4
            && (w.Z - want[2]).abs() < 1e-4
    );
    assert!(built.out_of_gamut_nodes > 0 && built.out_of_gamut_nodes < built.b2a_nodes);
}

#[test]
fn colours_round_trip_and_the_table_matches_the_predictor() {
    let spec = small_spec();
    let built = build_cmyk_profile(toy, &spec).unwrap();
    let transforms = lab_transforms(&built.icc, Intent::RelativeColorimetric).unwrap();
    let (abs_forward, _) = lab_transforms(&built.icc, Intent::AbsoluteColorimetric).unwrap();
    let steps = [0.0, 0.2, 0.45, 0.7, 1.0];
    let mut cmyk = Vec::new();
    for &c in &steps {
        for &m in &steps {
            for &y in &steps {
                for &k in &steps {
                    if c + m + y + k <= spec.ink_limit {
                        cmyk.push([c, m, y, k]);
                    }
                }
            }
        }
    }
    let percent: Vec<[f64; 4]> = cmyk.iter().map(|c| c.map(|v| 100.0 * v)).collect();
    let (again, trip) = round_trip(&transforms, &percent);
    let mean = trip.iter().sum::<f64>() / trip.len() as f64;
    assert!(mean < 1.0, "round trip mean dE00 {mean}");
    for c in &again {
        assert!(
            c.iter().sum::<f64>() <= 100.0 * spec.ink_limit + 0.5,
            "{c:?}"
        );
    }
    // Absolute colorimetric Lab against the predictor's own.
    let mut abs = vec![[0.0; 3]; cmyk.len()];
    abs_forward.transform_pixels(&percent, &mut abs);
    let model: Vec<f64> = cmyk
        .iter()
        .zip(&abs)
        .map(|(c, l)| delta_e00(lab_of_xyz_relative(toy(*c), PCS_D50), *l))
        .collect();
    let mean = model.iter().sum::<f64>() / model.len() as f64;
    assert!(mean < 1.0, "table vs predictor mean dE00 {mean}");
}

#[test]
fn bad_specs_and_bad_predictors_are_refused() {
    for spec in [
        CmykProfileSpec {
            a2b_points: 1,
            ..small_spec()
        },
        CmykProfileSpec {
            b2a_points: 99,
            ..small_spec()
        },
        CmykProfileSpec {
            ink_limit: 4.5,
            ..small_spec()
        },
    ] {
        let e = build_cmyk_profile(toy, &spec).unwrap_err();
        assert!(e.is_user_error(), "{e}");
    }
    let e = build_cmyk_profile(|_| [f64::NAN; 3], &small_spec()).unwrap_err();
    assert!(matches!(e, ProfileBuildError::Predictor(_)), "{e}");
    let e = build_cmyk_profile(
        |c: [f64; 4]| if c[2] > 0.5 { [-1.0; 3] } else { toy(c) },
        &small_spec(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("non-negative"), "{e}");
}

#[test]
fn black_generation_follows_lightness_and_chroma() {
    let g = BlackGeneration::medium();
    assert_eq!(g.k([80.0, 0.0, 0.0], 10.0), 0.0);
    assert!((g.k([10.0, 0.0, 0.0], 10.0) - 1.0).abs() < 1e-12);
    let grey = g.k([40.0, 0.0, 0.0], 10.0);
    let tinted = g.k([40.0, 30.0, 0.0], 10.0);
    assert!(grey > 0.2 && grey < 1.0 && (tinted - grey / 2.0).abs() < 1e-12);
    assert_eq!(g.k([40.0, 60.0, 10.0], 10.0), 0.0);
}
