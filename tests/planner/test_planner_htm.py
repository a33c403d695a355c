"""HTM: shipped tasks, JSON round trip, parallel and alternative nodes, one-line errors."""

import json

import pytest

from hrc_bridge.planner import htm
from hrc_bridge.planner.htm import HTM, HTMError, Leaf, Parallel, Sequential
from hrc_bridge.planner.supportive import SupportivePOMDP

# the original's figures: (leaves, initial leaves, states in the original layout, actions)
TABLE = {"live": (8, 1, 1280, 12), "sequence": (20, 1, 1408, 11), "uniform": (64, 16, 4224, 11),
         "alternative": (16, 4, 1152, 11), "preference": (1, 1, 192, 11)}


@pytest.mark.parametrize("name", list(TABLE))
def test_shipped_task_sizes(name):
    task = htm.load_task(name)
    leaves, init, states, actions = TABLE[name]
    dag = task.flatten()
    assert (len(dag.leaves), len(dag.init)) == (leaves, init)
    faithful = SupportivePOMDP(task, faithful=True)
    assert (faithful.n_states, faithful.n_actions) == (states, actions)
    # the default drops the dead 'holding' bit: half the states
    assert SupportivePOMDP(task).n_states == states // 2


def test_shipped_json_matches_python_definitions():
    for name, build in htm.BUILTIN_TASKS.items():
        assert htm.load_task(name).as_dictionary() == build().as_dictionary()


def test_live_actions_in_original_order():
    m = SupportivePOMDP(htm.load_task("live"))
    assert m.actions == ["wait", "hold H", "hold V", "ask hold", "bring joints", "clear joints",
                         "bring leg", "bring screwdriver", "clear screwdriver", "bring screws",
                         "clear screws", "bring top"]


def test_json_round_trip(tmp_path):
    for name in TABLE:
        task = htm.load_task(name)
        path = tmp_path / f"{name}.json"
        task.save(path)
        again = HTM.load(path)
        assert again.as_dictionary() == task.as_dictionary()
        assert again.objects == task.objects
        assert [leaf.hold for leaf in again.leaves()] == [leaf.hold for leaf in task.leaves()]


def _parallel_task():
    legs = [htm.assemble_leg(f"leg-{i}", hold="hv"[i % 2]) for i in range(3)]
    return HTM("par", Sequential("root", [Parallel("legs", legs), htm.assemble_leg_to_top("leg-0", True)]),
               ["joints", "leg", "screwdriver", "screws", "top"])


def test_parallel_node_is_plannable_and_round_trips(tmp_path):
    task = _parallel_task()
    path = tmp_path / "par.json"
    task.save(path)
    task = HTM.load(path)
    dag = task.flatten()
    assert len(dag.init) == 6  # 3! orderings
    assert len(dag.leaves) == 6 * 3 + 1
    assert sorted(set(dag.source)) == [0, 1, 2, 3]
    m = SupportivePOMDP(task)
    assert abs(sum(m.htm_init_probs) - 1) < 1e-12
    # every ordering ends in the leg-to-top leaf, which then leads to clean
    top = len(dag.leaves) - 1
    assert all(m.leaf_successors[i] == [top] for i in range(top) if (i % 3) == 2)
    assert m.leaf_successors[top] == [m.htm_clean]
    assert set(m.htm_leaf_marginal(m.start_distribution())) >= {"Assemble leg-0", "clean", "final"}


def test_alternative_probabilities_kept_in_default_uniform_in_faithful():
    a, b = htm.assemble_leg("a"), htm.assemble_leg("b", hold="v")
    task = HTM("alt", htm.Alternative("alt", [a, b], [0.8, 0.2]), list(htm.MULTITASK_OBJECTS))
    assert SupportivePOMDP(task).htm_init_probs == pytest.approx([0.8, 0.2])
    assert SupportivePOMDP(task, faithful=True).htm_init_probs == pytest.approx([0.5, 0.5])
    doc = task.as_dictionary()
    assert HTM.from_dictionary(doc).root.probabilities == pytest.approx([0.8, 0.2])


def _doc():
    return htm.load_task("live").as_dictionary()


def _one_line(exc):
    msg = str(exc.value)
    assert "\n" not in msg and msg
    return msg


def test_malformed_json(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text('{"name": "x", "nodes": {')
    with pytest.raises(HTMError) as exc:
        HTM.load(p)
    assert "bad.json" in _one_line(exc) and "line 1" in str(exc.value)


def test_unknown_combination_names_node():
    doc = _doc()
    doc["nodes"]["children"][1]["combination"] = "Shuffle"
    with pytest.raises(HTMError) as exc:
        HTM.from_dictionary(doc, "t.json")
    msg = _one_line(exc)
    assert "'Leg 1'" in msg and "Shuffle" in msg


def test_leaf_without_conditions_names_node():
    doc = _doc()
    doc["nodes"]["children"][2]["children"][0]["conditions"] = []
    with pytest.raises(HTMError) as exc:
        HTM.from_dictionary(doc)
    assert "'Assemble leg-2'" in _one_line(exc) and "conditions" in str(exc.value)


def test_unknown_object_names_leaf():
    doc = _doc()
    doc["nodes"]["children"][0]["children"][1]["conditions"].append(["uses", "hammer"])
    with pytest.raises(HTMError) as exc:
        HTM.from_dictionary(doc)
    msg = _one_line(exc)
    assert "'Assemble leg-0 to top'" in msg and "hammer" in msg


def test_bad_condition_kind_and_structure():
    doc = _doc()
    doc["nodes"]["children"][3]["children"][0]["conditions"][0] = ["eats", "joints"]
    with pytest.raises(HTMError) as exc:
        HTM.from_dictionary(doc)
    assert "'Assemble leg-3'" in _one_line(exc)
    with pytest.raises(HTMError):
        HTM.from_dictionary({"name": "x"})
    with pytest.raises(HTMError) as exc:
        HTM.from_dictionary(json.loads('{"nodes": {"name": "r", "combination": "Sequential", '
                                       '"children": []}}'))
    assert "'r'" in _one_line(exc)
    with pytest.raises(HTMError):
        Leaf("x", ())
