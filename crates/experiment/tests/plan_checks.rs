//! Campaign plans that the evaluation could not honour are refused when the campaign is
//! resolved, naming the key (found by trying the tool off its default path).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use gear_experiment::campaign::config::CampaignConfig;

fn campaign(healthy: usize, train_fraction: f64) -> CampaignConfig {
    let text = format!(
        "[campaign]\nname = \"t\"\nspeeds_rps = [45.0]\nstates = [\"healthy\", \"CT2\"]\n\
         records_per_state = 1\nhealthy_records = {healthy}\nseconds_per_record = 0.3\n\
         revs_per_block = 2\nseed = 1\ntrain_fraction = {train_fraction}\n"
    );
    toml::from_str(&text).unwrap()
}

/// `train_fraction = 0.34` of 3 healthy records trained the standardisation on one record
/// (the split keeps `max(1, round(0.66·3)) = 2` for test); the run finished with the healthy
/// test blocks all at −0.77σ (spread 0.0004σ) and CT2 at −0.72σ, undetected: a silent wrong
/// answer. The rule the check states ("2 to train a standardisation") now holds for any
/// fraction.
#[test]
fn a_train_fraction_that_leaves_one_training_record_is_refused() {
    for (healthy, tf) in [(3, 0.34), (3, 0.5), (4, 0.3), (10, 0.1)] {
        let err = campaign(healthy, tf)
            .resolve_with("tf.toml", None)
            .err()
            .unwrap_or_else(|| panic!("healthy {healthy}, train_fraction {tf} was accepted"))
            .to_string();
        assert!(
            err.contains("campaign.train_fraction") && err.contains("leaves 1 healthy record"),
            "{err}"
        );
    }
    // Splits that leave two or more training records still resolve.
    for (healthy, tf) in [(3, 0.9), (3, 0.99), (4, 0.5), (10, 0.2), (40, 0.9)] {
        let r = campaign(healthy, tf).resolve_with("tf.toml", None);
        assert!(r.is_ok(), "healthy {healthy}, tf {tf}: {:?}", r.err());
    }
}

/// The plan's arithmetic is the split's: the sizes it checks are the sizes `split_groups`
/// makes.
#[test]
fn planned_split_sizes_are_the_split_s() {
    for g in 2..12usize {
        for f in [0.05, 0.1, 0.34, 0.5, 0.66, 0.9, 0.99] {
            let groups: Vec<String> = (0..g).map(|i| format!("r{i}")).collect();
            let s = health_indicator::eval::split_groups(&groups, f, 7).unwrap();
            assert_eq!(
                health_indicator::eval::group_split_sizes(g, f),
                (s.train.len(), s.test.len()),
                "{g} groups, test fraction {f}"
            );
        }
    }
}

/// A variant without per-record randomness is warned about (every record would be the same);
/// a sweep where only some variants have noise warns about exactly those.
#[test]
fn variants_without_per_record_randomness_are_warned_about() {
    let quiet = campaign(4, 0.75).resolve_with("q.toml", None).unwrap();
    let w = quiet.warnings();
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].starts_with("variant base: every record"), "{w:?}");
    let mut swept = campaign(4, 0.75);
    swept.sweep.insert(
        "simulation.speed_fluctuation_percent".into(),
        vec![toml::Value::Float(0.0), toml::Value::Float(0.3)],
    );
    let w = swept.resolve_with("s.toml", None).unwrap().warnings();
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].contains("speed_fluctuation_percent=0"), "{w:?}");
}

/// A catalogue tooth that a variant's wheel does not have (a sweep of `gear.teeth_gear` down
/// to 35 with gear tooth 40 damaged) passed the plan and the dry run; the run then created the
/// output folder and failed on the model load without naming the variant. It is now a plan
/// problem naming the variant and the state; without a sweep, the key alone.
#[test]
fn a_catalogue_tooth_missing_from_a_variant_s_wheel_is_a_plan_problem() {
    let dir = std::env::temp_dir().join(format!("gearlab-plan-teeth-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("f.toml"),
        "[[state]]\nname = \"healthy\"\n\n[[state]]\nname = \"T40\"\ntooth = 40\n\
         damage = { kind = \"missing\" }\n",
    )
    .unwrap();
    let mut c = campaign(4, 0.75);
    c.campaign.states = None;
    c.campaign.catalogue = Some("f.toml".into());
    c.sweep.insert(
        "gear.teeth_gear".into(),
        vec![toml::Value::Integer(41), toml::Value::Integer(35)],
    );
    let e = c
        .clone()
        .resolve_with("teeth.toml", Some(&dir))
        .expect_err("a variant without tooth 40 was accepted")
        .to_string();
    assert!(
        e.contains("variant 1 (gear.teeth_gear=35): catalogue:")
            && e.contains("tooth 40 does not exist on the gear (35 teeth)")
            && !e.contains("variant 0"),
        "{e}"
    );
    // no sweep: the base model's 35 teeth, the key without a variant prefix
    c.sweep.clear();
    let e = c
        .resolve_with("teeth.toml", Some(&dir))
        .expect_err("the base model without tooth 40 was accepted")
        .to_string();
    assert!(
        e.contains("- catalogue: ") && !e.contains("variant 0 ()"),
        "{e}"
    );
}

/// A speed of 1e-300 rps was refused with its value spelt out in 301 digits; numbers in the
/// message are compact now.
#[test]
fn a_tiny_speed_is_refused_in_a_compact_message() {
    let mut c = campaign(4, 0.75);
    c.campaign.speeds_rps = vec![1e-300];
    let e = c
        .resolve_with("slow.toml", None)
        .expect_err("accepted")
        .to_string();
    assert!(
        e.contains("a 0.3 s record at 1e-300 rps holds 1.543e-301 gear revolutions"),
        "{e}"
    );
    assert!(e.len() < 400, "{e}");
}

/// A catalogue state other than `healthy` without damage is warned about.
#[test]
fn a_fault_state_without_damage_is_warned_about() {
    let dir = std::env::temp_dir().join(format!("gearlab-plan-nodmg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("f.toml"),
        "[[state]]\nname = \"healthy\"\n\n[[state]]\nname = \"CT5\"\ndescription = \"to do\"\n",
    )
    .unwrap();
    let mut c = campaign(4, 0.75);
    c.campaign.states = None;
    c.campaign.catalogue = Some("f.toml".into());
    c.overrides
        .insert("simulation.snr_db".into(), toml::Value::Float(20.0));
    let w = c.resolve_with("n.toml", Some(&dir)).unwrap().warnings();
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].starts_with("state \"CT5\" of ") && w[0].contains("has no damage"),
        "{w:?}"
    );
}

/// Without `revs_per_block` each record is one block: 3 healthy records at train_fraction 0.9
/// leave 2 training blocks. The plan and the dry run accepted it; the run simulated every case
/// and then failed with `fitting the traditional detector …: fitting: 2 records, need at
/// least 3`. It is a plan problem now, naming the key; with blocks of 2 revolutions the same
/// campaign resolves.
#[test]
fn too_few_training_blocks_are_a_plan_problem() {
    let mut c = campaign(3, 0.9);
    c.campaign.revs_per_block = None;
    let e = c
        .clone()
        .resolve_with("b.toml", None)
        .expect_err("2 training blocks were accepted")
        .to_string();
    assert!(
        e.contains(
            "campaign.revs_per_block: at 45 rps the 2 training record(s) give at most 2 block(s)"
        ),
        "{e}"
    );
    c.campaign.revs_per_block = Some(2);
    assert!(c.clone().resolve_with("b.toml", None).is_ok());
    // blocks too long for more than one per record: named by the speed
    c.campaign.revs_per_block = Some(6); // 0.3 s at 45 rps: 6.9 gear revolutions
    let e = c
        .resolve_with("b.toml", None)
        .expect_err("2 training blocks were accepted")
        .to_string();
    assert!(
        e.contains("campaign.speeds_rps[0]: at 45 rps the 2 training record(s) give at most 2"),
        "{e}"
    );
}

/// A bad model value among the overrides (`stiffness.slices = 0`) was listed only once every
/// other campaign problem was fixed, so "every problem at once" took several rounds; it is
/// listed with them now.
#[test]
fn model_problems_are_listed_with_the_campaign_s_own() {
    let mut c = campaign(4, 0.75);
    c.overrides
        .insert("simulation.snr".into(), toml::Value::Float(20.0));
    c.overrides
        .insert("stiffness.slices".into(), toml::Value::Integer(0));
    let e = c
        .resolve_with("all.toml", None)
        .expect_err("accepted")
        .to_string();
    assert!(e.contains("overrides.simulation.snr: no such key"), "{e}");
    assert!(
        e.contains("model.stiffness: invalid mesh-stiffness parameters: slices"),
        "{e}"
    );
}
