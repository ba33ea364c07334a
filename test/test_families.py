"""
The randomised families of benchmarks/family_scenes.py, a few scenes each, against their truth.

``python -m benchmarks.families`` (``make bench``) runs many; here two scenes per family, drawn
with another seed than the report's, one plan each. Asserted: no false success (a path the
independent checker refuses), no false failure (a scene with a path keeping 10 mm more than the
clearance, on the paper's arm, left unsolved), no false proof, and every scene unsolvable by
construction reported as proven.
"""

import math

import numpy as np
import pytest
from trajga_ros.io.scenario import scenario_from_dict

from benchmarks import families
from benchmarks.family_scenes import FAMILIES, family_scenes

pytestmark = pytest.mark.timeout(900)

#: The scenes' seed: not the report's (12), so that nothing is tuned to its scenes.
SEED = 7


@pytest.fixture(scope='module')
def rows():
    return families.evaluate(count=2, seeds=1, seed=SEED)


def test_every_family_is_drawn_and_planned(rows):
    assert {row['family'] for row in rows} == set(FAMILIES)
    assert len(rows) == 2 * len(FAMILIES)


def test_no_false_success_failure_or_proof(rows):
    for row in rows:
        assert not row['false_success'], row
        assert not row['false_failure'], row
        assert not row['false_proof'], row


def test_unsolvable_scenes_are_reported_proven(rows):
    unsolvable = [row for row in rows if row['family'] == 'unsolvable']
    assert unsolvable and all(row['unsolvable'] and row['proven'] for row in unsolvable)
    assert all('no collision-free path exists (proven' in row['reason'] for row in unsolvable)


def test_most_solvable_scenes_are_required_and_near_the_optimum(rows):
    """The truth asks something of most scenes, and the plans are near the grid optimum."""
    solvable = [row for row in rows if row['solvable']]
    assert sum(row['success'] for row in solvable) >= 0.9 * len(solvable)
    ratios = [row['ratio'] for row in rows if row['ratio'] is not None and row['ratio'] > 0.1]
    assert np.median(ratios) <= 1.02


def test_the_table_has_a_line_per_family_and_a_total(rows):
    table = families.family_table(rows).splitlines()
    assert table[0].split()[:3] == ['family', 'scenes', 'runs']
    assert [line.split()[0] for line in table[1:]] == [*FAMILIES, 'all']


def test_the_scenes_are_reproducible_and_usable():
    first = family_scenes(1, SEED, ('wall_gap', 'wide_joint1'), accept=families.usable)
    second = family_scenes(1, SEED, ('wall_gap', 'wide_joint1'), accept=families.usable)
    assert [scene.data for scene in first] == [scene.data for scene in second]
    for scene in first:
        problem = scenario_from_dict(scene.data).problem
        assert math.isfinite(problem.arm.outer_radius)
