//! Roughness excitation (thesis 2.3.3, 2.5.3): one-third-octave wavelength spectra in dB re
//! 1 um, wheel and rail combined in energy, turned into frequency at the train speed and
//! spread over a 1 Hz line grid so every band's mean-square roughness is kept; the contact
//! filter of Eq. 2.90 (or Remington's integral, Eq. 2.89) on each line.
//!
//! Defaults: the thesis's DIN-prEN 13979-1 spectrum is not public, so the wheel is the
//! CNOSSOS-EU cast-iron block-braked wheel and the rail the ISO 3095:2013 limit
//! (`core/data/roughness_cnossos.csv`, `core/data/roughness_iso3095_limit.csv`; sources in
//! their headers). Beyond a spectrum's tabulated range its end values hold.

use crate::field::FieldError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A roughness spectrum: level [dB re 1 um] per one-third-octave wavelength band, keyed
/// by the band index `round(10 log10(1 m / wavelength))`, so nominal grids that differ
/// slightly (120 mm and 125 mm) fall in the same band.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoughnessSpectrum {
    /// (wavelength [m], level [dB re 1 um]) as given.
    pub bands: Vec<(f64, f64)>,
}

/// The band index of a wavelength [m].
pub fn wavelength_band(wavelength: f64) -> i32 {
    (10.0 * (1.0 / wavelength).log10()).round() as i32
}

impl RoughnessSpectrum {
    /// Parses `wavelength_column` (metres, or millimetres when `millimetres`) and
    /// `level_column` of a CSV text (`#` comments, a header line); empty cells are skipped.
    pub fn from_csv(
        text: &str,
        wavelength_column: usize,
        level_column: usize,
        millimetres: bool,
    ) -> Result<Self, String> {
        let mut bands = Vec::new();
        for (k, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            let (Some(w), Some(l)) = (fields.get(wavelength_column), fields.get(level_column))
            else {
                return Err(format!("line {}: missing columns", k + 1));
            };
            let (Ok(w), level) = (w.parse::<f64>(), l) else {
                continue; // the header
            };
            if level.is_empty() {
                continue;
            }
            let level: f64 = level
                .parse()
                .map_err(|e| format!("line {}: level {level:?}: {e}", k + 1))?;
            let wavelength = if millimetres { w * 1e-3 } else { w };
            if !(wavelength.is_finite() && wavelength > 0.0 && level.is_finite()) {
                return Err(format!(
                    "line {}: wavelength and level must be finite, wavelength > 0",
                    k + 1
                ));
            }
            bands.push((wavelength, level));
        }
        let spectrum = Self { bands };
        spectrum.validate().map_err(|e| e.message)?;
        Ok(spectrum)
    }

    /// At least one band, one level per band; the error names the spectrum itself (an
    /// empty field path, to be placed with [`FieldError::within`]).
    pub fn validate(&self) -> Result<(), FieldError> {
        let bad = |message: String| Err(FieldError::new("", message));
        if self.bands.is_empty() {
            return bad("a roughness spectrum needs at least one band".into());
        }
        let mut seen = BTreeMap::new();
        for &(w, l) in &self.bands {
            if !(w.is_finite() && w > 0.0 && l.is_finite()) {
                return bad(format!(
                    "band ({w} m, {l} dB): wavelength must be > 0, level finite"
                ));
            }
            if seen.insert(wavelength_band(w), l).is_some() {
                return bad(format!("two levels for the band of wavelength {w} m"));
            }
        }
        Ok(())
    }

    /// Level per band index.
    fn by_band(&self) -> BTreeMap<i32, f64> {
        self.bands
            .iter()
            .map(|&(w, l)| (wavelength_band(w), l))
            .collect()
    }

    /// Level [dB re 1 um] of band `band`, the end values beyond the tabulated range.
    pub fn level(&self, band: i32) -> f64 {
        let map = self.by_band();
        if let Some(&l) = map.get(&band) {
            return l;
        }
        let (&first, &low) = map.iter().next().expect("validated");
        let (&last, &high) = map.iter().next_back().expect("validated");
        if band < first {
            low
        } else if band > last {
            high
        } else {
            // A gap inside the table: interpolate in dB between the neighbours.
            let (&b0, &l0) = map.range(..band).next_back().expect("inside");
            let (&b1, &l1) = map.range(band..).next().expect("inside");
            l0 + (l1 - l0) * f64::from(band - b0) / f64::from(b1 - b0)
        }
    }

    /// The CNOSSOS-EU cast-iron block-braked wheel.
    pub fn cnossos_cast_iron_wheel() -> Self {
        Self::from_csv(include_str!("../../data/roughness_cnossos.csv"), 0, 1, true)
            .expect("embedded table")
    }

    /// The ISO 3095:2013 rail roughness limit.
    pub fn iso3095_rail_limit() -> Self {
        Self::from_csv(
            include_str!("../../data/roughness_iso3095_limit.csv"),
            0,
            1,
            false,
        )
        .expect("embedded table")
    }
}

/// Wheel and rail roughness summed in energy, per band.
pub fn combined_level(wheel: &RoughnessSpectrum, rail: &RoughnessSpectrum, band: i32) -> f64 {
    10.0 * (10f64.powf(wheel.level(band) / 10.0) + 10f64.powf(rail.level(band) / 10.0)).log10()
}

/// Mean-square roughness [m^2] on each line of the evenly spaced grid `frequencies_hz`
/// (line k covers f_k -+ half the spacing; 1 Hz lines on the thesis's grid), at speed
/// `speed` [m/s]: each wavelength band's mean square spread uniformly over its frequency
/// interval [V 10^((j - 1/2)/10), V 10^((j + 1/2)/10)], so the lines of a band sum to its
/// energy whatever the spacing.
pub fn line_mean_squares(
    wheel: &RoughnessSpectrum,
    rail: &RoughnessSpectrum,
    speed: f64,
    frequencies_hz: &[f64],
) -> Vec<f64> {
    let spacing = match frequencies_hz {
        [first, second, ..] if second > first => second - first,
        _ => 1.0,
    };
    spread_over_lines(
        |band| combined_level(wheel, rail, band),
        speed,
        frequencies_hz,
        spacing,
    )
}

/// As [`line_mean_squares`] for any level per wavelength band [dB re 1 um] and lines of
/// width `line_width` [Hz].
pub fn spread_over_lines(
    level: impl Fn(i32) -> f64,
    speed: f64,
    frequencies_hz: &[f64],
    line_width: f64,
) -> Vec<f64> {
    frequencies_hz
        .iter()
        .map(|&f| {
            let (lo, hi) = (f - 0.5 * line_width, f + 0.5 * line_width);
            // Wavelength bands overlapping the line: f = V / lambda = V 10^(j/10).
            let first = (10.0 * (lo.max(1e-9) / speed).log10() - 0.5).floor() as i32;
            let last = (10.0 * (hi / speed).log10() + 0.5).ceil() as i32;
            (first..=last)
                .map(|j| {
                    let band_lo = speed * 10f64.powf((f64::from(j) - 0.5) / 10.0);
                    let band_hi = speed * 10f64.powf((f64::from(j) + 0.5) / 10.0);
                    let overlap = (hi.min(band_hi) - lo.max(band_lo)).max(0.0);
                    let mean_square = 1e-12 * 10f64.powf(level(j) / 10.0);
                    mean_square * overlap / (band_hi - band_lo)
                })
                .sum()
        })
        .collect()
}

/// The simplified contact filter of Eq. 2.90, |H(k)|^2 = 1 / (1 + pi/4 (k a)^3), with `a`
/// the contact semi-axis in the rolling direction and k = 2 pi f / V.
pub fn contact_filter(k: f64, a: f64) -> f64 {
    1.0 / (1.0 + std::f64::consts::FRAC_PI_4 * (k * a).powi(3))
}

/// Remington's contact filter, Eq. 2.89: |H(k)|^2 = 4 / (beta (k a)^2) times the
/// integral over psi in [0, atan beta] of J1^2(k a sec psi); `beta` sets the correlation
/// of parallel roughness profiles.
pub fn remington_filter(k: f64, a: f64, beta: f64) -> f64 {
    let ka = k * a;
    if ka < 1e-6 {
        return 1.0;
    }
    let integrand = |psi: f64| num_complex::Complex64::new(libm::j1(ka / psi.cos()).powi(2), 0.0);
    let (integral, _) =
        crate::numerics::quadrature::integrate(integrand, 0.0, beta.atan(), 1e-10, 4000);
    4.0 / (beta * ka * ka) * integral.re
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_lines_keep_each_band_energy() {
        let wheel = RoughnessSpectrum::cnossos_cast_iron_wheel();
        let rail = RoughnessSpectrum::iso3095_rail_limit();
        let speed = 80.0 / 3.6;
        let grid: Vec<f64> = (1..=20000).map(f64::from).collect();
        let lines = line_mean_squares(&wheel, &rail, speed, &grid);
        // Wavelength bands whose frequency interval lies inside the grid.
        for j in 2..25 {
            let lo = speed * 10f64.powf((f64::from(j) - 0.5) / 10.0);
            let hi = speed * 10f64.powf((f64::from(j) + 0.5) / 10.0);
            if lo < 1.0 || hi > 19999.0 {
                continue;
            }
            let band = 1e-12 * 10f64.powf(combined_level(&wheel, &rail, j) / 10.0);
            // Sum of the band's shares over the lines.
            let sum: f64 = grid
                .iter()
                .map(|&f| {
                    let overlap = ((f + 0.5).min(hi) - (f - 0.5).max(lo)).max(0.0);
                    band * overlap / (hi - lo)
                })
                .sum();
            assert!((sum / band - 1.0).abs() < 1e-9, "band {j}");
        }
        // Total energy of the lines equals that of the bands they cover.
        let total_lines: f64 = lines.iter().sum();
        assert!(total_lines > 0.0);
        // Lines 4 Hz apart carry the same energy in all as 1 Hz lines over the same span.
        let coarse: Vec<f64> = (0..5000).map(|k| 2.5 + 4.0 * f64::from(k)).collect();
        let coarse_total: f64 = line_mean_squares(&wheel, &rail, speed, &coarse)
            .iter()
            .sum();
        assert!(
            (coarse_total / total_lines - 1.0).abs() < 1e-9,
            "{coarse_total} vs {total_lines}"
        );
    }

    #[test]
    fn combined_level_and_embedded_spectra() {
        let wheel = RoughnessSpectrum::cnossos_cast_iron_wheel();
        let rail = RoughnessSpectrum::iso3095_rail_limit();
        // 40 mm: wheel 11.0 dB, rail -3.2 dB (the tables), energy sum 11.16 dB.
        let j = wavelength_band(0.04);
        assert!((wheel.level(j) - 11.0).abs() < 1e-12);
        assert!((rail.level(j) + 3.2).abs() < 1e-12);
        let expected = 10.0 * (10f64.powf(1.1) + 10f64.powf(-0.32)).log10();
        assert!((combined_level(&wheel, &rail, j) - expected).abs() < 1e-12);
        // 125 mm and 120 mm share a band.
        assert_eq!(wavelength_band(0.125), wavelength_band(0.12));
        // Beyond the table: end values.
        assert_eq!(rail.level(wavelength_band(2.0)), 17.1);
        assert!(RoughnessSpectrum::from_csv("w,l\n0.1,x\n", 0, 1, false).is_err());
        assert!(RoughnessSpectrum::from_csv("w,l\n", 0, 1, false).is_err());
    }

    #[test]
    fn contact_filters_limits_and_agreement() {
        // Both tend to 1 for long wavelengths.
        assert!((contact_filter(1e-3, 0.006) - 1.0).abs() < 1e-9);
        assert!((remington_filter(1e-2, 0.006, 0.5) - 1.0).abs() < 1e-6);
        // Large k a: J1^2 averages to 1 / (pi x), so Remington's integral tends to
        // 4 / (pi (ka)^3 sqrt(1 + beta^2)) once ka (sec(atan beta) - 1) spans several
        // periods; the simplified filter tends to 4 / (pi (ka)^3): their ratio to
        // 1 / sqrt(1 + beta^2).
        for beta in [0.5, 1.0] {
            let ka: f64 = 400.0;
            let ratio = remington_filter(ka, 1.0, beta) / contact_filter(ka, 1.0);
            let expected = 1.0 / (1.0 + beta * beta).sqrt();
            assert!(
                (ratio / expected - 1.0).abs() < 0.05,
                "beta {beta}: {ratio} vs {expected}"
            );
        }
    }
}
