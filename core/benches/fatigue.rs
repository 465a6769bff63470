//! Benchmark of the per-candidate fatigue check (EN 13979-1, thesis 3.4): the reference
//! wheel at h = 7 mm, three load cases, harmonics 0..8, 72 angles; reusing the modal
//! analysis's factorizations (as the evaluation pipeline does) and on its own. Run with
//! `cargo bench -p quietwheel-core --bench fatigue`.

use quietwheel_core::fe::material::Material;
use quietwheel_core::wheel::fatigue::{FatigueConfig, fatigue_check};
use quietwheel_core::wheel::modal::{ModalOptions, WheelModel};
use quietwheel_core::wheel::{WheelGenes, WheelTemplate};
use std::time::Instant;

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

fn main() {
    let section = WheelTemplate::default()
        .build(&WheelGenes::REFERENCE)
        .expect("reference wheel");
    let config = FatigueConfig::default();
    let runs = 7;
    let mut shared = Vec::new();
    let mut alone = Vec::new();
    let mut margin = 0.0;
    for _ in 0..runs {
        let model =
            WheelModel::new(&section, &Material::steel(), &ModalOptions::default()).expect("model");
        let (_, mut factors) = model.solve_keeping_factors().expect("modes");
        let start = Instant::now();
        let result = fatigue_check(&model, &mut factors, &config).expect("fatigue");
        shared.push(start.elapsed().as_secs_f64() * 1e3);
        margin = result.margin;
        let mut own = model.no_factorizations();
        let start = Instant::now();
        fatigue_check(&model, &mut own, &config).expect("fatigue");
        alone.push(start.elapsed().as_secs_f64() * 1e3);
    }
    println!(
        "fatigue check, reference wheel, h = 7 mm, n = 0..{}, {} angles: {:.1} ms after the modal analysis (its factorizations reused), {:.1} ms on its own (median of {runs}); margin {margin:.3}",
        config.max_harmonic,
        config.angles,
        median(shared),
        median(alone)
    );
}
