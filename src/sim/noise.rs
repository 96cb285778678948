//! Seeded smooth random fields and camera noise for the synthetic images.

use rand::Rng;
use rand_distr::StandardNormal;

/// Smooth value noise on a `width x height` grid: independent N(0, 1) values on
/// a lattice with spacing `cell` pixels, interpolated with the C¹ smoothstep
/// `3t² - 2t³` (Perlin 1985, "An image synthesizer", SIGGRAPH). The result has
/// unit-order amplitude and features about `cell` pixels across.
pub fn value_noise<R: Rng>(rng: &mut R, width: usize, height: usize, cell: f32) -> Vec<f32> {
    let cell = cell.max(1.0);
    let gw = (width as f32 / cell).ceil() as usize + 2;
    let gh = (height as f32 / cell).ceil() as usize + 2;
    let lattice: Vec<f32> = (0..gw * gh).map(|_| rng.sample(StandardNormal)).collect();
    let smooth = |t: f32| t * t * (3.0 - 2.0 * t);
    let mut out = vec![0.0; width * height];
    for y in 0..height {
        let fy = y as f32 / cell;
        let (iy, ty) = (fy as usize, smooth(fy.fract()));
        for x in 0..width {
            let fx = x as f32 / cell;
            let (ix, tx) = (fx as usize, smooth(fx.fract()));
            let at = |i: usize, j: usize| lattice[j * gw + i];
            let top = at(ix, iy) * (1.0 - tx) + at(ix + 1, iy) * tx;
            let bottom = at(ix, iy + 1) * (1.0 - tx) + at(ix + 1, iy + 1) * tx;
            out[y * width + x] = top * (1.0 - ty) + bottom * ty;
        }
    }
    out
}

/// Sensor model for one exposure: shot noise (Poisson, approximated as
/// Gaussian with variance = signal in electrons) plus Gaussian read noise,
/// then quantisation to `bits`. Values in, out: fraction of full scale.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct SensorNoise {
    /// Electrons at full scale (full-well capacity), e.g. 20 000.
    pub full_well_electrons: f32,
    /// Read noise, electrons RMS, e.g. 3.
    pub read_noise_electrons: f32,
    /// ADC bit depth, e.g. 12.
    pub bits: u32,
}

impl SensorNoise {
    /// A typical 12-bit industrial sensor: 20 000 e⁻ full well, 3 e⁻ read noise.
    pub fn industrial_12bit() -> Self {
        Self {
            full_well_electrons: 20_000.0,
            read_noise_electrons: 3.0,
            bits: 12,
        }
    }

    /// A skin-photography setup: 14-bit, 100 000 e⁻ effective full well (four
    /// averaged exposures of a 25 000 e⁻ sensor), 3 e⁻ read noise. Per-pixel
    /// separation amplifies noise about threefold (the 3x3 unmixing), so skin
    /// photos for basis estimation are taken this clean.
    pub fn studio_14bit() -> Self {
        Self {
            full_well_electrons: 100_000.0,
            read_noise_electrons: 3.0,
            bits: 14,
        }
    }

    /// Applies noise and quantisation, and returns a 16-bit code with the
    /// ADC value in the top `bits` bits (as 12-bit cameras store 16-bit TIFFs).
    pub fn capture<R: Rng>(&self, rng: &mut R, signal: f32) -> u16 {
        let electrons = signal.max(0.0) * self.full_well_electrons;
        let sigma = (electrons + self.read_noise_electrons.powi(2)).sqrt();
        let noisy = electrons + sigma * rng.sample::<f32, _>(StandardNormal);
        let levels = ((1u32 << self.bits) - 1) as f32;
        let adc = (noisy / self.full_well_electrons * levels)
            .round()
            .clamp(0.0, levels) as u32;
        (adc << (16 - self.bits)) as u16
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn value_noise_is_smooth_and_seeded() {
        let a = value_noise(&mut Xoshiro256PlusPlus::seed_from_u64(1), 64, 64, 16.0);
        let b = value_noise(&mut Xoshiro256PlusPlus::seed_from_u64(1), 64, 64, 16.0);
        assert_eq!(a, b);
        let max_step = a
            .chunks(64)
            .flat_map(|row| row.windows(2).map(|w| (w[1] - w[0]).abs()))
            .fold(0.0f32, f32::max);
        let spread = a.iter().fold(0.0f32, |m, v| m.max(v.abs()));
        assert!(
            max_step < 0.2 * spread.max(1.0) + 0.5,
            "{max_step} vs {spread}"
        );
    }

    #[test]
    fn sensor_noise_has_the_expected_spread() {
        let s = SensorNoise::industrial_12bit();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
        let codes: Vec<f32> = (0..20_000)
            .map(|_| s.capture(&mut rng, 0.5) as f32 / 65535.0)
            .collect();
        let mean = codes.iter().sum::<f32>() / codes.len() as f32;
        let sd =
            (codes.iter().map(|c| (c - mean).powi(2)).sum::<f32>() / codes.len() as f32).sqrt();
        // 10 000 e-: sd = sqrt(10 009) / 20 000 = 0.0050 of full scale.
        assert!((mean - 0.5).abs() < 1e-3, "{mean}");
        assert!((sd - 0.0050).abs() < 4e-4, "{sd}");
    }
}
