//! The physics report commands as a user runs them: `modal` on a genome and on an
//! outline file written by an earlier run, `fatigue`, `wheel-sections`, and their errors
//! (exit status 2 naming the flag or field).

use quietwheel_tests::{binary, scratch};
use std::process::Command;

/// Fails unless the command exits with code 2 (a config error) naming `field`.
fn assert_refused(args: &[&str], field: &str) {
    let run = master(args);
    assert_eq!(run.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&run.stderr).contains(field),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
}

/// Fails with the command's stderr unless it succeeded.
fn assert_success(run: &std::process::Output) {
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
}

fn master(args: &[&str]) -> std::process::Output {
    Command::new(binary("quietwheel-master"))
        .args(args)
        .output()
        .expect("master binary runs")
}

#[test]
fn modal_command_writes_the_report_and_reads_back_its_own_outline() {
    let dir = scratch("modal-command");
    let config = dir.join("coarse.toml");
    std::fs::write(
        &config,
        "[modal]\nmax_element_size = 0.014\nmax_harmonic = 6\n\n[modal.modes.lowest]\ncount = 12\n",
    )
    .unwrap();
    let out = dir.join("genome");
    let run = master(&[
        "modal",
        "--genome",
        "0.45,0.0427,0.0681,0.03",
        "--config",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--vtk-slices",
        "12",
    ]);
    assert_success(&run);
    for file in [
        "modes.csv",
        "modes.json",
        "modes.vtk",
        "receptance_point.csv",
        "receptance_rings.csv",
        "receptance.svg",
        "section.svg",
        "section.outline",
        "landmarks.toml",
    ] {
        assert!(out.join(file).is_file(), "{file} missing");
    }
    let modes = std::fs::read_to_string(out.join("modes.csv")).unwrap();
    let rows: Vec<&str> = modes.lines().skip(1).collect();
    let counted: usize = rows
        .iter()
        .map(|r| r.split(',').nth(6).unwrap().parse::<usize>().unwrap())
        .sum();
    assert!(counted == 12 || counted == 13, "{counted}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("modes.json")).unwrap()).unwrap();
    let mass = json["section"]["mass_kg"].as_f64().unwrap();
    assert!((mass / 285.92 - 1.0).abs() < 0.01, "{mass}");
    // 4951 frequencies of 9 complex point receptances.
    let point = std::fs::read_to_string(out.join("receptance_point.csv")).unwrap();
    assert_eq!(point.lines().count(), 1 + 4951);
    let vtk = std::fs::read(out.join("modes.vtk")).unwrap();
    assert!(vtk.starts_with(b"# vtk DataFile Version 3.0"));
    // Mixed quadrilaterals and triangles revolved into hexahedra (9 list entries each)
    // and wedges (7): the header's counts agree with the mesh summary.
    let mesh = &json["mesh"];
    let (elements, quadrilaterals) = (
        mesh["elements"].as_u64().unwrap(),
        mesh["quadrilaterals"].as_u64().unwrap(),
    );
    assert!(quadrilaterals > 0 && quadrilaterals < elements);
    let header = String::from_utf8_lossy(&vtk);
    let slices = 12;
    let cells = format!(
        "CELLS {} {}",
        elements * slices,
        (9 * quadrilaterals + 7 * (elements - quadrilaterals)) * slices
    );
    assert!(header.contains(&cells), "{cells}");

    // The written outline and landmarks are a user section; the result is the same.
    let again = dir.join("outline");
    let run = master(&[
        "modal",
        "--outline",
        out.join("section.outline").to_str().unwrap(),
        "--landmarks",
        out.join("landmarks.toml").to_str().unwrap(),
        "--config",
        config.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
        "--vtk-slices",
        "12",
    ]);
    assert_success(&run);
    let first: Vec<f64> = frequencies(&modes);
    let second = frequencies(&std::fs::read_to_string(again.join("modes.csv")).unwrap());
    assert_eq!(first.len(), second.len());
    for (a, b) in first.iter().zip(&second) {
        assert!((a / b - 1.0).abs() < 1e-6, "{a} vs {b}");
    }
}

fn frequencies(csv: &str) -> Vec<f64> {
    csv.lines()
        .skip(1)
        .map(|r| r.split(',').nth(4).unwrap().parse().unwrap())
        .collect()
}

#[test]
fn fatigue_command_writes_the_check_and_its_maps() {
    let dir = scratch("fatigue-command");
    let config = dir.join("coarse.toml");
    std::fs::write(&config, "[modal]\nmax_element_size = 0.014\n").unwrap();
    let out = dir.join("out");
    let run = master(&[
        "fatigue",
        "--config",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_success(&run);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("fatigue.json")).unwrap()).unwrap();
    let margin = json["margin"].as_f64().unwrap();
    assert!(
        json["feasible"].as_bool().unwrap() && margin > 1.0,
        "{json}"
    );
    let range = json["max_stress_range_mpa"].as_f64().unwrap();
    assert!((range * margin - 360.0).abs() < 1e-6 * 360.0);
    for file in ["stress_range.csv", "stress_range.svg", "stress_range.vtk"] {
        assert!(out.join(file).is_file(), "{file} missing");
    }
    // A stricter permissible range makes the same wheel fail; the command still reports.
    let strict = dir.join("strict.toml");
    std::fs::write(
        &strict,
        "[modal]\nmax_element_size = 0.014\n\n[fatigue]\npermissible_range = 2.9e8\n",
    )
    .unwrap();
    let run = master(&[
        "fatigue",
        "--config",
        strict.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(run.status.success());
    assert!(String::from_utf8_lossy(&run.stdout).contains("FAILS"));
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[fatigue]\nangles = 2\n").unwrap();
    assert_refused(
        &[
            "fatigue",
            "--config",
            bad.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        "fatigue.angles",
    );
}

#[test]
fn noise_command_writes_the_wheel_levels() {
    let dir = scratch("noise-command");
    let config = dir.join("coarse.toml");
    std::fs::write(&config, "[modal]\nmax_element_size = 0.014\n").unwrap();
    let out = dir.join("out");
    let run = master(&[
        "noise",
        "--config",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_success(&run);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("noise.json")).unwrap()).unwrap();
    // Each component's level is the energy sum of its band levels written beside it, and
    // the total that of the three.
    let bands = std::fs::read_to_string(out.join("swl.csv")).unwrap();
    let energy_sum = |column: usize| -> f64 {
        let sum: f64 = bands
            .lines()
            .skip(1)
            .map(|l| 10f64.powf(l.split(',').nth(column).unwrap().parse::<f64>().unwrap() / 10.0))
            .sum();
        10.0 * sum.log10()
    };
    for (key, column) in [
        ("law_dba", 3),
        ("lar_dba", 4),
        ("lasl_dba", 5),
        ("lat_dba", 6),
    ] {
        let level = json[key].as_f64().unwrap();
        assert!((energy_sum(column) - level).abs() < 1e-9, "{key}: {level}");
        assert!((80.0..120.0).contains(&level), "{key}: {level}");
    }
    for file in [
        "swl.svg",
        "contact_force.csv",
        "wheel_receptance_point.csv",
        "track/track_receptance.csv",
    ] {
        assert!(out.join(file).exists(), "{file}");
    }
    let shares = std::fs::read_to_string(out.join("mode_shares.csv")).unwrap();
    let total: f64 = shares
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(5).unwrap().parse::<f64>().unwrap())
        .sum();
    assert!((total - 1.0).abs() < 1e-9);
    for file in ["contact_force.csv", "contact_force.svg", "swl.svg"] {
        assert!(out.join(file).is_file(), "{file} missing");
    }
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[rolling]\nspeed_kmh = -3.0\n").unwrap();
    assert_refused(
        &[
            "noise",
            "--config",
            bad.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        "rolling.speed_kmh",
    );
}

#[test]
fn a_surface_over_genes_with_an_inactive_block_is_reported() {
    // x2 is inactive at the centre (layers = 1): the store leaves it blank, and the
    // surface of layers x x1 still finds every design of its grid.
    let dir = scratch("surfaces-optional");
    let config = dir.join("optional.toml");
    std::fs::write(
        &config,
        "[run]\nname = \"optional\"\nseed = 3\nobjective = \"rastrigin\"\n\
         [[genes]]\nname = \"layers\"\nlower = 1\nupper = 3\ninteger = true\n\
         [[genes]]\nname = \"x1\"\nlower = -5.12\nupper = 5.12\n\
         [[genes]]\nname = \"x2\"\nlower = -5.12\nupper = 5.12\n\
         active_when = { gene = \"layers\", at_least = 2 }\n\
         [problem.constrained_rastrigin]\nmin_sum = -100.0\ncost_ms = 0\n",
    )
    .unwrap();
    let run_dir = dir.join("run");
    let sweep = |centre: &str| {
        master(&[
            "response-surface",
            config.to_str().unwrap(),
            "--centre",
            centre,
            "--pairs",
            "layers:x1",
            "--points",
            "3",
            "--run-dir",
            run_dir.to_str().unwrap(),
            "--no-multicast",
            "--local-workers",
            "1",
        ])
    };
    assert_success(&sweep("1,0.5,1.0"));
    let path = run_dir.join("surfaces/surface_layers_x1.csv");
    let surface = std::fs::read_to_string(&path).unwrap();
    assert_eq!(surface.lines().count(), 1 + 9, "{surface}");
    // The same sweep again in its directory: the surfaces are written again, from the
    // store; another sweep there is refused.
    std::fs::remove_file(&path).unwrap();
    assert_success(&sweep("1,0.5,1.0"));
    assert_eq!(std::fs::read_to_string(&path).unwrap(), surface);
    let other = sweep("1,0.5,2.0");
    assert!(!other.status.success());
    let stderr = String::from_utf8_lossy(&other.stderr);
    assert!(stderr.contains("--run-dir"), "{stderr}");
}

#[test]
fn response_surfaces_sweep_every_pair_through_the_workers() {
    let dir = scratch("surfaces");
    let config = dir.join("rastrigin.toml");
    std::fs::write(&config, include_str!("../configs/rastrigin.toml")).unwrap();
    let run_dir = dir.join("run");
    let run = master(&[
        "response-surface",
        config.to_str().unwrap(),
        "--centre",
        "0.5,-0.5,1.0,1.0",
        "--points",
        "5",
        "--run-dir",
        run_dir.to_str().unwrap(),
        "--no-multicast",
        "--local-workers",
        "2",
    ]);
    assert_success(&run);
    let summary = std::fs::read_to_string(run_dir.join("surfaces/surfaces.csv")).unwrap();
    let rows: Vec<&str> = summary.lines().skip(1).collect();
    assert_eq!(rows.len(), 6, "{summary}");
    for row in rows {
        let f: Vec<&str> = row.split(',').collect();
        let (a, b) = (f[0], f[1]);
        let surface =
            std::fs::read_to_string(run_dir.join(format!("surfaces/surface_{a}_{b}.csv"))).unwrap();
        let values: Vec<f64> = surface
            .lines()
            .skip(1)
            .filter_map(|l| l.split(',').nth(2).and_then(|v| v.parse().ok()))
            .collect();
        let infeasible: usize = f[3].parse().unwrap();
        assert_eq!(values.len() + infeasible, 25, "{a} x {b}");
        let minimum = values.iter().copied().fold(f64::INFINITY, f64::min);
        assert_eq!(f[2].parse::<f64>().unwrap(), minimum, "{a} x {b}");
        assert!(
            run_dir
                .join(format!("surfaces/surface_{a}_{b}.svg"))
                .is_file()
        );
    }
    // 6 grids of 25 designs, a generation 0 only.
    let evaluations = std::fs::read_to_string(run_dir.join("evaluations.csv")).unwrap();
    assert_eq!(evaluations.lines().count(), 1 + 150);
    // No centre given: a clear error.
    assert_refused(
        &[
            "response-surface",
            config.to_str().unwrap(),
            "--run-dir",
            dir.join("x").to_str().unwrap(),
        ],
        "--centre",
    );
}

/// `optimise CONFIG` into `run_dir` with two in-process workers.
fn optimise_embedded(config: &std::path::Path, run_dir: &std::path::Path) -> std::process::Output {
    master(&[
        "optimise",
        config.to_str().unwrap(),
        "--run-dir",
        run_dir.to_str().unwrap(),
        "--no-multicast",
        "--local-workers",
        "2",
    ])
}

#[test]
fn a_wheel_run_ends_with_its_report() {
    let dir = scratch("report");
    let config = dir.join("tiny.toml");
    let text = include_str!("../configs/default.toml")
        .replace("population = 20", "population = 6")
        .replace("max_generations = 15", "max_generations = 1")
        .replace("max_element_size = 0.014", "max_element_size = 0.02");
    std::fs::write(&config, text).unwrap();
    let run_dir = dir.join("run");
    let run = optimise_embedded(&config, &run_dir);
    assert_success(&run);
    // The end of the run in names and units, beside the reference wheel.
    let text = String::from_utf8_lossy(&run.stdout);
    for expected in [
        "best design (generation",
        "x1",
        "wheel radius at the rolling circle",
        "dB(A)",
        "against the reference wheel",
        "mass_kg",
        "fatigue_margin",
        "report in",
    ] {
        assert!(text.contains(expected), "{expected:?} missing: {text}");
    }
    // The same as JSON, from the finished run (resume only reports).
    let resumed = master(&[
        "resume",
        run_dir.to_str().unwrap(),
        "--json",
        "--no-multicast",
    ]);
    assert_success(&resumed);
    let result: serde_json::Value = serde_json::from_slice(&resumed.stdout).expect("JSON");
    let best = &result["best"];
    assert_eq!(best["genes"][0]["name"], "x1");
    assert_eq!(best["genes"][0]["unit"], "m");
    let law = &best["quantities"][0];
    assert_eq!(law["name"], "law_dba");
    assert_eq!(law["unit"], "dB(A)");
    assert_eq!(law["optimised"], true);
    let (value, reference) = (
        law["value"].as_f64().unwrap(),
        law["reference"].as_f64().unwrap(),
    );
    assert!((law["difference"].as_f64().unwrap() - (value - reference)).abs() < 1e-12);
    assert!(
        best["mass_kg"].as_f64().is_some_and(|m| m > 150.0),
        "{best}"
    );
    assert!(best["fatigue_margin"].as_f64().is_some(), "{best}");
    assert!(result["report_dir"].as_str().unwrap().ends_with("report"));
    for file in [
        "convergence.svg",
        "correlation.svg",
        "sections.svg",
        "swl.svg",
        "summary.md",
    ] {
        assert!(
            run_dir.join("report").join(file).is_file(),
            "{file} missing"
        );
    }
    let summary = std::fs::read_to_string(run_dir.join("report/summary.md")).unwrap();
    assert!(summary.contains("| reference | 0.4500 |"), "{summary}");
    // The report's reference wheel (its own noise computation) and the run's agree.
    assert!(
        summary.contains(&format!("| {reference:.2} | +0.00 |")),
        "{reference}: {summary}"
    );
    assert!(summary.contains("| best |"), "{summary}");
    // The report command rewrites it on demand.
    std::fs::remove_file(run_dir.join("report/summary.md")).unwrap();
    let run = master(&["report", run_dir.to_str().unwrap()]);
    assert!(run.status.success());
    assert!(run_dir.join("report/summary.md").is_file());
}

#[test]
fn a_perforation_study_runs_through_the_workers() {
    // The straight-web study config with a tiny budget, a coarse mesh, modes below 1.5 kHz
    // and a quick force: every design through the distributed path.
    let dir = scratch("perforated-study");
    let config = dir.join("tiny.toml");
    let text = include_str!("../configs/perforated-straight.toml")
        .replace("population = 50", "population = 4")
        .replace("max_generations = 1000", "max_generations = 1")
        + &quick_perforated_tables("problem.perforated_wheel.");
    std::fs::write(&config, text).unwrap();
    let run_dir = dir.join("run");
    assert_success(&optimise_embedded(&config, &run_dir));
    let evaluations = std::fs::read_to_string(run_dir.join("evaluations.csv")).unwrap();
    let header = evaluations.lines().next().unwrap();
    for column in ["law_dba", "mass_kg", "modes"] {
        assert!(header.contains(column), "{header}");
    }
    let rows = evaluations.lines().count() - 1;
    assert!(rows >= 4, "{evaluations}");
    assert!(
        evaluations.contains("feasible"),
        "no feasible design: {evaluations}"
    );
    let best: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run_dir.join("best.json")).unwrap()).unwrap();
    let law = best["best"]["objective"].as_f64();
    assert!(law.is_some_and(|l| l.is_finite() && l > 60.0), "{best}");
    assert_eq!(best["best"]["objectives"][1][0], "mass_kg");
    // The report holds the force every design was driven with.
    for file in ["contact_force.csv", "contact_force_time.svg", "summary.md"] {
        assert!(
            run_dir.join("report").join(file).is_file(),
            "{file} missing"
        );
    }
}

#[test]
fn wheel_sections_are_written() {
    let out = scratch("wheel-sections");
    let run = master(&["wheel-sections", "--out", out.to_str().unwrap()]);
    assert!(run.status.success());
    for file in [
        "reference.outline",
        "lower_bounds.outline",
        "upper_bounds.outline",
        "wheel_sections.csv",
        "wheel_sections.svg",
    ] {
        assert!(out.join(file).is_file(), "{file} missing");
    }
}

#[test]
fn bad_modal_inputs_exit_with_status_2_naming_the_problem() {
    let dir = scratch("modal-errors");
    let bad_config = dir.join("bad.toml");
    std::fs::write(&bad_config, "[modal]\nmax_element_size = -1.0\n").unwrap();
    let unknown = dir.join("unknown.toml");
    std::fs::write(&unknown, "[modal]\nelement = 0.01\n").unwrap();
    let garbage = dir.join("garbage.outline");
    std::fs::write(&garbage, "0 0\nnot a number\n").unwrap();
    let landmarks = dir.join("landmarks.toml");
    std::fs::write(&landmarks, "bore_radius = 0.06\n").unwrap();
    let out = dir.join("out");
    let out = out.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["modal", "--genome", "0.45,0.04", "--out", out],
            "--genome",
        ),
        (
            vec!["modal", "--genome", "0.15,0.0427,0.0681,0.03", "--out", out],
            "leaves no web",
        ),
        (
            vec!["modal", "--genome", "a,b,c,d", "--out", out],
            "--genome",
        ),
        (
            vec![
                "modal",
                "--config",
                bad_config.to_str().unwrap(),
                "--out",
                out,
            ],
            "modal.max_element_size",
        ),
        (
            vec!["modal", "--config", unknown.to_str().unwrap(), "--out", out],
            "element",
        ),
        (
            vec![
                "modal",
                "--outline",
                garbage.to_str().unwrap(),
                "--landmarks",
                landmarks.to_str().unwrap(),
                "--out",
                out,
            ],
            "line 2",
        ),
        (
            vec!["modal", "--vtk-slices", "1", "--out", out],
            "--vtk-slices",
        ),
        (vec!["modal", "--max-hz=-5", "--out", out], "--max-hz"),
    ];
    for (args, needle) in cases {
        let run = master(&args);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
    }
}

#[test]
fn track_command_runs_the_deformable_model_on_an_outline_file() {
    let dir = scratch("track-deformable");
    let config = dir.join("track.toml");
    std::fs::write(&config, include_str!("../configs/track-deformable.toml")).unwrap();
    let rails = dir.join("rails");
    assert!(
        master(&["rail-profiles", "--out", rails.to_str().unwrap()])
            .status
            .success()
    );
    let out = dir.join("out");
    let run = master(&[
        "track",
        config.to_str().unwrap(),
        "--rail-outline",
        rails.join("uic54_modified.outline").to_str().unwrap(),
        "--max-hz",
        "400",
        "--step-hz",
        "50",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_success(&run);
    for file in [
        "track_receptance.csv",
        "track_decay.csv",
        "track_waves.csv",
        "track_section_receptance.csv",
        "track_lateral_twist.csv",
        "track_receptance.svg",
    ] {
        assert!(out.join(file).is_file(), "{file} missing");
    }
    let receptance = std::fs::read_to_string(out.join("track_receptance.csv")).unwrap();
    assert_eq!(receptance.lines().count(), 1 + 8);
    // A broken outline is refused and named.
    let broken = dir.join("broken.outline");
    std::fs::write(&broken, "0 0\n0.1 0\n").unwrap();
    assert_refused(
        &[
            "track",
            config.to_str().unwrap(),
            "--rail-outline",
            broken.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        "track.rail_outline",
    );
}

/// Options of a quick perforated-wheel analysis, its tables under `prefix`: a coarse
/// mesh, modes below 1.5 kHz, a 0.25 s force to 4 kHz on the Timoshenko track.
fn quick_perforated_tables(prefix: &str) -> String {
    format!(
        "[{prefix}modal]\nmax_frequency = 1500.0\n[{prefix}modal.mesh]\n\
         section_element_size = 0.03\nhub_element_size = 0.03\nweb_element_size = 0.06\nhole_element_size = 0.02\n\
         circumferential_element_size = 0.06\nweb_layers = 1\n\
         [{prefix}force]\nsample_rate_hz = 16384.0\nduration_s = 0.25\nhighest_hz = 4000.0\n\
         [{prefix}force.track]\nmodel = \"timoshenko\"\n\
         [{prefix}force.wheel_modal]\nmax_element_size = 0.02\n\
         modes = {{ below = {{ frequency_hz = 5000.0 }} }}\n\
         [{prefix}noise]\nlast_band = 36\n"
    )
}

#[test]
fn perforated_noise_command_writes_force_bands_and_shares() {
    let dir = scratch("perforated-noise");
    let config = dir.join("quick.toml");
    std::fs::write(&config, quick_perforated_tables("")).unwrap();
    let out = dir.join("out");
    let args = |seed: &str, out: &std::path::Path| {
        master(&[
            "perforated-noise",
            "--scheme",
            "6:0.26:0.03",
            "--config",
            config.to_str().unwrap(),
            "--seed",
            seed,
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let run = args("5", &out);
    assert_success(&run);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(stdout.contains("L_A,W = "), "{stdout}");
    // Bands 17..36 with finite levels; the record of 4096 samples; the lines every 4 Hz.
    let bands = std::fs::read_to_string(out.join("noise.csv")).unwrap();
    let rows: Vec<Vec<f64>> = bands
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 20, "{bands}");
    assert!(rows.iter().all(|r| r[3].is_finite()));
    let samples = std::fs::read_to_string(out.join("contact_force.csv")).unwrap();
    assert_eq!(samples.lines().count(), 1 + 4096);
    let lines = std::fs::read_to_string(out.join("contact_force_lines.csv")).unwrap();
    assert!(lines.lines().nth(1).unwrap().starts_with("48,"), "{lines}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("noise.json")).unwrap()).unwrap();
    // L_A,W is the energy sum of the A-weighted bands.
    let law = json["law_dba"].as_f64().unwrap();
    let sum: f64 = rows.iter().map(|r| 10f64.powf(r[4] / 10.0)).sum();
    assert!((10.0 * sum.log10() - law).abs() < 0.01, "{law}");
    // The shares of the modes sum to one, and the modal report is beside them.
    let shares = std::fs::read_to_string(out.join("mode_shares.csv")).unwrap();
    let total: f64 = shares
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap().parse::<f64>().unwrap())
        .sum();
    assert!((total - 1.0).abs() < 1e-4, "{total}");
    let vtk = std::fs::read_to_string(out.join("surface_velocity.vtk")).unwrap();
    assert!(vtk.contains("SCALARS rms_normal_velocity"));
    for file in [
        "modes.csv",
        "contact_force_time.svg",
        "contact_force_spectrum.svg",
        "noise.svg",
    ] {
        assert!(out.join(file).is_file(), "{file} missing");
    }
    // Another seed: other phases, so another signal, but the same line levels.
    let other = dir.join("other");
    assert_success(&args("6", &other));
    let other_lines = std::fs::read_to_string(other.join("contact_force_lines.csv")).unwrap();
    let level = |text: &str| -> Vec<String> {
        text.lines()
            .map(|l| l.split(',').take(2).collect::<Vec<_>>().join(","))
            .collect()
    };
    assert_eq!(level(&lines), level(&other_lines));
    assert_ne!(
        std::fs::read_to_string(other.join("contact_force.csv")).unwrap(),
        samples
    );
    // A bad option is named.
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[force]\nsample_rate_hz = 1000.0\n").unwrap();
    let run = master(&[
        "perforated-noise",
        "--config",
        bad.to_str().unwrap(),
        "--out",
        dir.join("never").to_str().unwrap(),
    ]);
    assert!(!run.status.success());
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stderr.contains("force.sample_rate_hz"), "{stderr}");
}

#[test]
fn perforated_modal_command_writes_modes_mesh_and_drawings() {
    let dir = scratch("perforated-modal");
    let config = dir.join("coarse.toml");
    std::fs::write(
        &config,
        "[modal]\nmax_frequency = 1500.0\n[modal.mesh]\nsection_element_size = 0.03\nhub_element_size = 0.03\n\
         web_element_size = 0.06\nhole_element_size = 0.02\n\
         circumferential_element_size = 0.06\nweb_layers = 1\n",
    )
    .unwrap();
    let out = dir.join("out");
    let run = master(&[
        "perforated-modal",
        "--scheme",
        "6:0.26:0.03",
        "--web",
        "curved",
        "--config",
        config.to_str().unwrap(),
        "--vtk-modes",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_success(&run);
    let csv = std::fs::read_to_string(out.join("modes.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert!(rows.len() >= 8, "{csv}");
    assert!(rows.iter().all(|r| r.split(',').count() == 7));
    let vtk = std::fs::read_to_string(out.join("wheel.vtk")).unwrap();
    assert_eq!(vtk.matches("VECTORS mode_").count(), 3);
    for file in ["modes.json", "planform.svg", "section.svg"] {
        assert!(out.join(file).is_file(), "{file} missing");
    }
    // The fatigue check on the same factorizations: printed and written.
    let printed = String::from_utf8_lossy(&run.stdout);
    assert!(printed.contains("EN 13979-1: stress range"), "{printed}");
    let fatigue: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("fatigue.json")).unwrap()).unwrap();
    let margin = fatigue["result"]["margin"].as_f64().unwrap();
    assert!(margin > 0.2 && margin < 5.0, "{margin}");
    assert!(fatigue["critical_case"].is_string());
    // The base written beside the report, given back as a user outline with its web band:
    // the same wheel, the same modes.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("modes.json")).unwrap()).unwrap();
    let band = &json["web_band_m"];
    let band = format!(
        "{}:{}",
        band[0].as_f64().unwrap(),
        band[1].as_f64().unwrap()
    );
    let again = dir.join("again");
    let run = master(&[
        "perforated-modal",
        "--scheme",
        "6:0.26:0.03",
        "--outline",
        out.join("section.outline").to_str().unwrap(),
        "--landmarks",
        out.join("landmarks.toml").to_str().unwrap(),
        "--web-band",
        &band,
        "--config",
        config.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]);
    assert_success(&run);
    let frequencies = |csv: &str| -> Vec<f64> {
        csv.lines()
            .skip(1)
            .map(|r| r.split(',').next().unwrap().parse().unwrap())
            .collect()
    };
    let (template, outline) = (
        frequencies(&csv),
        frequencies(&std::fs::read_to_string(again.join("modes.csv")).unwrap()),
    );
    assert_eq!(template.len(), outline.len());
    for (a, b) in template.iter().zip(&outline) {
        assert!((a - b).abs() <= 1e-6 * a, "{a} vs {b}");
    }
    assert_refused(
        &[
            "perforated-modal",
            "--outline",
            out.join("section.outline").to_str().unwrap(),
            "--landmarks",
            out.join("landmarks.toml").to_str().unwrap(),
            "--web-band",
            "0.1:0.3:0.5",
            "--out",
            again.to_str().unwrap(),
        ],
        "--web-band",
    );
    // Holes that overlap the hub fillet: infeasible (status 3) with the reason.
    let run = master(&[
        "perforated-modal",
        "--scheme",
        "16:0.2:0.045",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(run.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&run.stderr).contains("hub fillet"));
    assert_refused(
        &[
            "perforated-modal",
            "--scheme",
            "6:0.26",
            "--out",
            out.to_str().unwrap(),
        ],
        "--scheme",
    );
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[modal.mesh]\nweb_layers = 0\n").unwrap();
    assert_refused(
        &[
            "perforated-modal",
            "--config",
            bad.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        "modal.mesh.web_layers",
    );
    std::fs::write(&bad, "[modal]\nligament = -0.01\n").unwrap();
    assert_refused(
        &[
            "perforated-modal",
            "--config",
            bad.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        "modal.ligament",
    );
    // The unperforated wheel beside the axisymmetric model of its section.
    let run = master(&[
        "perforated-modal",
        "--config",
        config.to_str().unwrap(),
        "--compare-axisymmetric",
        "0.02",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_success(&run);
    let comparison = std::fs::read_to_string(out.join("comparison.csv")).unwrap();
    let differences: Vec<f64> = comparison
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(differences.len() >= 8, "{comparison}");
    // Even this coarse 3D mesh is within 0.6 % of the axisymmetric model, mode by mode
    // (measured: 0.53 %), and the stiffer of the two.
    assert!(
        differences.iter().all(|&d| d > 0.0 && d < 0.6),
        "{comparison}"
    );
    assert_refused(
        &[
            "perforated-modal",
            "--scheme",
            "6:0.26:0.03",
            "--compare-axisymmetric",
            "0.005",
            "--out",
            out.to_str().unwrap(),
        ],
        "--compare-axisymmetric",
    );
}

#[test]
fn the_track_study_writes_table_4_15_with_the_pad_stiffness_trends() {
    // Coarse meshes, 24 wheel modes and 10 Hz lines keep it to about a minute; the levels
    // stay within about 0.6 dB of the full model's (docs/results.md).
    let dir = scratch("track-study");
    let options = dir.join("coarse.toml");
    std::fs::write(
        &options,
        "frequency_grid = [50.0, 5000.0, 10.0]\n\n[modal]\nmax_element_size = 0.03\n\n\
         [modal.modes.lowest]\ncount = 24\n\n[track.deformable]\nmax_element_size = 0.03\n\
         basis_modes_per_wavenumber = 8\n",
    )
    .unwrap();
    // A track_section run whose best design is Foundation 2 on the modified profile (the
    // lateral pad and ballast at the config's ratios, within 0.3 % of Table 4.14's).
    let run_dir = dir.join("run");
    std::fs::create_dir_all(&run_dir).unwrap();
    let gene = |name: &str, lower: f64, upper: f64| {
        format!("[[genes]]\nname = \"{name}\"\nlower = {lower:e}\nupper = {upper:e}\n\n")
    };
    std::fs::write(
        run_dir.join("run.toml"),
        format!(
            "[run]\nname = \"track\"\nobjective = \"lat_dba\"\n\n{}{}{}{}{}\
             [problem.track_section]\nwheel_genome = [0.4314058556575437, 0.04498791769707199, \
             0.09838436692760663, -0.019678940626367658]\n\n\
             [problem.track_section.analysis.track]\nmodel = \"deformable\"\n",
            gene("head_width", 0.064, 0.070),
            gene("foot_width", 0.125, 0.140),
            gene("pad_stiffness", 6.83e8, 6.83e9),
            gene("pad_loss_factor", 0.1, 0.5),
            gene("ballast_stiffness", 1e8, 2e8),
        ),
    )
    .unwrap();
    std::fs::write(
        run_dir.join("best.json"),
        r#"{"run_id": "track", "objective": "lat_dba", "generations": 3, "stopped": null,
            "best": {"generation": 3, "genome": [0.064, 0.125, 2.28e9, 0.5, 1.67e8],
            "objective": 100.0, "objectives": [], "diagnostics": []}}"#,
    )
    .unwrap();
    let out = dir.join("study");
    let run = master(&[
        "track-study",
        "--config",
        options.to_str().unwrap(),
        "--design",
        &format!("searched={}", run_dir.display()),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_success(&run);
    for file in [
        "table_4_15.csv",
        "table_4_15.md",
        "rail_swl.svg",
        "sleeper_swl.svg",
        "total_swl.svg",
        "reference/noise.json",
        "modified_foundation_2/noise.json",
    ] {
        assert!(out.join(file).is_file(), "{file} missing");
    }
    let table = std::fs::read_to_string(out.join("table_4_15.csv")).unwrap();
    let rows: Vec<Vec<f64>> = table
        .lines()
        .skip(1)
        .map(|line| {
            line.split(',')
                .skip(1)
                .map(|v| v.parse().unwrap())
                .collect()
        })
        .collect();
    assert_eq!(rows.len(), 6, "{table}");
    // The run's design is computed as its own case, like the Table 4.14 case it copies.
    assert!(
        table.lines().nth(6).unwrap().starts_with("searched,"),
        "{table}"
    );
    for column in [0, 2, 4, 6] {
        assert!(
            (rows[5][column] - rows[3][column]).abs() < 0.05,
            "column {column}: {table}"
        );
    }
    // Columns: L_A,R 0, L_A,Sl 2, L_A,W 4, L_A,T 6 (differences beside each).
    let (rail, sleeper, total) = (
        |r: &Vec<f64>| r[0],
        |r: &Vec<f64>| r[2],
        |r: &Vec<f64>| r[6],
    );
    // On the modified profile: a softer pad (Foundation 1) raises the rail and lowers the
    // sleeper, a stiffer one (Foundation 3) the other way round (thesis 4.5).
    assert!(
        rail(&rows[2]) > rail(&rows[1]) && rail(&rows[1]) > rail(&rows[4]),
        "{table}"
    );
    assert!(
        sleeper(&rows[2]) < sleeper(&rows[1]) && sleeper(&rows[1]) < sleeper(&rows[4]),
        "{table}"
    );
    // Every modified case is quieter in total than the reference, Foundation 2 the most.
    let quietest = (1..5).min_by(|&a, &b| total(&rows[a]).total_cmp(&total(&rows[b])));
    assert_eq!(quietest, Some(3), "{table}");
    assert!(
        rows[1..].iter().all(|r| total(r) < total(&rows[0])),
        "{table}"
    );
}
