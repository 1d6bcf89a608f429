"""lkbench check: passes on the committed golden metrics, fails (naming the metric) when a
vehicle parameter or a controller weight changes slightly."""

from pathlib import Path

import pytest

from lkbench.control import weights
from tests.test_bad_inputs import GOOD_VEHICLE

REPO = Path(__file__).resolve().parents[1]
CHECK = ("check", "--only", "table1", "--workers", "1")  # in-process: sees monkeypatches


# pytest-xdist runs this module on one worker, so that the tests whose designs' inputs are
# the same share the H-infinity designs (seconds each) through the in-process design cache
# (pyproject.toml: --dist loadgroup); the test that patches a weight, which the cache's key
# does not hold, empties it before and after (fresh_designs)
pytestmark = pytest.mark.xdist_group("check")


def test_check_passes_on_main(cli):
    result = cli(*CHECK)
    assert result.code == 0, result.out + result.err
    assert "check passed: 3 rows in 1 tables" in result.out


def test_check_passes_on_another_linear_algebra_path(cli):
    """The sparse constraint Jacobian: the same discretisation, other round-off."""
    result = cli(*CHECK, "--set", 'plants.multibody.jacobian="sparse"')
    assert result.code == 0, result.out + result.err


def test_check_fails_when_a_vehicle_parameter_moves(cli, tmp_path):
    assert "lky_front = 0.5819713851172159 " in GOOD_VEHICLE
    changed = GOOD_VEHICLE.replace("lky_front = 0.5819713851172159 ",
                                   "lky_front = 0.5877910989683881 ")  # +1 %
    path = tmp_path / "vehicle.toml"
    path.write_text(changed)
    result = cli(*CHECK, "--set", f'vehicle_file="{path}"')
    assert result.code == 1
    moved = [line for line in result.out.splitlines() if line.startswith("moved: table1: ")]
    assert moved, result.out
    assert any("controller=cubic: delta_max_deg:" in line for line in moved)
    assert "check failed" in result.out


@pytest.mark.usefixtures("fresh_designs")
def test_check_fails_when_a_controller_weight_moves(cli, monkeypatch):
    original = weights.paper_offset_weight
    monkeypatch.setattr(weights, "paper_offset_weight", lambda: 1.02 * original())  # W_ye +2 %
    result = cli(*CHECK)
    assert result.code == 1
    moved = [line for line in result.out.splitlines() if line.startswith("moved: table1: ")]
    assert moved, result.out
    assert all("controller=proposed_hinf" in line for line in moved)  # only W_ye's controller
