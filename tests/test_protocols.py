"""Object symmetry, physical identity of scenarios and the split protocols that keep twins
and yaw neighbours of held-out scenarios out of training (no simulator, no dataset file)."""

import json
import math

import pytest

from cograsp_ms.ce.protocols import NEIGHBOUR_DEG, forbidden_in_training, split
from cograsp_ms.dataset.identity import distinct_physical, split_identities
from cograsp_ms.dataset.splits import load_split
from cograsp_ms.specs import load_object
from cograsp_ms.symmetry import physical_yaw, symmetry_group, yaw_distance

FRACTIONS = (0.7, 0.2, 0.1)


@pytest.fixture(scope="module")
def train_identities():
    return split_identities(load_split("train"))


@pytest.mark.parametrize("name, size", [("long_bar", 2), ("rect_panel", 2), ("t_panel", 1), ("asym_panel", 1)])
def test_symmetry_group_of_shipped_objects(name, size):
    group = symmetry_group(load_object(name))
    assert len(group) == size and group[0] == 0.0
    if size == 2:
        assert group[1] == pytest.approx(math.pi)


def _write_object(tmp_path, polygon, handles, name="custom"):
    spec = {
        "name": name,
        "polygon": polygon,
        "thickness": 0.02,
        "mass": 1.0,
        "handles": [{"position": p, "radius": 0.015, "height": 0.1} for p in handles],
    }
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps(spec))
    return load_object(str(path))


def test_a_square_with_four_handles_has_a_group_of_four_and_one_moved_handle_breaks_it(tmp_path):
    square = [[-0.3, -0.3], [0.3, -0.3], [0.3, 0.3], [-0.3, 0.3]]
    four = [[0.3, 0.0], [0.0, 0.3], [-0.3, 0.0], [0.0, -0.3]]
    group = symmetry_group(_write_object(tmp_path, square, four))
    assert group == pytest.approx((0.0, math.pi / 2, math.pi, 3 * math.pi / 2))
    moved = [[0.3, 0.1], [0.0, 0.3], [-0.3, 0.0], [0.0, -0.3]]
    assert symmetry_group(_write_object(tmp_path, square, moved, "moved")) == (0.0,)
    # a collinear extra vertex on one edge does not change the outline, so not the group
    square_plus = [[-0.3, -0.3], [0.0, -0.3], [0.3, -0.3], [0.3, 0.3], [-0.3, 0.3]]
    assert len(symmetry_group(_write_object(tmp_path, square_plus, four, "plus"))) == 4


def test_folded_yaw_and_distance():
    assert physical_yaw(-math.pi, math.pi) == pytest.approx(0.0)
    assert physical_yaw(math.pi / 2 + math.pi, math.pi) == pytest.approx(math.pi / 2)
    assert yaw_distance(0.1, math.pi - 0.1, math.pi) == pytest.approx(0.2)


def test_train_holds_288_physically_distinct_scenarios(train_identities):
    assert len(train_identities) == 576 and distinct_physical(train_identities) == 288


def test_the_paper_protocol_is_the_old_permutation_with_its_twins(train_identities):
    parts = split(train_identities, "paper", FRACTIONS, 0)
    assert [len(parts[k]) for k in ("train", "val", "test")] == [403, 115, 58]
    scenarios = load_split("train").scenarios
    shipped = {s.key() for s in load_split("train_test").scenarios}  # the test part the bundled v1 model was split with
    assert {scenarios[k].key() for k in parts["test"]} == shipped
    training = {train_identities[k].physical for k in parts["train"]}
    assert sum(train_identities[k].physical in training for k in parts["test"]) > 0  # why it is not the default


def test_the_shipped_twin_free_test_split_is_the_held_out_part_of_the_twin_free_model(train_identities):
    parts = split(train_identities, "twin-free", FRACTIONS, 0)  # ce_twin-free.pt's protocol and split seed
    scenarios = load_split("train").scenarios
    assert [s.key() for s in load_split("train_twin-free_test").scenarios] == [scenarios[k].key() for k in parts["test"]]


@pytest.mark.parametrize("seed", [0, 1, 7])
def test_twin_free_keeps_twins_and_yaw_neighbours_of_held_out_scenarios_out_of_training(train_identities, seed):
    parts = split(train_identities, "twin-free", FRACTIONS, seed)
    assert set(parts["train"]).isdisjoint(parts["val"] + parts["test"] + parts["buffer"])
    assert sorted(parts["train"] + parts["val"] + parts["test"] + parts["buffer"]) == list(range(576))
    limit = math.radians(NEIGHBOUR_DEG) + 1e-9
    for h in (train_identities[k] for k in parts["val"] + parts["test"]):
        for t in (train_identities[k] for k in parts["train"]):
            if t.placement == h.placement:
                assert yaw_distance(t.yaw, h.yaw, h.period) > limit
                assert t.physical != h.physical
    # roughly 70 / 20 / 10 of the groups, and training keeps most of its share
    assert 0.15 <= len(parts["val"]) / 576 <= 0.25 and 0.05 <= len(parts["test"]) / 576 <= 0.15
    assert len(parts["train"]) >= 0.5 * 576


def test_unseen_table_holds_whole_tables_out(train_identities):
    parts = split(train_identities, "unseen-table", FRACTIONS, 0)
    held = {(train_identities[k].scene, train_identities[k].table) for k in parts["val"] + parts["test"]}
    trained = {(train_identities[k].scene, train_identities[k].table) for k in parts["train"]}
    assert held and not held & trained and len(trained) + len(held) == 12
    assert parts["val"] and parts["test"]


def test_forbidden_in_training_follows_each_protocol(train_identities):
    a, b = train_identities[0], train_identities[1]  # same placement, yaws 15° apart
    assert a.placement == b.placement and yaw_distance(a.yaw, b.yaw, a.period) == pytest.approx(math.radians(15))
    assert forbidden_in_training(b, [a], "twin-free") and not forbidden_in_training(b, [a], "paper")
    assert forbidden_in_training(a, [a], "paper")
    far = train_identities[6]  # 90° away on the same placement
    assert not forbidden_in_training(far, [a], "twin-free") and forbidden_in_training(far, [a], "unseen-table")


def test_an_unknown_protocol_is_refused(train_identities):
    with pytest.raises(ValueError, match="protocol"):
        split(train_identities, "leaky", FRACTIONS, 0)
