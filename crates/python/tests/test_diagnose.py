"""Alarms and localisation from Python (`HealthModel.fit(manifest=)`, `HealthModel.diagnose`,
`gearlab.diagnose_recordings`) against `gearlab fit` / `gearlab score --json` on the PHM09
clips: the same models and the same verdicts, exactly (both call gear_experiment::health)."""

from __future__ import annotations

import json

import pytest

import gearlab
from conftest import PHM, PHM_RIG

CHANNELS = ["input_side", "output_side"]


@pytest.fixture(scope="module")
def manifests(tmp_path_factory):
    d = tmp_path_factory.mktemp("diagnose")
    train = d / "train.csv"
    train.write_text(
        "path,condition\n"
        f"{PHM}/helical1_30hz_High_1_clip.zip,High\n"
        f"{PHM}/helical1_50hz_High_1_clip.zip,High\n"
    )
    test = d / "test.csv"
    test.write_text(
        "path,condition\n"
        f"{PHM}/helical2_30hz_High_1_clip.zip,High\n"
        f"{PHM}/helical2_50hz_High_1_clip.zip,High\n"
    )
    return train, test


@pytest.fixture(scope="module")
def cli_models(cli, manifests, tmp_path_factory):
    """`gearlab fit --manifest` per channel, 2 revolutions per block."""
    train, _ = manifests
    d = tmp_path_factory.mktemp("models")
    out = {}
    for ch in CHANNELS:
        out[ch] = d / f"{ch}.json"
        cli("fit", "--rig", PHM_RIG, "--channel", ch, "--manifest", train,
            "--revs-per-block", "2", "--out", out[ch])
    return out


def test_fit_from_a_manifest_equals_gearlab_fit(cli_models, manifests):
    train, _ = manifests
    for ch in CHANNELS:
        m = gearlab.HealthModel.fit(manifest=train, rig=PHM_RIG, channel=ch, revs_per_block=2)
        assert json.loads(m.to_json()) == json.loads(cli_models[ch].read_text())


def test_diagnose_equals_the_localisation_of_gearlab_score(cli, cli_models, manifests):
    _, test = manifests
    for ch in CHANNELS:
        want = cli("score", "--model", cli_models[ch], "--manifest", test)["localisation"]
        got = gearlab.HealthModel.load(cli_models[ch]).diagnose(manifest=test)
        assert got == want
        assert [g["kind"] for g in got] != [] and all(
            g["kind"] in ("healthy", "gear", "other") for g in got
        )
        # alarm exactly when the alarm statistic exceeds the threshold (docs/detector.md §10)
        assert all(g["alarm"] == (g["sigma"] > g["threshold"]) for g in got)
    # plain paths take the model's only label (High), as `gearlab score FILE` does
    m = gearlab.HealthModel.load(cli_models["input_side"])
    f = PHM / "helical2_30hz_High_1_clip.zip"
    want = cli("score", "--model", cli_models["input_side"], f)["localisation"]
    assert m.diagnose(f) == want
    assert want[0]["condition"] == "High"


def test_diagnose_recordings_equals_gearlab_score_with_a_model_per_channel(
    cli, cli_models, manifests
):
    _, test = manifests
    paths = [cli_models[ch] for ch in CHANNELS]
    want = cli("score", "--model", paths[0], "--model", paths[1], "--manifest", test)[
        "localisation"
    ]
    got = gearlab.diagnose_recordings([gearlab.HealthModel.load(p) for p in paths], manifest=test)
    assert got == want
    assert len(got) == 2
    for v in got:
        assert sorted(c["channel"] for c in v["channels"]) == sorted(CHANNELS)
        # the recording alarms only when an indicator exceeds the threshold on every sensor,
        # so its statistic is never above any channel's own largest σ
        assert all(v["sigma"] <= c["sigma"] + 1e-12 for c in v["channels"])


def test_a_training_file_warns(cli_models):
    m = gearlab.HealthModel.load(cli_models["input_side"])
    with pytest.warns(UserWarning, match="a training file"):
        m.diagnose(PHM / "helical1_30hz_High_1_clip.zip")


def test_bad_calls_name_the_argument(cli_models, manifests, tmp_path):
    train, test = manifests
    m = gearlab.HealthModel.load(cli_models["input_side"])
    f = PHM / "helical2_30hz_High_1_clip.zip"
    with pytest.raises(ValueError, match="not both"):
        m.diagnose(f, manifest=test)
    with pytest.raises(ValueError, match="none given"):
        m.diagnose()
    other = tmp_path / "unknown.csv"
    other.write_text(f"path,condition\n{f},Medium\n")
    with pytest.raises(ValueError, match="Medium"):
        m.diagnose(manifest=other)
    with pytest.raises(ValueError, match="at least two"):
        gearlab.diagnose_recordings([m], manifest=test)
    with pytest.raises(ValueError, match="second model of channel input_side"):
        gearlab.diagnose_recordings([m, m], manifest=test)
    with pytest.raises(ValueError, match="not both"):
        gearlab.HealthModel.fit(f, rig=PHM_RIG, manifest=train)
    with pytest.raises(ValueError, match="rig"):
        gearlab.HealthModel.fit(manifest=train)


def test_channel_models_of_different_shafts_are_refused(manifests):
    train, test = manifests
    a = gearlab.HealthModel.fit(manifest=train, rig=PHM_RIG, channel="input_side",
                                shafts=["idler"], revs_per_block=2)
    b = gearlab.HealthModel.fit(manifest=train, rig=PHM_RIG, channel="output_side",
                                shafts=["output"], revs_per_block=2)
    with pytest.raises(ValueError, match="same shafts and gears"):
        gearlab.diagnose_recordings([a, b], manifest=test)


def test_a_rig_of_another_gearbox_is_refused(cli_models, tmp_path):
    m = gearlab.HealthModel.load(cli_models["input_side"])
    wrong = tmp_path / "wrong.toml"
    wrong.write_text(PHM_RIG.read_text().replace("gear_teeth = [48, 24]", "gear_teeth = [48, 25]"))
    with pytest.raises(ValueError, match=r"shafts\.idler\.gear_teeth"):
        m.diagnose(PHM / "helical2_30hz_High_1_clip.zip", rig=wrong)


@pytest.fixture(scope="module")
def labelled(tmp_path_factory):
    """A labelled manifest of the clips: one healthy training file, a held-out healthy file
    and the chipped gear at both speeds."""
    p = tmp_path_factory.mktemp("labelled") / "study.csv"
    p.write_text(
        "path,condition,state,split\n"
        f"{PHM}/helical1_30hz_High_1_clip.zip,High,healthy,train\n"
        f"{PHM}/helical1_50hz_High_1_clip.zip,High,healthy,test\n"
        f"{PHM}/helical2_30hz_High_1_clip.zip,High,chipped,test\n"
        f"{PHM}/helical2_50hz_High_1_clip.zip,High,chipped,test\n"
    )
    return p


@pytest.mark.parametrize("channels", [["input_side"], CHANNELS])
def test_evaluate_manifest_equals_gearlab_evaluate(cli, labelled, tmp_path, channels):
    out = tmp_path / "ev"
    args = ["evaluate", "--rig", PHM_RIG, "--manifest", labelled, "--shaft", "idler",
            "--gear", "24", "--revs-per-block", "2", "--out", out]
    for ch in channels:
        args += ["--channel", ch]
    cli(*args)
    want = json.loads((out / "evaluation.json").read_text())
    with pytest.warns(UserWarning):
        got = gearlab.evaluate_manifest(labelled, PHM_RIG, shaft="idler", gear=24,
                                        channels=channels, revs_per_block=2)
    assert got == want
    states = (got if len(channels) == 1 else got["recording"])["states"]
    assert [s["state"] for s in states] == ["healthy", "chipped"]
    assert [s["n_files"] for s in states] == [1, 2]


def test_evaluate_manifest_checks_before_reading(labelled, tmp_path):
    with pytest.raises(ValueError, match="shaft idler carries gears"):
        gearlab.evaluate_manifest(labelled, PHM_RIG, shaft="idler", gear=25)
    with pytest.raises(ValueError, match="given twice"):
        gearlab.evaluate_manifest(labelled, PHM_RIG, channels=["input_side", "input_side"])
