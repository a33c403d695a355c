"""The controller's pure parts: planner action -> DoAction call, response -> observation, timer log."""

from __future__ import annotations

import json

import pytest

from hrc_bridge.controller.mapping import ControllerError, ObjectDB, RobotCall, observation_of
from hrc_bridge.controller.timer import Timer

# the parameters modular_furniture.launch sets (dict order as in the file)
LEFT = {"table_top": 200, "leg_1": 150, "leg_2": 151, "leg_3": 152, "leg_4": 153}
RIGHT = {"screwdriver": 1, "screws_box": 2, "brackets_box": 3}


def test_object_db_collapses_and_renames_as_supportive_py():
    db = ObjectDB(LEFT, RIGHT)
    assert db.left == {"table_top": [200], "leg": [150, 151, 152, 153]}
    assert db.call_for("bring leg") == RobotCall("left", "get_pass", (150, 151, 152, 153))
    assert db.call_for("bring top") == RobotCall("left", "get_pass", (200,))
    assert db.call_for("bring screwdriver") == RobotCall("right", "get_pass", (1,))
    assert db.call_for("bring screws") == RobotCall("right", "get_pass", (2,))
    assert db.call_for("bring joints") == RobotCall("right", "get_pass", (3,))
    assert db.call_for("clear joints") == RobotCall("right", "cleanup", (3,))
    assert db.call_for("clear screws") == RobotCall("right", "cleanup", (2,))
    assert db.call_for("hold H") == RobotCall("right", "hold_leg", (60, 180))
    assert db.call_for("hold V") == RobotCall("right", "hold_top", (60, 180))
    assert db.call_for("wait") is None and db.call_for("ask hold") is None
    assert str(db.call_for("bring leg")) == "left get_pass [150, 151, 152, 153]"


def test_left_database_is_checked_first():
    db = ObjectDB({"screwdriver": 9}, RIGHT)
    assert db.call_for("bring screwdriver") == RobotCall("left", "get_pass", (9,))


@pytest.mark.parametrize("action", ["bring chair", "fly away", "clear", "bring"])
def test_unknown_actions_and_objects_raise_one_line(action):
    with pytest.raises(ControllerError) as info:
        ObjectDB(LEFT, RIGHT).call_for(action)
    assert "\n" not in str(info.value) and action.split()[-1] in str(info.value)


def test_observations_from_responses():
    assert observation_of(None, "") == "none"  # the cuff press came first
    assert observation_of(True, "") == "none"
    assert observation_of(False, "No object detected") == "not-found"
    for failure in ("Inverse Kinematics failed", "Action killed by user", "Action failed",
                    "Requested object not available in DB", "ServiceException: gone"):
        assert observation_of(False, failure) == "fail"


def test_timer_log_layout_and_atomic_save(tmp_path):
    now = [5_000_000_000]
    path = tmp_path / "logs" / "timer-u.json"
    timer = Timer(path, lambda: now[0])
    timer.start()
    now[0] += 1_500_000_000
    timer.log({"belief preference": 0.3})
    timer.save()
    records = json.loads(path.read_text())
    assert records == [
        {"timestamp": "5000000000", "elapsed": 0.0, "value": "started"},
        {"timestamp": "6500000000", "elapsed": 1.5, "value": {"belief preference": 0.3}},
    ]
    assert not list(tmp_path.glob("logs/*.tmp"))
