//! A CMYK output ICC profile built from a patch predictor, written through
//! LittleCMS: what a printer maker ships with a printer, made from a model
//! of the print instead of from a measured chart.
//!
//! The predictor is any function `CMYK (0..1 per ink) → CIE XYZ` (CIE 1931
//! 2°, illuminant D50, a perfect white reflector at Y = 1, so the bare media
//! reads below 1). The profile (ICC v2.4, class `prtr`, CMYK → PCS Lab) has:
//! - `A2B0` (= `A2B1`, `A2B2`): a CLUT of `a2b_points`⁴ nodes, the
//!   predictor's colour at each node, media-relative (XYZ scaled by
//!   D50 / media white, ICC's relative colorimetry), as PCS Lab;
//! - `B2A0` (= `B2A1`, `B2A2`): a CLUT of `b2a_points`³ Lab nodes, each the
//!   CMYK that [`invert`] finds with the stated [`BlackGeneration`] and total
//!   ink limit; out-of-gamut Lab goes to the nearest printable colour in
//!   CIELAB (minimum ΔE*ab clipping). The perceptual and saturation tables
//!   are the colorimetric ones: no gamut compression beyond that clipping;
//! - `gamt`: 0 where the B2A node prints its Lab (ΔE*ab ≤ [`IN_GAMUT_DELTA_E`]),
//!   rising to full scale at 10 ΔE*ab beyond;
//! - `wtpt` (the media white: the predictor at CMYK 0), `desc`, `cprt`.
//!
//! The LittleCMS crate builds the profile, its header and text and XYZ
//! tags; its `Pipeline` has no call to add a stage, so the CLUT stages are
//! made and inserted with `lcms2-sys` (`cmsStageAllocCLut16bit`,
//! `cmsPipelineInsertStage`), then written with the crate's `write_tag`.

mod invert;

use lcms2::{
    CIEXYZ, CIExyY, ColorSpaceSignature, GlobalContext, Intent, Locale, MLU, Pipeline, PipelineRef,
    PixelFormat, Profile, ProfileClassSignature, Tag, TagSignature, Transform,
};
use rayon::prelude::*;

/// ΔE*ab under which a B2A node counts as in gamut.
pub const IN_GAMUT_DELTA_E: f64 = 0.5;

/// LittleCMS's D50 (`cmsD50_XYZ`), the PCS white Lab is relative to.
pub const PCS_D50: [f64; 3] = [0.9642, 1.0, 0.8249];

/// Black generation (grey-component replacement): the K a Lab colour is
/// preferably printed with, from its media-relative lightness L* and chroma C*:
///
/// `K_pref = max_k · s^exponent · max(0, 1 − C*/chroma_zero)`,
/// `s = clamp((start_l − L*) / (start_l − L*_black), 0, 1)`,
///
/// with `L*_black` the darkest L* the printer reaches within the ink limit.
/// No black above `start_l`; black rising to `max_k` at the printer's
/// darkest; less black the more chromatic the colour (none from
/// `chroma_zero` up). Where the target cannot be printed with `K_pref`, the
/// inversion moves K as little as it can.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BlackGeneration {
    /// L* (0..100) below which black starts.
    pub start_l: f64,
    /// K (0..1) at the darkest L*.
    pub max_k: f64,
    /// Shape of the rise (1 = linear in L*).
    pub exponent: f64,
    /// C* at and above which no black is preferred.
    pub chroma_zero: f64,
}

impl BlackGeneration {
    /// A medium GCR: black from L* 75, full at the darkest, exponent 1.5,
    /// none from C* 60.
    pub fn medium() -> Self {
        Self {
            start_l: 75.0,
            max_k: 1.0,
            exponent: 1.5,
            chroma_zero: 60.0,
        }
    }

    /// `K_pref` (0..1) of a media-relative Lab, the printer's darkest L* being `black_l`.
    pub fn k(&self, lab: [f64; 3], black_l: f64) -> f64 {
        let span = (self.start_l - black_l).max(1e-6);
        let s = ((self.start_l - lab[0]) / span).clamp(0.0, 1.0);
        let chroma = lab[1].hypot(lab[2]);
        let fade = (1.0 - chroma / self.chroma_zero.max(1e-6)).max(0.0);
        (self.max_k * s.powf(self.exponent) * fade).clamp(0.0, 1.0)
    }
}

/// What the profile is to be.
#[derive(Debug, Clone, PartialEq)]
pub struct CmykProfileSpec {
    /// The description tag (`desc`).
    pub description: String,
    /// The copyright tag (`cprt`).
    pub copyright: String,
    /// Grid points per ink of the A2B CLUT (2..=17).
    pub a2b_points: usize,
    /// Grid points per Lab axis of the B2A CLUT (2..=65).
    pub b2a_points: usize,
    /// Total ink limit, sum of C, M, Y, K in 0..1 each (1..=4; 3 = 300 %).
    pub ink_limit: f64,
    /// Black generation.
    pub black: BlackGeneration,
}

impl CmykProfileSpec {
    /// 11-point A2B, 33-point B2A, 300 % ink, [`BlackGeneration::medium`].
    pub fn new(description: &str, copyright: &str) -> Self {
        Self {
            description: description.into(),
            copyright: copyright.into(),
            a2b_points: 11,
            b2a_points: 33,
            ink_limit: 3.0,
            black: BlackGeneration::medium(),
        }
    }

    fn check(&self) -> Result<(), ProfileBuildError> {
        let bad = |m: String| Err(ProfileBuildError::Spec(m));
        if !(2..=17).contains(&self.a2b_points) {
            return bad(format!(
                "A2B grid of {} points per ink: use 2..=17",
                self.a2b_points
            ));
        }
        if !(2..=65).contains(&self.b2a_points) {
            return bad(format!(
                "B2A grid of {} points per Lab axis: use 2..=65",
                self.b2a_points
            ));
        }
        if !(1.0..=4.0).contains(&self.ink_limit) {
            return bad(format!(
                "total ink limit {}: use 1..=4 (sum of C, M, Y, K in 0..1; 3 = 300 %)",
                self.ink_limit
            ));
        }
        let b = &self.black;
        let ok = (0.0..=100.0).contains(&b.start_l)
            && (0.0..=1.0).contains(&b.max_k)
            && b.exponent > 0.0
            && b.exponent.is_finite()
            && b.chroma_zero > 0.0
            && b.chroma_zero.is_finite();
        if !ok {
            return bad(format!(
                "black generation {b:?}: start_l in 0..100, max_k in 0..1, exponent and chroma_zero > 0"
            ));
        }
        if !self.description.is_ascii() || !self.copyright.is_ascii() {
            return bad("description and copyright must be ASCII text (ICC v2 text tags)".into());
        }
        Ok(())
    }
}

/// An error building a profile.
#[derive(Debug, thiserror::Error)]
pub enum ProfileBuildError {
    /// An invalid specification (the caller's to fix).
    #[error("invalid profile specification: {0}")]
    Spec(String),
    /// The predictor gave a colour that is not one (not finite, negative, or
    /// a media white that is not a white).
    #[error("the patch predictor {0}")]
    Predictor(String),
    /// LittleCMS refused a step.
    #[error("LittleCMS could not {0}")]
    Lcms(String),
}

impl ProfileBuildError {
    /// True for the caller's mistakes.
    pub fn is_user_error(&self) -> bool {
        matches!(self, Self::Spec(_))
    }
}

/// A built profile.
#[derive(Debug, Clone)]
pub struct BuiltProfile {
    /// The ICC profile's bytes.
    pub icc: Vec<u8>,
    /// The media white, CIE XYZ D50 (Y = 1 for a perfect white reflector).
    pub media_white: [f64; 3],
    /// The darkest media-relative L* within the ink limit (the grid's nodes).
    pub black_l: f64,
    /// B2A nodes in all.
    pub b2a_nodes: usize,
    /// B2A nodes out of gamut (ΔE*ab > [`IN_GAMUT_DELTA_E`] after the inversion).
    pub out_of_gamut_nodes: usize,
    /// The largest ΔE*ab left at an in-gamut B2A node (against the A2B table).
    pub max_in_gamut_delta_e: f64,
}

/// CIELAB of XYZ relative to `white` (CIE 15:2004 §8.2.1).
pub fn lab_of_xyz_relative(xyz: [f64; 3], white: [f64; 3]) -> [f64; 3] {
    let f = |t: f64| {
        const E: f64 = 216.0 / 24389.0;
        const K: f64 = 24389.0 / 27.0;
        if t > E {
            t.cbrt()
        } else {
            (K * t + 16.0) / 116.0
        }
    };
    let [fx, fy, fz] = std::array::from_fn(|i| f(xyz[i] / white[i]));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

/// Media-relative Lab of an absolute XYZ (ICC relative colorimetry: XYZ
/// scaled by D50 / media white per component, then CIELAB against D50).
pub fn relative_lab(xyz: [f64; 3], media_white: [f64; 3]) -> [f64; 3] {
    let rel: [f64; 3] = std::array::from_fn(|i| xyz[i] * PCS_D50[i] / media_white[i]);
    lab_of_xyz_relative(rel, PCS_D50)
}

/// ICC v2 PCS Lab encoding (`lut16`): L* 0..100 → 0..0xFF00, a*, b* → (v + 128) · 256.
fn encode_lab_v2(lab: [f64; 3]) -> [u16; 3] {
    let q = |v: f64| v.round().clamp(0.0, 65535.0) as u16;
    [
        q(lab[0] * 652.80),
        q((lab[1] + 128.0) * 256.0),
        q((lab[2] + 128.0) * 256.0),
    ]
}

/// The Lab of a B2A node's 16-bit input `v` per axis (v2 encoding).
fn decode_lab_v2(v: [f64; 3]) -> [f64; 3] {
    [v[0] / 652.80, v[1] / 256.0 - 128.0, v[2] / 256.0 - 128.0]
}

/// A pipeline of one 16-bit CLUT stage (`points` per input), in → out channels.
fn clut_pipeline(
    points: usize,
    inputs: u32,
    outputs: u32,
    table: &[u16],
) -> Result<Pipeline, ProfileBuildError> {
    let fail = |what: &str| ProfileBuildError::Lcms(what.into());
    let expected = points.pow(inputs) * outputs as usize;
    if table.len() != expected {
        return Err(fail("size a CLUT (table length mismatch)"));
    }
    let pipeline = Pipeline::new(inputs as usize, outputs as usize)
        .map_err(|e| ProfileBuildError::Lcms(format!("allocate a pipeline: {e}")))?;
    // SAFETY: `cmsStageAllocCLut16bit` copies `points^inputs · outputs`
    // values from `table`, which has exactly that many (checked above); it
    // returns an owned stage or null. `cmsPipelineInsertStage` takes the
    // stage's ownership on success (on failure we free it). The pipeline
    // pointer is the address of the crate's `PipelineRef`, which is how
    // `foreign_types` references are laid out (`ForeignTypeRef::as_ptr`).
    unsafe {
        let stage = lcms2_sys::cmsStageAllocCLut16bit(
            std::ptr::null_mut(),
            points as u32,
            inputs,
            outputs,
            table.as_ptr(),
        );
        if stage.is_null() {
            return Err(fail("allocate a CLUT stage"));
        }
        let raw = std::ptr::from_ref::<PipelineRef>(&pipeline)
            .cast::<lcms2_sys::Pipeline>()
            .cast_mut();
        if lcms2_sys::cmsPipelineInsertStage(raw, lcms2_sys::StageLoc::AT_END, stage) == 0 {
            lcms2_sys::cmsStageFree(stage);
            return Err(fail("insert a CLUT stage"));
        }
    }
    if pipeline.stage_count() != 1
        || pipeline.input_channels() != inputs as usize
        || pipeline.output_channels() != outputs as usize
    {
        return Err(fail("build a one-stage CLUT pipeline"));
    }
    Ok(pipeline)
}

/// Builds the profile of `predict` (CMYK 0..1 → XYZ D50, Y = 1 for a perfect
/// white reflector) to `spec`.
///
/// Calls `predict` `a2b_points`⁴ times (+1 for the media white), in parallel.
pub fn build_cmyk_profile<P>(
    predict: P,
    spec: &CmykProfileSpec,
) -> Result<BuiltProfile, ProfileBuildError>
where
    P: Fn([f64; 4]) -> [f64; 3] + Sync,
{
    spec.check()?;
    let white = predict([0.0; 4]);
    if !white.iter().all(|v| v.is_finite() && *v > 0.0) || !(0.05..=1.5).contains(&white[1]) {
        return Err(ProfileBuildError::Predictor(format!(
            "gives the media white (CMYK 0) XYZ {white:?}: expected positive values with 0.05 <= Y <= 1.5"
        )));
    }

    // A2B: the predictor at every node, media-relative Lab.
    let n = spec.a2b_points;
    let at = |i: usize| i as f64 / (n - 1) as f64;
    let nodes: Vec<[f64; 4]> = (0..n.pow(4))
        .map(|i| {
            [
                at(i / n.pow(3)),
                at(i / n.pow(2) % n),
                at(i / n % n),
                at(i % n),
            ]
        })
        .collect();
    let xyz: Vec<[f64; 3]> = nodes.par_iter().map(|&c| predict(c)).collect();
    if let Some((c, v)) = nodes
        .iter()
        .zip(&xyz)
        .find(|(_, v)| !v.iter().all(|x| x.is_finite() && *x >= 0.0))
    {
        return Err(ProfileBuildError::Predictor(format!(
            "gives XYZ {v:?} at CMYK {c:?}: expected finite, non-negative values"
        )));
    }
    let lab: Vec<[f64; 3]> = xyz.iter().map(|&v| relative_lab(v, white)).collect();
    let black_l = nodes
        .iter()
        .zip(&lab)
        .filter(|(c, _)| c.iter().sum::<f64>() <= spec.ink_limit + 1e-9)
        .map(|(_, l)| l[0])
        .fold(f64::INFINITY, f64::min);
    let a2b_table: Vec<u16> = lab.iter().flat_map(|&l| encode_lab_v2(l)).collect();
    let grid = invert::ForwardGrid::new(n, lab);

    // B2A: the inverse at every Lab node.
    let m = spec.b2a_points;
    let code = |i: usize| i as f64 * 65535.0 / (m - 1) as f64;
    let targets: Vec<[f64; 3]> = (0..m.pow(3))
        .map(|i| decode_lab_v2([code(i / (m * m)), code(i / m % m), code(i % m)]))
        .collect();
    let inverse = invert::invert(&grid, &targets, spec.ink_limit, &spec.black, black_l);
    let q = |v: f64| (v * 65535.0).round().clamp(0.0, 65535.0) as u16;
    let b2a_table: Vec<u16> = inverse.iter().flat_map(|s| s.cmyk.map(q)).collect();
    let gamut_table: Vec<u16> = inverse
        .iter()
        .map(|s| {
            if s.delta_e <= IN_GAMUT_DELTA_E {
                0
            } else {
                q((s.delta_e / 10.0).min(1.0)).max(1)
            }
        })
        .collect();
    let out_of_gamut_nodes = inverse
        .iter()
        .filter(|s| s.delta_e > IN_GAMUT_DELTA_E)
        .count();
    let max_in_gamut_delta_e = inverse
        .iter()
        .map(|s| s.delta_e)
        .filter(|&d| d <= IN_GAMUT_DELTA_E)
        .fold(0.0, f64::max);

    let icc = write_profile(spec, white, &a2b_table, &b2a_table, &gamut_table)?;
    Ok(BuiltProfile {
        icc,
        media_white: white,
        black_l,
        b2a_nodes: targets.len(),
        out_of_gamut_nodes,
        max_in_gamut_delta_e,
    })
}

/// The profile's bytes from its tables.
fn write_profile(
    spec: &CmykProfileSpec,
    white: [f64; 3],
    a2b: &[u16],
    b2a: &[u16],
    gamut: &[u16],
) -> Result<Vec<u8>, ProfileBuildError> {
    let fail = |what: &str| ProfileBuildError::Lcms(what.into());
    let a2b = clut_pipeline(spec.a2b_points, 4, 3, a2b)?;
    let b2a = clut_pipeline(spec.b2a_points, 3, 4, b2a)?;
    let gamt = clut_pipeline(spec.b2a_points, 3, 1, gamut)?;

    let mut profile = Profile::new_placeholder();
    // Version first: LittleCMS picks each tag's type (lut16, textDescription) by it.
    profile.set_version(2.4);
    profile.set_device_class(ProfileClassSignature::OutputClass);
    profile.set_color_space(ColorSpaceSignature::CmykData);
    profile.set_pcs(ColorSpaceSignature::LabData);
    profile.set_header_rendering_intent(Intent::Perceptual);

    let text = |s: &str| {
        let mut mlu = MLU::new(1);
        mlu.set_text_ascii(s, Locale::none());
        mlu
    };
    let (desc, cprt) = (text(&spec.description), text(&spec.copyright));
    let wtpt = CIEXYZ {
        X: white[0],
        Y: white[1],
        Z: white[2],
    };
    let writes = [
        (TagSignature::ProfileDescriptionTag, Tag::MLU(&desc)),
        (TagSignature::CopyrightTag, Tag::MLU(&cprt)),
        (TagSignature::MediaWhitePointTag, Tag::CIEXYZ(&wtpt)),
        (TagSignature::AToB0Tag, Tag::Pipeline(&a2b)),
        (TagSignature::BToA0Tag, Tag::Pipeline(&b2a)),
        (TagSignature::GamutTag, Tag::Pipeline(&gamt)),
    ];
    for (sig, tag) in writes {
        if !profile.write_tag(sig, tag) {
            return Err(ProfileBuildError::Lcms(format!("write the {sig:?} tag")));
        }
    }
    // The colorimetric and saturation intents share the perceptual tables.
    for (link, to) in [
        (TagSignature::AToB1Tag, TagSignature::AToB0Tag),
        (TagSignature::AToB2Tag, TagSignature::AToB0Tag),
        (TagSignature::BToA1Tag, TagSignature::BToA0Tag),
        (TagSignature::BToA2Tag, TagSignature::BToA0Tag),
    ] {
        if !profile.link_tag(link, to) {
            return Err(ProfileBuildError::Lcms(format!("link {link:?} to {to:?}")));
        }
    }
    profile
        .icc()
        .map_err(|e| fail(&format!("save the profile ({e})")))
}

/// LittleCMS's Lab identity profile (v4, D50 white): the PCS as a colour space.
pub fn lab_d50_profile() -> Result<Profile, ProfileBuildError> {
    let sum: f64 = PCS_D50.iter().sum();
    let white = CIExyY {
        x: PCS_D50[0] / sum,
        y: PCS_D50[1] / sum,
        Y: 1.0,
    };
    Profile::new_lab4_context(GlobalContext::new(), &white)
        .map_err(|e| ProfileBuildError::Lcms(format!("make a Lab profile: {e}")))
}

/// A CMYK → Lab (D50) transform through the CMYK profile `icc` with `intent`
/// and its reverse, in doubles: CMYK 0..100 (LittleCMS's float CMYK scale),
/// Lab as L* a* b*.
pub type LabTransforms = (Transform<[f64; 4], [f64; 3]>, Transform<[f64; 3], [f64; 4]>);

/// The transforms of [`LabTransforms`] for the profile `icc`.
pub fn lab_transforms(icc: &[u8], intent: Intent) -> Result<LabTransforms, ProfileBuildError> {
    let fail = |e: lcms2::Error| ProfileBuildError::Lcms(format!("use the profile: {e}"));
    let cmyk = Profile::new_icc(icc).map_err(fail)?;
    let lab = lab_d50_profile()?;
    let forward = Transform::new(
        &cmyk,
        PixelFormat::CMYK_DBL,
        &lab,
        PixelFormat::Lab_DBL,
        intent,
    )
    .map_err(fail)?;
    let back = Transform::new(
        &lab,
        PixelFormat::Lab_DBL,
        &cmyk,
        PixelFormat::CMYK_DBL,
        intent,
    )
    .map_err(fail)?;
    Ok((forward, back))
}

/// CMYK (percent) → Lab → CMYK → Lab through `transforms`: the CMYK the
/// way back gives (percent) and each colour's ΔE00 between the two Labs.
pub fn round_trip(transforms: &LabTransforms, percent: &[[f64; 4]]) -> (Vec<[f64; 4]>, Vec<f64>) {
    let (forward, back) = transforms;
    let mut lab = vec![[0.0; 3]; percent.len()];
    forward.transform_pixels(percent, &mut lab);
    let mut again = vec![[0.0; 4]; percent.len()];
    back.transform_pixels(&lab, &mut again);
    let mut lab2 = vec![[0.0; 3]; percent.len()];
    forward.transform_pixels(&again, &mut lab2);
    let trip = lab
        .iter()
        .zip(&lab2)
        .map(|(a, b)| crate::color::appearance::delta_e00(*a, *b))
        .collect();
    (again, trip)
}

#[cfg(test)]
mod tests;
