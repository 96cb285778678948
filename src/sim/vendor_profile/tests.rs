use lcms2::Intent;

use super::*;
use crate::color::appearance::delta_e00;
use crate::color::colorimetry::{LabWhite, lab_of_xyz};
use crate::color::profile_builder::{lab_transforms, round_trip};
use crate::sim::cmyk_chart::conventional_stack;

/// 2000 CMYK (0..1 per ink) within the total ink `limit`, seeded, off the
/// A2B grid's nodes (uniform in the ink cube, rejected above the limit),
/// plus the solids and the paper.
fn samples(limit: f64) -> Vec<[f64; 4]> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(14);
    let mut out = vec![
        [0.0; 4],
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ];
    while out.len() < 2000 {
        let c: [f64; 4] = std::array::from_fn(|_| rng.gen_range(0.0..=1.0));
        if c.iter().sum::<f64>() <= limit {
            out.push(c);
        }
    }
    out
}

fn mean_max(v: &[f64]) -> (f64, f64) {
    (
        v.iter().sum::<f64>() / v.len() as f64,
        v.iter().copied().fold(0.0, f64::max),
    )
}

/// The vendor profile of the ujf-like printer on the conventional stack,
/// with the shipped grid sizes: LittleCMS round trips CMYK → Lab → CMYK →
/// Lab (relative colorimetric) within ΔE00 1 on average, and its absolute
/// colorimetric Lab agrees with the spectral prediction within ΔE00 1 on
/// average.
#[test]
fn the_vendor_profile_round_trips_and_matches_the_spectral_model() {
    let printer = VirtualPrinter::ujf_like();
    let stack = conventional_stack();
    let spec = vendor_spec(&printer, &stack);
    let started = std::time::Instant::now();
    let built = vendor_profile(&printer, &stack, &spec).unwrap();
    eprintln!(
        "built in {:.2} s (opt-level of the test build): {} bytes, {} of {} B2A nodes out of gamut, max in-gamut node dE*ab {:.3}, darkest L* {:.1}",
        started.elapsed().as_secs_f64(),
        built.icc.len(),
        built.out_of_gamut_nodes,
        built.b2a_nodes,
        built.max_in_gamut_delta_e,
        built.black_l
    );
    let cmyk = samples(spec.ink_limit);
    let percent: Vec<[f64; 4]> = cmyk.iter().map(|c| c.map(|v| 100.0 * v)).collect();

    let transforms = lab_transforms(&built.icc, Intent::RelativeColorimetric).unwrap();
    let (forward, back) = &transforms;
    let (again, trip) = round_trip(&transforms, &percent);
    let (mean, max) = mean_max(&trip);
    let mut worst: Vec<usize> = (0..trip.len()).collect();
    worst.sort_by(|&a, &b| trip[b].total_cmp(&trip[a]));
    for &i in worst.iter().take(3) {
        eprintln!("  {:.2} at {:?} -> {:?}", trip[i], cmyk[i], again[i]);
    }
    eprintln!(
        "round trip over {} CMYK: dE00 mean {mean:.3}, max {max:.3}",
        cmyk.len()
    );
    assert!(mean < 1.0, "round trip mean dE00 {mean}");
    assert!(max < 4.0, "round trip max dE00 {max}");
    for c in &again {
        assert!(
            c.iter().sum::<f64>() <= 100.0 * spec.ink_limit + 0.5,
            "{c:?}"
        );
    }

    let (absolute, _) = lab_transforms(&built.icc, Intent::AbsoluteColorimetric).unwrap();
    let predict = patch_predictor(&printer, &stack);
    let mut abs = vec![[0.0; 3]; cmyk.len()];
    absolute.transform_pixels(&percent, &mut abs);
    let model: Vec<f64> = cmyk
        .iter()
        .zip(&abs)
        .map(|(c, l)| delta_e00(lab_of_xyz(predict(*c), LabWhite::D50), *l))
        .collect();
    let (mean, max) = mean_max(&model);
    eprintln!("profile (absolute) vs spectral model: dE00 mean {mean:.3}, max {max:.3}");
    assert!(mean < 1.0, "profile vs model mean dE00 {mean}");
    assert!(max < 3.0, "profile vs model max dE00 {max}");
    // Black generation: a light grey gets no black, a mid grey some (the
    // GCR curve's K at L* 50, 19 %), a dark grey more.
    let mut greys = [[0.0; 4]; 3];
    back.transform_pixels(
        &[[90.0, 0.0, 0.0], [50.0, 0.0, 0.0], [20.0, 0.0, 0.0]],
        &mut greys,
    );
    let k = greys.map(|c| c[3]);
    assert!(
        k[0] < 0.5 && k[1] > 10.0 && k[1] < 30.0 && k[2] > 50.0,
        "{greys:?}"
    );
    // The paper white is the media white, L* 100 relative.
    let mut white = [[0.0; 3]];
    forward.transform_pixels(&[[0.0; 4]], &mut white);
    assert!(
        (white[0][0] - 100.0).abs() < 0.05 && white[0][1].abs() < 0.1,
        "{white:?}"
    );
}

#[test]
fn the_predictor_is_the_layer_model_on_the_stack() {
    let printer = VirtualPrinter::dye_like();
    let stack = StackSpec {
        n1: 2,
        n2: 1,
        n3: 3,
        white: true,
    };
    let predict = patch_predictor(&printer, &stack);
    let paper = predict([0.0; 4]);
    // The white under the surface, through the six clear layers twice,
    // seen through the surface again (Williams–Clapper).
    let under = printer.base_under_the_surface(true);
    let white = xyz_of_reflectance(
        &std::array::from_fn(|b| {
            printer
                .surface
                .seen_from_above(under[b] * (-2.0 * 6.0 * printer.clear_absorbance[b]).exp())
        }),
        &D50,
    );
    for i in 0..3 {
        assert!((paper[i] - white[i]).abs() < 1e-12);
    }
    let (cyan, black) = (predict([1.0, 0.0, 0.0, 0.0]), predict([0.0, 0.0, 0.0, 1.0]));
    assert!(cyan[0] < 0.5 * paper[0] && cyan[2] > 0.5 * paper[2]);
    assert!(black[1] < 0.01);
    // More clear layers: a darker paper.
    let deeper = patch_predictor(&printer, &StackSpec { n3: 10, ..stack })([0.0; 4]);
    assert!(deeper[1] < paper[1]);
}

#[test]
fn a_stack_out_of_range_is_the_callers_error() {
    let printer = VirtualPrinter::ujf_like();
    let stack = StackSpec {
        n1: 99,
        ..conventional_stack()
    };
    let e = vendor_profile(&printer, &stack, &vendor_spec(&printer, &stack)).unwrap_err();
    assert!(
        e.is_user_error() && e.to_string().contains("n1 = 99"),
        "{e}"
    );
}
