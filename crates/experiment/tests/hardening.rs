//! Hardening of the write module and the campaign planner (issue 13): property tests feed
//! random names to the writers and random values to the planner, and check that nothing is
//! written outside the output folder, no temporary file stays, and nothing panics; plus the
//! planted-symlink cases of the temporary files.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};

use gear_experiment::campaign::config::{CampaignConfig, CampaignSection};
use gear_experiment::campaign::plan::Plan;
use gear_experiment::write::{self, OutDir, TEMP_SUFFIX};
use proptest::prelude::*;

/// A fresh sandbox folder; the output folder is `sandbox/out`.
fn sandbox(name: &str) -> PathBuf {
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = NEXT.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    let d = std::env::temp_dir().join(format!(
        "gearlab-exp-harden-{}-{name}-{k}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Every path below `dir` (relative), symlinks not followed.
fn tree(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            out.push(p.strip_prefix(dir).unwrap().to_path_buf());
            if e.file_type().unwrap().is_dir() {
                stack.push(p);
            }
        }
    }
    out.sort();
    out
}

/// Names a hostile input could produce: dots, separators, absolute paths, control
/// characters, long names, and ordinary text.
fn hostile_name() -> impl Strategy<Value = String> {
    prop_oneof![
        Just(String::new()),
        Just(".".to_string()),
        Just("..".to_string()),
        Just("...".to_string()),
        Just("../x".to_string()),
        Just("a/../../x".to_string()),
        Just("/etc/passwd".to_string()),
        Just("a/./b".to_string()),
        Just("..\\..\\x".to_string()),
        Just("a\0b".to_string()),
        "[./\\\\a-z\u{0}-\u{1f}é:]{0,12}",
        "[a-z./]{1,300}",
        any::<String>(),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 192, ..ProptestConfig::default() })]

    /// Any name given to `OutDir::write` is refused or lands inside the root; a name made
    /// with `safe_name` is always accepted and lands directly in the root; no temporary file
    /// remains and nothing appears beside the root.
    #[test]
    fn writes_stay_below_the_output_folder(names in proptest::collection::vec(hostile_name(), 1..6)) {
        let sb = sandbox("names");
        let out = OutDir::create(sb.join("out")).unwrap();
        let root = out.root().canonicalize().unwrap();
        for name in &names {
            if let Ok(p) = out.write(name, b"x") {
                let c = p.canonicalize().unwrap();
                prop_assert!(c.starts_with(&root), "{name:?} -> {}", c.display());
            }
            let safe = write::safe_name(name);
            prop_assert!(write::check_relative(Path::new(&safe)).is_ok(), "{name:?} -> {safe:?}");
            let p = out.write(&safe, b"y");
            prop_assert!(p.is_ok(), "{name:?} -> {safe:?}: {:?}", p.err());
            let p = p.unwrap();
            let c = p.canonicalize().unwrap();
            prop_assert_eq!(c.parent().unwrap(), root.as_path());
        }
        let beside: Vec<PathBuf> = tree(&sb).into_iter().filter(|p| !p.starts_with("out")).collect();
        prop_assert!(beside.is_empty(), "written outside: {beside:?}");
        let temps: Vec<PathBuf> = tree(&sb)
            .into_iter()
            .filter(|p| p.to_string_lossy().ends_with(TEMP_SUFFIX))
            .collect();
        prop_assert!(temps.is_empty(), "temporary files left: {temps:?}");
        let _ = std::fs::remove_dir_all(&sb);
    }

    /// Random campaign values (speeds including NaN, negative and huge ones, durations,
    /// counts, blocks, unknown states, swept values) never make the planner panic; a campaign
    /// it accepts has case keys that are safe relative paths (they name the output files).
    #[test]
    fn the_planner_never_panics_and_its_keys_stay_inside(
        speeds in proptest::collection::vec(
            prop_oneof![Just(f64::NAN), Just(-1.0), Just(0.0), Just(1e300), Just(45.0), 1e-3..1e4f64],
            0..4,
        ),
        seconds in prop_oneof![Just(f64::INFINITY), Just(-1.0), Just(1e9), 1e-4..2.0f64],
        records in 0usize..5,
        healthy in 0usize..6,
        revs in prop_oneof![Just(None), Just(Some(0usize)), (1usize..5).prop_map(Some), Just(Some(usize::MAX))],
        states in prop_oneof![
            Just(None),
            Just(Some(vec!["healthy".to_string(), "BT3".to_string()])),
            proptest::collection::vec(hostile_name(), 0..3).prop_map(Some),
        ],
        sweep_len in 0usize..4,
        snr in prop_oneof![Just(f64::NAN), -50.0..80.0f64],
        fraction in prop_oneof![Just(0.0), Just(1.0), 0.01..0.99f64],
        overrides in proptest::collection::btree_map(override_key(), override_value(), 0..3),
    ) {
        let mut sweep = std::collections::BTreeMap::new();
        if sweep_len > 0 {
            sweep.insert(
                "simulation.snr_db".to_string(),
                (0..sweep_len).map(|i| toml::Value::Float(snr + i as f64)).collect(),
            );
        }
        let cfg = CampaignConfig {
            campaign: CampaignSection {
                name: "prop".into(),
                model_config: None,
                catalogue: None,
                speeds_rps: speeds,
                states,
                records_per_state: records,
                healthy_records: healthy,
                seconds_per_record: seconds,
                revs_per_block: revs,
                seed: 7,
                train_fraction: fraction,
                channel: "vertical".into(),
                detectors: vec!["traditional".into(), "sensitive".into()],
                keep_records: false,
            },
            overrides: overrides.into_iter().collect(),
            sweep,
        };
        if let Ok(r) = cfg.resolve_with("prop.toml", None) {
            let plan = Plan::new(&r);
            let sb = sandbox("plan");
            let out = OutDir::create(sb.join("out")).unwrap();
            let root = out.root().canonicalize().unwrap();
            for case in plan.iter().take(16) {
                let key = case.key();
                prop_assert!(write::check_relative(Path::new(&key)).is_ok(), "{key:?}");
                for rel in [format!("cases/{key}.json"), format!("cases/{key}.sa.npy")] {
                    prop_assert!(write::check_relative(Path::new(&rel)).is_ok(), "{rel:?}");
                    // The store writes exactly these names: they land below the root.
                    let p = out.write(&rel, b"x");
                    prop_assert!(p.is_ok(), "{rel:?}: {:?}", p.err());
                    let c = p.unwrap().canonicalize().unwrap();
                    prop_assert!(c.starts_with(&root), "{rel:?} -> {}", c.display());
                }
            }
            let beside: Vec<PathBuf> = tree(&sb).into_iter().filter(|p| !p.starts_with("out")).collect();
            prop_assert!(beside.is_empty(), "written outside: {beside:?}");
            let _ = std::fs::remove_dir_all(&sb);
        }
    }

    /// Issue 12: a catalogue state named `..`, `a/b`, `.x` or holding other characters that
    /// cannot name a folder made every case of it fail at the first write. Reference: the
    /// rule of `write::unsafe_name_reason` (a name `safe_name` leaves unchanged is one safe
    /// path component). A user catalogue with a random state name, selected by the campaign
    /// (listed or implicitly), is either refused before any work naming `campaign.states`, or
    /// the name is a safe component; the planner never panics.
    #[test]
    fn catalogue_state_names_that_cannot_name_a_folder_are_refused_at_plan_time(
        name in hostile_name(),
        listed in any::<bool>(),
    ) {
        let sb = sandbox("catalogue");
        let quoted = toml::Value::String(name.clone()).to_string();
        let catalogue = format!(
            "[[state]]\nname = \"healthy\"\n\n[[state]]\nname = {quoted}\ndamage = {{ kind = \"missing\" }}\n"
        );
        let path = sb.join("faults.toml");
        std::fs::write(&path, catalogue).unwrap();
        let mut cfg = prop_campaign();
        cfg.campaign.catalogue = Some(path);
        if listed {
            cfg.campaign.states = Some(vec!["healthy".into(), name.clone()]);
        }
        let unsafe_name = write::unsafe_name_reason(&name).is_some();
        match cfg.resolve_with("prop.toml", None) {
            Ok(r) => {
                prop_assert!(!unsafe_name, "{name:?} accepted");
                prop_assert!(r.states.iter().all(|s| write::unsafe_name_reason(s).is_none()));
                prop_assert_eq!(write::safe_name(&name), name.clone());
            }
            Err(e) => {
                let msg = e.to_string();
                if unsafe_name {
                    // Refused by the plan check (or by the catalogue itself, e.g. an empty or
                    // duplicate name): never accepted.
                    prop_assert!(
                        msg.contains("campaign.states") || msg.contains("faults.toml"),
                        "{name:?}: {msg}"
                    );
                    if listed && msg.contains("cannot name a case folder") {
                        prop_assert!(msg.contains("campaign.states[1]"), "{msg}");
                    }
                }
            }
        }
        let _ = std::fs::remove_dir_all(&sb);
    }
}

/// Model config keys a campaign may override, and two it may not (set per case).
fn override_key() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("simulation.snr_db".to_string()),
        Just("simulation.sample_rate_hz".to_string()),
        Just("simulation.transient_s".to_string()),
        Just("simulation.tach_pulses_per_rev".to_string()),
        Just("simulation.speed_rps".to_string()),
        Just("gear.face_width_mm".to_string()),
        Just("gear.teeth_pinion".to_string()),
        Just("stiffness.slices".to_string()),
        Just("no.such.key".to_string()),
    ]
}

/// Hostile TOML values: non-finite, huge, tiny, negative, of the wrong type.
fn override_value() -> impl Strategy<Value = toml::Value> {
    prop_oneof![
        Just(toml::Value::Float(f64::NAN)),
        Just(toml::Value::Float(f64::INFINITY)),
        Just(toml::Value::Float(1e300)),
        Just(toml::Value::Float(1e-300)),
        Just(toml::Value::Float(-1.0)),
        Just(toml::Value::Integer(0)),
        Just(toml::Value::Integer(i64::MAX)),
        Just(toml::Value::String("../x".into())),
        (-1e6..1e6f64).prop_map(toml::Value::Float),
        (0i64..100_000).prop_map(toml::Value::Integer),
    ]
}

/// A small valid campaign (the shipped model and catalogue).
fn prop_campaign() -> CampaignConfig {
    CampaignConfig {
        campaign: CampaignSection {
            name: "prop".into(),
            model_config: None,
            catalogue: None,
            speeds_rps: vec![45.0],
            states: None,
            records_per_state: 1,
            healthy_records: 3,
            seconds_per_record: 0.5,
            revs_per_block: None,
            seed: 7,
            train_fraction: 0.5,
            channel: "vertical".into(),
            detectors: vec!["traditional".into(), "sensitive".into()],
            keep_records: false,
        },
        overrides: Default::default(),
        sweep: Default::default(),
    }
}

/// Issue 13: temporary files were `DIR/.<name>.<pid>.tmp`, opened without exclusive create, so
/// a symlink planted at that name made gearlab overwrite what it points to. Reference: a
/// victim file outside the output folder, and symlinks to it at the old predictable name and
/// at the final name; after the write the victim is unchanged and the final name is a plain
/// file.
#[test]
fn a_planted_symlink_at_a_temporary_name_is_not_followed() {
    let sb = sandbox("symlink");
    let victim = sb.join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    let out = OutDir::create(sb.join("out")).unwrap();
    let pid = std::process::id();
    #[cfg(unix)]
    {
        use std::os::unix::fs::symlink;
        symlink(&victim, out.root().join(format!(".data.json.{pid}.tmp"))).unwrap();
        symlink(&victim, out.root().join(".data.json.tmp")).unwrap();
        symlink(&victim, out.root().join("final.json")).unwrap();
    }
    out.write("data.json", b"new").unwrap();
    out.write("final.json", b"new").unwrap();
    write::write_atomic(&out.root().join("direct.json"), b"new").unwrap();
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    let final_meta = std::fs::symlink_metadata(out.root().join("final.json")).unwrap();
    assert!(
        final_meta.file_type().is_file(),
        "the rename replaces the link"
    );
    assert_eq!(
        std::fs::read_to_string(out.root().join("final.json")).unwrap(),
        "new"
    );
    let _ = std::fs::remove_dir_all(&sb);
}

/// A symlinked subfolder pointing outside the root is refused, not written through.
#[cfg(unix)]
#[test]
fn a_symlinked_subfolder_pointing_outside_is_refused() {
    let sb = sandbox("subfolder");
    let elsewhere = sb.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    let out = OutDir::create(sb.join("out")).unwrap();
    std::os::unix::fs::symlink(&elsewhere, out.root().join("sub")).unwrap();
    let err = out.write("sub/x.json", b"x").unwrap_err().to_string();
    assert!(err.contains("outside"), "{err}");
    assert!(tree(&elsewhere).is_empty());
    assert!(out.sub("sub").is_err());
    let _ = std::fs::remove_dir_all(&sb);
}

/// Every error path removes its temporary file: a stream dropped before commit, a rename onto
/// a folder, and `write_atomic` onto a folder (refused before anything is created); an empty
/// output folder path is refused.
#[test]
fn error_paths_leave_no_temporary_file() {
    let sb = sandbox("errors");
    let out = OutDir::create(sb.join("out")).unwrap();
    {
        let mut s = out.stream("dropped.csv").unwrap();
        s.write_all(b"half a table").unwrap();
    }
    std::fs::create_dir_all(out.root().join("taken/inner")).unwrap();
    let mut s = out.stream("taken").unwrap();
    s.write_all(b"x").unwrap();
    let err = s.commit().unwrap_err().to_string();
    assert!(err.contains("taken"), "{err}");
    let err = write::write_atomic(&out.root().join("taken"), b"x")
        .unwrap_err()
        .to_string();
    assert!(err.contains("is a folder"), "{err}");
    let left: Vec<PathBuf> = tree(&sb)
        .into_iter()
        .filter(|p| p.to_string_lossy().contains("tmp"))
        .collect();
    assert!(left.is_empty(), "temporary files left: {left:?}");
    assert!(!out.root().join("dropped.csv").exists());
    assert!(OutDir::create("").is_err());
    // Stale temporaries of a killed run are removed by the next one.
    std::fs::write(
        out.root().join(format!(".a.json.0123{TEMP_SUFFIX}")),
        b"old",
    )
    .unwrap();
    assert_eq!(write::clean_stale_temps(out.root()).unwrap(), 1);
    let _ = std::fs::remove_dir_all(&sb);
}

/// Found by `loaders_mutation.rs` (a mutated `records_per_state = 9223372036854775807`):
/// the plan summed the records per state without a bound ("attempt to add with overflow" in a
/// debug build, a wrapped, wrong case count in release). Reference: usize::MAX records of each
/// state cannot be counted; the count saturates, `check_size` refuses the plan, and asking for
/// a case past what can be indexed gives `None`, never a panic.
#[test]
fn a_plan_too_large_to_count_saturates_and_is_refused() {
    let mut cfg = prop_campaign();
    cfg.campaign.records_per_state = usize::MAX;
    cfg.campaign.healthy_records = usize::MAX;
    cfg.campaign.speeds_rps = vec![45.0, 30.0];
    if let Ok(r) = cfg.resolve_with("huge.toml", None) {
        let plan = Plan::new(&r);
        assert_eq!(plan.len(), usize::MAX);
        assert!(plan.check_size(1_000_000).is_err());
        let _ = plan.case(usize::MAX - 1);
        let _ = plan.case(0);
    }
}

/// An output folder that is an existing file is refused as such (was the bare `creating X:
/// File exists (os error 17)` of `create_dir_all`), and the file is left as it was.
#[test]
fn an_output_folder_that_is_a_file_is_refused_as_not_a_folder() {
    let d = sandbox("out-file");
    let f = d.join("out");
    std::fs::write(&f, "x").unwrap();
    let e = OutDir::create(&f).err().unwrap().to_string();
    assert!(e.contains("exists and is not a folder"), "{e}");
    assert_eq!(std::fs::read_to_string(&f).unwrap(), "x");
}
