//! Benchmark of the per-candidate modal analysis: the reference wheel (Table 3.2) at the
//! default options (h = 7 mm, n = 0..12, lowest 48 modes), by stage. Run with
//! `cargo bench -p quietwheel-core --bench modal`.

use quietwheel_core::axisymmetric::Material;
use quietwheel_core::wheel::modal::{ModalOptions, StageTimings, WheelModel};
use quietwheel_core::wheel::{WheelGenes, WheelTemplate};
use std::time::Instant;

fn main() {
    let section = WheelTemplate::default()
        .build(&WheelGenes::REFERENCE)
        .expect("reference wheel");
    let options = ModalOptions::default();
    let runs = 7;
    let mut samples: Vec<(f64, StageTimings, usize)> = Vec::new();
    let mut size = (0, 0, 0, 0);
    for _ in 0..runs {
        let start = Instant::now();
        let model = WheelModel::new(&section, &Material::steel(), &options).expect("model");
        let solution = model.solve().expect("modes");
        let total = start.elapsed().as_secs_f64() * 1e3;
        size = (
            model.mesh.elements.len(),
            model.dofs(),
            model.nonzeros(),
            model.factor_nonzeros(),
        );
        samples.push((total, solution.timings, solution.solves));
    }
    samples.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (total, t, solves) = samples[runs / 2];
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    println!(
        "reference wheel, h = 7 mm: {} elements, {} free dofs, {} entries in K (lower), {} in L",
        size.0, size.1, size.2, size.3
    );
    println!(
        "median of {runs}: total {total:.1} ms = mesh {:.1} + assembly {:.1} + factorization {:.1} + eigen-solve {:.1} + identification {:.1} ms; {solves} shifted solves",
        ms(t.mesh),
        ms(t.assembly),
        ms(t.factorization),
        ms(t.eigensolve),
        ms(t.identification)
    );
    // One harmonic in isolation: the cost of one factorization and of one solve.
    let model = WheelModel::new(&section, &Material::steel(), &options).expect("model");
    let mut factor = Vec::new();
    let mut eigen = Vec::new();
    for _ in 0..runs {
        let (_, f, e, steps) = model.harmonic_modes(2, 4).expect("harmonic 2");
        factor.push(ms(f));
        eigen.push(ms(e) / steps as f64);
    }
    factor.sort_by(f64::total_cmp);
    eigen.sort_by(f64::total_cmp);
    println!(
        "harmonic 2, 4 modes: numeric factorization {:.2} ms, {:.3} ms per Lanczos step (median of {runs})",
        factor[runs / 2],
        eigen[runs / 2]
    );
    // Coarser meshes (the convergence study in docs/validation.md: within 0.05 % at 14 mm).
    for h in [0.010, 0.014] {
        let options = ModalOptions {
            max_element_size: h,
            ..ModalOptions::default()
        };
        let mut totals: Vec<f64> = (0..runs)
            .map(|_| {
                let start = Instant::now();
                let model = WheelModel::new(&section, &Material::steel(), &options).expect("model");
                model.solve().expect("modes");
                start.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        totals.sort_by(f64::total_cmp);
        println!(
            "h = {} mm: total {:.1} ms (median of {runs})",
            h * 1e3,
            totals[runs / 2]
        );
    }
}
