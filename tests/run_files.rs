//! Damaged run directories: `resume` recovers a torn last row of the evaluation log
//! exactly and refuses every other kind of damage with a message naming the file (and the
//! line of the log), never continuing from a silently wrong state.

use quietwheel_tests::*;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

const CONFIG: &str = r#"
[run]
name = "files"
seed = 9
objective = "rastrigin"

[ga]
population = 12
max_generations = 6

[[genes]]
name = "layers"
lower = 1
upper = 3
integer = true

[[genes]]
name = "x1"
lower = -5.12
upper = 5.12

[[genes]]
name = "x2"
lower = -5.12
upper = 5.12
active_when = { gene = "layers", at_least = 2 }

[problem.constrained_rastrigin]
min_sum = -100.0
cost_ms = 0
"#;

/// A finished run to damage copies of.
fn finished_run(dir: &Path) -> PathBuf {
    let config = write_config(dir, "files", CONFIG);
    run_embedded(dir, "original", &config, "files-original", 1)
}

fn copy_run(from: &Path, to: &Path) {
    let _ = std::fs::remove_dir_all(to);
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        if entry.file_type().unwrap().is_file() {
            std::fs::copy(entry.path(), to.join(entry.file_name())).unwrap();
        }
    }
}

/// `resume` of a run directory: exit status and stderr.
fn resume(run_dir: &Path) -> (Option<i32>, String) {
    let out = Command::new(binary("quietwheel-master"))
        .args([
            "resume",
            &run_dir.display().to_string(),
            "--local-workers",
            "1",
        ])
        .args(loopback(Some(free_port()), &[]))
        .env("RUST_LOG", "warn,zenoh=warn")
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

fn edit_checkpoint(run_dir: &Path, edit: impl FnOnce(&mut Value)) {
    let path = run_dir.join("checkpoint.json");
    let mut checkpoint: Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    edit(&mut checkpoint);
    std::fs::write(&path, serde_json::to_vec_pretty(&checkpoint).unwrap()).unwrap();
}

fn log_lines(run_dir: &Path) -> Vec<String> {
    std::fs::read_to_string(run_dir.join("evaluations.csv"))
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect()
}

fn write_log(run_dir: &Path, lines: &[String]) {
    let mut text = lines.join("\n");
    text.push('\n');
    std::fs::write(run_dir.join("evaluations.csv"), text).unwrap();
}

/// Changes one digit of the first objective value of log row `row` (1 = first data row)
/// into another plausible value.
fn change_a_number(run_dir: &Path, row: usize) {
    let mut lines = log_lines(run_dir);
    let line = &mut lines[row];
    let mut fields: Vec<String> = line.split(',').map(str::to_string).collect();
    let value: f64 = fields[4].parse().expect("the row's first objective");
    fields[4] = format!("{}", value + 0.5);
    *line = fields.join(",");
    write_log(run_dir, &lines);
}

#[test]
fn damaged_run_files_are_recovered_exactly_or_refused_by_name() {
    let dir = scratch("run-files");
    let original = finished_run(&dir);
    let reference = reproducible_result(&original);
    let rows = log_lines(&original).len() - 1;
    assert!(rows > 20, "{rows} rows");

    type Damage = fn(&Path);
    let refused: Vec<(&str, Damage, &str)> = vec![
        (
            "last row changed",
            |d| change_a_number(d, log_lines(d).len() - 1),
            "evaluations.csv line",
        ),
        (
            "middle row changed",
            |d| change_a_number(d, 5),
            "evaluations.csv line 6",
        ),
        (
            "middle row removed",
            |d| {
                let mut lines = log_lines(d);
                lines.remove(7);
                write_log(d, &lines);
            },
            "evaluations.csv",
        ),
        (
            "log cut to its header",
            |d| {
                let lines = log_lines(d);
                write_log(d, &lines[..1]);
            },
            "evaluations.csv holds",
        ),
        (
            "log cut to zero bytes",
            |d| {
                std::fs::write(d.join("evaluations.csv"), b"").unwrap();
            },
            "evaluations.csv is empty",
        ),
        (
            "gene out of bounds",
            |d| {
                edit_checkpoint(d, |c| {
                    c["population"][0][1] = Value::from(7.5);
                })
            },
            "checkpoint.json",
        ),
        (
            "short genome",
            |d| {
                edit_checkpoint(d, |c| {
                    c["population"][2].as_array_mut().unwrap().pop();
                })
            },
            "checkpoint.json",
        ),
        (
            "shorter population",
            |d| {
                edit_checkpoint(d, |c| {
                    c["population"].as_array_mut().unwrap().pop();
                })
            },
            "checkpoint.json",
        ),
        (
            "generation changed",
            |d| {
                edit_checkpoint(d, |c| {
                    c["generation"] = Value::from(c["generation"].as_u64().unwrap() - 2);
                })
            },
            "checkpoint.json",
        ),
        (
            "best changed",
            |d| {
                edit_checkpoint(d, |c| {
                    let best = c["best"]["objective"].as_f64().unwrap();
                    c["best"]["objective"] = Value::from(best * 0.5);
                })
            },
            "checkpoint.json",
        ),
        (
            "seed changed",
            |d| {
                edit_checkpoint(d, |c| {
                    c["seed"] = Value::from(10);
                })
            },
            "checkpoint.json",
        ),
    ];
    for (name, damage, needle) in refused {
        let copy = dir.join(name.replace(' ', "-"));
        copy_run(&original, &copy);
        damage(&copy);
        let (code, stderr) = resume(&copy);
        assert_eq!(code, Some(1), "{name}: {stderr}");
        assert!(
            stderr.contains(needle),
            "{name}: expected {needle:?} in {stderr}"
        );
    }

    // A write cut short after the last checkpoint (a crash in the next generation): the
    // torn row is removed and the run is exactly the undamaged one.
    let copy = dir.join("torn-last-row");
    copy_run(&original, &copy);
    let mut log = std::fs::read(copy.join("evaluations.csv")).unwrap();
    let kept = log.len();
    log.extend_from_slice(b"6,3,99,feasible,1.2");
    std::fs::write(copy.join("evaluations.csv"), &log).unwrap();
    let (code, stderr) = resume(&copy);
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(
        std::fs::read(copy.join("evaluations.csv")).unwrap().len(),
        kept
    );
    assert_eq!(reproducible_result(&copy), reference);
    // And the undamaged directory resumes as it is.
    let (code, stderr) = resume(&original);
    assert_eq!(code, Some(0), "{stderr}");
}
