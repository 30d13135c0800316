//! Hardening of the `gearlab` binary (issue 13): writes stay below `--out`, work is bounded
//! before it starts, and `--json` holds on every path (usage errors included). Each test runs
//! the real binary; each one failed on the main branch before the fix (f1897a8): the
//! stems `..` and `.` wrote into the parent of `--out` and into `--out` itself, the hostile
//! simulation values hung or aborted (exit 134), usage errors printed nothing on stdout, and
//! `--seconds -1` was read as a flag. `docs/robustness.md` points at these tests.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)
}

/// A fresh folder (tests run in parallel: nothing is shared).
fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gearlab-harden-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The outcome of one run.
struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
    wall: Duration,
}

impl Run {
    /// stdout as exactly one JSON object.
    fn json(&self) -> Value {
        serde_json::from_str(self.stdout.trim()).unwrap_or_else(|e| {
            panic!(
                "stdout is not one JSON object ({e}): {:?}\nstderr: {}",
                self.stdout, self.stderr
            )
        })
    }

    /// The message of a failure: exit `code`, stdout exactly `{"error": "…"}`.
    fn error(&self, code: i32) -> String {
        assert_eq!(
            self.code,
            Some(code),
            "exit code (stdout {:?}, stderr {})",
            self.stdout,
            self.stderr
        );
        let v = self.json();
        assert_eq!(
            v.as_object().map(|o| o.len()),
            Some(1),
            "error output must be exactly {{\"error\": …}}: {v}"
        );
        v["error"].as_str().unwrap().to_string()
    }
}

/// Runs `gearlab ARGS` in `cwd`, killed after `limit` (a hang fails the test, it does not
/// block it).
fn run_in(cwd: &Path, args: &[&str], limit: Duration) -> Run {
    let started = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_gearlab"))
        .args(args)
        .current_dir(cwd)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("gearlab {args:?} still running after {limit:?}: no bound on its work");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = child.wait_with_output().unwrap();
    let r = Run {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        wall: started.elapsed(),
    };
    assert!(
        !r.stderr.contains("panicked") && !r.stderr.contains("memory allocation"),
        "gearlab {args:?} crashed:\n{}",
        r.stderr
    );
    r
}

fn run(args: &[&str]) -> Run {
    run_in(&repo(""), args, Duration::from_secs(300))
}

/// Every file below `dir` (relative paths, sorted).
fn tree(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            out.push(p.strip_prefix(dir).unwrap().display().to_string());
            if e.file_type().unwrap().is_dir() {
                stack.push(p);
            }
        }
    }
    out.sort();
    out
}

const RIG: &str = r#"
sample_rate_hz = 5000.0
[channels]
acc = 0
tach = 1
[tach]
channel = "tach"
pulses_per_rev = 2
shaft = "input"
[shafts.input]
ratio_to_tach = 1.0
gear_teeth = [20]
"#;

/// 4 s at 5 kHz of a 12.5 rev/s shaft: acc = cos(2π·20φ), tach a 2-per-rev sine (a file
/// `analyze` averages).
fn signal_text() -> String {
    let fs = 5000.0;
    let mut s = String::from("acc tach\n");
    for i in 0..20_000 {
        let phi = 12.5 * f64::from(i) / fs;
        let acc = (2.0 * PI * 20.0 * phi).cos();
        let tach = (2.0 * PI * 2.0 * phi).sin();
        s.push_str(&format!("{acc:.9e} {tach:.9e}\n"));
    }
    s
}

/// Issue 13: a file `...txt` (stem `..`) wrote its outputs into the parent of `--out`, `..txt`
/// (stem `.`) into `--out` itself, and two files of one stem shared (overwrote) a folder.
#[test]
fn analyze_folders_from_stems_stay_below_out_and_are_distinct() {
    let d = tmp("stems");
    std::fs::write(d.join("rig.toml"), RIG).unwrap();
    let text = signal_text();
    let base = d.join("base");
    std::fs::create_dir_all(base.join("a")).unwrap();
    std::fs::create_dir_all(base.join("b")).unwrap();
    let files = [
        base.join("...txt"),
        base.join("..txt"),
        base.join("a/x.txt"),
        base.join("b/x.txt"),
        base.join("b/X.txt"),
    ];
    for f in &files {
        std::fs::write(f, &text).unwrap();
    }
    let before = tree(&base);
    let out = base.join("out");
    let mut args = vec![
        "--json".to_string(),
        "analyze".into(),
        "--rig".into(),
        d.join("rig.toml").display().to_string(),
        "--out".into(),
        out.display().to_string(),
    ];
    args.extend(files.iter().map(|f| f.display().to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let r = run_in(&d, &args, Duration::from_secs(300));
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let v = r.json();
    // Nothing new beside `out` in its parent.
    let after: Vec<String> = tree(&base)
        .into_iter()
        .filter(|p| !p.starts_with("out"))
        .collect();
    assert_eq!(after, before, "files written outside --out");
    // `--out` holds the run summary and one folder per file, nothing else at its top.
    let mut top: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    top.sort();
    assert_eq!(top.len(), files.len() + 1, "{top:?}");
    assert!(top.contains(&"analyze.json".to_string()), "{top:?}");
    for name in top.iter().filter(|n| *n != "analyze.json") {
        assert!(!name.starts_with('.'), "hidden or dot folder {name:?}");
        assert!(
            out.join(name).join("summary.json").is_file(),
            "{name}: no summary"
        );
    }
    // Each file's summary names its own file: no folder was shared.
    let listed: Vec<String> = v["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| {
            Path::new(f["outputs"]["sa_csv"].as_str().unwrap())
                .parent()
                .unwrap()
                .display()
                .to_string()
        })
        .collect();
    let mut distinct = listed.clone();
    distinct.sort();
    distinct.dedup();
    assert_eq!(distinct.len(), files.len(), "{listed:?}");
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue 13: a write that fails half-way left its temporary file behind. Here the final name
/// `sa.csv` is taken by a folder: the rename fails, the error names the file, and no
/// temporary file stays anywhere below `--out`.
#[test]
fn a_failed_write_names_the_file_and_leaves_no_temporary() {
    let d = tmp("failwrite");
    std::fs::write(d.join("rig.toml"), RIG).unwrap();
    std::fs::write(d.join("sig.txt"), signal_text()).unwrap();
    let out = d.join("out");
    std::fs::create_dir_all(out.join("sig/sa.csv/blocker")).unwrap();
    let r = run_in(
        &d,
        &[
            "--json", "analyze", "--rig", "rig.toml", "--out", "out", "sig.txt",
        ],
        Duration::from_secs(300),
    );
    let msg = r.error(1);
    assert!(msg.contains("sa.csv"), "{msg}");
    let left: Vec<String> = tree(&d).into_iter().filter(|p| p.contains("tmp")).collect();
    assert!(left.is_empty(), "temporary files left: {left:?}");
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue 13: `fit --out <existing dir>` left `.models.<pid>.tmp` (1.1 MB) in the working
/// directory. Now: a clear error naming the folder, and nothing written.
#[test]
fn fit_out_an_existing_folder_is_refused_and_leaves_nothing() {
    let d = tmp("fitdir");
    let dir = d.join("models");
    std::fs::create_dir_all(&dir).unwrap();
    let rig = repo("configs/phm09-helical.toml");
    let clip = repo("fixtures/phm09/helical1_30hz_High_1_clip.zip");
    let r = run_in(
        &d,
        &[
            "--json",
            "fit",
            "--rig",
            rig.to_str().unwrap(),
            "--healthy",
            clip.to_str().unwrap(),
            "--revs-per-block",
            "2",
            "--out",
            "models",
        ],
        Duration::from_secs(300),
    );
    let msg = r.error(1);
    assert!(msg.contains("models") && msg.contains("folder"), "{msg}");
    assert!(tree(&d) == ["models"], "left behind: {:?}", tree(&d));
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue 13: `analyze --samples-per-rev 67108864` aborted (exit 134, "memory allocation of
/// N bytes failed"). Now refused before any file is read, naming the option and the limit.
#[test]
fn analyze_samples_per_rev_is_bounded() {
    let d = tmp("spr");
    std::fs::write(d.join("rig.toml"), RIG).unwrap();
    std::fs::write(d.join("sig.txt"), signal_text()).unwrap();
    let r = run_in(
        &d,
        &[
            "--json",
            "analyze",
            "--rig",
            "rig.toml",
            "--samples-per-rev",
            "67108864",
            "--out",
            "out",
            "sig.txt",
        ],
        Duration::from_secs(60),
    );
    let msg = r.error(1);
    assert!(
        msg.contains("--samples-per-rev") && msg.contains("1048576"),
        "{msg}"
    );
}

/// A model config: the embedded paper rig with `[simulation]` lines replaced.
fn model_with(dir: &Path, name: &str, replace: &[(&str, &str)]) -> PathBuf {
    let mut text = std::fs::read_to_string(repo("crates/experiment/configs/paper-helical.toml"))
        .unwrap_or_else(|_| std::fs::read_to_string(repo("configs/paper-helical.toml")).unwrap());
    for (from, to) in replace {
        assert!(text.contains(from), "{from:?} not in the paper config");
        text = text.replace(from, to);
    }
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Issue 13: `simulate --speed-rps 1e9`, `--transient-s 1e9`, `modal_step_s = 1e-15`, rk4
/// `fixed_step_s = 1e-12` hung; `tach_pulses_per_rev = 1000000000` aborted; `--speed-rps
/// 1e5` and `sample_rate_hz = 10` wrote aliased records. Each now fails within seconds
/// naming its key and limit, and writes nothing.
#[test]
fn simulate_work_is_bounded_before_it_starts() {
    let d = tmp("bounds");
    let modal = model_with(
        &d,
        "modal.toml",
        &[("modal_step_s = 3e-6", "modal_step_s = 1e-15")],
    );
    let rk4 = model_with(
        &d,
        "rk4.toml",
        &[
            ("solver = \"modal\"", "solver = \"rk4\""),
            ("fixed_step_s = 2e-6", "fixed_step_s = 1e-12"),
        ],
    );
    let slow_rate = model_with(
        &d,
        "rate.toml",
        &[("sample_rate_hz = 50000.0", "sample_rate_hz = 10.0")],
    );
    let tach = model_with(
        &d,
        "tach.toml",
        &[(
            "tach_pulses_per_rev = 1",
            "tach_pulses_per_rev = 1000000000",
        )],
    );
    let p = |p: &Path| p.display().to_string();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["--speed-rps".into(), "1e9".into()],
            "simulation.speed_rps",
        ),
        (vec!["--speed-rps".into(), "1e5".into()], "alias"),
        (
            vec!["--transient-s".into(), "1e9".into()],
            "simulation.transient_s",
        ),
        (vec![p(&modal)], "simulation.modal_step_s"),
        (vec![p(&rk4)], "simulation.fixed_step_s"),
        (vec![p(&slow_rate)], "alias"),
        (vec![p(&tach)], "simulation.tach_pulses_per_rev"),
        (
            vec!["--seconds".into(), "1e-9".into()],
            "recorded samples: at least 4",
        ),
    ];
    for (extra, needle) in cases {
        let out = d.join("out");
        let mut args = vec![
            "--json".to_string(),
            "simulate".into(),
            "--out".into(),
            p(&out),
        ];
        args.extend(extra.iter().cloned());
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let r = run_in(&d, &a, Duration::from_secs(120));
        let msg = r.error(1);
        assert!(msg.contains(needle), "{extra:?}: {needle:?} not in {msg}");
        assert!(
            msg.contains("at most")
                || msg.contains("at least")
                || msg.contains("Nyquist")
                || msg.contains("half of"),
            "{extra:?}: no limit named: {msg}"
        );
        assert!(!out.exists(), "{extra:?}: output written despite {msg}");
        assert!(r.wall < Duration::from_secs(60), "{extra:?}: {:?}", r.wall);
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue 13: a face width of 1e-12 mm passed `geometry` and `stiffness` without a word (only
/// `simulate` refused it). Now both warn, on stderr and in the JSON `warnings` array.
#[test]
fn a_sliver_face_width_is_warned_about_in_geometry_and_stiffness() {
    let d = tmp("sliver");
    let cfg = model_with(
        &d,
        "sliver.toml",
        &[("face_width_mm = ", "face_width_mm = 1e-12 # ")],
    );
    for sub in ["geometry", "stiffness"] {
        let r = run_in(
            &d,
            &["--json", sub, cfg.to_str().unwrap()],
            Duration::from_secs(300),
        );
        assert_eq!(r.code, Some(0), "{sub}: {}", r.stderr);
        let v = r.json();
        let w = v["warnings"].as_array().unwrap();
        assert!(
            w.iter()
                .any(|w| w.as_str().unwrap().contains("gear.face_width_mm")),
            "{sub}: {v}"
        );
        assert!(r.stderr.contains("warning: gear.face_width_mm"), "{sub}");
        if sub == "stiffness" {
            assert!(
                w.iter()
                    .any(|w| w.as_str().unwrap().contains("`simulate` would refuse")),
                "{v}"
            );
        }
    }
    // A sound config has an empty `warnings` array (always present under --json).
    let r = run_in(&d, &["--json", "geometry"], Duration::from_secs(60));
    assert_eq!(r.json()["warnings"], serde_json::json!([]));
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue 13: clap usage errors (missing `--out`, a bad enum value, an unknown subcommand,
/// `--out ''`) exited 2 with nothing on stdout under `--json`. Now: one `{"error": …}`,
/// exit 2; a command that fails after parsing exits 1.
#[test]
fn usage_errors_keep_the_json_contract_with_exit_code_2() {
    let cases: [(&[&str], &str); 5] = [
        (&["--json", "simulate"], "--out"),
        (&["--json", "frobnicate"], "frobnicate"),
        (
            &[
                "--json",
                "fit",
                "--rig",
                "r.toml",
                "--healthy",
                "h.txt",
                "--out",
                "m.json",
                "--calibration",
                "bogus",
            ],
            "bogus",
        ),
        (&["--json", "simulate", "--out", ""], "--out"),
        (
            &["simulate", "--json", "--seconds", "abc", "--out", "o"],
            "abc",
        ),
    ];
    for (args, needle) in cases {
        let r = run(args);
        let msg = r.error(2);
        assert!(msg.contains(needle), "{args:?}: {msg}");
        assert!(!msg.starts_with("error:"), "{msg}");
    }
    // Without --json the usage error stays clap's text on stderr, stdout empty.
    let r = run(&["simulate"]);
    assert_eq!(r.code, Some(2));
    assert!(
        r.stdout.is_empty() && r.stderr.contains("--out"),
        "{}",
        r.stderr
    );
    // Help is not a failure.
    let r = run(&["--json", "--help"]);
    assert_eq!(r.code, Some(0));
    // A failure after parsing: exit 1.
    let r = run(&["--json", "geometry", "/nonexistent/model.toml"]);
    assert!(r.error(1).contains("/nonexistent/model.toml"));
}

/// Issue 13: `--seconds -1` was taken for a flag ("unexpected argument '-1'"), so the real
/// message never showed. Negative numbers are now values, then validated.
#[test]
fn negative_option_values_reach_their_check() {
    let d = tmp("neg");
    for (flag, v, needle) in [
        ("--seconds", "-1", "seconds must be positive"),
        ("--speed-rps", "-45", "speed rps must be positive"),
        (
            "--transient-s",
            "-0.5",
            "transient s must be finite and at least 0",
        ),
    ] {
        let r = run_in(
            &d,
            &["--json", "simulate", flag, v, "--out", "o"],
            Duration::from_secs(60),
        );
        let msg = r.error(1);
        assert!(msg.contains(needle) && msg.contains(v), "{flag} {v}: {msg}");
    }
    assert!(!d.join("o").exists());
    // A negative count is a usage error naming the value (usize), not an unknown flag.
    let r = run(&["--json", "stiffness", "--points", "-5"]);
    let msg = r.error(2);
    assert!(
        msg.contains("-5") && !msg.contains("unexpected argument"),
        "{msg}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue 13: `simulate --stem ../../X` (or an absolute stem) wrote the record anywhere.
#[test]
fn simulate_refuses_unsafe_stems_before_any_work() {
    let d = tmp("stem");
    for stem in ["../../X", "/tmp/abs", "..", ".hidden", "a/b", ""] {
        let r = run_in(
            &d,
            &["--json", "simulate", "--stem", stem, "--out", "o"],
            Duration::from_secs(60),
        );
        let msg = r.error(1);
        assert!(msg.contains("--stem"), "{stem:?}: {msg}");
        assert!(
            r.wall < Duration::from_secs(20),
            "{stem:?}: refused only after simulating"
        );
    }
    assert_eq!(tree(&d), Vec::<String>::new());
    let _ = std::fs::remove_dir_all(&d);
}

/// Catalogue state names become file names in `faults --plot` and `stiffness --out`: a state
/// named `../evil` must not write outside the folder.
#[test]
fn state_names_from_a_catalogue_stay_below_the_plot_folder() {
    let d = tmp("states");
    let cat = std::fs::read_to_string(repo("configs/faults.toml")).unwrap();
    let evil = cat.replacen("name = \"BT3\"", "name = \"../evil\"", 1);
    assert_ne!(cat, evil, "no BT3 state in the catalogue");
    std::fs::write(d.join("evil.toml"), evil).unwrap();
    let r = run_in(
        &d,
        &[
            "--json",
            "faults",
            "--catalogue",
            "evil.toml",
            "--plot",
            "plots",
            "--slices",
            "8",
            "--heights",
            "6",
        ],
        Duration::from_secs(300),
    );
    if r.code == Some(0) {
        let outside: Vec<String> = tree(&d)
            .into_iter()
            .filter(|p| !p.starts_with("plots") && p != "evil.toml")
            .collect();
        assert!(outside.is_empty(), "written outside --plot: {outside:?}");
        assert!(d.join("plots/mask-_._evil.png").is_file(), "{:?}", tree(&d)); // PNG is the default format
    } else {
        // A catalogue may refuse such a name itself: then it must say so.
        assert!(r.error(1).contains("evil"));
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// `geometry --slices 1000000000` and `faults --slices 100000 --heights 100000` aborted
/// (exit 134, "memory allocation of 8000000000 bytes failed"). Now refused, naming the
/// option and the limit (the stiffness model's own `slices` bound, 1..=10000).
#[test]
fn geometry_and_fault_grids_are_bounded() {
    let cases: [(&[&str], &str); 3] = [
        (
            &["--json", "geometry", "--slices", "1000000000"],
            "--slices 1000000000: must be in 1..=10000",
        ),
        (
            &["--json", "faults", "--slices", "100000"],
            "--slices 100000: must be in 1..=10000",
        ),
        (
            &[
                "--json",
                "faults",
                "--slices",
                "10000",
                "--heights",
                "10000",
            ],
            "at most 10000000",
        ),
    ];
    for (args, needle) in cases {
        let r = run_in(&repo(""), args, Duration::from_secs(60));
        let msg = r.error(1);
        assert!(msg.contains(needle), "{args:?}: {msg}");
    }
}

/// A device or a folder given as a config (`simulate /dev/zero`, `catalogue = "/dev/zero"`)
/// was read without end (memory exhausted). Config files are now read only when regular and
/// at most 16 MiB.
#[cfg(unix)]
#[test]
fn a_device_or_folder_as_config_is_refused_before_reading() {
    let d = tmp("device");
    let cfg = model_with(
        &d,
        "devcat.toml",
        &[("[gear]", "catalogue = \"/dev/zero\"\n[gear]")],
    );
    let cases: [(Vec<&str>, &str); 3] = [
        (
            vec!["--json", "geometry", "/dev/zero"],
            "/dev/zero: not a regular file",
        ),
        (
            vec!["--json", "simulate", cfg.to_str().unwrap(), "--out", "o"],
            "/dev/zero: not a regular file",
        ),
        (
            vec!["--json", "experiment", "/tmp", "--dry-run"],
            "/tmp: not a regular file",
        ),
    ];
    for (args, needle) in cases {
        let r = run_in(&d, &args, Duration::from_secs(60));
        let msg = r.error(1);
        assert!(msg.contains(needle), "{args:?}: {msg}");
    }
    let _ = std::fs::remove_dir_all(&d);
}
