//! A stable-toolchain stand-in for the `loaders` fuzz target (`fuzz/fuzz_targets/loaders.rs`),
//! for machines where the cargo-fuzz AddressSanitizer build is not available or too slow:
//! mutations of the target's own seeds (`fuzz/seeds/loaders/`: model config, campaign, rig,
//! fitted model and model set) go through the same loaders, which must return a checked value
//! or a typed error, never panic. Mutations: byte flips, cut and duplicated ranges, inserted
//! bytes, and numbers replaced by hostile ones (NaN, ±inf, 1e308, 1e-308, 2^64, −0, huge
//! integers). 256 cases by default; `GEARLAB_LOADER_CASES=N` runs more (the count reported in
//! `docs/robustness.md`).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;

use proptest::prelude::*;

/// The seeds of the fuzz target.
fn seeds() -> Vec<String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/seeds/loaders");
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    names.sort();
    names
        .iter()
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect()
}

/// What the fuzz target does with one input (kept in step with `fuzz/fuzz_targets/loaders.rs`).
fn load_everything(text: &str) {
    let _ = health_indicator::ModelSet::from_json(text, Some("fuzz.json"));
    let _ = health_indicator::Model::from_json(text, Some("fuzz.json"));
    let _ = order_tracking::Rig::from_toml_str(Path::new("fuzz.toml"), text);
    if let Ok(m) = gear_experiment::LoadedModel::from_text("fuzz.toml", text, None, None)
        && let Ok(pair) = m.pair()
    {
        let teeth = (pair.pinion().teeth, pair.gear().teeth);
        let _ = gear_experiment::bounds::work_problems(&m.config.simulation, teeth);
        let _ = gear_experiment::config::pair_warnings(&pair);
    }
    if let Ok(mut c) = toml::from_str::<gear_experiment::campaign::config::CampaignConfig>(text) {
        c.campaign.model_config = None;
        c.campaign.catalogue = None;
        c.overrides.remove("catalogue");
        if let Ok(r) = c.resolve_with("fuzz.toml", None) {
            let plan = gear_experiment::campaign::plan::Plan::new(&r);
            for case in plan.iter().take(8) {
                assert!(
                    gear_experiment::write::check_relative(Path::new(&case.key())).is_ok(),
                    "unsafe case key {:?}",
                    case.key()
                );
            }
        }
    }
}

/// One mutation of a text.
#[derive(Debug, Clone)]
enum Mutation {
    Flip(usize, u8),
    Cut(usize, usize),
    Duplicate(usize, usize),
    Insert(usize, Vec<u8>),
    Number(usize, &'static str),
}

const HOSTILE: [&str; 12] = [
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e-308",
    "18446744073709551616",
    "-0.0",
    "9223372036854775807",
    "0",
    "-1",
    "1e9",
];

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::Flip(i, b)),
        (any::<usize>(), 0usize..64).prop_map(|(i, n)| Mutation::Cut(i, n)),
        (any::<usize>(), 0usize..200).prop_map(|(i, n)| Mutation::Duplicate(i, n)),
        (
            any::<usize>(),
            proptest::collection::vec(
                prop_oneof![
                    Just(b'\n'),
                    Just(b'='),
                    Just(b'['),
                    Just(b']'),
                    Just(b'"'),
                    any::<u8>()
                ],
                1..8
            )
        )
            .prop_map(|(i, b)| Mutation::Insert(i, b)),
        (any::<usize>(), 0usize..HOSTILE.len()).prop_map(|(i, k)| Mutation::Number(i, HOSTILE[k])),
    ]
}

/// Applies `m` to `bytes` (positions taken modulo the length).
fn apply(bytes: &mut Vec<u8>, m: &Mutation) {
    if bytes.is_empty() {
        return;
    }
    let at = |i: usize, len: usize| i % len;
    match m {
        Mutation::Flip(i, b) => {
            let k = at(*i, bytes.len());
            bytes[k] ^= b | 1;
        }
        Mutation::Cut(i, n) => {
            let k = at(*i, bytes.len());
            let e = (k + n).min(bytes.len());
            bytes.drain(k..e);
        }
        Mutation::Duplicate(i, n) => {
            let k = at(*i, bytes.len());
            let e = (k + n).min(bytes.len());
            let part = bytes[k..e].to_vec();
            bytes.splice(e..e, part);
        }
        Mutation::Insert(i, b) => {
            let k = at(*i, bytes.len());
            bytes.splice(k..k, b.iter().copied());
        }
        Mutation::Number(i, v) => {
            // the number token at or after position i
            let text = String::from_utf8_lossy(bytes).into_owned();
            let mut start = at(*i, text.len());
            while !text.is_char_boundary(start) {
                start -= 1;
            }
            let is_num = |c: char| c.is_ascii_digit() || c == '.' || c == 'e' || c == '-';
            if let Some(off) = text[start..].find(|c: char| c.is_ascii_digit()) {
                let s = start + off;
                let e = text[s..]
                    .find(|c: char| !is_num(c))
                    .map_or(text.len(), |x| s + x);
                let mut t = text;
                t.replace_range(s..e, v);
                *bytes = t.into_bytes();
            }
        }
    }
}

fn cases() -> u32 {
    std::env::var("GEARLAB_LOADER_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(256)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    /// Any mutation of a seed: the loaders give a checked value or a typed error, no panic,
    /// and an accepted campaign's case keys are safe relative paths.
    #[test]
    fn mutated_seeds_never_panic_the_loaders(
        seed in 0usize..5,
        muts in proptest::collection::vec(mutation(), 1..6),
    ) {
        let all = seeds();
        prop_assert_eq!(all.len(), 5);
        let mut bytes = all[seed].clone().into_bytes();
        for m in &muts {
            apply(&mut bytes, m);
        }
        if let Ok(text) = std::str::from_utf8(&bytes) {
            load_everything(text);
        }
    }
}

/// The seeds themselves load: the model config, the campaign and the rig resolve, and the
/// fitted-model seeds parse (reference: they are the shipped configs and a real fitted model).
#[test]
fn the_seeds_load() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/seeds/loaders");
    let read = |n: &str| std::fs::read_to_string(dir.join(n)).unwrap();
    assert!(
        gear_experiment::LoadedModel::from_text("m.toml", &read("paper-helical.toml"), None, None)
            .is_ok()
    );
    assert!(
        order_tracking::Rig::from_toml_str(Path::new("r.toml"), &read("phm09-helical.toml"))
            .is_ok()
    );
    let ok_set = health_indicator::ModelSet::from_json(&read("modelset.json"), None).is_ok();
    let ok_model = health_indicator::Model::from_json(&read("model.json"), None).is_ok();
    assert!(ok_set && ok_model, "set {ok_set}, model {ok_model}");
    let mut c: gear_experiment::campaign::config::CampaignConfig =
        toml::from_str(&read("paper-campaign.toml")).unwrap();
    c.campaign.model_config = None;
    c.campaign.catalogue = None;
    let r = c.resolve_with("c.toml", None);
    assert!(r.is_ok(), "{:?}", r.err());
}
