//! The `track` command: receptances and decay rates of a track configuration (thesis
//! 2.4.1-2.4.3, Table 4.2 by default; Timoshenko beam or deformable cross-section model) on
//! a frequency grid, written as CSV and SVG.

use crate::config::ConfigError;
use crate::plot::{LineChart, Series};
use crate::progress::{ProgressMode, StepProgress};
use crate::store::write_atomic;
use anyhow::{Context, Result};
use quietwheel_core::FieldError;
use quietwheel_core::track::table::TrackError;
use quietwheel_core::track::{TrackConfig, TrackModel, TrackTable, track_table};
use std::fmt::Write;
use std::path::Path;
use std::sync::Arc;

/// ISO 3095:2013 lower limits of the track decay rate, drawn for comparison.
const ISO_3095_DECAY: &str = include_str!("../../core/data/track_decay_iso3095_limit.csv");

/// Reads a track config (TOML, every field of [`TrackConfig`]); errors name the field.
pub fn load_track_config(path: &Path) -> Result<TrackConfig, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
        path: path.display().to_string(),
        source,
    })?;
    let config: TrackConfig = toml::from_str(&text).map_err(|e| ConfigError::Parse {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    config.validate().map_err(ConfigError::Field)?;
    Ok(config)
}

/// A frequency grid from `min` to `max` in steps of `step` [Hz]; errors name the flag.
pub fn frequency_grid(min: f64, max: f64, step: f64) -> Result<Vec<f64>, ConfigError> {
    let bad = |field: &str, message: String| ConfigError::Field(FieldError::new(field, message));
    if !(min.is_finite() && min > 0.0) {
        return Err(bad("--min-hz", format!("must be > 0, got {min}")));
    }
    if !(max.is_finite() && max >= min && max <= 1e5) {
        return Err(bad(
            "--max-hz",
            format!("must lie in [--min-hz, 100000], got {max}"),
        ));
    }
    if !(step.is_finite() && step > 0.0 && (max - min) / step <= 1e6) {
        return Err(bad(
            "--step-hz",
            format!("must be > 0 and give at most 1e6 points, got {step}"),
        ));
    }
    let n = ((max - min) / step + 1e-9).floor() as usize + 1;
    Ok((0..n).map(|i| min + i as f64 * step).collect())
}

fn db(x: num_complex::Complex64) -> f64 {
    20.0 * x.norm().log10()
}

/// Writes the UIC54 and modified UIC54 profiles (outline files, section properties, a
/// drawing) into `dir`.
pub fn write_rail_profiles(dir: &Path) -> Result<()> {
    use quietwheel_core::track::rail_profile::RailProfile;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut table =
        String::from("profile,area_m2,centroid_height_m,second_moment_x_m4,second_moment_y_m4\n");
    let mut drawn = Vec::new();
    for (name, profile) in [
        ("UIC54", RailProfile::uic54()),
        ("UIC54 modified (thesis 4.5)", RailProfile::uic54_modified()),
    ] {
        let outline = profile.outline()?;
        let file = if name == "UIC54" {
            "uic54.outline"
        } else {
            "uic54_modified.outline"
        };
        write_atomic(dir, file, outline.to_text().as_bytes())?;
        let p = outline.properties();
        let _ = writeln!(
            table,
            "{name},{},{},{},{}",
            p.area, p.centroid_y, p.second_moment_x, p.second_moment_y
        );
        drawn.push((name, outline.polygon(0.5e-3)));
    }
    write_atomic(dir, "rail_profiles.csv", table.as_bytes())?;
    write_atomic(
        dir,
        "rail_profiles.svg",
        crate::plot::drawing::sections_svg(
            "Rail profiles",
            "lateral y [m]",
            "height z above the foot [m]",
            &drawn,
        )
        .as_bytes(),
    )?;
    Ok(())
}

/// The track table of `config` on `grid`; errors name the config field (or `--max-hz`
/// past the Timoshenko beam's validity limit).
fn compute_track_table(config: &TrackConfig, grid: &[f64]) -> Result<Arc<TrackTable>> {
    track_table(config, grid).map_err(|e| {
        let field = match e {
            TrackError::Validity(_) => "--max-hz".to_string(),
            _ => e.field(),
        };
        ConfigError::Field(FieldError::new(field, e.to_string())).into()
    })
}

/// Computes the track on `grid` and writes the report into `dir`, showing `progress`
/// (the table, then each band of the deformable model's wave table).
pub fn write_track_report(
    config: &TrackConfig,
    grid: &[f64],
    dir: &Path,
    progress: ProgressMode,
) -> Result<Arc<TrackTable>> {
    let bands = if config.model == TrackModel::Deformable {
        wave_table_bands(grid).count()
    } else {
        0
    };
    let mut steps = StepProgress::new(progress, "track", 1 + bands);
    steps.step("track table (receptances, radiation)");
    let table = compute_track_table(config, grid)?;
    let model = match config.model {
        TrackModel::Timoshenko => "Timoshenko beam",
        TrackModel::Deformable => "deformable cross-section",
    };
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    write_atomic(
        dir,
        "track.toml",
        toml::to_string_pretty(config)?.as_bytes(),
    )?;

    let mut receptance = String::from(
        "frequency_hz,vertical_re_m_per_n,vertical_im_m_per_n,vertical_db,vertical_phase_deg,lateral_re_m_per_n,lateral_im_m_per_n,lateral_db,lateral_phase_deg,cross_re_m_per_n,cross_im_m_per_n,cross_db,cross_phase_deg\n",
    );
    let mut decay = String::from("frequency_hz,vertical_db_per_m,lateral_db_per_m\n");
    for (i, &f) in table.frequencies_hz.iter().enumerate() {
        let r = &table.receptance[i];
        let _ = write!(receptance, "{f}");
        for h in [r.vertical, r.lateral, r.cross] {
            let _ = write!(
                receptance,
                ",{},{},{:.4},{:.3}",
                h.re,
                h.im,
                db(h),
                h.arg().to_degrees()
            );
        }
        receptance.push('\n');
        let [v, l] = table.decay_db_per_m[i];
        let _ = writeln!(decay, "{f},{v},{l}");
    }
    write_atomic(dir, "track_receptance.csv", receptance.as_bytes())?;
    write_atomic(dir, "track_decay.csv", decay.as_bytes())?;

    let curve = |name: &str, values: Vec<f64>| Series {
        name: name.into(),
        points: table.frequencies_hz.iter().copied().zip(values).collect(),
    };
    let receptance_chart = LineChart {
        title: format!("Rail receptance at the contact ({model})"),
        x_label: "frequency [Hz]".into(),
        y_label: "|H| [dB re 1 m/N]".into(),
        log_x: true,
        scatter: false,
        series: vec![
            curve(
                "vertical",
                table.receptance.iter().map(|r| db(r.vertical)).collect(),
            ),
            curve(
                "lateral",
                table.receptance.iter().map(|r| db(r.lateral)).collect(),
            ),
            curve(
                "cross",
                table.receptance.iter().map(|r| db(r.cross)).collect(),
            ),
        ],
    };
    write_atomic(
        dir,
        "track_receptance.svg",
        receptance_chart.to_svg().as_bytes(),
    )?;

    let iso: Vec<Vec<f64>> = ISO_3095_DECAY
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .filter_map(|l| l.split(',').map(|x| x.parse().ok()).collect())
        .collect();
    let decay_chart = LineChart {
        title: format!("Track decay rate ({model})"),
        x_label: "frequency [Hz]".into(),
        y_label: "decay rate [dB/m]".into(),
        log_x: true,
        scatter: false,
        series: vec![
            curve(
                "vertical",
                table.decay_db_per_m.iter().map(|d| d[0]).collect(),
            ),
            curve(
                "lateral",
                table.decay_db_per_m.iter().map(|d| d[1]).collect(),
            ),
            Series {
                name: "ISO 3095 limit, vertical".into(),
                points: iso.iter().map(|r| (r[0], r[1])).collect(),
            },
            Series {
                name: "ISO 3095 limit, lateral".into(),
                points: iso.iter().map(|r| (r[0], r[2])).collect(),
            },
        ],
    };
    write_atomic(dir, "track_decay.svg", decay_chart.to_svg().as_bytes())?;
    if config.model == TrackModel::Deformable {
        write_wave_table(config, grid, dir, &mut steps)?;
    }
    Ok(table)
}

/// The one-third-octave band centres inside `grid` (the wave table's rows).
fn wave_table_bands(grid: &[f64]) -> impl Iterator<Item = f64> + '_ {
    (0..=50)
        .map(|band| 10f64.powf(f64::from(band) / 10.0))
        .filter(|centre| *centre >= grid[0] && *centre <= grid[grid.len() - 1])
}

/// Waves kept in the per-band wave table, least decaying first.
const WAVES_PER_BAND: usize = 12;

/// The deformable model's waves at the one-third-octave band centres inside `grid`:
/// wavenumber, decay rate per wave and the contact-point shape amplitudes; its section
/// receptances (the beam's degree of freedom) beside the Timoshenko beam's and the
/// lateral-torsional beam's; and the head's lateral motion (receptance, twist) beside the
/// lateral-torsional beam's.
fn write_wave_table(
    config: &TrackConfig,
    grid: &[f64],
    dir: &Path,
    steps: &mut StepProgress,
) -> Result<()> {
    use quietwheel_core::track::deformable::DeformableTrack;
    use quietwheel_core::track::lateral_torsional::{LateralTorsionalBeam, LateralTorsionalError};
    use quietwheel_core::track::timoshenko::TimoshenkoTrack;
    let beam = TimoshenkoTrack::new(config)?;
    let mut section_csv = String::from(
        "band_centre_hz,section_vertical_db,timoshenko_vertical_db,section_lateral_db,timoshenko_lateral_db,lateral_torsional_lateral_db\n",
    );
    let mut heads: [Vec<(f64, f64)>; 3] = Default::default();
    let mut twist_csv = String::from(
        "band_centre_hz,head_lateral_db,lateral_torsional_head_lateral_db,timoshenko_lateral_db,twist_db_re_1_rad_per_n,lateral_torsional_twist_db_re_1_rad_per_n\n",
    );
    let outline = config.rail_section()?;
    let model = DeformableTrack::new(config, &outline, &config.deformable)?;
    // The comparison needs a section symmetric about a vertical axis; for any other it is
    // left out with a warning and the rest of the report is written.
    let twisting = match LateralTorsionalBeam::of_rail(config, &model.slice) {
        Ok(beam) => Some(beam),
        Err(LateralTorsionalError::Asymmetric { .. }) => {
            tracing::warn!(
                "rail section not symmetric about a vertical axis: no lateral-torsional comparison"
            );
            None
        }
        Err(e) => return Err(e.into()),
    };
    let head_height = model.slice.contact_height();
    let mut csv = String::from(
        "band_centre_hz,wave,wavenumber_re_rad_per_m,wavenumber_im_rad_per_m,decay_db_per_m,vertical_amplitude_m_per_n,lateral_amplitude_m_per_n\n",
    );
    for centre in wave_table_bands(grid) {
        steps.step(&format!("waves at {centre:.0} Hz"));
        let waves = model.solve(centre)?;
        let section = model.section_receptance(centre)?;
        let point = beam.receptance(centre);
        let omega = 2.0 * std::f64::consts::PI * centre;
        let _ = write!(
            section_csv,
            "{centre:.2},{},{},{},{},",
            db(section.vertical),
            db(point.vertical),
            db(section.lateral),
            db(point.lateral),
        );
        if let Some(twisting) = &twisting {
            let _ = write!(section_csv, "{}", db(twisting.section_receptance(omega)));
            let head = model.lateral_head_motion(centre)?;
            let twisting_head = twisting.head_motion(omega, head_height);
            for (curve, h) in heads
                .iter_mut()
                .zip([head.head, twisting_head.head, point.lateral])
            {
                curve.push((centre, db(h)));
            }
            let _ = writeln!(
                twist_csv,
                "{centre:.2},{},{},{},{},{}",
                db(head.head),
                db(twisting_head.head),
                db(point.lateral),
                db(head.twist),
                db(twisting_head.twist),
            );
        }
        section_csv.push('\n');
        let mut order: Vec<usize> = (0..waves.wavenumbers.len()).collect();
        order.sort_by(|&a, &b| waves.decay_db_per_m(a).total_cmp(&waves.decay_db_per_m(b)));
        for (rank, &n) in order.iter().take(WAVES_PER_BAND).enumerate() {
            let k = waves.wavenumbers[n];
            let _ = writeln!(
                csv,
                "{centre:.2},{},{},{},{},{},{}",
                rank + 1,
                k.re,
                k.im,
                waves.decay_db_per_m(n),
                (waves.amplitudes[0][n] * waves.contact_shapes[0][n]).norm(),
                (waves.amplitudes[1][n] * waves.contact_shapes[1][n]).norm(),
            );
        }
    }
    write_atomic(dir, "track_waves.csv", csv.as_bytes())?;
    write_atomic(dir, "track_section_receptance.csv", section_csv.as_bytes())?;
    if twisting.is_none() {
        return Ok(());
    }
    write_atomic(dir, "track_lateral_twist.csv", twist_csv.as_bytes())?;
    let [deformable, lateral_torsional, timoshenko] = heads;
    let chart = LineChart {
        title: "Lateral rail receptance at the head, one-third-octave band centres".into(),
        x_label: "frequency [Hz]".into(),
        y_label: "|H| [dB re 1 m/N]".into(),
        log_x: true,
        scatter: false,
        series: vec![
            Series {
                name: "deformable cross-section".into(),
                points: deformable,
            },
            Series {
                name: "beam bending and twisting".into(),
                points: lateral_torsional,
            },
            Series {
                name: "lateral Timoshenko beam".into(),
                points: timoshenko,
            },
        ],
    };
    write_atomic(dir, "track_lateral_twist.svg", chart.to_svg().as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_and_their_errors() {
        assert_eq!(frequency_grid(50.0, 5000.0, 1.0).unwrap().len(), 4951);
        assert_eq!(frequency_grid(10.0, 10.0, 1.0).unwrap(), vec![10.0]);
        for (min, max, step, field) in [
            (0.0, 10.0, 1.0, "--min-hz"),
            (10.0, 5.0, 1.0, "--max-hz"),
            (10.0, 20.0, 0.0, "--step-hz"),
        ] {
            match frequency_grid(min, max, step) {
                Err(ConfigError::Field(e)) => assert_eq!(e.field, field),
                other => panic!("{other:?}"),
            }
        }
    }

    #[test]
    fn report_files_are_written_and_consistent() {
        let dir = std::env::temp_dir().join(format!("qw-track-report-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let grid = frequency_grid(50.0, 5000.0, 50.0).unwrap();
        let table =
            write_track_report(&TrackConfig::default(), &grid, &dir, ProgressMode::Hidden).unwrap();
        let csv = std::fs::read_to_string(dir.join("track_receptance.csv")).unwrap();
        assert_eq!(csv.lines().count(), grid.len() + 1);
        let first: Vec<f64> = csv
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .map(|x| x.parse().unwrap())
            .collect();
        assert_eq!(first[0], 50.0);
        assert_eq!(first[1], table.receptance[0].vertical.re);
        assert!(
            std::fs::read_to_string(dir.join("track_decay.svg"))
                .unwrap()
                .contains("ISO 3095")
        );
        let reread = load_track_config(&dir.join("track.toml")).unwrap();
        assert_eq!(reread, TrackConfig::default());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_asymmetric_rail_gets_its_report_without_the_twist_comparison() {
        // A rail-like section whose head sits 20 mm to one side of the web: the deformable
        // model runs, the lateral-torsional beam (symmetric sections only) is left out.
        let dir = std::env::temp_dir().join(format!("qw-track-asymmetric-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let corners = "-0.07 0\n0.07 0\n0.07 0.012\n0.008 0.03\n0.008 0.115\n0.055 0.12\n\
                       0.055 0.16\n-0.015 0.16\n-0.015 0.12\n-0.008 0.115\n-0.008 0.03\n\
                       -0.07 0.012\n";
        let config = TrackConfig {
            model: TrackModel::Deformable,
            rail_outline: Some(corners.into()),
            ..TrackConfig::default()
        };
        let grid = frequency_grid(100.0, 300.0, 100.0).unwrap();
        write_track_report(&config, &grid, &dir, ProgressMode::Hidden).unwrap();
        assert!(dir.join("track_waves.csv").is_file());
        assert!(!dir.join("track_lateral_twist.csv").exists());
        let section = std::fs::read_to_string(dir.join("track_section_receptance.csv")).unwrap();
        let row: Vec<&str> = section.lines().nth(1).unwrap().split(',').collect();
        assert_eq!(row.len(), 6);
        assert_eq!(row[5], "");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn rail_profile_files_are_written() {
        let dir = std::env::temp_dir().join(format!("qw-rail-profiles-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        write_rail_profiles(&dir).unwrap();
        let outline = std::fs::read_to_string(dir.join("uic54.outline")).unwrap();
        let parsed = quietwheel_core::geometry::Outline::parse(&outline).unwrap();
        assert!((parsed.properties().area - 69.34e-4).abs() < 1e-6);
        assert_eq!(
            std::fs::read_to_string(dir.join("rail_profiles.svg"))
                .unwrap()
                .matches("<polygon")
                .count(),
            2
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn grid_past_the_validity_limit_is_refused() {
        let dir = std::env::temp_dir().join(format!("qw-track-limit-{}", std::process::id()));
        let grid = frequency_grid(50.0, 8000.0, 50.0).unwrap();
        let err = write_track_report(&TrackConfig::default(), &grid, &dir, ProgressMode::Hidden)
            .unwrap_err();
        assert!(err.to_string().contains("not valid"), "{err}");
    }
}
