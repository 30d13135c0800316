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

// ---- The rest of issue 13's list on the real binary (the audit of this session). Before,
// each of these was covered by a library test only; each test below failed on f1897a8 as its
// comment says.

/// Temporary files below `dir`: the old `.NAME.PID.tmp` and the current `*.gearlab-tmp`.
fn temps_below(dir: &Path) -> Vec<String> {
    tree(dir)
        .into_iter()
        .filter(|p| p.ends_with(".tmp") || p.contains("gearlab-tmp"))
        .collect()
}

/// `gearlab --json ARGS` through `sh -c`, so the shell can prepare the process (`exec` keeps
/// the shell's pid: `$$` is the pid gearlab will have).
fn run_sh(cwd: &Path, script: &str) -> Run {
    let started = Instant::now();
    let out = Command::new("sh")
        .arg("-c")
        .arg(script)
        .current_dir(cwd)
        .env("GEARLAB", env!("CARGO_BIN_EXE_gearlab"))
        .output()
        .unwrap();
    let r = Run {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        wall: started.elapsed(),
    };
    assert!(!r.stderr.contains("panicked"), "{script}: {}", r.stderr);
    r
}

/// `analyze --rig RIG FILE --out OUT` in `d` (rig text written to `d/rig.toml`).
fn analyze_with(d: &Path, rig: &str, file: &Path, out: &str, extra: &[&str]) -> Run {
    std::fs::write(d.join("rig.toml"), rig).unwrap();
    let mut args = vec![
        "--json",
        "analyze",
        "--rig",
        "rig.toml",
        file.to_str().unwrap(),
        "--out",
        out,
    ];
    args.extend_from_slice(extra);
    run_in(d, &args, Duration::from_secs(120))
}

/// Issue 13: temporary files were `DIR/.<name>.<pid>.tmp`, opened without exclusive create, so
/// a symlink planted at that name made gearlab write through it. Reference: symlinks to a
/// victim file outside `--out` planted at the old names of gearlab's own pid (the shell
/// `exec`s gearlab, so `$$` is its pid) for `analyze.json` and the per-file outputs; the victim
/// must be unchanged and the outputs complete. On f1897a8 the victim received the JSON.
#[cfg(unix)]
#[test]
fn symlinks_planted_at_the_old_temporary_names_are_not_followed() {
    let d = tmp("plant");
    std::fs::write(d.join("sig.txt"), signal_text()).unwrap();
    std::fs::write(d.join("rig.toml"), RIG).unwrap();
    std::fs::write(d.join("victim"), "precious").unwrap();
    std::fs::create_dir_all(d.join("out/sig")).unwrap();
    let mut script = String::new();
    for name in [
        "analyze.json",
        "sig/summary.json",
        "sig/sa.csv",
        "sig/sa.npy",
    ] {
        let (dir, file) = name.rsplit_once('/').unwrap_or(("", name));
        let dir = if dir.is_empty() {
            "out".to_string()
        } else {
            format!("out/{dir}")
        };
        script.push_str(&format!("ln -s \"$PWD/victim\" {dir}/.{file}.$$.tmp; "));
    }
    script.push_str("exec \"$GEARLAB\" --json analyze --rig rig.toml sig.txt --out out");
    let r = run_sh(&d, &script);
    assert_eq!(r.code, Some(0), "{}\n{}", r.stdout, r.stderr);
    assert_eq!(
        std::fs::read_to_string(d.join("victim")).unwrap(),
        "precious"
    );
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("out/sig/summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["averaged"], true, "{summary}");
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue 13: after ENOSPC or EFBIG the temporary files stayed. Reference: a file-size limit
/// of 8 KiB (`ulimit -f 16`, SIGXFSZ ignored so the write returns EFBIG) below the size of
/// `sa.csv`: the run fails naming the file, and no temporary file is left (f1897a8 left
/// `.sa.csv.<pid>.tmp`).
#[cfg(unix)]
#[test]
fn a_write_failing_with_efbig_names_the_file_and_leaves_no_temporary() {
    let d = tmp("efbig");
    std::fs::write(d.join("sig.txt"), signal_text()).unwrap();
    std::fs::write(d.join("rig.toml"), RIG).unwrap();
    let r = run_sh(
        &d,
        "trap '' XFSZ; ulimit -f 16; exec \"$GEARLAB\" --json analyze --rig rig.toml sig.txt --out out",
    );
    let msg = r.error(1);
    assert!(msg.contains("sa.csv") && msg.contains("too large"), "{msg}");
    assert!(temps_below(&d).is_empty(), "left: {:?}", temps_below(&d));
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue 13: a rig `ratio_to_tach = 1e12` (or the same in a record's sidecar) aborted with
/// "memory allocation of N bytes failed" (exit 134). Reference: the rig's bound
/// (0.0001..=10000) named with the field, before any file is analysed.
#[test]
fn huge_shaft_ratios_in_a_rig_or_a_record_are_refused_naming_the_field() {
    let d = tmp("ratio");
    std::fs::write(d.join("sig.txt"), signal_text()).unwrap();
    let r = analyze_with(
        &d,
        &RIG.replace("ratio_to_tach = 1.0", "ratio_to_tach = 1e12"),
        &d.join("sig.txt"),
        "out",
        &[],
    );
    let msg = r.error(1);
    assert!(
        msg.contains("shafts.input.ratio_to_tach") && msg.contains("10000"),
        "{msg}"
    );
    // the same in a record sidecar
    let rec = d.join("rec");
    std::fs::create_dir_all(&rec).unwrap();
    for e in std::fs::read_dir(repo("fixtures/sim/sim_ct2_45")).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), rec.join(e.file_name())).unwrap();
    }
    let side = rec.join("record.json");
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&side).unwrap()).unwrap();
    v["shafts"]["output"] = serde_json::json!(1e12);
    std::fs::write(&side, v.to_string()).unwrap();
    let r = run_in(
        &d,
        &["--json", "analyze", side.to_str().unwrap(), "--out", "out2"],
        Duration::from_secs(120),
    );
    let msg = r.error(1);
    assert!(
        msg.contains("ratio_to_tach") && msg.contains("1e12"),
        "{msg}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue 13: a zip of 4.4 MB holding 3 GB of valid rows aborted. Reference: the byte cap of
/// a zip member, lowered to 1 MB through `GEARLAB_MAX_INPUT_BYTES` for a 16 MB member; the
/// error names the member, the limit and the variable, and comes within the time bound.
#[test]
fn a_zip_member_above_the_byte_cap_stops_at_the_cap() {
    use std::io::Write as _;
    let d = tmp("zipcap");
    let zpath = d.join("big.zip");
    let mut z = zip::ZipWriter::new(std::fs::File::create(&zpath).unwrap());
    z.start_file(
        "big.txt",
        zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated),
    )
    .unwrap();
    z.write_all(b"acc tach\n").unwrap();
    for _ in 0..2_000 {
        z.write_all("1.0 0.0\n".repeat(1000).as_bytes()).unwrap();
    }
    z.finish().unwrap();
    assert!(std::fs::metadata(&zpath).unwrap().len() < 1_000_000);
    std::fs::write(d.join("rig.toml"), RIG).unwrap();
    let started = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_gearlab"))
        .args([
            "--json", "analyze", "--rig", "rig.toml", "big.zip", "--out", "out",
        ])
        .current_dir(&d)
        .env("GEARLAB_MAX_INPUT_BYTES", "1000000")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    while child.try_wait().unwrap().is_none() {
        assert!(started.elapsed() < Duration::from_secs(120), "no bound");
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let msg = v["error"].as_str().unwrap();
    assert!(
        msg.contains("big.zip")
            && msg.contains("1000000 bytes")
            && msg.contains("GEARLAB_MAX_INPUT_BYTES"),
        "{msg}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// A 16-bit PCM WAV of `channels` channels at `rate` Hz (the header written by hand after the
/// RIFF/WAVE format: fmt chunk of 16 bytes, then data).
fn wav_bytes(rate: u32, frames: &[[i16; 2]]) -> Vec<u8> {
    let data: Vec<u8> = frames
        .iter()
        .flat_map(|f| f.iter().flat_map(|s| s.to_le_bytes()))
        .collect();
    let mut b = Vec::new();
    b.extend_from_slice(b"RIFF");
    b.extend_from_slice(&(36 + data.len() as u32).to_le_bytes());
    b.extend_from_slice(b"WAVEfmt ");
    b.extend_from_slice(&16u32.to_le_bytes());
    b.extend_from_slice(&1u16.to_le_bytes()); // PCM
    b.extend_from_slice(&2u16.to_le_bytes()); // channels
    b.extend_from_slice(&rate.to_le_bytes());
    b.extend_from_slice(&(rate * 4).to_le_bytes()); // bytes per second
    b.extend_from_slice(&4u16.to_le_bytes()); // block align
    b.extend_from_slice(&16u16.to_le_bytes()); // bits
    b.extend_from_slice(b"data");
    b.extend_from_slice(&(data.len() as u32).to_le_bytes());
    b.extend_from_slice(&data);
    b
}

/// Issue 13: a WAV whose header says 8000 Hz (or 0) was read at the rig's rate without a
/// word. Reference: the signal of `signal_text` as 16-bit PCM; the rig says 5000 Hz. 8000 Hz is
/// an error naming both rates and the rig key that decides; 0 Hz is an error, not a rate.
#[test]
fn a_wav_rate_that_disagrees_with_the_rig_is_an_error() {
    let d = tmp("wav");
    let frames: Vec<[i16; 2]> = signal_text()
        .lines()
        .skip(1)
        .map(|l| {
            let mut it = l.split(' ').map(|x| x.parse::<f64>().unwrap());
            let (a, t) = (it.next().unwrap(), it.next().unwrap());
            [(a * 20000.0) as i16, (t * 20000.0) as i16]
        })
        .collect();
    for rate in [8000u32, 0] {
        let f = d.join(format!("r{rate}.wav"));
        std::fs::write(&f, wav_bytes(rate, &frames)).unwrap();
        let r = analyze_with(&d, RIG, &f, "out", &[]);
        let msg = r.error(1);
        assert!(msg.contains(&format!("r{rate}.wav")), "{msg}");
        if rate == 8000 {
            assert!(
                msg.contains("8000 Hz")
                    && msg.contains("5000 Hz")
                    && msg.contains("sample_rate_from"),
                "{msg}"
            );
        }
    }
    // told which wins (here the rig), the file is read
    let r = analyze_with(
        &d,
        &format!("sample_rate_from = \"rig\"\n{RIG}"),
        &d.join("r8000.wav"),
        "out-rig",
        &[],
    );
    assert_eq!(r.code, Some(0), "{} {}", r.stdout, r.stderr);
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue 13: rig rates of 1e300 or 1e-300 Hz were accepted, and `hysteresis = 1e300` printed
/// 301 digits. Reference: the rig's bounds (1 Hz..=1 GHz, hysteresis in [0, 0.5)) named with
/// the field; numbers beyond 12 characters printed in exponent form.
#[test]
fn absurd_rig_rates_and_hysteresis_are_refused_compactly() {
    let d = tmp("rates");
    std::fs::write(d.join("sig.txt"), signal_text()).unwrap();
    for (from, to, field, shown) in [
        (
            "sample_rate_hz = 5000.0",
            "sample_rate_hz = 1e300",
            "sample_rate_hz",
            "1e300",
        ),
        (
            "sample_rate_hz = 5000.0",
            "sample_rate_hz = 1e-300",
            "sample_rate_hz",
            "1e-300",
        ),
        (
            "shaft = \"input\"",
            "shaft = \"input\"\nhysteresis = 1e300",
            "tach.hysteresis",
            "1e300",
        ),
    ] {
        let r = analyze_with(&d, &RIG.replace(from, to), &d.join("sig.txt"), "out", &[]);
        let msg = r.error(1);
        assert!(msg.contains(field) && msg.contains(shown), "{to}: {msg}");
        assert!(!msg.contains("0000000000"), "{to}: long number in {msg}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue 13: a rig with two gears of one tooth count on a shaft, a shaft without gears, a ratio
/// that contradicts the teeth and `default_channel = "tach"` were accepted without a word
/// (`Rig::warnings()` existed, nothing printed it), and a `(3, N)` `.npy` was read without
/// saying how. Reference: each warning named by its field, on stderr in text mode and in the
/// `warnings` array under `--json`; the channel-major note likewise. The consistent rig of
/// `RIG` gives no warning.
#[test]
fn analyze_prints_rig_warnings_and_reader_notes() {
    let d = tmp("warn");
    std::fs::write(d.join("sig.txt"), signal_text()).unwrap();
    let questionable = format!(
        "default_channel = \"tach\"\n{}",
        RIG.replace(
            "gear_teeth = [20]",
            "gear_teeth = [20, 20]\n[shafts.idle]\nratio_to_tach = 0.7\ngear_teeth = [24]\n[shafts.bare]\nratio_to_tach = 2.0\ngear_teeth = []"
        )
    );
    let r = analyze_with(&d, &questionable, &d.join("sig.txt"), "out", &[]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let w: Vec<String> = r.json()["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap().to_string())
        .collect();
    let has = |f: &str, m: &str| w.iter().any(|x| x.contains(f) && x.contains(m));
    assert!(
        has("shafts.input.gear_teeth", "two gears of 20 teeth"),
        "{w:?}"
    );
    assert!(has("shafts.bare.gear_teeth", "no gear"), "{w:?}");
    assert!(has("shafts.idle.ratio_to_tach", "not explained"), "{w:?}");
    assert!(has("default_channel", "tachometer"), "{w:?}");
    assert!(w.iter().all(|x| x.starts_with("rig.toml: ")), "{w:?}");
    // text mode: the same on stderr
    let t = run_in(
        &d,
        &["analyze", "--rig", "rig.toml", "sig.txt", "--out", "out-t"],
        Duration::from_secs(120),
    );
    assert_eq!(t.code, Some(0));
    assert_eq!(
        t.stderr.matches("warning: rig.toml: ").count(),
        w.len(),
        "{}",
        t.stderr
    );
    // a consistent rig: none
    let r = analyze_with(&d, RIG, &d.join("sig.txt"), "out-ok", &[]);
    assert_eq!(r.json()["warnings"], serde_json::json!([]), "{}", r.stdout);

    // a (3, N) array: read channel-major, and said so
    let n = 8000;
    let text = signal_text();
    let rows: Vec<(f64, f64)> = text
        .lines()
        .skip(1)
        .take(n)
        .map(|l| {
            let mut it = l.split(' ').map(|x| x.parse::<f64>().unwrap());
            (it.next().unwrap(), it.next().unwrap())
        })
        .collect();
    let mut data: Vec<u8> = Vec::new();
    for k in 0..3 {
        for (a, t) in &rows {
            let v = [*a, *t, 0.0][k];
            data.extend_from_slice(&v.to_le_bytes());
        }
    }
    let f = d.join("t3.npy");
    std::fs::write(
        &f,
        npy_with_header(
            &format!("{{'descr': '<f8', 'fortran_order': False, 'shape': (3, {n}), }}"),
            &data,
        ),
    )
    .unwrap();
    let r = analyze_with(
        &d,
        &RIG.replace("tach = 1\n", "tach = 1\nspare = 2\n"),
        &f,
        "out-npy",
        &[],
    );
    assert_eq!(r.code, Some(0), "{} {}", r.stdout, r.stderr);
    let v = r.json();
    let note = format!("3 rows × {n} columns");
    assert!(
        v["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|x| x.as_str().unwrap().contains(&note)),
        "{v}"
    );
    assert!(
        v["files"][0]["notes"][0].as_str().unwrap().contains(&note),
        "{v}"
    );
    assert!(r.stderr.contains(&note), "{}", r.stderr);
    let _ = std::fs::remove_dir_all(&d);
}

/// An `.npy` file: magic, version 1.0, the header dict padded to a multiple of 64, the data.
fn npy_with_header(dict: &str, data: &[u8]) -> Vec<u8> {
    let unpadded = 10 + dict.len() + 1;
    let pad = (64 - unpadded % 64) % 64;
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&((dict.len() + pad + 1) as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out.extend(std::iter::repeat_n(b' ', pad));
    out.push(b'\n');
    out.extend_from_slice(data);
    out
}

/// Issue 13: a malformed `.npy` header (`'fortran_order': Flase`) and trailing bytes after the
/// data were accepted. Reference: the npy format (a Python bool literal; exactly
/// `prod(shape) × itemsize` data bytes).
#[test]
fn malformed_npy_headers_and_trailing_bytes_are_named() {
    let d = tmp("npy");
    let data: Vec<u8> = (0..4000).flat_map(|i| f64::from(i).to_le_bytes()).collect();
    let flase = d.join("flase.npy");
    std::fs::write(
        &flase,
        npy_with_header(
            "{'descr': '<f8', 'fortran_order': Flase, 'shape': (2000, 2), }",
            &data,
        ),
    )
    .unwrap();
    let msg = analyze_with(&d, RIG, &flase, "out", &[]).error(1);
    assert!(
        msg.contains("flase.npy") && msg.contains("'Flase'"),
        "{msg}"
    );
    let trail = d.join("trail.npy");
    let mut more = data.clone();
    more.extend_from_slice(b"junk");
    std::fs::write(
        &trail,
        npy_with_header(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (2000, 2), }",
            &more,
        ),
    )
    .unwrap();
    let msg = analyze_with(&d, RIG, &trail, "out", &[]).error(1);
    assert!(
        msg.contains("trail.npy") && msg.contains("4 trailing byte"),
        "{msg}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue 13: decimal-comma text and CR-only line ends surfaced as pulse errors. Reference: the
/// same signal with `,` decimals and `;` separators is named as such (line 2, after the
/// header), and with `\r` line ends it is averaged like the `\n` file (same revolutions).
#[test]
fn decimal_commas_are_named_and_cr_only_line_ends_are_read() {
    let d = tmp("eol");
    let text = signal_text();
    let eu: String = text.replace('.', ",").replace(' ', ";");
    std::fs::write(d.join("eu.csv"), eu).unwrap();
    let msg = analyze_with(&d, RIG, &d.join("eu.csv"), "out", &[]).error(1);
    assert!(
        msg.contains("eu.csv:") && msg.contains("decimal commas"),
        "{msg}"
    );
    assert!(!msg.contains("pulse"), "{msg}");
    std::fs::write(d.join("lf.txt"), &text).unwrap();
    std::fs::write(d.join("cr.txt"), text.replace('\n', "\r")).unwrap();
    let lf = analyze_with(&d, RIG, &d.join("lf.txt"), "out-lf", &[]).json();
    let cr = analyze_with(&d, RIG, &d.join("cr.txt"), "out-cr", &[]).json();
    assert_eq!(cr["files"][0]["averaged"], true, "{cr}");
    assert_eq!(cr["files"][0]["revolutions"], lf["files"][0]["revolutions"]);
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue 13: a tach with 2 short pulses reported "found 0" and a wrong range. Reference: a
/// 40 s record at 5 kHz whose tach channel is 0 except two 2-sample pulses of 5 V; with 2
/// pulses per revolution that is one revolution: the message is about revolutions (not
/// "found 0"), and with one pulse it says "found 1" and the range 0..5.
#[test]
fn a_tach_with_two_short_pulses_is_not_called_empty() {
    let d = tmp("twopulse");
    let text = |pulses: &[usize]| {
        let mut s = String::from("acc tach\n");
        for i in 0..200_000usize {
            let t = if pulses.contains(&i) { 5.0 } else { 0.0 };
            s.push_str(&format!("{:.6e} {t}\n", (i as f64 * 0.1).cos()));
        }
        s
    };
    std::fs::write(d.join("two.txt"), text(&[60_000, 60_001, 140_000, 140_001])).unwrap();
    let msg = analyze_with(&d, RIG, &d.join("two.txt"), "out", &[]).error(1);
    assert!(!msg.contains("found 0"), "{msg}");
    assert!(msg.contains("revolution"), "{msg}");
    std::fs::write(d.join("one.txt"), text(&[60_000, 60_001])).unwrap();
    let msg = analyze_with(&d, RIG, &d.join("one.txt"), "out", &[]).error(1);
    assert!(
        msg.contains("found 1 pulse") && msg.contains("range 0..5"),
        "{msg}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue 13: a failed PNG write omitted the path. Reference: a non-empty folder planted at
/// the plot's own name (`out/sig/sa.png`) makes the final rename fail; the message names it
/// and no temporary file is left.
#[test]
fn a_failed_png_write_names_the_plot_on_the_binary() {
    let d = tmp("png");
    std::fs::write(d.join("sig.txt"), signal_text()).unwrap();
    std::fs::create_dir_all(d.join("out/sig/sa.png/occupied")).unwrap();
    let msg = analyze_with(&d, RIG, &d.join("sig.txt"), "out", &[]).error(1);
    assert!(msg.contains("sa.png"), "{msg}");
    assert!(temps_below(&d).is_empty(), "left: {:?}", temps_below(&d));
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue 13: a directory or an extension-less file said "unsupported file type ''", and
/// binary bytes were echoed raw into messages. Reference: the names of the two cases, and a
/// line holding ESC, NUL and an invalid UTF-8 byte shown escaped (no control byte on stdout or
/// stderr).
#[test]
fn directories_extensionless_files_and_binary_bytes_get_clear_messages() {
    let d = tmp("kinds");
    std::fs::create_dir_all(d.join("adir")).unwrap();
    let msg = analyze_with(&d, RIG, &d.join("adir"), "out", &[]).error(1);
    assert!(
        msg.contains("adir") && msg.contains("is a directory"),
        "{msg}"
    );
    std::fs::write(d.join("noext"), signal_text()).unwrap();
    let msg = analyze_with(&d, RIG, &d.join("noext"), "out", &[]).error(1);
    assert!(
        msg.contains("no file extension") && !msg.contains("''"),
        "{msg}"
    );
    std::fs::write(d.join("bin.txt"), b"acc tach\n1 0\n\x1b[31m\x00\xff 1\n").unwrap();
    let r = analyze_with(&d, RIG, &d.join("bin.txt"), "out", &[]);
    let msg = r.error(1);
    assert!(msg.contains("bin.txt:3:"), "{msg}");
    for text in [&msg, &r.stderr] {
        assert!(
            !text.chars().any(|c| c == '\u{1b}' || c == '\0'),
            "{text:?}"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue 13: `SLURM_ARRAY_TASK_ID` without a count ran everything as shard 1/1. Reference:
/// Slurm sets both for a job array; one alone is an error naming the missing variable.
#[test]
fn a_slurm_task_id_without_a_count_is_an_error() {
    let d = tmp("slurm");
    let out = Command::new(env!("CARGO_BIN_EXE_gearlab"))
        .args(["--json", "experiment", "--dry-run", "--out", "out"])
        .current_dir(&d)
        .env("SLURM_ARRAY_TASK_ID", "3")
        .env_remove("SLURM_ARRAY_TASK_COUNT")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let msg = v["error"].as_str().unwrap();
    assert!(
        msg.contains("SLURM_ARRAY_TASK_COUNT") && msg.contains("--shard"),
        "{msg}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue 13: a fitted model whose `samples_per_rev` is 2^40 aborted `score` (exit 134).
/// Reference: the resampling bound (2^28 samples) named with the parameter. The model is
/// fitted on the PHM09 clip, then its `samples_per_rev` entries edited.
#[test]
fn a_model_with_a_huge_samples_per_rev_is_refused() {
    let d = tmp("spr-model");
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
            "model.json",
        ],
        Duration::from_secs(300),
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let text = std::fs::read_to_string(d.join("model.json")).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    let mut edited = 0;
    fn edit(v: &mut Value, n: &mut usize) {
        match v {
            Value::Object(o) => {
                for (k, x) in o.iter_mut() {
                    if k == "samples_per_rev" && x.is_u64() {
                        *x = serde_json::json!(1u64 << 40);
                        *n += 1;
                    } else {
                        edit(x, n);
                    }
                }
            }
            Value::Array(a) => a.iter_mut().for_each(|x| edit(x, n)),
            _ => {}
        }
    }
    edit(&mut v, &mut edited);
    assert!(edited > 0, "no samples_per_rev in the model file");
    std::fs::write(d.join("huge.json"), v.to_string()).unwrap();
    let r = run_in(
        &d,
        &[
            "--json",
            "score",
            "--model",
            "huge.json",
            clip.to_str().unwrap(),
        ],
        Duration::from_secs(300),
    );
    let msg = r.error(1);
    assert!(msg.contains("samples_per_rev"), "{msg}");
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue 12: `gearlab faults` listed only the first damaged tooth of a state. Reference: a
/// user catalogue whose state `TWO` removes gear tooth 0 entirely (`missing`: removed fraction
/// 1, the closed form) and the tip half of pinion tooth 5 (`tip_loss`, strictly between 0 and
/// 1); both are listed, in the JSON `damaged_teeth` and as two text rows, and the mask figure
/// is drawn.
#[test]
fn faults_lists_every_damaged_tooth_of_a_state() {
    let d = tmp("teeth");
    std::fs::write(
        d.join("cat.toml"),
        "[[state]]\nname = \"healthy\"\n\n[[state]]\nname = \"TWO\"\ndamage = { kind = \"missing\" }\n\
         damaged = [ { member = \"pinion\", tooth = 5, damage = { kind = \"tip_loss\", height_fraction = 0.5 } } ]\n",
    )
    .unwrap();
    let r = run_in(
        &d,
        &[
            "--json",
            "faults",
            "--catalogue",
            "cat.toml",
            "--plot",
            "plots",
            "--format",
            "svg",
        ],
        Duration::from_secs(120),
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let v = r.json();
    let states = v["states"].as_array().unwrap();
    assert_eq!(states[0]["damaged_teeth"], serde_json::json!([]));
    let teeth = states[1]["damaged_teeth"].as_array().unwrap();
    assert_eq!(teeth.len(), 2, "{v}");
    assert_eq!(teeth[0]["member"], "gear");
    assert_eq!(teeth[0]["tooth"], 0);
    assert_eq!(teeth[0]["kind"], "missing");
    assert_eq!(teeth[0]["removed_fraction"], 1.0);
    assert_eq!(teeth[1]["member"], "pinion");
    assert_eq!(teeth[1]["tooth"], 5);
    assert_eq!(teeth[1]["kind"], "tip_loss");
    let f = teeth[1]["removed_fraction"].as_f64().unwrap();
    assert!(f > 0.0 && f < 1.0, "{f}");
    assert!(d.join("plots/mask-TWO.svg").is_file());
    let t = run_in(
        &d,
        &["faults", "--catalogue", "cat.toml"],
        Duration::from_secs(120),
    );
    let rows: Vec<&str> = t.stdout.lines().filter(|l| l.starts_with("TWO ")).collect();
    assert_eq!(rows.len(), 2, "{}", t.stdout);
    assert!(
        rows[0].contains("gear") && rows[0].contains("missing"),
        "{rows:?}"
    );
    assert!(
        rows[1].contains("pinion") && rows[1].contains("tip_loss"),
        "{rows:?}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// `--out` naming an existing file failed with `creating afile: File exists (os error 17)`,
/// which does not say that a folder was expected (the check meant to say so came after the
/// failing `create_dir_all`). Every command writing below `--out` now says it, before any
/// work, and leaves the file as it was.
#[test]
fn an_out_that_is_an_existing_file_is_named_as_not_a_folder() {
    let d = tmp("out-is-file");
    let file = d.join("afile");
    std::fs::write(&file, "keep me").unwrap();
    let f = file.to_str().unwrap();
    let rig = repo("configs/phm09-helical.toml");
    let clip = repo("fixtures/phm09/helical1_30hz_High_1_clip.zip");
    for args in [
        vec!["--json", "experiment", "--out", f],
        vec!["--json", "simulate", "--seconds", "0.3", "--out", f],
        vec!["--json", "stiffness", "--out", f],
        vec![
            "--json",
            "analyze",
            "--rig",
            rig.to_str().unwrap(),
            clip.to_str().unwrap(),
            "--out",
            f,
        ],
    ] {
        let r = run(&args);
        let e = r.error(1);
        assert!(
            e.contains(f) && e.contains("exists and is not a folder"),
            "{args:?}: {e}"
        );
        assert!(r.wall < Duration::from_secs(20), "{args:?}: {:?}", r.wall);
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep me");
}

/// `simulate` then `analyze RECORD` analysed the `axial` channel (the first by name) and the
/// text report did not name the channel; campaigns and the fixtures' rig use `vertical`. A
/// record now defaults to `vertical`, and the text names the channel.
#[test]
fn analyze_of_a_simulated_record_takes_vertical_and_says_so() {
    let d = tmp("rec-channel");
    let sim = d.join("sim");
    let r = run(&[
        "--json",
        "simulate",
        "--seconds",
        "0.5",
        "--out",
        sim.to_str().unwrap(),
    ]);
    let rec = r.json()["record"].as_str().unwrap().to_string();
    let out = d.join("an");
    let r = run(&["--json", "analyze", &rec, "--out", out.to_str().unwrap()]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(r.json()["files"][0]["channel"], "vertical", "{}", r.stdout);
    let out2 = d.join("an2");
    let r = run(&["analyze", &rec, "--out", out2.to_str().unwrap()]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(
        r.stdout.contains(": channel vertical, input shaft"),
        "{}",
        r.stdout
    );
}
