"""The bridge's test-only world_edits: parsing with named errors, map vs physics worlds,
and the cylinder moved in the physics."""
import math

import numpy as np
import pytest

from sim_bridge.core.sim import Simulation
from sim_bridge.core.world_edits import WorldEditsError, apply_edits, parse_world_edits
from navgrasp_common.core.world_gen import generate_world


def test_empty_text_means_no_edits():
    assert parse_world_edits("").empty and parse_world_edits("  ").empty


def test_mapped_and_unmapped_cubes_split_the_map_from_the_physics():
    spec = generate_world(3)
    edits = parse_world_edits('{"cubes": {"obstacle0": [1.0, 2.0, 0.5]}, '
                              '"unmapped_cubes": {"obstacle1": [-1.0, -2.0, 0]}}')
    mapped, physical = apply_edits(spec, edits)
    by_name = lambda s: {c.name: c.pose for c in s.cubes}
    assert by_name(mapped)["obstacle0"] == by_name(physical)["obstacle0"]
    assert (by_name(mapped)["obstacle0"].x, by_name(mapped)["obstacle0"].yaw) == (1.0, 0.5)
    assert by_name(mapped)["obstacle1"] == by_name(spec)["obstacle1"]  # the map keeps the generated pose
    assert (by_name(physical)["obstacle1"].x, by_name(physical)["obstacle1"].y) == (-1.0, -2.0)
    untouched = [c.name for c in spec.cubes[2:]]
    assert all(by_name(physical)[n] == by_name(spec)[n] for n in untouched)
    map_obstacles = {o.name: o.pose for o in mapped.semantic_map().obstacles}
    assert map_obstacles["obstacle1"] == by_name(spec)["obstacle1"]


def test_target_moves_are_sorted_by_time_and_nudges_kept_in_order():
    edits = parse_world_edits('{"target_moves": [[5, 0.1, 0], [2.5, 0, -0.2]], '
                              '"target_nudges": [[0.1, 0, 0.15], [0.05, 0.1, 0]]}')
    assert edits.target_moves == ((2.5, 0.0, -0.2), (5.0, 0.1, 0.0))
    assert edits.target_nudges == ((0.1, 0.0, 0.15), (0.05, 0.1, 0.0))


@pytest.mark.parametrize("text, words", [
    ("{", "world_edits: not JSON"),
    ("[1, 2]", "JSON object"),
    ('{"cube": {}}', "unknown keys ['cube']"),
    ('{"cubes": [1, 2, 3]}', "cubes must be an object"),
    ('{"cubes": {"obstacle0": [1, 2]}}', "cubes.obstacle0 must be a list of 3 numbers"),
    ('{"unmapped_cubes": {"obstacle0": [1, "a", 0]}}', "unmapped_cubes.obstacle0"),
    ('{"cubes": {"obstacle0": [1e999, 0, 0]}}', "must be finite"),
    ('{"target_moves": [[1, 0]]}', "target_moves[0] must be a list of 3 numbers"),
    ('{"target_moves": [[-1, 0, 0]]}', "times must be >= 0"),
    ('{"target_moves": {"a": 1}}', "target_moves must be a list"),
    ('{"target_nudges": [[0, 0, 0.1]]}', "distances must be > 0"),
    ('{"target_nudges": [[0.1, 0]]}', "target_nudges[0] must be a list of 3 numbers"),
])
def test_bad_edits_name_the_key_and_value(text, words):
    with pytest.raises(WorldEditsError) as err:
        parse_world_edits(text)
    assert words in str(err.value)


def test_unknown_cube_names_are_refused():
    with pytest.raises(WorldEditsError, match="unknown cubes \\['obstacle9'\\]"):
        apply_edits(generate_world(3), parse_world_edits('{"unmapped_cubes": {"obstacle9": [0, 0, 0]}}'))


def test_the_simulation_builds_the_physical_world_and_moves_the_target():
    spec = generate_world(3)
    _, physical = apply_edits(spec, parse_world_edits('{"unmapped_cubes": {"obstacle2": [2.0, -1.0, 0.0]}}'))
    sim = Simulation()
    try:
        sim.build(physical)
        names = [c.name for c in physical.cubes]
        pos, _ = sim.body_pose(sim.cube_ids[names.index("obstacle2")])
        assert math.hypot(pos[0] - 2.0, pos[1] + 1.0) < 1e-6
        before, _ = sim.body_pose(sim.target_id)
        sim.move_target(0.05, -0.1)
        sim.step(50)
        after, _ = sim.body_pose(sim.target_id)
        np.testing.assert_allclose(after[:2], before[:2] + np.array([0.05, -0.1]), atol=2e-3)
        assert abs(after[2] - before[2]) < 5e-3  # still standing on the table
    finally:
        sim.close()
