//! Benchmark of the perforated wheel's 3D modal analysis (thesis 3.3.1, 4.3: every mode
//! below 6 kHz, bore clamped) at the default mesh: the unperforated straight-web base
//! wheel (8 sectors), the thesis's straight-web best one-layer scheme (6 holes, 6
//! sectors) and a two-layer scheme whose hole counts share no factor (7 and 9 holes: the
//! whole wheel, no cyclic symmetry), by stage, with the problem sizes and the peak
//! resident memory of the process; then, for each design, the time-domain response and
//! sound power under the study's contact force (built once first, and timed apart). Run
//! with `cargo bench -p quietwheel-core --bench perforated`.

use quietwheel_core::acoustics::contact_force::{ContactForce, ContactForceConfig, contact_force};
use quietwheel_core::acoustics::perforated_noise::{PerforatedNoiseOptions, perforated_noise};
use quietwheel_core::fe::material::Material;
use quietwheel_core::perforated::base::{BaseWeb, BaseWheel};
use quietwheel_core::perforated::scheme::PerforationScheme;
use quietwheel_core::perforated::{PerforatedModalOptions, PerforatedModes};
use std::time::{Duration, Instant};

/// Peak resident set size of this process so far [MiB] (Linux `VmHWM`).
fn peak_memory_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// Median of `runs` analyses of `scheme`, printed by stage.
fn report(name: &str, scheme: &str, runs: usize, force: &ContactForce) {
    let base = BaseWheel::template(BaseWeb::Straight).expect("base wheel");
    let scheme = PerforationScheme::parse(scheme).expect("scheme");
    let options = PerforatedModalOptions::default();
    let mut samples: Vec<(Duration, PerforatedModes)> = (0..runs)
        .map(|_| {
            let start = Instant::now();
            let modes = PerforatedModes::compute(&base, &scheme, &Material::steel(), &options)
                .expect("modes");
            (start.elapsed(), modes)
        })
        .collect();
    samples.sort_by_key(|s| s.0);
    let (total, modes) = &samples[runs / 2];
    let t = modes.solution.timings;
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    let count: usize = modes.modes.iter().map(|m| if m.pair { 2 } else { 1 }).sum();
    println!(
        "{name}: {} sectors, {} wedges and {} nodes per sector, {} unknowns in the largest harmonic, {count} modes below {} Hz",
        modes.sector.sectors,
        modes.sector.mesh.elements.len(),
        modes.sector.mesh.nodes.len(),
        modes.solution.largest_problem,
        options.max_frequency
    );
    println!(
        "  median of {runs}: total {:.0} ms (fastest {:.0}, slowest {:.0}) = mesh {:.0} + element matrices {:.0} + assembly {:.0} + factorization {:.0} + Lanczos {:.0} ms; peak memory {:.0} MiB",
        ms(*total),
        ms(samples[0].0),
        ms(samples[runs - 1].0),
        ms(modes.mesh_time),
        ms(t.element_matrices),
        ms(t.assembly),
        ms(t.factorization),
        ms(t.lanczos),
        peak_memory_mib().unwrap_or(f64::NAN)
    );
    let options = PerforatedNoiseOptions::default();
    let mut noise_times: Vec<Duration> = (0..3)
        .map(|_| {
            let start = Instant::now();
            perforated_noise(modes, &base, force, &options).expect("sound power");
            start.elapsed()
        })
        .collect();
    noise_times.sort();
    println!(
        "  response and sound power ({} samples): median of 3 {:.0} ms; peak memory {:.0} MiB",
        force.samples.len(),
        ms(noise_times[1]),
        peak_memory_mib().unwrap_or(f64::NAN)
    );
}

fn main() {
    let base = BaseWheel::template(BaseWeb::Straight).expect("base wheel");
    let start = Instant::now();
    let force = contact_force(
        &ContactForceConfig::default(),
        &base.section,
        &Material::steel(),
    )
    .expect("contact force");
    println!(
        "contact force (once per study: deformable track on {} lines, base wheel modes): {:.1} s",
        force.frequencies_hz.len(),
        start.elapsed().as_secs_f64()
    );
    report("unperforated straight web", "none", 3, &force);
    report("straight web, 6 holes", "6:0.26039:0.03031", 3, &force);
    report(
        "straight web, 7 + 9 holes",
        "7:0.25:0.03+9:0.37:0.03",
        1,
        &force,
    );
}
