"""Condition metrics and health models against `gearlab fit` / `gearlab score` on the PHM09
clips (features and σ exactly equal), and model files in both directions."""

from __future__ import annotations

import json

import numpy as np
import pytest

import gearlab
from conftest import PHM, PHM_RIG

HEALTHY = PHM / "helical1_30hz_High_1_clip.zip"
FAULTY = PHM / "helical2_30hz_High_1_clip.zip"
IDLER = [48, 24]


@pytest.fixture(scope="module")
def cli_scores(cli, phm_model):
    return cli("score", "--model", phm_model, "--all-features", FAULTY)["results"]


@pytest.fixture(scope="module")
def faulty_blocks(phm_model):
    m = gearlab.HealthModel.load(phm_model)
    setup = m.provenance["shafts"]["idler"]
    rec = gearlab.read(FAULTY, rig=PHM_RIG)
    p = gearlab.tach_pulses(rec["tach"], rec["fs_hz"])
    blocks = gearlab.tsa(rec["channels"]["input_side"], rec["fs_hz"], p, pulses_per_rev=10,
                         ratio_to_tach=1 / 3, samples_per_rev=setup["samples_per_rev"],
                         revs_per_block=2)
    return m, setup, blocks


def test_condition_metrics_equal_the_cli_features_exactly(cli_scores, faulty_blocks):
    m, setup, blocks = faulty_blocks
    for z in IDLER:
        cm = gearlab.condition_metrics(
            blocks, z, shaft_teeth=IDLER, bandwidth_orders=setup["bandwidth_orders"],
            baseline=m.baseline("idler", f"z{z}"), all_features=True,
        )
        rows = [r for r in cli_scores if r["gear"] == f"z{z}"]
        assert len(rows) == blocks.shape[0] > 1
        for r in rows:
            for name, v in r["features"].items():
                assert cm[name][r["block"]] == v, (z, r["block"], name)
        # the short names are the same values
        assert np.array_equal(cm["fm4"], cm["diff.fm4"])
        assert np.array_equal(cm["na4"], cm["res.na4"])


def test_condition_metrics_without_baseline_use_the_record_itself():
    # Reference: with the record as its own ensemble, NA4 = m4 / m2² of the residual, i.e.
    # its kurtosis (the CLI's res.kurtosis).
    i = np.arange(1024)
    sa = np.cos(2 * np.pi * 24 * i / 1024) + 0.1 * np.cos(2 * np.pi * 5 * i / 1024) ** 3
    cm = gearlab.condition_metrics(sa, 24)
    assert cm["na4"] == pytest.approx(cm["res.kurtosis"], rel=1e-12)
    assert cm["rms"] == pytest.approx(np.sqrt(np.mean(sa**2)), rel=1e-12)


def test_fit_equals_gearlab_fit(phm_model):
    # Reference: the model file `gearlab fit` wrote with the same options (both call
    # gear_experiment::health).
    m = gearlab.HealthModel.fit([HEALTHY], rig=PHM_RIG, shafts=["idler"], revs_per_block=2)
    assert json.loads(m.to_json()) == json.loads(phm_model.read_text())


def test_a_cli_model_round_trips_byte_for_byte(phm_model, tmp_path):
    # Reference: the CLI's model file itself.
    m = gearlab.HealthModel.load(phm_model)
    out = tmp_path / "again.json"
    m.save(out)
    assert out.read_text() == phm_model.read_text()
    # idler: traditional and sensitive HI of z48 and z24 (4), the own-orders HI of z24 and its
    # images (2: its odd harmonics are its own), the shaft's shaft-order HI (1)
    assert len(m.models) == 7
    assert {g["gear"] for g in m.gears} == {"z48", "z24", "shaft_orders"}


def test_score_equals_gearlab_score(cli_scores, phm_model):
    m = gearlab.HealthModel.load(phm_model)
    rows = m.score(FAULTY, all_features=True)
    assert len(rows) == len(cli_scores)
    key = lambda r: (r["gear"], r["block"])
    for a, b in zip(sorted(rows, key=key), sorted(cli_scores, key=key)):
        assert a["traditional_hi_sigma"] == b["traditional_hi_sigma"]
        assert a["sensitive_hi_sigma"] == b["sensitive_hi_sigma"]
        assert a["features"] == b["features"]


def test_the_cli_scores_a_model_saved_from_python(cli, tmp_path):
    m = gearlab.HealthModel.fit(HEALTHY, rig=PHM_RIG, shafts=["idler"], revs_per_block=2)
    p = tmp_path / "py-model.json"
    m.save(p)
    cli_rows = cli("score", "--model", p, FAULTY)["results"]
    py_rows = m.score(FAULTY)
    got = {(r["gear"], r["block"]): r["sensitive_hi_sigma"] for r in py_rows}
    assert got == {(r["gear"], r["block"]): r["sensitive_hi_sigma"] for r in cli_rows}


def test_scoring_arrays_equals_scoring_the_file(phm_model, faulty_blocks):
    m, _, blocks = faulty_blocks
    by_file = {(r["gear"], r["block"]): r for r in m.score(FAULTY)}
    for r in m.score(blocks, shaft="idler", gear="z24"):
        f = by_file[("z24", r["block"])]
        assert r["sensitive_hi_sigma"] == f["sensitive_hi_sigma"]
        assert r["traditional_hi_sigma"] == f["traditional_hi_sigma"]
    with pytest.raises(ValueError, match="several gears"):
        m.score(blocks)


def test_fit_sa_gives_the_models_of_gearlab_fit(phm_model):
    # Reference: the CLI's models of idler/z24, fitted on the same blocks' features, with the
    # training file's shaft speed and the image periods of the rig's other shafts.
    cli_set = json.loads(phm_model.read_text())
    setup = cli_set["provenance"]["shafts"]["idler"]
    shafts = cli_set["provenance"]["rig"]["shafts"]
    others = [s["ratio_to_tach"] for k, s in shafts.items() if k != "idler"]
    images = gearlab.image_periods(shafts["idler"]["ratio_to_tach"], others)
    rec = gearlab.read(HEALTHY, rig=PHM_RIG)
    p = gearlab.tach_pulses(rec["tach"], rec["fs_hz"])
    blocks = gearlab.tsa(rec["channels"]["input_side"], rec["fs_hz"], p, pulses_per_rev=10,
                         ratio_to_tach=1 / 3, samples_per_rev=setup["samples_per_rev"],
                         revs_per_block=2)
    m = gearlab.HealthModel.fit_sa(blocks, 24, shaft_teeth=IDLER,
                                   bandwidth_orders=setup["bandwidth_orders"],
                                   rig=cli_set["provenance"]["rig"]["name"], shaft="idler",
                                   speed_hz=setup["training_speed_hz"][0],
                                   groups=[HEALTHY.name] * blocks.shape[0],
                                   image_periods=images)
    mine = json.loads(m.to_json())["models"]
    theirs = [x for x in cli_set["models"]
              if x["gear"]["gear"] in ("z24", "shaft_orders") and x["gear"]["shaft"] == "idler"]
    assert mine == theirs
