//! A controlled-degradation campaign driven from Rust, without the `gearlab` binary: a small
//! campaign (healthy, BT3 and MT at 45 rps) is resolved, run into a temporary folder, and
//! evaluated; the table is printed.
//!
//! `cargo run --release -p gear-experiment --example campaign`

use gear_experiment::OutDir;
use gear_experiment::campaign::config::CampaignConfig;
use gear_experiment::campaign::run::{RunOptions, Silent, run};
use gear_experiment::campaign::{evaluate, plan::Plan};

const CAMPAIGN: &str = r#"
[campaign]
name = "example"
speeds_rps = [45.0]
states = ["healthy", "BT3", "MT"]
records_per_state = 2
healthy_records = 6
seconds_per_record = 0.3
revs_per_block = 2
seed = 1

[overrides]
"simulation.transient_s" = 0.05
"stiffness.slices" = 30
"#;

fn main() -> gear_experiment::Result<()> {
    let config: CampaignConfig = gear_experiment::config::parse("example campaign", CAMPAIGN)?;
    let resolved = config.resolve_with("example campaign", None)?;
    println!("{} cases", Plan::new(&resolved).len());
    let dir = std::env::temp_dir().join(format!("gearlab-example-{}", std::process::id()));
    let out = OutDir::create(&dir)?;
    let outcome = run(&resolved, &out, &RunOptions::default(), &Silent)?;
    assert!(outcome.complete(), "{:?}", outcome.failures);
    let ev = evaluate::evaluate(&resolved, out.root(), &out)?;
    for row in ev.rows() {
        println!(
            "{:8} traditional {:7.2} σ   sensitive {:7.2} σ",
            row.state, row.traditional.median_sigma, row.sensitive.median_sigma
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}
