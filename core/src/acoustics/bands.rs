//! One-third-octave bands and the A-weighting: band n has the exact base-10 centre
//! frequency 10^(n/10) Hz and edges 10^((n -+ 1/2)/10) (IEC 61260-1); the A-weighting is
//! the analytic expression of IEC 61672-1 Annex E (Eq. E.6), which reproduces the
//! standard's tabulated values within 0.1 dB at these centres (`core/data/a_weighting_iec61672.csv`).

use crate::field::FieldError;

/// Checks a range of bands for a level sum: `1 <= first <= last <= 50`; the error names
/// `last_band`.
pub fn check_band_range(first: i32, last: i32) -> Result<(), FieldError> {
    if !(1..=50).contains(&first) || last < first || last > 50 {
        return Err(FieldError::new(
            "last_band",
            format!(
                "need 1 <= first_band <= last_band <= 50, got first_band = {first}, last_band = {last}"
            ),
        ));
    }
    Ok(())
}

/// Sound power levels [dB re 1 pW] of powers [W].
pub fn power_levels(powers: &[f64]) -> Vec<f64> {
    powers.iter().map(|w| 10.0 * (w / 1e-12).log10()).collect()
}

/// A-weighted levels of `levels` in `bands` (IEC 61672-1 at each band's centre).
pub fn a_weighted(bands: &[i32], levels: &[f64]) -> Vec<f64> {
    bands
        .iter()
        .zip(levels)
        .map(|(&b, l)| l + a_weighting(band_centre(b)))
        .collect()
}

/// The energy sum of levels [dB] (Eq. 3.21 over bands, or of sources).
pub fn energy_sum(levels: &[f64]) -> f64 {
    10.0 * levels
        .iter()
        .map(|l| 10f64.powf(l / 10.0))
        .sum::<f64>()
        .log10()
}

/// Exact centre frequency of band `n` [Hz].
pub fn band_centre(n: i32) -> f64 {
    10f64.powf(f64::from(n) / 10.0)
}

/// Lower and upper edge frequencies of band `n` [Hz].
pub fn band_edges(n: i32) -> (f64, f64) {
    let n = f64::from(n);
    (10f64.powf((n - 0.5) / 10.0), 10f64.powf((n + 0.5) / 10.0))
}

/// The band whose interval holds frequency `f` [Hz].
pub fn band_of(f: f64) -> i32 {
    (10.0 * f.log10()).round() as i32
}

/// A-weighting [dB] at frequency `f` [Hz] (IEC 61672-1, Eq. E.6 with A1000 = -2.000 dB).
pub fn a_weighting(f: f64) -> f64 {
    const F1: f64 = 20.598997057618316;
    const F2: f64 = 107.65264864304629;
    const F3: f64 = 737.8622307362901;
    const F4: f64 = 12194.217147998012;
    let f2 = f * f;
    let response = F4 * F4 * f2 * f2
        / ((f2 + F1 * F1) * (f2 + F2 * F2).sqrt() * (f2 + F3 * F3).sqrt() * (f2 + F4 * F4));
    20.0 * response.log10() + 2.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_weighting_matches_iec_61672_table_3() {
        let table = include_str!("../../data/a_weighting_iec61672.csv");
        let mut checked = 0;
        for line in table
            .lines()
            .filter(|l| !l.starts_with('#') && !l.starts_with("nominal"))
        {
            let fields: Vec<&str> = line.split(',').collect();
            let band: i32 = fields[1].parse().unwrap();
            let tabulated: f64 = fields[2].parse().unwrap();
            let ours = a_weighting(band_centre(band));
            assert!(
                (ours - tabulated).abs() < 0.1,
                "band {band}: {ours} vs {tabulated}"
            );
            checked += 1;
        }
        assert!(checked >= 28);
        assert!(a_weighting(1000.0).abs() < 5e-4);
    }

    #[test]
    fn bands_tile_the_frequency_axis() {
        for n in 10..45 {
            let (lo, hi) = band_edges(n);
            assert!((band_edges(n + 1).0 / hi - 1.0).abs() < 1e-12);
            assert_eq!(band_of(band_centre(n)), n);
            assert_eq!(band_of(lo * 1.0001), n);
            assert_eq!(band_of(hi * 0.9999), n);
        }
    }
}
