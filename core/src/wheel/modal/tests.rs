//! Tests of the modal analysis: dense reference solutions, closed forms, convergence.

use super::*;
use crate::fe::axisymmetric::dense_frequencies;
use crate::fe::material::Material;
use crate::wheel::receptance::wheel_receptance;
use crate::wheel::section::WheelSection;
use crate::wheel::section::{WheelGenes, WheelTemplate};
use std::f64::consts::PI;

fn reference_section() -> WheelSection {
    WheelTemplate::default()
        .build(&WheelGenes::REFERENCE)
        .unwrap()
}

/// A small annular disc with rounded outer corners (curved quadratic edges), a few
/// hundred dofs: dense references stay cheap.
fn small_disc() -> WheelSection {
    let outline = crate::geometry::Outline::from_corners(&[
        (0.0, 0.1, 0.0),
        (0.06, 0.1, 0.0),
        (0.06, 0.3, 0.01),
        (0.0, 0.3, 0.01),
    ])
    .unwrap();
    WheelSection {
        outline,
        bore_radius: 0.1,
        hub_radius: 0.12,
        wheel_radius: 0.3,
        inner_tyre_radius: 0.27,
        tyre_width: 0.06,
        web_width: 0.06,
        ring_radii: [0.12, 0.15, 0.18, 0.21, 0.24, 0.27, 0.29],
        contact_point: (0.035, 0.3),
    }
}

fn coarse(h: f64, max_harmonic: u32, modes: ModeSelection) -> ModalOptions {
    ModalOptions {
        max_element_size: h,
        max_harmonic,
        modes,
        ..ModalOptions::default()
    }
}

#[test]
fn sparse_lanczos_matches_the_dense_eigen_solution() {
    let options = coarse(0.03, 12, ModeSelection::Lowest { count: 30 });
    let model = WheelModel::new(&small_disc(), &Material::steel(), &options).unwrap();
    assert!(model.dofs() < 800, "{}", model.dofs());
    let fixed: Vec<bool> = model.free.iter().map(Option::is_none).collect();
    for n in [0, 1, 2, 7] {
        let dense = dense_frequencies(&model.mesh, &model.material, n, &fixed);
        let (modes, ..) = model.harmonic_modes(n, 6).unwrap();
        for (i, lambda) in modes.eigenvalues.iter().enumerate() {
            let f = lambda.sqrt() / (2.0 * PI);
            assert!(
                (f / dense[i] - 1.0).abs() < 1e-9,
                "n = {n}, mode {i}: {f} vs dense {}",
                dense[i]
            );
        }
    }
}

/// All harmonics' dense spectra of the small disc (h = 30 mm, n = 0..12), ascending,
/// with their harmonic.
fn small_disc_dense_spectrum() -> Vec<(f64, u32)> {
    let options = coarse(0.03, 12, ModeSelection::Lowest { count: 1 });
    let model = WheelModel::new(&small_disc(), &Material::steel(), &options).unwrap();
    let fixed: Vec<bool> = model.free.iter().map(Option::is_none).collect();
    let mut all: Vec<(f64, u32)> = (0..=12)
        .flat_map(|n| {
            dense_frequencies(&model.mesh, &model.material, n, &fixed)
                .into_iter()
                .map(move |f| (f, n))
        })
        .collect();
    all.sort_by(|a, b| a.0.total_cmp(&b.0));
    all
}

#[test]
fn the_tangent_bound_never_clears_a_harmonic_with_a_mode_below_the_shift() {
    // `definite_through(n, last, shift)` may only say yes when no harmonic in
    // (n, last] has an eigenvalue below the shift (dense spectra, every harmonic of
    // the small disc); it must also say yes somewhere, or it would save nothing.
    let options = coarse(0.03, 12, ModeSelection::Lowest { count: 1 });
    let model = WheelModel::new(&small_disc(), &Material::steel(), &options).unwrap();
    let spectrum = small_disc_dense_spectrum();
    let lowest: Vec<f64> = (0..=12u32)
        .map(|n| {
            let f = spectrum
                .iter()
                .filter(|&&(_, m)| m == n)
                .map(|&(f, _)| f)
                .fold(f64::INFINITY, f64::min);
            (2.0 * PI * f).powi(2)
        })
        .collect();
    let (mut cleared, mut refused) = (0, 0);
    for first in 0..=10u32 {
        for last in first + 2..=12u32 {
            let floor = lowest[first as usize..=last as usize]
                .iter()
                .fold(f64::INFINITY, |a, &b| a.min(b));
            // Below every lowest eigenvalue of the range, and just above the lowest.
            for shift in [0.5 * floor, 0.9 * floor, 1.001 * floor] {
                let (premise, _) = model.definite_above(first, shift).unwrap();
                if !premise {
                    continue;
                }
                let (all, _) = model.definite_through(first, last, shift).unwrap();
                let truly = floor > shift;
                assert!(!all || truly, "n = {first}..{last}, shift {shift:e}");
                if all {
                    cleared += 1;
                } else if !truly {
                    refused += 1;
                }
            }
        }
    }
    // 51 and 11 when written; the refusals come from n = 0, whose lowest mode lies above
    // harmonic 1's.
    assert!(cleared >= 40, "the bound cleared only {cleared} ranges");
    assert!(
        refused >= 5,
        "only {refused} ranges with a mode below the shift were tested"
    );
}

/// Solves the small disc with `modes` and checks the result against `expected` (dense
/// frequency and harmonic, ascending), each to the full tolerance; the highest
/// harmonic must be settled by the definiteness test alone, and no harmonic with a
/// frequency in `expected` may be.
fn assert_selection_is(modes: ModeSelection, expected: &[(f64, u32)]) {
    let options = coarse(0.03, 12, modes);
    let model = WheelModel::new(&small_disc(), &Material::steel(), &options).unwrap();
    let solution = model.solve().unwrap();
    let skipped = &solution.harmonics_without_modes;
    assert!(skipped.contains(&12), "{skipped:?}");
    assert!(
        expected.iter().all(|(_, n)| !skipped.contains(n)),
        "{skipped:?}"
    );
    assert_eq!(solution.modes.len(), expected.len());
    for (mode, (f, n)) in solution.modes.iter().zip(expected) {
        assert_eq!(
            mode.nodal_diameters, *n,
            "{} Hz vs dense {f} Hz",
            mode.frequency_hz
        );
        assert!(
            (mode.frequency_hz / f - 1.0).abs() < 1e-9,
            "n = {n}: {} vs dense {f}",
            mode.frequency_hz
        );
    }
}

#[test]
fn the_selected_modes_are_the_lowest_of_the_whole_dense_spectrum() {
    // The estimate-and-widen passes must find exactly the lowest 30 (pairs counted
    // twice) of all harmonics' dense spectra.
    let mut expected = Vec::new();
    let mut counted = 0;
    for (f, n) in small_disc_dense_spectrum() {
        if counted >= 30 {
            break;
        }
        counted += if n == 0 { 1 } else { 2 };
        expected.push((f, n));
    }
    assert_selection_is(ModeSelection::Lowest { count: 30 }, &expected);
}

#[test]
fn the_modes_below_a_limit_are_all_those_of_the_dense_spectrum() {
    // With a frequency limit the cut is known from the start: every harmonic may be
    // settled by the definiteness test, none that has a mode below the limit may be.
    let all = small_disc_dense_spectrum();
    let limit = 0.5 * (all[24].0 + all[25].0);
    let expected: Vec<(f64, u32)> = all.into_iter().filter(|(f, _)| *f < limit).collect();
    assert_selection_is(
        ModeSelection::Below {
            frequency_hz: limit,
        },
        &expected,
    );
}

/// Eq. 2.6 with every mode of harmonics 0..=3 equals the direct solution of
/// (K_n - omega^2 M_n) U = F summed over the harmonics (undamped, below the first
/// resonance), for the three contact directions and the ring responses.
#[test]
// The loops index several parallel arrays (direction, ring) at once.
#[allow(clippy::needless_range_loop)]
fn modal_receptance_equals_the_direct_harmonic_solution() {
    let mut options = coarse(0.03, 3, ModeSelection::Lowest { count: 1 });
    options.damping = ModalDamping {
        zero_diameters: 0.0,
        one_diameter: 0.0,
        more_diameters: 0.0,
    };
    // A small annular disc keeps the full eigen-decomposition cheap.
    let model = WheelModel::new(&small_disc(), &Material::steel(), &options).unwrap();
    assert!(model.dofs() < 600, "{}", model.dofs());
    // Every mode of each harmonic.
    let mut modes = Vec::new();
    for n in 0..=3 {
        let (harmonic, ..) = model.harmonic_modes(n, model.dofs()).unwrap();
        for (lambda, shape) in harmonic.eigenvalues.iter().zip(&harmonic.shapes) {
            modes.push(model.identify(n, *lambda, shape, 0));
        }
    }
    let frequency = 40.0;
    let modal = wheel_receptance(&modes, &[frequency]);
    let omega2 = (2.0 * PI * frequency).powi(2);
    let mut direct = [[0.0; 3]; 3];
    let mut rings = [[0.0; 3]; 6];
    // Section dof of each thesis direction: radial U_r, axial U_z, circumferential U_theta.
    let dof = [0, 2, 1];
    for n in 0..=3u32 {
        let c = crate::fe::axisymmetric::circumferential_factor(n);
        let nf = f64::from(n);
        let values: Vec<f64> = (0..model.mass.len())
            .map(|p| {
                c * (model.k_parts[0][p] + nf * model.k_parts[1][p] + nf * nf * model.k_parts[2][p])
                    - omega2 * c * model.mass[p]
            })
            .collect();
        let factor = model.pattern.factorize(&model.analysis, &values).unwrap();
        for k in 0..3 {
            let mut rhs = vec![0.0; model.dofs()];
            let probe = model.contact_probe;
            for (w, node) in probe.weights.iter().zip(probe.nodes) {
                if let Some(i) = model.free[3 * node + dof[k]] {
                    rhs[i] += w;
                }
            }
            factor.solve_in_place(&mut rhs);
            let at = |node: usize, d: usize| model.free[3 * node + d].map_or(0.0, |i| rhs[i]);
            for j in 0..3 {
                // For n >= 1 a circumferential force drives the sin family only.
                let coupled = n == 0 || (j == 2) == (k == 2);
                if coupled {
                    direct[j][k] += probe.value(|node| at(node, dof[j]));
                }
            }
            if n == 0 || k != 2 {
                for (r, ring) in model.ring_probes.iter().enumerate() {
                    rings[r][k] += ring.value(|node| at(node, 2));
                }
            }
        }
    }
    let scale = direct[0][0].abs().max(direct[1][1].abs());
    for j in 0..3 {
        for k in 0..3 {
            let ours = modal.point[0][j][k];
            assert!(ours.im.abs() < 1e-12 * scale);
            assert!(
                (ours.re - direct[j][k]).abs() < 1e-6 * scale,
                "H[{j}][{k}]: modal {} vs direct {}",
                ours.re,
                direct[j][k]
            );
        }
    }
    for r in 0..6 {
        for k in 0..3 {
            let ours = modal.rings[0][r][k].re;
            assert!(
                (ours - rings[r][k]).abs() < 1e-6 * scale,
                "ring {r}, force {k}: modal {ours} vs direct {}",
                rings[r][k]
            );
        }
    }
}

#[test]
fn an_unclamped_wheel_has_six_rigid_body_modes() {
    let mut options = coarse(0.02, 3, ModeSelection::Lowest { count: 10 });
    options.clamp_bore = false;
    let model = WheelModel::new(&reference_section(), &Material::steel(), &options).unwrap();
    let solution = model.solve().unwrap();
    // n = 0: axial translation and spin; n = 1: lateral translation and rocking, twice.
    let rigid: Vec<&Mode> = solution
        .modes
        .iter()
        .filter(|m| m.frequency_hz < 1.0)
        .collect();
    let count: usize = rigid.iter().map(|m| m.multiplicity).sum();
    assert_eq!(
        count,
        6,
        "{:?}",
        solution
            .modes
            .iter()
            .map(|m| m.frequency_hz)
            .collect::<Vec<_>>()
    );
    for m in &rigid {
        assert!(m.frequency_hz < 1e-2, "{} Hz", m.frequency_hz);
    }
    let first_elastic = solution
        .modes
        .iter()
        .find(|m| m.frequency_hz >= 1.0)
        .unwrap();
    assert!(first_elastic.frequency_hz > 50.0);
}

#[test]
fn mesh_area_and_mass_match_the_section() {
    let section = reference_section();
    let options = ModalOptions {
        clamp_bore: false,
        ..ModalOptions::default()
    };
    let model = WheelModel::new(&section, &Material::steel(), &options).unwrap();
    let area = section.outline.properties().area;
    assert!((model.mesh.area() / area - 1.0).abs() < 1e-5);
    // Mass: u^T M u for a unit axial translation (n = 0 has the factor 2 pi).
    let mut u = vec![0.0; model.dofs()];
    for node in 0..model.mesh.nodes.len() {
        u[model.free[3 * node + 2].unwrap()] = 1.0;
    }
    let mut mu = vec![0.0; u.len()];
    model.pattern.multiply(&model.mass, &u, &mut mu);
    let mass = 2.0 * PI * u.iter().zip(&mu).map(|(a, b)| a * b).sum::<f64>();
    let pappus = section.volume() * 7850.0;
    assert!((mass / pappus - 1.0).abs() < 1e-5, "{mass} vs {pappus}");
}

#[test]
fn reference_wheel_modes_are_identified() {
    let model = WheelModel::new(
        &reference_section(),
        &Material::steel(),
        &ModalOptions::default(),
    )
    .unwrap();
    let solution = model.solve().unwrap();
    // 48 modes, or 49 when the 48th is the first of a pair (pairs are kept whole).
    let count: usize = solution.modes.iter().map(|m| m.multiplicity).sum();
    assert!(count == 48 || count == 49, "{count}");
    // Harmonics 8..12 have nothing below the cut: one definiteness test for n = 8 and
    // one tangent bound for 9..12, besides the eight harmonics with modes.
    assert_eq!(solution.harmonics_without_modes, vec![8, 9, 10, 11, 12]);
    assert_eq!(solution.factorizations, 10);
    assert!(
        solution
            .modes
            .windows(2)
            .all(|w| w[0].frequency_hz <= w[1].frequency_hz)
    );
    // The (n, 0) axial family, the modes that dominate rolling noise (2.3.1), for
    // n = 2..6, each with zero nodal circles, mostly axial tyre motion.
    for n in 2..=6 {
        let family: Vec<&Mode> = solution
            .modes
            .iter()
            .filter(|m| m.nodal_diameters == n && m.class == ModeClass::Axial)
            .collect();
        assert!(!family.is_empty(), "no axial mode with n = {n}");
        assert_eq!(family[0].nodal_circles, 0, "n = {n}");
    }
    // Frequencies of the (n, 0) axial family grow with n.
    let lowest = |n: u32| {
        solution
            .modes
            .iter()
            .find(|m| m.nodal_diameters == n && m.class == ModeClass::Axial)
            .unwrap()
            .frequency_hz
    };
    assert!((2..6).all(|n| lowest(n) < lowest(n + 1)));
    // Damping by Eq. 3.19.
    for m in &solution.modes {
        let expected = match m.nodal_diameters {
            0 => 1e-3,
            1 => 1e-2,
            _ => 1e-4,
        };
        assert_eq!(m.damping_ratio, expected);
    }
}

/// Item 6a: the first 20 modes (pairs counted twice) converge with the element size;
/// the table is printed for `docs/validation.md` (run with `--nocapture`).
#[test]
fn first_twenty_frequencies_converge_with_element_size() {
    let section = reference_section();
    let sizes = [0.014, 0.010, 0.007, 0.005, 0.0035];
    let mut table: Vec<Vec<(u32, f64)>> = Vec::new();
    for &h in &sizes {
        let options = coarse(h, 12, ModeSelection::Lowest { count: 20 });
        let model = WheelModel::new(&section, &Material::steel(), &options).unwrap();
        let solution = model.solve().unwrap();
        eprintln!(
            "h = {h}: {} elements, {} dofs",
            model.mesh.elements.len(),
            model.dofs()
        );
        table.push(
            solution
                .modes
                .iter()
                .map(|m| (m.nodal_diameters, m.frequency_hz))
                .collect(),
        );
    }
    let finest = table.last().unwrap().clone();
    eprintln!("| mode | n | h = 14 mm | 10 mm | 7 mm | 5 mm | 3.5 mm | 7 mm vs 3.5 mm |");
    for (i, &(n, f_fine)) in finest.iter().enumerate() {
        let row: Vec<String> = table.iter().map(|t| format!("{:.2}", t[i].1)).collect();
        eprintln!(
            "| {} | {n} | {} | {:+.3} % |",
            i + 1,
            row.join(" | "),
            100.0 * (table[2][i].1 / f_fine - 1.0)
        );
        for (k, t) in table.iter().enumerate() {
            assert_eq!(t[i].0, n, "mode order differs at h = {}", sizes[k]);
        }
        // Conforming elements converge from above; the 7 mm default is within 0.05 %
        // and 5 mm within 0.02 % of the 3.5 mm result (measured: 0.006 % and 0.002 %).
        assert!(table[2][i].1 >= f_fine * (1.0 - 1e-7));
        assert!(table[2][i].1 / f_fine - 1.0 < 5e-4, "mode {}", i + 1);
        assert!(table[3][i].1 / f_fine - 1.0 < 2e-4, "mode {}", i + 1);
    }
}

/// Item 6b through the whole pipeline (mesh, sparse solver, identification): a thin
/// annular plate, b/a = 0.5, clamped inside and free outside, against Blevins's
/// frequency parameters (reference CSV in `core/data`), within 1 %; each lowest mode
/// of n = 0..3 is found with zero nodal circles and axial motion.
#[test]
fn clamped_free_annular_plate_matches_blevins() {
    let (a, b, thickness) = (0.5, 0.25, 0.01);
    let outline = crate::geometry::Outline::from_corners(&[
        (0.0, b, 0.0),
        (thickness, b, 0.0),
        (thickness, a, 0.0),
        (0.0, a, 0.0),
    ])
    .unwrap();
    let plate = WheelSection {
        outline,
        bore_radius: b,
        hub_radius: 0.26,
        wheel_radius: a,
        inner_tyre_radius: 0.45,
        tyre_width: thickness,
        web_width: thickness,
        ring_radii: [0.26, 0.3, 0.34, 0.38, 0.42, 0.45, 0.5],
        contact_point: (0.5 * thickness, a),
    };
    let options = coarse(
        thickness,
        3,
        ModeSelection::Below {
            frequency_hz: 250.0,
        },
    );
    let material = Material::steel();
    let model = WheelModel::new(&plate, &material, &options).unwrap();
    let solution = model.solve().unwrap();
    let d = material.youngs_modulus * thickness.powi(3)
        / (12.0 * (1.0 - material.poisson_ratio.powi(2)));
    let to_hz =
        |lambda2: f64| lambda2 / (a * a) * (d / (material.density * thickness)).sqrt() / (2.0 * PI);
    let table = include_str!("../../../data/annular_plate_clamped_free.csv");
    let mut checked = 0;
    for line in table
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("b_over_a"))
    {
        let fields: Vec<&str> = line.split(',').collect();
        let (ratio, n, circles, lambda2): (f64, u32, usize, f64) = (
            fields[0].parse().unwrap(),
            fields[1].parse().unwrap(),
            fields[2].parse().unwrap(),
            fields[3].parse().unwrap(),
        );
        if (ratio - 0.5).abs() > 1e-9 || circles != 0 || n > 3 {
            continue;
        }
        let exact = to_hz(lambda2);
        let mode = solution
            .modes
            .iter()
            .find(|m| m.nodal_diameters == n)
            .unwrap();
        let error = mode.frequency_hz / exact - 1.0;
        eprintln!(
            "| {n} | {lambda2} | {exact:.3} | {:.3} | {:+.3} % |",
            mode.frequency_hz,
            100.0 * error
        );
        assert!(
            error.abs() < 0.01,
            "n = {n}: {} vs {exact}",
            mode.frequency_hz
        );
        assert_eq!(mode.nodal_circles, 0, "n = {n}");
        assert_eq!(mode.class, ModeClass::Axial, "n = {n}");
        checked += 1;
    }
    assert_eq!(checked, 4);
}
