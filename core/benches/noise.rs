//! Benchmark of the per-candidate rolling-noise stage (thesis 2.3.3, 2.6.1, 3.7.1): the
//! contact, the coupled response on the 4951-line grid (50-5000 Hz at 1 Hz), the modal
//! velocities and radiation, band levels and L_A,W, for the reference wheel's modes; the
//! track table and roughness lines are built once, as the evaluator does. Run with
//! `cargo bench -p quietwheel-core --bench noise`.

use quietwheel_core::acoustics::roughness::RoughnessSpectrum;
use quietwheel_core::acoustics::track_noise::{Air, track_radiation};
use quietwheel_core::acoustics::wheel_noise::{RollingConfig, RollingSetup, wheel_noise};
use quietwheel_core::fe::material::Material;
use quietwheel_core::track::{TimoshenkoTrack, TrackConfig};
use quietwheel_core::wheel::modal::{ModalOptions, WheelModel};
use quietwheel_core::wheel::{WheelGenes, WheelTemplate};
use std::time::Instant;

fn main() {
    let section = WheelTemplate::default()
        .build(&WheelGenes::REFERENCE)
        .expect("reference wheel");
    let model =
        WheelModel::new(&section, &Material::steel(), &ModalOptions::default()).expect("model");
    let modes = model.solve().expect("modes").modes;
    let grid: Vec<f64> = (50..=5000).map(f64::from).collect();
    let start = Instant::now();
    let table = TimoshenkoTrack::new(&TrackConfig::default())
        .expect("track")
        .tabulate(&grid)
        .expect("grid within the validity limit");
    let rolling = RollingConfig::default();
    let air = Air {
        density: rolling.air_density,
        sound_speed: rolling.sound_speed,
    };
    let radiation = track_radiation(&TrackConfig::default(), air, &grid).expect("radiation");
    let setup = RollingSetup::new(
        rolling,
        std::sync::Arc::new(table),
        radiation,
        0.3,
        &RoughnessSpectrum::cnossos_cast_iron_wheel(),
        &RoughnessSpectrum::iso3095_rail_limit(),
        &Material::steel(),
    );
    let once = start.elapsed().as_secs_f64() * 1e3;
    let runs = 15;
    let mut times = Vec::with_capacity(runs);
    let mut law = 0.0;
    for _ in 0..runs {
        let start = Instant::now();
        law = wheel_noise(&setup, &section, &modes).law;
        times.push(start.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "wheel rolling noise, {} modes, {} lines: {:.1} ms per candidate (median of {runs}; min {:.1}, max {:.1}); per-track setup {:.1} ms once; L_A,W {law:.2} dB(A)",
        modes.len(),
        grid.len(),
        times[runs / 2],
        times[0],
        times[runs - 1],
        once
    );
}
