//! Fuzz target: the loaders of gearlab's own files. Any text must give a checked value or a
//! typed error, never a panic, an abort or a hang:
//!
//! - a **model config** (`gear_experiment::LoadedModel::from_text`: every section, the
//!   embedded catalogue, the pair check) and, when it loads, the work bounds of its record
//!   (`gear_experiment::bounds::work_problems`);
//! - a **campaign** (`CampaignConfig` + `resolve_with`, the embedded model; file paths in the
//!   input are dropped so that the target reads nothing from disk) and, when it resolves, its
//!   first case keys;
//! - a **rig** (`order_tracking::Rig::from_toml_str`);
//! - a **fitted model** (`health_indicator::ModelSet::from_json` and `Model::from_json`).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let _ = health_indicator::ModelSet::from_json(text, Some("fuzz.json"));
    let _ = health_indicator::Model::from_json(text, Some("fuzz.json"));
    let _ = order_tracking::Rig::from_toml_str(std::path::Path::new("fuzz.toml"), text);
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
                let _ = gear_experiment::write::check_relative(std::path::Path::new(&case.key()));
            }
        }
    }
});
