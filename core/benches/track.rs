//! Benchmark of the per-track work: the Timoshenko receptances and waves, vertical and
//! lateral, over 50-5000 Hz at 1 Hz (4951 frequencies). Run with
//! `cargo bench -p quietwheel-core --bench track`.

use quietwheel_core::track::{TimoshenkoTrack, TrackConfig};
use std::hint::black_box;
use std::time::Instant;

fn main() {
    let track = TimoshenkoTrack::new(&TrackConfig::default()).expect("default track");
    let grid: Vec<f64> = (50..=5000).map(f64::from).collect();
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
}
