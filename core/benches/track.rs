//! Benchmark of the per-track work over 50-5000 Hz at 1 Hz (4951 frequencies): the
//! Timoshenko receptances and waves, vertical and lateral; and the deformable cross-section
//! model of UIC54 (10 mm mesh) by stage: mesh and matrices, reduced basis, and the waves
//! and receptances of every line; then one `track_section` design's track work on the
//! modified profile (slice, basis, waves on 6 points per band, radiation forms), the cost
//! that the 2 s per design goal is about. Run with
//! `cargo bench -p quietwheel-core --bench track` (`-- design` for the last stage only).

use quietwheel_core::acoustics::track_noise::{Air, compute_radiation};
use quietwheel_core::fe::material::Material;
use quietwheel_core::track::TrackModel;
use quietwheel_core::track::deformable::DeformableTrack;
use quietwheel_core::track::rail_profile::RailProfile;
use quietwheel_core::track::slice::RailSlice;
use quietwheel_core::track::table::compute_table;
use quietwheel_core::track::{TimoshenkoTrack, TrackConfig};
use std::hint::black_box;
use std::time::Instant;

fn main() {
    let config = TrackConfig::default();
    let track = TimoshenkoTrack::new(&config).expect("default track");
    let grid: Vec<f64> = (50..=5000).map(f64::from).collect();
    // `-- design`: the per-design stage only.
    if std::env::args().any(|a| a == "design") {
        track_design(&grid);
        return;
    }
    let mut times = Vec::new();
    for _ in 0..50 {
        let start = Instant::now();
        let table = track
            .tabulate(black_box(&grid))
            .expect("within the validity limit");
        black_box(&table);
        times.push(start.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "timoshenko track, {} frequencies: median {:.3} ms, min {:.3} ms, max {:.3} ms (50 runs)",
        grid.len(),
        times[times.len() / 2],
        times[0],
        times[times.len() - 1]
    );

    let outline = RailProfile::uic54().outline().expect("UIC54 outline");
    let options = &config.deformable;
    let material = Material {
        youngs_modulus: config.rail.youngs_modulus,
        poisson_ratio: config.rail.poisson_ratio,
        density: config.rail.density,
    };
    for run in 0..3 {
        let start = Instant::now();
        let slice = RailSlice::new(&outline, options.max_element_size, &material, 0.0)
            .expect("UIC54 slice");
        let slice_ms = start.elapsed().as_secs_f64() * 1e3;
        black_box(&slice);
        let start = Instant::now();
        let model = DeformableTrack::new(&config, &outline, options).expect("deformable track");
        let build_ms = start.elapsed().as_secs_f64() * 1e3;
        let start = Instant::now();
        for &f in &grid {
            black_box(model.solve(black_box(f)).expect("waves"));
        }
        let lines_s = start.elapsed().as_secs_f64();
        println!(
            "deformable track run {run}: {} face dofs -> {} basis vectors; mesh + matrices {slice_ms:.1} ms, whole model (incl. basis) {build_ms:.1} ms, {} lines {lines_s:.2} s ({:.3} ms per line), total {:.2} s",
            model.full_size(),
            model.reduced_size(),
            grid.len(),
            lines_s * 1e3 / grid.len() as f64,
            lines_s + build_ms * 1e-3
        );
    }

    track_design(&grid);
}

/// One design's track on the analysis grid, as `track_section` computes it: the table (the
/// slice and basis, waves at 6 points per band) and the radiation forms on the same model;
/// 5 designs (the pad stiffness 1 % apart).
fn track_design(grid: &[f64]) {
    let mut config = TrackConfig {
        model: TrackModel::Deformable,
        rail_profile: RailProfile::uic54_modified(),
        ..TrackConfig::default()
    };
    config.deformable.receptance_points_per_band = Some(6);
    let air = Air {
        density: 1.21,
        sound_speed: 343.0,
    };
    let mut totals = Vec::new();
    let pad = config.foundation.vertical.pad_stiffness;
    for run in 0..5 {
        // A new design each run: no track model, table or rail form of the previous one is
        // reused (the sleeper's powers are, as in a run).
        config.foundation.vertical.pad_stiffness = pad * (1.0 + 0.01 * run as f64);
        let start = Instant::now();
        black_box(compute_table(&config, grid).expect("table"));
        let table_s = start.elapsed().as_secs_f64();
        let start = Instant::now();
        black_box(compute_radiation(&config, air, grid).expect("radiation"));
        let radiation_s = start.elapsed().as_secs_f64();
        println!(
            "track design run {run}: table {table_s:.2} s, radiation forms {radiation_s:.2} s, total {:.2} s",
            table_s + radiation_s
        );
        totals.push(table_s + radiation_s);
    }
    totals.sort_by(f64::total_cmp);
    println!("track design: median {:.2} s (5 runs)", totals[2]);
}
