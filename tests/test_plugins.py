"""Controller plugins given as module:attribute, and the example in examples/."""

import json
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def test_example_plugin_runs_and_settles(cli, tmp_path, monkeypatch):
    monkeypatch.chdir(REPO)
    result = cli("run", "lane_change", "--plant", "single_track", "-c",
                 "examples.preview_pd:PreviewPD", "--json", "--out", str(tmp_path))
    assert result.code == 0, result.err
    metrics = json.loads(result.out)
    assert metrics["t_s_s"] is not None and metrics["t_s_s"] < 10.0  # reaches the new lane
    folder = tmp_path / "lane_change" / "single_track" / "examples.preview_pd_PreviewPD"
    assert (folder / "metrics.json").exists()


def test_plugin_options_are_validated_with_file_and_key(cli, tmp_path, monkeypatch):
    monkeypatch.chdir(REPO)
    result = cli("run", "lane_change", "--plant", "single_track", "-c",
                 "examples.preview_pd:PreviewPD", "--out", str(tmp_path),
                 "--set", 'controllers."examples.preview_pd:PreviewPD".kp=1')
    assert result.code == 2
    assert 'controllers."examples.preview_pd:PreviewPD".kp: unknown key' in result.err


def test_plugin_gains_from_set_change_the_run(cli, tmp_path, monkeypatch):
    monkeypatch.chdir(REPO)
    base = ["run", "lane_change", "--plant", "single_track", "-c",
            "examples.preview_pd:PreviewPD", "--json", "--out", str(tmp_path)]
    soft = cli(*base, "--set", 'controllers."examples.preview_pd:PreviewPD".kp_rad_m=0.012')
    stiff = cli(*base)
    assert json.loads(soft.out)["delta_max_deg"] < json.loads(stiff.out)["delta_max_deg"]


@pytest.mark.parametrize(("name", "message"), [
    ("no_such_module:Thing", "cannot import 'no_such_module'"),
    ("examples.preview_pd:Missing", "has no callable 'Missing'"),
    ("examples.preview_pd:", "expected MODULE:ATTRIBUTE"),
])
def test_bad_plugin_names(cli, tmp_path, monkeypatch, name, message):
    monkeypatch.chdir(REPO)
    result = cli("run", "lane_change", "-c", name, "--out", str(tmp_path / "out"))
    assert result.code == 2
    assert len(result.err.strip().splitlines()) == 1
    assert message in result.err
    assert not (tmp_path / "out").exists()
