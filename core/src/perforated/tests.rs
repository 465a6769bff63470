use super::base::{BaseWeb, BaseWheel};
use super::scheme::PerforationScheme;
use super::*;
use crate::wheel::modal::{ModalOptions, ModeSelection, WheelModel};
use mesh::SolidMeshOptions;

/// Every mode of the axisymmetric model below `max_frequency`, a pair twice, ascending [Hz].
pub(crate) fn axisymmetric_frequencies(base: &BaseWheel, h: f64, max_frequency: f64) -> Vec<f64> {
    let options = ModalOptions {
        max_element_size: h,
        max_harmonic: 40,
        modes: ModeSelection::Below {
            frequency_hz: max_frequency,
        },
        ..ModalOptions::default()
    };
    let model = WheelModel::new(&base.section, &Material::steel(), &options).unwrap();
    let solution = model.solve().unwrap();
    let mut f: Vec<f64> = solution
        .modes
        .iter()
        .flat_map(|m| std::iter::repeat_n(m.frequency_hz, m.multiplicity))
        .collect();
    f.sort_by(f64::total_cmp);
    f
}

#[test]
fn the_unperforated_wheel_in_3d_matches_the_axisymmetric_model() {
    // Every mode below 6 kHz of the straight-web base wheel, the 3D model at its default
    // mesh against the axisymmetric model at h = 5 mm (converged to about 0.01 %): within
    // 0.3 %, the 3D model the stiffer discretisation.
    let base = BaseWheel::template(BaseWeb::Straight).unwrap();
    let modes = PerforatedModes::compute(
        &base,
        &PerforationScheme::none(),
        &Material::steel(),
        &PerforatedModalOptions::default(),
    )
    .unwrap();
    let solid = modes.solution.wheel_frequencies();
    let axisymmetric = axisymmetric_frequencies(&base, 0.005, 6000.0);
    assert_eq!(solid.len(), axisymmetric.len());
    assert!(solid.len() >= 100, "{}", solid.len());
    let mut worst: f64 = 0.0;
    for (a, b) in solid.iter().zip(&axisymmetric) {
        let error = a / b - 1.0;
        assert!(
            error > -1e-4 && error < 3e-3,
            "3D {a} Hz, axisymmetric {b} Hz"
        );
        worst = worst.max(error);
    }
    assert!(
        worst > 1e-4,
        "a 3D model at this mesh cannot agree better: {worst}"
    );
}

#[test]
fn nodal_circles_and_classes_match_the_axisymmetric_identification() {
    // The unperforated curved-web wheel (axial-radial coupling), 8 sectors: each harmonic's
    // modes in frequency order against the axisymmetric model's of the same harmonic. The
    // class agrees for every mode; the nodal circles for every axial mode the sector side
    // measures (below 3 kHz: seven with none, one with one).
    let base = BaseWheel::template(BaseWeb::Curved).unwrap();
    let max_frequency = 3000.0;
    let options = PerforatedModalOptions {
        mesh: SolidMeshOptions {
            section_element_size: 0.025,
            hub_element_size: 0.025,
            web_element_size: 0.05,
            circumferential_element_size: 0.05,
            web_layers: 2,
            ..SolidMeshOptions::default()
        },
        max_frequency,
        ..PerforatedModalOptions::default()
    };
    let solid = PerforatedModes::compute(
        &base,
        &PerforationScheme::none(),
        &Material::steel(),
        &options,
    )
    .unwrap();
    let axisymmetric = WheelModel::new(
        &base.section,
        &Material::steel(),
        &ModalOptions {
            max_element_size: 0.01,
            max_harmonic: 20,
            modes: ModeSelection::Below {
                frequency_hz: max_frequency,
            },
            ..ModalOptions::default()
        },
    )
    .unwrap()
    .solve()
    .unwrap();
    let mut measured = [0usize; 2];
    for n in 0..=20 {
        // n = g / 2 (and n = g) come as two real modes, equal up to the mesh's asymmetry
        // within the sector (about 2e-4): one is kept.
        let mut ours: Vec<&PerforatedMode> = Vec::new();
        for m in solid.modes.iter().filter(|m| m.harmonic == n) {
            if ours
                .last()
                .is_none_or(|l| (m.frequency_hz / l.frequency_hz - 1.0).abs() > 1e-3)
            {
                ours.push(m);
            }
        }
        let theirs: Vec<_> = axisymmetric
            .modes
            .iter()
            .filter(|m| m.nodal_diameters == n)
            .collect();
        for (a, b) in ours.iter().zip(&theirs) {
            // The coarse 3D mesh is within 1.5 % (it is the same mode).
            assert!(
                (a.frequency_hz / b.frequency_hz - 1.0).abs() < 0.015,
                "n = {n}: {} vs {} Hz",
                a.frequency_hz,
                b.frequency_hz
            );
            assert_eq!(a.class, b.class, "n = {n}, {} Hz", a.frequency_hz);
            if let (Some(circles), ModeClass::Axial) = (a.nodal_circles, b.class) {
                assert_eq!(
                    circles as usize, b.nodal_circles,
                    "n = {n}, {} Hz",
                    a.frequency_hz
                );
                if b.nodal_circles < 2 {
                    measured[b.nodal_circles] += 1;
                }
            }
        }
    }
    assert!(measured[0] >= 6 && measured[1] >= 1, "{measured:?}");
}

/// A coarse mesh and a low limit: the structural checks below need no converged modes.
pub(crate) fn coarse_options(max_frequency: f64, cyclic_symmetry: bool) -> PerforatedModalOptions {
    PerforatedModalOptions {
        mesh: SolidMeshOptions {
            section_element_size: 0.03,
            hub_element_size: 0.03,
            web_element_size: 0.06,
            hole_element_size: 0.02,
            circumferential_element_size: 0.06,
            web_layers: 1,
            ..SolidMeshOptions::default()
        },
        max_frequency,
        cyclic_symmetry,
        ..PerforatedModalOptions::default()
    }
}

#[test]
fn the_sector_model_gives_the_full_wheel_frequencies() {
    let base = BaseWheel::template(BaseWeb::Curved).unwrap();
    let scheme = PerforationScheme::with_default_phases(&[(4, 0.3, 0.04)]);
    let material = Material::steel();
    let sector =
        PerforatedModes::compute(&base, &scheme, &material, &coarse_options(1500.0, true)).unwrap();
    assert_eq!(sector.sector.sectors, 4);
    // The full wheel from the same sector mesh, turned four times: the reference path.
    let (full_mesh, _) = sector.sector.full_wheel(base.section.bore_radius);
    let full = modal::cyclic_modes(&full_mesh, &material, 1500.0).unwrap();
    let (a, b) = (
        sector.solution.wheel_frequencies(),
        full.wheel_frequencies(),
    );
    assert!(a.len() >= 12, "{} modes", a.len());
    assert_eq!(a.len(), b.len(), "{a:?}\n{b:?}");
    for (x, y) in a.iter().zip(&b) {
        assert!(
            (x / y - 1.0).abs() < 1e-6,
            "sector {x} Hz, full wheel {y} Hz"
        );
    }
}

#[test]
fn holes_in_one_layer_split_only_the_harmonics_with_2n_a_multiple_of_n() {
    // N = 4: n = 1, 3, 5 stay degenerate pairs, n = 0 is single, n = 2, 4, 6 split into
    // two modes of different frequencies. Checked on the whole wheel (no symmetry used in
    // the solve; the mesh is the sector's turned four times, exactly symmetric).
    let base = BaseWheel::template(BaseWeb::Straight).unwrap();
    let scheme = PerforationScheme::with_default_phases(&[(4, 0.3, 0.04)]);
    let options = coarse_options(1500.0, true);
    let sector = mesh::sector_mesh(&base, &scheme, 4, &options.mesh).unwrap();
    let (full, _) = sector.full_wheel(base.section.bore_radius);
    let solution = modal::cyclic_modes(&full, &Material::steel(), 1500.0).unwrap();
    let harmonic = &solution.harmonics[0];
    let f: Vec<f64> = harmonic
        .eigenvalues
        .iter()
        .map(|l| l.sqrt() / std::f64::consts::TAU)
        .collect();
    let mut checked = [0usize; 2];
    for i in 0..f.len() {
        let n = identify::identify(&full, harmonic, i, &[]).harmonic;
        let close = |j: usize| j < f.len() && (f[j] / f[i] - 1.0).abs() < 1e-6;
        let twin = (i > 0 && close(i - 1)) || close(i + 1);
        if n == 0 {
            assert!(!twin, "n = 0 at {} Hz is not single", f[i]);
        } else if !(2 * n).is_multiple_of(4) {
            assert!(twin, "n = {n} at {} Hz has no twin", f[i]);
            checked[0] += 1;
        } else {
            assert!(!twin, "n = {n} at {} Hz did not split", f[i]);
            checked[1] += 1;
        }
    }
    assert!(checked[0] >= 4 && checked[1] >= 4, "{checked:?}");
}

#[test]
fn volume_is_the_sections_minus_the_holes() {
    // Exact volume: Pappus for the section, minus each hole's web thickness integrated
    // over its disc (Gauss-Legendre in radius and angle, converged to 1e-12).
    for web in [BaseWeb::Straight, BaseWeb::Curved] {
        let base = BaseWheel::template(web).unwrap();
        let scheme = PerforationScheme::with_default_phases(&[(6, 0.26, 0.03), (8, 0.38, 0.025)]);
        let sector = mesh::sector_mesh(&base, &scheme, 2, &SolidMeshOptions::default()).unwrap();
        let meshed = sector.mesh.volume() * 2.0;
        let mut holes = 0.0;
        let (nodes, weights) = gauss_legendre(40);
        for hole in scheme.holes() {
            for (&u, &wu) in nodes.iter().zip(&weights) {
                let rho = 0.5 * hole.radius * (u + 1.0);
                for (&v, &wv) in nodes.iter().zip(&weights) {
                    let phi = std::f64::consts::PI * (v + 1.0);
                    let (x, y) = (
                        hole.centre.0 + rho * phi.cos(),
                        hole.centre.1 + rho * phi.sin(),
                    );
                    let (front, back) = base.web_faces(x.hypot(y));
                    holes +=
                        (back - front) * rho * wu * wv * 0.5 * hole.radius * std::f64::consts::PI;
                }
            }
        }
        let exact = base.volume() - holes;
        assert!(
            (meshed / exact - 1.0).abs() < 1e-3,
            "{web:?}: {meshed} vs {exact}"
        );
        assert!(sector.min_jacobian_ratio > 0.2);
    }
}

/// Gauss-Legendre nodes and weights on [-1, 1] (Newton on the Legendre recurrence).
fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut nodes = Vec::with_capacity(n);
    let mut weights = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-15 {
                let w = 2.0 / ((1.0 - x * x) * dp * dp);
                nodes.push(x);
                weights.push(w);
                break;
            }
        }
    }
    (nodes, weights)
}
