//! Sound power of a perforated wheel from its time-domain response to the study's contact
//! force, with radiation efficiency 1 (thesis 2.3.4, Eq. 2.14-2.16; 2.6.1.2, Eq.
//! 2.105-2.106; L_A,W of Eq. 3.20-3.21).
//!
//! Each mode (unit modal mass, undamped as in the thesis or with the modal damping of Eq.
//! 3.19 as an option) is driven by `Q = psi_c F_c(t)`, psi_c its radial amplitude at the
//! contact, and integrated exactly for the force linear between samples
//! (`crate::numerics::oscillator`), from rest (the thesis) or on the periodic steady state.
//! The effective normal velocity of a surface triangle is its vertices' mean velocity
//! projected on its normal (Eq. 2.105), and `W = rho c sum_i S_i <v_i^2>` (Eq. 2.106),
//! split into one-third-octave bands through the DFT of the record.
//!
//! The sum runs over the modal coordinates, not the surface nodes: with `a_ie` the normal
//! velocity of triangle i in mode e, `W(t) = rho c sum_(e,e') B_ee' u_e(t) u_e'(t)` with
//! `B_ee' = sum_i S_i a_ie a_ie'` and u_e the velocity of mode e's oscillator under F_c(t)
//! alone. For a wheel of g sectors, mode e of sector harmonic k stands for one mode of the
//! wheel (k = 0, g/2) or a degenerate pair (sector shape U complex; wheel modes
//! `Re(U e^(i k 2 pi s / g))` and `Re(i U e^(...))` on sector s); over the whole wheel
//! different harmonics do not couple. Within a harmonic, the sector shapes mass-normalised
//! on one sector are the wheel's modes times sqrt(g/2) (complex) or sqrt(g) (real), the sum
//! over the sectors of a product of two modes is g/2 (or g) times the sector's, and the
//! pair's two modes, driven at the contact on sector 0, add up to
//! `B_ee' = c Re sum_i S_i beta_ie conj(beta_ie')` over one sector's triangles, with
//! `beta_ie = a_ie conj(w_e)`, w_e the (complex) radial sector amplitude at the contact and
//! c = 2/g (complex) or 1/g (real). The contact amplitudes are folded into B, so the
//! oscillators run under F_c(t) itself.
//!
//! Bands: line k of the record's DFT (frequency k / T) counts `2 |X_k|^2 / N^2` of mean
//! square (1 for k = 0 and N/2); band n takes the lines in [10^((n - 1/2)/10),
//! 10^((n + 1/2)/10)) Hz (the lines outside the bands are not summed; the tests check
//! Parseval's theorem over all of them).

use crate::acoustics::bands::{
    a_weighted, a_weighting, band_centre, band_edges, check_band_range, energy_sum, power_levels,
};
use crate::acoustics::contact_force::ContactForce;
use crate::acoustics::wheel_noise::ReceptanceTerm;
use crate::field::FieldError;
use crate::numerics::oscillator::{Oscillator, OscillatorError, Start};
use crate::perforated::modal::HarmonicSolution;
use crate::perforated::mode_order;
use crate::perforated::surface::{ContactProbe, SurfaceTriangle, contact_probe, sector_surface};
use crate::perforated::{PerforatedModes, base::BaseWheel};
use crate::wheel::modal::ModalDamping;
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};
use num_complex::Complex64;
use rustfft::{Fft, FftPlanner};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::sync::Arc;

/// Where the modal response starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ResponseStart {
    /// From rest at t = 0 (the thesis).
    Rest,
    /// On the periodic steady state of the periodic force.
    Periodic,
}

/// Options of the perforated wheel's sound power.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PerforatedNoiseOptions {
    /// Air density [kg/m^3] and speed of sound [m/s].
    pub air_density: f64,
    pub sound_speed: f64,
    /// First and last one-third-octave band of L_A,W (17: 50 Hz to 37: 5 kHz, the last
    /// band below the modes' 6 kHz limit).
    pub first_band: i32,
    pub last_band: i32,
    /// Modal damping ratios (Eq. 3.19, by the tyre's harmonic); absent: undamped, as the
    /// thesis's Eq. 2.14.
    pub damping: Option<ModalDamping>,
    pub start: ResponseStart,
}

impl Default for PerforatedNoiseOptions {
    fn default() -> Self {
        Self {
            air_density: 1.21,
            sound_speed: 343.0,
            first_band: 17,
            last_band: 37,
            damping: None,
            start: ResponseStart::Rest,
        }
    }
}

impl PerforatedNoiseOptions {
    /// Checks ranges; errors name the field.
    pub fn validate(&self) -> Result<(), FieldError> {
        for (field, value) in [
            ("air_density", self.air_density),
            ("sound_speed", self.sound_speed),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(FieldError::new(
                    field,
                    format!("must be finite and > 0, got {value}"),
                ));
            }
        }
        check_band_range(self.first_band, self.last_band)?;
        if let Some(d) = &self.damping {
            d.validate().map_err(|e| e.within("damping"))?;
        }
        Ok(())
    }
}

/// The sound power of a perforated wheel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PerforatedNoise {
    pub bands: Vec<i32>,
    /// Band sound power [W], its level [dB re 1 pW] and A-weighted level [dB(A)].
    pub band_power_w: Vec<f64>,
    pub swl: Vec<f64>,
    pub swl_a: Vec<f64>,
    /// L_A,W [dB(A)].
    pub law: f64,
    /// A-weighted share of each mode of `PerforatedModes::modes` (a pair counted together;
    /// the cross terms split evenly, so a share may be slightly negative; they sum to 1).
    pub mode_shares: Vec<f64>,
    /// Radiating area of the whole wheel [m^2] and the triangles of one sector.
    pub surface_area: f64,
    pub sector_triangles: usize,
    /// Distance of the interpolated contact point from the section's [m].
    pub contact_miss: f64,
}

impl PerforatedNoise {
    /// The `count` modes with the largest shares, as (index into
    /// `PerforatedModes::modes`, share), largest first.
    pub fn dominant_modes(&self, count: usize) -> Vec<(usize, f64)> {
        let mut ranked: Vec<(usize, f64)> = self.mode_shares.iter().copied().enumerate().collect();
        ranked.sort_by(|a, b| b.1.total_cmp(&a.1));
        ranked.truncate(count);
        ranked
    }
}

/// Why the sound power could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum PerforatedNoiseError {
    #[error("noise option {0}")]
    Option(FieldError),
    #[error("no surface edge of the tread passes within 1 mm of the contact point")]
    NoContact,
    #[error("modal response: {0}")]
    Response(OscillatorError),
}

/// What every harmonic's response needs: the surface, the contact, the record and the
/// modes' order.
struct Response<'a> {
    modes: &'a PerforatedModes,
    force: &'a ContactForce,
    options: &'a PerforatedNoiseOptions,
    triangles: Vec<SurfaceTriangle>,
    probe: ContactProbe,
    start: Start,
    /// Position in `modes.modes` of each (harmonic index, eigenvalue index).
    position: HashMap<(usize, usize), usize>,
    fft: Arc<dyn Fft<f64>>,
}

impl<'a> Response<'a> {
    fn new(
        modes: &'a PerforatedModes,
        base: &BaseWheel,
        force: &'a ContactForce,
        options: &'a PerforatedNoiseOptions,
    ) -> Result<Self, PerforatedNoiseError> {
        options.validate().map_err(PerforatedNoiseError::Option)?;
        let triangles = sector_surface(&modes.sector);
        let probe = contact_probe(&modes.sector, base).ok_or(PerforatedNoiseError::NoContact)?;
        let position = mode_positions(modes);
        Ok(Self {
            modes,
            force,
            options,
            triangles,
            probe,
            start: match options.start {
                ResponseStart::Rest => Start::Rest,
                ResponseStart::Periodic => Start::Periodic,
            },
            position,
            fft: FftPlanner::new().plan_fft_forward(force.samples.len()),
        })
    }

    /// Samples N of the record and the last one-sided DFT line, N / 2.
    fn lengths(&self) -> (usize, usize) {
        let n = self.force.samples.len();
        (n, n / 2)
    }

    /// `a_ie conj(w_e)` of harmonic `harmonic` (real and imaginary parts, one row per
    /// surface triangle, one column per mode): the triangle's normal velocity in the mode
    /// times the mode's conjugate radial amplitude at the contact.
    fn normal_contact(&self, harmonic: &HarmonicSolution) -> (Mat<f64>, Mat<f64>) {
        let node_count = self.modes.sector.mesh.nodes.len();
        let count = harmonic.eigenvalues.len();
        let mut re = Mat::<f64>::zeros(self.triangles.len(), count);
        let mut im = Mat::<f64>::zeros(self.triangles.len(), count);
        for (e, shape) in harmonic.shapes.iter().enumerate() {
            let contact =
                contact_amplitude(harmonic, shape, node_count, &self.probe, self.probe.radial);
            for (i, t) in self.triangles.iter().enumerate() {
                let normal_velocity: Complex64 = t
                    .nodes
                    .iter()
                    .map(|&node| {
                        (0..3)
                            .map(|d| {
                                shape_value(harmonic, shape, node_count, node, d) * t.normal[d]
                            })
                            .sum::<Complex64>()
                    })
                    .sum::<Complex64>()
                    / 3.0;
                let b = normal_velocity * contact.conj();
                re[(i, e)] = b.re;
                im[(i, e)] = b.im;
            }
        }
        (re, im)
    }

    /// `B` of harmonic `harmonic` times rho c: `c rho c Re(beta^H beta)` with `beta_ie =
    /// sqrt(S_i) a_ie conj(w_e)`.
    fn coupling(&self, harmonic: &HarmonicSolution) -> Mat<f64> {
        let (mut beta_re, mut beta_im) = self.normal_contact(harmonic);
        for (i, t) in self.triangles.iter().enumerate() {
            let root = t.area.sqrt();
            for e in 0..harmonic.eigenvalues.len() {
                beta_re[(i, e)] *= root;
                beta_im[(i, e)] *= root;
            }
        }
        let factor = self.options.air_density
            * self.options.sound_speed
            * sector_factor(harmonic, self.modes.sector.sectors);
        let count = harmonic.eigenvalues.len();
        let mut coupling = Mat::<f64>::zeros(count, count);
        product_transposed(&mut coupling, &beta_re, &beta_re, factor, false);
        product_transposed(&mut coupling, &beta_im, &beta_im, factor, true);
        coupling
    }

    /// The velocities of harmonic `k`'s oscillators under F_c(t), one column per mode.
    fn series(
        &self,
        k: usize,
        harmonic: &HarmonicSolution,
    ) -> Result<Mat<f64>, PerforatedNoiseError> {
        let (n, _) = self.lengths();
        let step = 1.0 / self.force.sample_rate_hz;
        let mut series = Mat::<f64>::zeros(n, harmonic.eigenvalues.len());
        for (e, &eigenvalue) in harmonic.eigenvalues.iter().enumerate() {
            let identity = &self.modes.modes[self.position[&(k, e)]];
            let oscillator = Oscillator {
                omega: eigenvalue.max(0.0).sqrt(),
                damping_ratio: self
                    .options
                    .damping
                    .map_or(0.0, |d| d.ratio(identity.harmonic)),
            };
            let velocities = oscillator
                .velocities(step, &self.force.samples, self.start)
                .map_err(PerforatedNoiseError::Response)?;
            series
                .col_mut(e)
                .copy_from(faer::ColRef::from_slice(&velocities));
        }
        Ok(series)
    }

    /// One-sided DFT (lines 0 ..= N/2) of each column of `series`, two real columns per
    /// complex FFT.
    fn spectra(&self, series: &Mat<f64>) -> (Mat<f64>, Mat<f64>) {
        let (n, half) = self.lengths();
        let count = series.ncols();
        let mut re = Mat::<f64>::zeros(half + 1, count);
        let mut im = Mat::<f64>::zeros(half + 1, count);
        let mut buffer = vec![Complex64::new(0.0, 0.0); n];
        for e in (0..count).step_by(2) {
            let second = e + 1 < count;
            for (j, z) in buffer.iter_mut().enumerate() {
                *z = Complex64::new(
                    series[(j, e)],
                    if second { series[(j, e + 1)] } else { 0.0 },
                );
            }
            self.fft.process(&mut buffer);
            for line in 0..=half {
                let z = buffer[line];
                let mirror = buffer[(n - line) % n].conj();
                let x = 0.5 * (z + mirror);
                re[(line, e)] = x.re;
                im[(line, e)] = x.im;
                if second {
                    let y = (z - mirror) * Complex64::new(0.0, -0.5);
                    re[(line, e + 1)] = y.re;
                    im[(line, e + 1)] = y.im;
                }
            }
        }
        (re, im)
    }

    /// The band of each one-sided DFT line (None outside the bands).
    fn line_bands(&self, bands: &[i32]) -> Vec<Option<usize>> {
        let (_, half) = self.lengths();
        let duration = self.force.duration();
        (0..=half)
            .map(|k| {
                let f = k as f64 / duration;
                bands.iter().position(|&b| {
                    let (lo, hi) = band_edges(b);
                    (lo..hi).contains(&f)
                })
            })
            .collect()
    }

    /// Mean-square weight of a one-sided DFT line: `2 / N^2` (`1 / N^2` at 0 and N/2).
    fn line_weight(&self, line: usize) -> f64 {
        let (n, half) = self.lengths();
        let scale = 1.0 / (n as f64 * n as f64);
        if line == 0 || line == half {
            scale
        } else {
            2.0 * scale
        }
    }
}

/// Position in `modes.modes` of each (harmonic index, eigenvalue index).
fn mode_positions(modes: &PerforatedModes) -> HashMap<(usize, usize), usize> {
    mode_order(&modes.solution)
        .into_iter()
        .enumerate()
        .map(|(p, key)| (key, p))
        .collect()
}

/// 2 / g for a complex sector harmonic (a pair of wheel modes), 1 / g for a real one: the
/// sum over a pair's two wheel modes (or the one mode) of a product of their amplitudes at
/// a point of sector 0 is c times the sector shapes' (module documentation).
fn sector_factor(harmonic: &HarmonicSolution, sectors: u32) -> f64 {
    let sectors = f64::from(sectors);
    if harmonic.complex {
        2.0 / sectors
    } else {
        1.0 / sectors
    }
}

/// Displacement component `d` of sector node `node` in `shape` (complex for a complex
/// harmonic: real parts first, then imaginary).
fn shape_value(
    harmonic: &HarmonicSolution,
    shape: &[f64],
    node_count: usize,
    node: usize,
    d: usize,
) -> Complex64 {
    let im = if harmonic.complex {
        shape[3 * node_count + 3 * node + d]
    } else {
        0.0
    };
    Complex64::new(shape[3 * node + d], im)
}

/// The (complex) amplitude of `shape` at the contact point along `direction`.
fn contact_amplitude(
    harmonic: &HarmonicSolution,
    shape: &[f64],
    node_count: usize,
    probe: &ContactProbe,
    direction: [f64; 3],
) -> Complex64 {
    (0..3)
        .map(|j| {
            (0..3)
                .map(|d| shape_value(harmonic, shape, node_count, probe.nodes[j], d) * direction[d])
                .sum::<Complex64>()
                * probe.weights[j]
        })
        .sum()
}

/// The modal terms of a perforated design's point receptance at the contact (Eq. 2.6 over
/// its 3D modes; radial and axial, as the base wheel's `wheel_noise::wheel_point_receptance`
/// takes them), with the damping ratios of `damping` by the tyre harmonic: a pair of wheel
/// modes gives one term, `c Re(w_j conj(w_k))` of its sector amplitudes w at the contact
/// (`sector_factor`).
pub fn design_receptance_terms(
    modes: &PerforatedModes,
    base: &BaseWheel,
    damping: &ModalDamping,
) -> Result<Vec<ReceptanceTerm>, PerforatedNoiseError> {
    let probe = contact_probe(&modes.sector, base).ok_or(PerforatedNoiseError::NoContact)?;
    let node_count = modes.sector.mesh.nodes.len();
    let position = mode_positions(modes);
    let mut terms = Vec::new();
    for (k, harmonic) in modes.solution.harmonics.iter().enumerate() {
        let c = sector_factor(harmonic, modes.sector.sectors);
        for (e, (shape, &eigenvalue)) in harmonic
            .shapes
            .iter()
            .zip(&harmonic.eigenvalues)
            .enumerate()
        {
            let w = [
                contact_amplitude(harmonic, shape, node_count, &probe, probe.radial),
                contact_amplitude(harmonic, shape, node_count, &probe, [0.0, 0.0, 1.0]),
            ];
            let product = |j: usize, l: usize| c * (w[j] * w[l].conj()).re;
            terms.push(ReceptanceTerm {
                omega: eigenvalue.max(0.0).sqrt(),
                damping_ratio: damping.ratio(modes.modes[position[&(k, e)]].harmonic),
                products: [
                    [product(0, 0), product(0, 1)],
                    [product(1, 0), product(1, 1)],
                ],
            });
        }
    }
    Ok(terms)
}

/// `out = alpha (a^T b)`, or `out += ...` with `accumulate`.
fn product_transposed(
    out: &mut Mat<f64>,
    a: &Mat<f64>,
    b: &Mat<f64>,
    alpha: f64,
    accumulate: bool,
) {
    let accum = if accumulate {
        Accum::Add
    } else {
        Accum::Replace
    };
    matmul(
        out.as_mut(),
        accum,
        a.transpose(),
        b.as_ref(),
        alpha,
        Par::Seq,
    );
}

/// The sound power of `modes` (a perforated design on `base`) under `force`.
pub fn perforated_noise(
    modes: &PerforatedModes,
    base: &BaseWheel,
    force: &ContactForce,
    options: &PerforatedNoiseOptions,
) -> Result<PerforatedNoise, PerforatedNoiseError> {
    let response = Response::new(modes, base, force, options)?;
    let bands: Vec<i32> = (options.first_band..=options.last_band).collect();
    // The DFT lines inside the bands, with their band.
    let lines: Vec<(usize, usize)> = response
        .line_bands(&bands)
        .iter()
        .enumerate()
        .filter_map(|(line, band)| band.map(|b| (line, b)))
        .collect();
    let a_weights: Vec<f64> = bands
        .iter()
        .map(|&b| 10f64.powf(a_weighting(band_centre(b)) / 10.0))
        .collect();
    let mut band_power = vec![0.0; bands.len()];
    let mut mode_energy = vec![0.0; modes.modes.len()];
    for (k, harmonic) in modes.solution.harmonics.iter().enumerate() {
        let count = harmonic.eigenvalues.len();
        if count == 0 {
            continue;
        }
        let coupling = response.coupling(harmonic);
        let (all_re, all_im) = response.spectra(&response.series(k, harmonic)?);
        let in_bands = |all: &Mat<f64>| {
            Mat::<f64>::from_fn(lines.len(), count, |row, e| all[(lines[row].0, e)])
        };
        let (spectra_re, spectra_im) = (in_bands(&all_re), in_bands(&all_im));
        // Per line and mode: Re(conj(X_e) (X B)_e).
        let weighted = |spectra: &Mat<f64>| {
            let mut out = Mat::<f64>::zeros(lines.len(), count);
            matmul(
                out.as_mut(),
                Accum::Replace,
                spectra.as_ref(),
                coupling.as_ref(),
                1.0,
                Par::Seq,
            );
            out
        };
        let (weighted_re, weighted_im) = (weighted(&spectra_re), weighted(&spectra_im));
        for e in 0..count {
            let p = response.position[&(k, e)];
            for (row, &(line, b)) in lines.iter().enumerate() {
                let power = response.line_weight(line)
                    * (spectra_re[(row, e)] * weighted_re[(row, e)]
                        + spectra_im[(row, e)] * weighted_im[(row, e)]);
                band_power[b] += power;
                mode_energy[p] += power * a_weights[b];
            }
        }
    }
    let swl = power_levels(&band_power);
    let swl_a = a_weighted(&bands, &swl);
    let law = energy_sum(&swl_a);
    let total: f64 = mode_energy.iter().sum();
    let sectors = f64::from(modes.sector.sectors);
    Ok(PerforatedNoise {
        bands,
        band_power_w: band_power,
        swl,
        swl_a,
        law,
        mode_shares: mode_energy.iter().map(|e| e / total).collect(),
        surface_area: sectors * response.triangles.iter().map(|t| t.area).sum::<f64>(),
        sector_triangles: response.triangles.len(),
        contact_miss: response.probe.miss,
    })
}

/// The expected sound power of one design over several phase realisations of the force
/// (`noises`, one per realisation, of the same design and bands): each band's power is the
/// mean of the realisations' (L_A,W is then that of the mean spectrum, not a mean of
/// levels), each mode's share its mean A-weighted energy over the total. `None` for no
/// realisation.
pub fn mean_over_realisations(noises: &[PerforatedNoise]) -> Option<PerforatedNoise> {
    let first = noises.first()?;
    let count = noises.len() as f64;
    let band_power: Vec<f64> = (0..first.bands.len())
        .map(|b| noises.iter().map(|n| n.band_power_w[b]).sum::<f64>() / count)
        .collect();
    // A mode's A-weighted energy in realisation r: its share times the total, 10^(L/10).
    let mut mode_energy = vec![0.0; first.mode_shares.len()];
    for noise in noises {
        let total = 10f64.powf(noise.law / 10.0);
        for (energy, share) in mode_energy.iter_mut().zip(&noise.mode_shares) {
            *energy += share * total;
        }
    }
    let total: f64 = mode_energy.iter().sum();
    let swl = power_levels(&band_power);
    let swl_a = a_weighted(&first.bands, &swl);
    Some(PerforatedNoise {
        bands: first.bands.clone(),
        band_power_w: band_power,
        law: energy_sum(&swl_a),
        swl,
        swl_a,
        mode_shares: mode_energy.iter().map(|e| e / total).collect(),
        ..first.clone()
    })
}

/// The rms normal velocity of every surface triangle of the whole wheel over the bands.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceVelocity {
    /// Vertex positions of each triangle [m], sector after sector.
    pub triangles: Vec<[[f64; 3]; 3]>,
    /// Its effective normal velocity (Eq. 2.105), rms over the bands' lines [m/s].
    pub rms: Vec<f64>,
}

/// The surface velocity field of `modes` under `force` (every sector: all modes couple at
/// a point, so the band-limited correlation of every pair of modes is used).
pub fn surface_velocity(
    modes: &PerforatedModes,
    base: &BaseWheel,
    force: &ContactForce,
    options: &PerforatedNoiseOptions,
) -> Result<SurfaceVelocity, PerforatedNoiseError> {
    let response = Response::new(modes, base, force, options)?;
    let bands: Vec<i32> = (options.first_band..=options.last_band).collect();
    let lines: Vec<usize> = response
        .line_bands(&bands)
        .iter()
        .enumerate()
        .filter_map(|(line, band)| band.map(|_| line))
        .collect();
    let harmonics = &modes.solution.harmonics;
    let total: usize = harmonics.iter().map(|h| h.eigenvalues.len()).sum();
    // The in-band lines of every mode, weighted: columns of all harmonics side by side.
    let mut spectra_re = Mat::<f64>::zeros(lines.len(), total);
    let mut spectra_im = Mat::<f64>::zeros(lines.len(), total);
    let mut first_column = Vec::with_capacity(harmonics.len());
    let mut column = 0;
    for (k, harmonic) in harmonics.iter().enumerate() {
        first_column.push(column);
        if harmonic.eigenvalues.is_empty() {
            continue;
        }
        let (re, im) = response.spectra(&response.series(k, harmonic)?);
        for (row, &line) in lines.iter().enumerate() {
            let root = response.line_weight(line).sqrt();
            for e in 0..harmonic.eigenvalues.len() {
                spectra_re[(row, column + e)] = root * re[(line, e)];
                spectra_im[(row, column + e)] = root * im[(line, e)];
            }
        }
        column += harmonic.eigenvalues.len();
    }
    let mut correlation = Mat::<f64>::zeros(total, total);
    product_transposed(&mut correlation, &spectra_re, &spectra_re, 1.0, false);
    product_transposed(&mut correlation, &spectra_im, &spectra_im, 1.0, true);
    let contact: Vec<(Mat<f64>, Mat<f64>)> = harmonics
        .iter()
        .map(|h| response.normal_contact(h))
        .collect();
    let sector = &modes.sector;
    let alpha = std::f64::consts::TAU / f64::from(sector.sectors);
    let count = response.triangles.len();
    let mut out = SurfaceVelocity {
        triangles: Vec::with_capacity(count * sector.sectors as usize),
        rms: Vec::with_capacity(count * sector.sectors as usize),
    };
    for s in 0..sector.sectors {
        // gamma_ie(s) = c Re(a_ie conj(w_e) e^(i k alpha s)): the velocity of triangle i
        // of sector s per unit oscillator velocity of mode e.
        let mut gamma = Mat::<f64>::zeros(count, total);
        for (k, harmonic) in harmonics.iter().enumerate() {
            let (re, im) = &contact[k];
            let (sin, cos) = (f64::from(harmonic.harmonic) * alpha * f64::from(s)).sin_cos();
            let c = sector_factor(harmonic, modes.sector.sectors);
            for e in 0..harmonic.eigenvalues.len() {
                for i in 0..count {
                    gamma[(i, first_column[k] + e)] = c * (re[(i, e)] * cos - im[(i, e)] * sin);
                }
            }
        }
        let mut weighted = Mat::<f64>::zeros(count, total);
        matmul(
            weighted.as_mut(),
            Accum::Replace,
            gamma.as_ref(),
            correlation.as_ref(),
            1.0,
            Par::Seq,
        );
        let (sin, cos) = (alpha * f64::from(s)).sin_cos();
        let turn = |p: [f64; 3]| [cos * p[0] - sin * p[1], sin * p[0] + cos * p[1], p[2]];
        for (i, t) in response.triangles.iter().enumerate() {
            let mean_square: f64 = (0..total).map(|e| gamma[(i, e)] * weighted[(i, e)]).sum();
            out.rms.push(mean_square.max(0.0).sqrt());
            out.triangles
                .push(t.nodes.map(|node| turn(sector.mesh.nodes[node])));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::acoustics::contact_force::tests::quick_config;
    use crate::acoustics::contact_force::{ContactForceConfig, contact_force, contact_forces};
    use crate::acoustics::wheel_noise::{modal_receptance, wheel_point_receptance};
    use crate::fe::material::Material;
    use crate::perforated::base::BaseWeb;
    use crate::perforated::modal::cyclic_modes;
    use crate::perforated::scheme::PerforationScheme;
    use crate::perforated::tests::coarse_options;
    use crate::perforated::{PerforatedModalOptions, PerforatedModes};
    use crate::track::{TrackConfig, TrackModel};
    use crate::wheel::modal::{ModalOptions, ModeSelection, WheelModel};
    use std::f64::consts::{PI, TAU};

    fn uniform_damping(ratio: f64) -> ModalDamping {
        ModalDamping {
            zero_diameters: ratio,
            one_diameter: ratio,
            more_diameters: ratio,
        }
    }

    /// The wheel's power averaged over the record in the time domain, `sum B_ee' <u_e
    /// u_e'>`, and summed over every DFT line: equal by Parseval's theorem.
    fn parseval_powers(
        modes: &PerforatedModes,
        base: &BaseWheel,
        force: &ContactForce,
        options: &PerforatedNoiseOptions,
    ) -> (f64, f64) {
        let response = Response::new(modes, base, force, options).unwrap();
        let (n, half) = response.lengths();
        let (mut time, mut lines) = (0.0, 0.0);
        for (k, harmonic) in modes.solution.harmonics.iter().enumerate() {
            let count = harmonic.eigenvalues.len();
            let coupling = response.coupling(harmonic);
            let series = response.series(k, harmonic).unwrap();
            let (re, im) = response.spectra(&series);
            for e in 0..count {
                for f in 0..count {
                    let mean: f64 = (0..n).map(|j| series[(j, e)] * series[(j, f)]).sum();
                    time += coupling[(e, f)] * mean / n as f64;
                    let spectral: f64 = (0..=half)
                        .map(|l| {
                            response.line_weight(l)
                                * (re[(l, e)] * re[(l, f)] + im[(l, e)] * im[(l, f)])
                        })
                        .sum();
                    lines += coupling[(e, f)] * spectral;
                }
            }
        }
        (time, lines)
    }

    #[test]
    fn the_3d_point_receptance_of_the_base_wheel_is_the_axisymmetric_models() {
        // The unperforated base wheel: its 3D modes' receptance at the contact against the
        // axisymmetric model's (Eq. 2.6), both over the modes below 1.5 kHz with 5 %
        // damping (broad peaks, so the coarse 3D mesh's frequency error of about 1 % moves
        // a peak by well under 1 dB); radial, axial and cross terms.
        let base = BaseWheel::template(BaseWeb::Curved).unwrap();
        let material = Material::steel();
        let damping = uniform_damping(0.05);
        let modes = PerforatedModes::compute(
            &base,
            &PerforationScheme::none(),
            &material,
            &coarse_options(1500.0, true),
        )
        .unwrap();
        let terms = design_receptance_terms(&modes, &base, &damping).unwrap();
        assert_eq!(terms.len(), modes.modes.len());
        let modal = ModalOptions {
            max_element_size: 0.01,
            modes: ModeSelection::Below {
                frequency_hz: 1500.0,
            },
            damping,
            ..ModalOptions::default()
        };
        let axisymmetric = WheelModel::new(&base.section, &material, &modal)
            .unwrap()
            .solve()
            .unwrap()
            .modes;
        let db = |z: Complex64| 20.0 * z.norm().log10();
        for step in 0..45 {
            let f = 100.0 + 25.0 * f64::from(step);
            let omega = TAU * f;
            let solid = modal_receptance(terms.iter().copied(), omega);
            let section = wheel_point_receptance(&axisymmetric, omega);
            for (j, k) in [(0, 0), (1, 1), (0, 1)] {
                let difference = db(solid[j][k]) - db(section[j][k]);
                // The cross term passes through zero between peaks: compared where it is
                // not small beside the direct terms.
                let relevant = j == k
                    || section[0][1].norm() > 0.1 * (section[0][0] * section[1][1]).norm().sqrt();
                if relevant {
                    assert!(
                        difference.abs() < 1.0,
                        "{f} Hz, term ({j}, {k}): 3D {} against {} ({difference:.2} dB)",
                        solid[j][k],
                        section[j][k]
                    );
                    // The same sign convention: the phases agree.
                    assert!(
                        (solid[j][k] * section[j][k].conj()).re > 0.0,
                        "{f} Hz, term ({j}, {k})"
                    );
                }
            }
        }
    }

    #[test]
    fn the_phases_move_only_the_response_from_rest_and_the_mean_is_the_energy_mean() {
        let base = BaseWheel::template(BaseWeb::Straight).unwrap();
        let scheme = PerforationScheme::with_default_phases(&[(4, 0.3, 0.04)]);
        let material = Material::steel();
        let modes =
            PerforatedModes::compute(&base, &scheme, &material, &coarse_options(1500.0, true))
                .unwrap();
        let forces = contact_forces(
            &ContactForceConfig {
                realisations: 3,
                ..quick_config()
            },
            &base.section,
            &material,
        )
        .unwrap();
        let spread = |laws: &[f64]| {
            laws.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - laws.iter().copied().fold(f64::INFINITY, f64::min)
        };
        for (start, damping) in [
            (ResponseStart::Periodic, Some(uniform_damping(0.01))),
            (ResponseStart::Rest, None),
        ] {
            let options = PerforatedNoiseOptions {
                damping,
                start,
                last_band: 36,
                ..PerforatedNoiseOptions::default()
            };
            let noises: Vec<PerforatedNoise> = forces
                .iter()
                .map(|force| perforated_noise(&modes, &base, force, &options).unwrap())
                .collect();
            let laws: Vec<f64> = noises.iter().map(|n| n.law).collect();
            let mean = mean_over_realisations(&noises).unwrap();
            // Second formulation: the energy mean of the realisations' levels.
            let energy_mean = 10.0
                * (laws.iter().map(|l| 10f64.powf(l / 10.0)).sum::<f64>() / laws.len() as f64)
                    .log10();
            assert!((mean.law - energy_mean).abs() < 1e-9, "{start:?}");
            assert!((mean.mode_shares.iter().sum::<f64>() - 1.0).abs() < 1e-9);
            match start {
                // On the periodic steady state each line drives its own frequency: the
                // power is |H F|^2 line by line, blind to the phases.
                ResponseStart::Periodic => {
                    assert!(spread(&laws) < 1e-6, "{laws:?}");
                    for noise in &noises {
                        for (a, b) in noise.band_power_w.iter().zip(&noises[0].band_power_w) {
                            assert!((a / b - 1.0).abs() < 1e-8);
                        }
                    }
                }
                // From rest, undamped: the ring-up of each mode depends on how the lines
                // near it beat, so the phases move the level.
                ResponseStart::Rest => assert!(spread(&laws) > 0.05, "{laws:?}"),
            }
        }
    }

    #[test]
    fn the_sector_gives_the_whole_wheels_power_and_parseval_holds() {
        // Four holes: sector harmonics 0 and 2 real, 1 complex. The whole wheel is the
        // sector mesh turned four times and solved without symmetry.
        let base = BaseWheel::template(BaseWeb::Curved).unwrap();
        let scheme = PerforationScheme::with_default_phases(&[(4, 0.3, 0.04)]);
        let material = Material::steel();
        let options = coarse_options(1500.0, true);
        let sector = PerforatedModes::compute(&base, &scheme, &material, &options).unwrap();
        assert_eq!(sector.sector.sectors, 4);
        let (full_mesh, _) = sector.sector.full_wheel(base.section.bore_radius);
        let full_solution = cyclic_modes(&full_mesh, &material, 1500.0).unwrap();
        let full = PerforatedModes::identified(&base, full_mesh, full_solution);
        let force = contact_force(&quick_config(), &base.section, &material).unwrap();
        for start in [ResponseStart::Periodic, ResponseStart::Rest] {
            let noise_options = PerforatedNoiseOptions {
                damping: Some(uniform_damping(0.01)),
                start,
                ..PerforatedNoiseOptions::default()
            };
            let a = perforated_noise(&sector, &base, &force, &noise_options).unwrap();
            let b = perforated_noise(&full, &base, &force, &noise_options).unwrap();
            assert!((a.surface_area / b.surface_area - 1.0).abs() < 1e-9);
            assert!(a.contact_miss < 1e-9 && b.contact_miss < 1e-9);
            let loudest = a.band_power_w.iter().copied().fold(0.0, f64::max);
            for (i, (x, y)) in a.band_power_w.iter().zip(&b.band_power_w).enumerate() {
                let difference = 10.0 * (x / y).log10();
                if *x > 1e-6 * loudest {
                    assert!(
                        difference.abs() < 0.01,
                        "band {}: {difference} dB",
                        a.bands[i]
                    );
                }
            }
            for (modes, noise) in [(&sector, &a), (&full, &b)] {
                let (time, lines) = parseval_powers(modes, &base, &force, &noise_options);
                assert!(
                    (time / lines - 1.0).abs() < 1e-9,
                    "Parseval: {time} W in time, {lines} W over the lines"
                );
                assert!((noise.mode_shares.iter().sum::<f64>() - 1.0).abs() < 1e-9);
                assert_eq!(noise.mode_shares.len(), modes.modes.len());
            }
            assert!((a.law - b.law).abs() < 0.01, "{} {}", a.law, b.law);
            // The surface field of every sector, all modes coupled, integrated over the
            // wheel: the in-band power again (the harmonics decouple only in the sum).
            let field = surface_velocity(&sector, &base, &force, &noise_options).unwrap();
            let area = |t: &[[f64; 3]; 3]| {
                let (u, v) = (
                    [0, 1, 2].map(|d| t[1][d] - t[0][d]),
                    [0, 1, 2].map(|d| t[2][d] - t[0][d]),
                );
                let n = [
                    u[1] * v[2] - u[2] * v[1],
                    u[2] * v[0] - u[0] * v[2],
                    u[0] * v[1] - u[1] * v[0],
                ];
                0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt()
            };
            let rho_c = noise_options.air_density * noise_options.sound_speed;
            let integrated: f64 = field
                .triangles
                .iter()
                .zip(&field.rms)
                .map(|(t, v)| rho_c * area(t) * v * v)
                .sum();
            let in_bands: f64 = a.band_power_w.iter().sum();
            assert!(
                (integrated / in_bands - 1.0).abs() < 1e-9,
                "{integrated} W over the field, {in_bands} W in the bands"
            );
            assert_eq!(field.rms.len(), 4 * a.sector_triangles);
        }
    }

    /// The same sound power in the frequency domain from the axisymmetric model: per line
    /// k and harmonic n, `W_k = rho c c_n / 2 sum_(e,e') psi_e psi_e' Re(u_e conj(u_e'))
    /// int (n . U_e)(n . U_e') r ds` over the section's boundary, `u_e = i w A_k / (w_e^2 -
    /// w^2 + 2 i xi w_e w)`, c_n = 2 pi (n = 0) or pi.
    fn axisymmetric_band_powers(
        base: &BaseWheel,
        force: &ContactForce,
        damping: f64,
        options: &PerforatedNoiseOptions,
    ) -> Vec<f64> {
        let modal = ModalOptions {
            max_element_size: 0.005,
            max_harmonic: 40,
            modes: ModeSelection::Below {
                frequency_hz: 6000.0,
            },
            damping: uniform_damping(damping),
            ..ModalOptions::default()
        };
        let model = WheelModel::new(&base.section, &Material::steel(), &modal).unwrap();
        let solution = model.solve().unwrap();
        let mesh = model.mesh();
        let edges = mesh.boundary_edges();
        // Gauss-Legendre, 4 points.
        let gauss = [
            (-0.861_136_311_594_052_6, 0.347_854_845_137_453_9),
            (-0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
            (0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
            (0.861_136_311_594_052_6, 0.347_854_845_137_453_9),
        ];
        // Each mode's normal amplitude n . U at every Gauss point of the boundary, and the
        // points' weights r |ds|.
        let mut weights = Vec::new();
        let mut normal: Vec<Vec<f64>> = vec![Vec::new(); solution.modes.len()];
        for edge in &edges {
            for &(s, w) in &gauss {
                let shape = [0.5 * s * (s - 1.0), 1.0 - s * s, 0.5 * s * (s + 1.0)];
                let slope = [s - 0.5, -2.0 * s, s + 0.5];
                let (mut dz, mut dr, mut r) = (0.0, 0.0, 0.0);
                for j in 0..3 {
                    let [z, rj] = mesh.nodes[edge[j]];
                    dz += slope[j] * z;
                    dr += slope[j] * rj;
                    r += shape[j] * rj;
                }
                let length = dz.hypot(dr);
                weights.push(w * r * length);
                // Unit normal (n_r, n_z) of the edge's tangent (dz, dr).
                let (nr, nz) = (dz / length, -dr / length);
                for (values, shape_values) in normal.iter_mut().zip(&solution.shapes) {
                    let (mut ur, mut uz) = (0.0, 0.0);
                    for j in 0..3 {
                        ur += shape[j] * shape_values[3 * edge[j]];
                        uz += shape[j] * shape_values[3 * edge[j] + 2];
                    }
                    values.push(nr * ur + nz * uz);
                }
            }
        }
        let coupling: Vec<Vec<f64>> = solution
            .modes
            .iter()
            .zip(&normal)
            .map(|(me, ve)| {
                solution
                    .modes
                    .iter()
                    .zip(&normal)
                    .map(|(mf, vf)| {
                        if me.nodal_diameters != mf.nodal_diameters {
                            return 0.0;
                        }
                        let integral: f64 = weights
                            .iter()
                            .zip(ve.iter().zip(vf))
                            .map(|(w, (a, b))| w * a * b)
                            .sum();
                        let c = if me.nodal_diameters == 0 { TAU } else { PI };
                        c * integral * me.contact.radial * mf.contact.radial
                    })
                    .collect()
            })
            .collect();
        let rho_c = options.air_density * options.sound_speed;
        let bands: Vec<i32> = (options.first_band..=options.last_band).collect();
        let mut powers = vec![0.0; bands.len()];
        for (&f, &a) in force.frequencies_hz.iter().zip(&force.amplitudes) {
            let Some(b) = bands.iter().position(|&b| {
                let (lo, hi) = band_edges(b);
                (lo..hi).contains(&f)
            }) else {
                continue;
            };
            let omega = TAU * f;
            let u: Vec<Complex64> = solution
                .modes
                .iter()
                .map(|m| {
                    let wm = TAU * m.frequency_hz;
                    Complex64::new(0.0, omega) * a
                        / Complex64::new(wm * wm - omega * omega, 2.0 * damping * wm * omega)
                })
                .collect();
            let power: f64 = coupling
                .iter()
                .zip(&u)
                .map(|(row, ue)| {
                    row.iter()
                        .zip(&u)
                        .map(|(b, ug)| b * (ue * ug.conj()).re)
                        .sum::<f64>()
                })
                .sum();
            powers[b] += 0.5 * rho_c * power;
        }
        powers
    }

    #[test]
    fn the_unperforated_wheel_radiates_as_the_axisymmetric_model_in_the_frequency_domain() {
        // Two independent paths to the same quantity: the 3D model's time-domain response
        // (periodic steady state, exact integration, DFT) and the axisymmetric model's
        // frequency-domain modal sum, with the same force lines and damping (1 %, so that
        // the 1 Hz lines resolve every resonance above 200 Hz). Measured: within 0.1 dB
        // per band from 200 Hz (0.31 dB at 80 Hz); asserted 0.2 dB from 200 Hz and 0.5 dB
        // in every band.
        let base = BaseWheel::template(BaseWeb::Straight).unwrap();
        let material = Material::steel();
        let modes = PerforatedModes::compute(
            &base,
            &PerforationScheme::none(),
            &material,
            &PerforatedModalOptions::default(),
        )
        .unwrap();
        let config = ContactForceConfig {
            track: TrackConfig {
                model: TrackModel::Timoshenko,
                ..TrackConfig::default()
            },
            highest_hz: 5000.0,
            ..ContactForceConfig::default()
        };
        let force = contact_force(&config, &base.section, &material).unwrap();
        let options = PerforatedNoiseOptions {
            damping: Some(uniform_damping(0.01)),
            start: ResponseStart::Periodic,
            last_band: 36,
            ..PerforatedNoiseOptions::default()
        };
        let solid = perforated_noise(&modes, &base, &force, &options).unwrap();
        let reference = axisymmetric_band_powers(&base, &force, 0.01, &options);
        let mut worst: f64 = 0.0;
        for (i, &band) in solid.bands.iter().enumerate() {
            let difference = 10.0 * (solid.band_power_w[i] / reference[i]).log10();
            eprintln!(
                "band {band}: 3D {:.2} dB, axisymmetric {:.2} dB, {difference:+.3} dB",
                solid.swl[i],
                10.0 * (reference[i] / 1e-12).log10()
            );
            assert!(difference.abs() < 0.5, "band {band}: {difference} dB");
            if band >= 23 {
                worst = worst.max(difference.abs());
            }
        }
        assert!(worst < 0.2, "worst band difference from 200 Hz: {worst} dB");
        let (time, lines) = parseval_powers(&modes, &base, &force, &options);
        assert!((time / lines - 1.0).abs() < 1e-9, "{time} {lines}");
    }
}
