//! The crate ships copies of the workspace's default configs (so it packages on its own); they
//! must stay identical to `configs/` at the workspace root, which users edit and read.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

#[test]
fn embedded_defaults_equal_the_workspace_configs() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    for name in ["paper-helical.toml", "paper-campaign.toml"] {
        let workspace = std::fs::read_to_string(root.join(name)).unwrap();
        let shipped = std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("configs")
                .join(name),
        )
        .unwrap();
        assert_eq!(
            workspace, shipped,
            "crates/experiment/configs/{name} differs from configs/{name}: copy it over"
        );
    }
}

#[test]
fn default_campaign_resolves_and_counts() {
    let r = gear_experiment::campaign::config::CampaignConfig::resolve(None).unwrap();
    let plan = gear_experiment::campaign::plan::Plan::new(&r);
    // 12 states at 2 speeds: 40 healthy + 11 × 8 faulty per speed (configs/paper-campaign.toml).
    let c = &r.config.campaign;
    let per_speed = c.healthy_records + (r.states.len() - 1) * c.records_per_state;
    assert_eq!(plan.len(), per_speed * c.speeds_rps.len());
    // Every case key is distinct (the store's folder layout).
    let mut keys: Vec<String> = plan.iter().map(|c| c.key()).collect();
    keys.sort();
    keys.dedup();
    assert_eq!(keys.len(), plan.len());
}
