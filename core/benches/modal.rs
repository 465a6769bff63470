//! Benchmark of the per-candidate modal analysis: the reference wheel (Table 3.2) at the
//! default options (8-node quadrilaterals, h = 7 mm, n = 0..12, lowest 48 modes), by
//! stage, beside the same in 6-node triangles, then both at 10 mm and 14 mm (the studies'
//! setting). Run with `cargo bench -p quietwheel-core --bench modal`. Two fixed kernels
//! before and after (a memory-bound triad and a latency-bound multiply-add chain) record
//! how fast the machine was at the time, since a shared machine drifts.

use quietwheel_core::fe::material::Material;
use quietwheel_core::mesh::ElementShape;
use quietwheel_core::wheel::modal::{ModalOptions, StageTimings, WheelModel};
use quietwheel_core::wheel::{WheelGenes, WheelSection, WheelTemplate};
use std::time::Instant;

const RUNS: usize = 7;

/// Median of `RUNS` analyses at element size `h`, printed by stage with the model's size.
fn report(section: &WheelSection, h: f64, element_shape: ElementShape) {
    let options = ModalOptions {
        max_element_size: h,
        element_shape,
        ..ModalOptions::default()
    };
    let mut samples: Vec<(f64, StageTimings, usize, usize)> = Vec::new();
    let mut size = (0, 0, 0, 0, 0);
    for _ in 0..RUNS {
        let start = Instant::now();
        let model = WheelModel::new(section, &Material::steel(), &options).expect("model");
        let solution = model.solve().expect("modes");
        let total = start.elapsed().as_secs_f64() * 1e3;
        size = (
            model.mesh().elements.len(),
            model.mesh().nodes.len(),
            model.dofs(),
            model.nonzeros(),
            model.factor_nonzeros(),
        );
        samples.push((
            total,
            solution.timings,
            solution.solves,
            solution.factorizations,
        ));
    }
    samples.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (total, t, solves, factorizations) = samples[RUNS / 2];
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    println!(
        "reference wheel, {element_shape:?} elements, h = {} mm: {} elements, {} nodes, {} free dofs, {} entries in K (lower), {} in L",
        h * 1e3,
        size.0,
        size.1,
        size.2,
        size.3,
        size.4
    );
    println!(
        "  median of {RUNS}: total {total:.1} ms (fastest {:.1}, slowest {:.1}) = mesh {:.1} + assembly {:.1} + factorization {:.1} + eigen-solve {:.1} + identification {:.1} ms; {factorizations} factorizations, {solves} shifted solves",
        samples[0].0,
        samples[RUNS - 1].0,
        ms(t.mesh),
        ms(t.assembly),
        ms(t.factorization),
        ms(t.eigensolve),
        ms(t.identification)
    );
}

/// The state of the machine: best of 10 triads `c = a + 1.5 b` over three 16 MiB
/// vectors [GB/s] and best of 5 chains of 2e7 dependent multiply-adds [ms].
fn machine_state(when: &str) {
    let n = 2 << 20;
    let (a, b, mut c) = (vec![1.0f64; n], vec![2.0f64; n], vec![0.0f64; n]);
    let mut triad = f64::INFINITY;
    for _ in 0..10 {
        let start = Instant::now();
        for ((ci, ai), bi) in c.iter_mut().zip(&a).zip(&b) {
            *ci = ai + 1.5 * bi;
        }
        std::hint::black_box(&c);
        triad = triad.min(start.elapsed().as_secs_f64());
    }
    let mut chain = f64::INFINITY;
    for _ in 0..5 {
        let start = Instant::now();
        let mut x = std::hint::black_box(1.0f64);
        for _ in 0..20_000_000 {
            x = x * 0.999_999_9 + 1e-9;
        }
        std::hint::black_box(x);
        chain = chain.min(start.elapsed().as_secs_f64());
    }
    println!(
        "machine {when}: triad {:.1} GB/s, multiply-add chain {:.1} ms",
        3.0 * 8.0 * n as f64 / triad / 1e9,
        chain * 1e3
    );
}

fn main() {
    machine_state("before");
    let section = WheelTemplate::default()
        .build(&WheelGenes::REFERENCE)
        .expect("reference wheel");
    report(&section, 0.007, ElementShape::Quadrilateral);
    report(&section, 0.007, ElementShape::Triangle);
    // One harmonic in isolation: the cost of one factorization and of one solve.
    let model =
        WheelModel::new(&section, &Material::steel(), &ModalOptions::default()).expect("model");
    let mut factor = Vec::new();
    let mut eigen = Vec::new();
    for _ in 0..RUNS {
        let (_, f, e, steps) = model.harmonic_modes(2, 4).expect("harmonic 2");
        factor.push(f.as_secs_f64() * 1e3);
        eigen.push(e.as_secs_f64() * 1e3 / steps as f64);
    }
    factor.sort_by(f64::total_cmp);
    eigen.sort_by(f64::total_cmp);
    println!(
        "  harmonic 2, 4 modes: numeric factorization {:.2} ms, {:.3} ms per Lanczos step (median of {RUNS})",
        factor[RUNS / 2],
        eigen[RUNS / 2]
    );
    for h in [0.010, 0.014] {
        report(&section, h, ElementShape::Quadrilateral);
        report(&section, h, ElementShape::Triangle);
    }
    machine_state("after");
}
