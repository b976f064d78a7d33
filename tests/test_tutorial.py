"""docs/TUTORIAL.md stays true: its files load and validate, and the numbers it quotes for
its first scenario are what the code gives."""

from pathlib import Path

import pytest

from cograsp_ms import specs
from cograsp_ms.candidates import grasp_candidates
from cograsp_ms.dataset.splits import load_split
from cograsp_ms.errors import InputError
from cograsp_ms.oracle import FeasibilityOracle
from cograsp_ms.scenario import Scenario

TUTORIAL = Path(__file__).resolve().parents[1] / "docs" / "tutorial"


def test_the_tutorials_split_holds_eight_valid_scenarios_and_its_pair_is_feasible():
    """Every scenario of the split is validated on load; at table 0, yaw 0 the board has
    the 120 candidates the tutorial quotes, and its pair (0, 17) plans as `ok` with a
    trajectory that passes the independent re-check."""
    split = load_split(str(TUTORIAL / "workshop_split.json"))
    assert len(split.scenarios) == 8
    scenario = Scenario.load(str(TUTORIAL / "workshop.json"), str(TUTORIAL / "shelf_board.json"), 0, 0)
    candidates = grasp_candidates(scenario)
    assert len(candidates) == 120
    assert [candidates[k].handle for k in (0, 17)] == [0, 1]
    plan, reason = FeasibilityOracle(scenario, candidates=candidates).plan(0, 17)
    assert plan is not None and str(reason) == "ok"
    assert plan.verify(scenario).ok


def test_the_tutorials_bad_board_is_refused_naming_its_middle_handle():
    """The tutorial's example of a spec error: the handle at the board's middle."""
    with pytest.raises(InputError, match=r"bad_board\.json: handles\[1\]\.position: handle centre is 15\.0 cm from the object's boundary"):
        specs.load_object(TUTORIAL / "bad_board.json")
