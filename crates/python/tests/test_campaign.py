"""A small campaign run from Python (gear-experiment, not the binary) and its outputs read
back as tables: a 3-key sweep whose variant label holds commas must stay one column."""

from __future__ import annotations

import csv

import pytest

import gearlab

CAMPAIGN = """
[campaign]
name = "pytest"
speeds_rps = [45.0]
states = ["healthy", "MT"]
records_per_state = 2
healthy_records = 4
seconds_per_record = 0.15
revs_per_block = 2
seed = 1

[overrides]
"simulation.transient_s" = 0.05
"stiffness.slices" = 20

[sweep]
"simulation.load_nm" = [15.0]
"simulation.snr_db" = [30.0]
"simulation.speed_fluctuation_percent" = [0.0]
"""


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    d = tmp_path_factory.mktemp("campaign")
    cfg = d / "campaign.toml"
    cfg.write_text(CAMPAIGN)
    out = d / "out"
    return gearlab.run_campaign(cfg, out), out, cfg


def test_run_campaign_writes_the_tables(campaign):
    rep, out, _ = campaign
    assert rep["computed"] > 0 and rep["reused"] == 0
    states = {r["state"] for r in rep["table"]}
    assert states >= {"MT"}
    loaded = gearlab.load_campaign(out)
    assert {"evaluation", "features", "evaluation_json", "campaign"} <= set(loaded)


def test_the_evaluation_csv_keeps_the_comma_label_in_one_column(campaign):
    _, out, _ = campaign
    with open(out / "evaluation.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert rows and all(None not in r for r in rows)  # no row longer than the header
    assert all(r["variant"].count("=") == 3 for r in rows), rows[0]["variant"]
    ev = gearlab.load_campaign(out)["evaluation"]
    variants = list(ev["variant"])
    assert all(v.count("=") == 3 for v in variants)
    assert "sens_median_sigma" in list(ev.keys() if isinstance(ev, dict) else ev.columns)


def test_a_second_run_reuses_every_case(campaign, tmp_path):
    rep, out, cfg = campaign
    again = gearlab.run_campaign(cfg, out)
    assert again["computed"] == 0 and again["reused"] == rep["computed"]


def test_load_campaign_of_a_folder_without_outputs(tmp_path):
    with pytest.raises(OSError, match="no campaign outputs"):
        gearlab.load_campaign(tmp_path)
