"""
The benchmark's scenes: the paper's case studies and a seeded random set.

Random scenes use the paper's arm (``L1 = L2 = 1`` m), its joint limits (0..180 deg each) or,
for about a third, joint 1 widened to -90..180 deg as in the paper's Fig. 12; a clearance of 0,
2 or 5 cm; ``mu`` of 0.3, 0.5 or 0.7; 1 to 8 point obstacles in the reachable annulus, most of
them scattered around the end-effector trace of the straight joint-space motion (a scene whose
straight motion is free is a trivial one), the rest anywhere the arm can reach. Start and
target are drawn in joint space inside the limits, at least 40 deg apart on joint 1, and kept
only when :func:`trajga_ros.planning.check_endpoint` accepts them with trajga's margin.

**Solvable scenes** are kept only when a coarse grid (1 deg, :mod:`benchmarks.grid`) finds a
certified path: that path *proves* the scene solvable, since every edge of it is certified
collision-free. Candidates it rejects are redrawn (their number goes into the report: they may
be unsolvable, or solvable only through passages narrower than a coarse cell).

**Unsolvable scenes** get one extra obstacle at a radius ``r < L1`` at a polar angle ``alpha``
strictly between the start's and the target's joint 1 angles. Joint 1 moves continuously
within limits that span less than a turn, so every path passes through ``theta1 = alpha``,
where link 1 (from the base, ``L1 > r`` long) contains the obstacle: no collision-free path
exists, whatever the planner. The fine grid confirms it (no path), and the planner's own
optimistic model (:mod:`trajga_ros.planning.proof`) proves it too.
"""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np
from trajga_ros.io.paths import config_path
from trajga_ros.io.scenario import load_scenario, scenario_from_dict

from benchmarks.model import Task, task_from_problem

#: The paper's cases (``paper_one_obstacle_pos`` mirrors ``_neg``: one of them suffices) and
#: the must-fail one.
PAPER_CASES = ('paper_one_obstacle_neg', 'paper_four_obstacles', 'paper_near_start',
               'paper_near_start_strict')
#: Paper cases with no collision-free path (the joint limits shut the only way around).
PAPER_UNSOLVABLE = ('paper_near_start_strict',)

_PAPER_LIMITS = [[0.0, math.pi], [0.0, math.pi]]
_WIDE_LIMITS = [[-math.pi / 2, math.pi], [0.0, math.pi]]


def paper_tasks(names: tuple[str, ...] = PAPER_CASES) -> list[Task]:
    """Load the paper's cases from ``config/scenarios``."""
    tasks = []
    for name in names:
        scenario = load_scenario(config_path('scenarios', f'{name}.yaml'))
        tasks.append(task_from_problem(name, 'paper', scenario.problem,
                                       ga_overrides=dict(scenario.ga_overrides),
                                       unsolvable_by_construction=name in PAPER_UNSOLVABLE,
                                       description={'file': f'config/scenarios/{name}.yaml'}))
    return tasks


def _draw_ends(rng: np.random.Generator, limits: list[list[float]]) -> tuple[list[float], ...]:
    """Start and target joint angles (rad): inside the limits, apart on joint 1."""
    margin = math.radians(5.0)
    while True:
        q = np.array([[rng.uniform(lo + margin, hi - margin) for lo, hi in limits]
                      for _ in range(2)])
        q[:, 1] = rng.uniform(math.radians(20.0), math.radians(160.0), size=2)
        if abs(q[0, 0] - q[1, 0]) >= math.radians(40.0):
            return tuple(q.tolist())


def _forward(q: list[float]) -> list[float]:
    """End-effector position (m) of the paper's arm (L1 = L2 = 1)."""
    return [math.cos(q[0]) + math.cos(q[0] + q[1]), math.sin(q[0]) + math.sin(q[0] + q[1])]


def _draw_obstacle(rng: np.random.Generator, q_start: list[float], q_goal: list[float],
                   limits: list[list[float]]) -> list[float]:
    """Draw a point obstacle (m) in the reachable annulus, near the straight motion or not."""
    while True:
        if rng.random() < 0.7:
            s = rng.uniform(0.15, 0.85)
            q = [a + s * (b - a) for a, b in zip(q_start, q_goal)]
            x, y = np.array(_forward(q)) + rng.normal(0.0, 0.2, size=2)
        else:
            radius = math.sqrt(rng.uniform(0.3 ** 2, 1.95 ** 2))
            angle = rng.uniform(limits[0][0] - math.radians(15.0),
                                limits[0][1] + math.radians(90.0))
            x, y = radius * math.cos(angle), radius * math.sin(angle)
        if 0.3 < math.hypot(x, y) < 1.95:
            return [round(float(x), 4), round(float(y), 4)]


def _barrier(rng: np.random.Generator, q_start: list[float], q_goal: list[float]) -> list[float]:
    """Place an obstacle link 1 must sweep over: radius < L1, angle between the two theta1."""
    alpha = q_start[0] + rng.uniform(0.3, 0.7) * (q_goal[0] - q_start[0])
    radius = rng.uniform(0.3, 0.8)
    return [round(radius * math.cos(alpha), 4), round(radius * math.sin(alpha), 4)]


def _scene_data(name: str, rng: np.random.Generator, unsolvable: bool) -> dict[str, Any]:
    """Draw one candidate scene as scenario data (see :mod:`trajga_ros.io.scenario`)."""
    limits = _WIDE_LIMITS if rng.random() < 0.3 else _PAPER_LIMITS
    q_start, q_goal = _draw_ends(rng, limits)
    count = int(rng.integers(1, 9))
    obstacles = [_draw_obstacle(rng, q_start, q_goal, limits)
                 for _ in range(count - 1 if unsolvable else count)]
    if unsolvable:
        obstacles.append(_barrier(rng, q_start, q_goal))
    return {
        'name': name,
        'arm': {'link_lengths': [1.0, 1.0], 'joint_limits': limits},
        'start': [round(v, 6) for v in _forward(q_start)],
        'target': [round(v, 6) for v in _forward(q_goal)],
        'obstacles': obstacles,
        'clearance': float(rng.choice([0.0, 0.02, 0.05])),
        'mu': float(rng.choice([0.3, 0.5, 0.7])),
        # interior_points: the scenario default (2), as in the paper's cases 1 and 3.
    }


def random_tasks(count: int, seed: int, is_solvable: Callable[[Task], bool],
                 unsolvable_every: int = 5) -> tuple[list[Task], int]:
    """
    Draw the random set: ``count`` scenes, every ``unsolvable_every``-th one unsolvable.

    :param count: number of scenes.
    :param seed: seed of the generator; equal seeds give equal sets.
    :param is_solvable: proves a candidate solvable (e.g. a coarse grid finds a path).
    :param unsolvable_every: period of the unsolvable scenes (index 4, 9, ... for 5).
    :return: the tasks, and how many solvable candidates ``is_solvable`` rejected.
    """
    rng = np.random.default_rng(seed)
    tasks, rejected = [], 0
    for i in range(count):
        unsolvable = (i + 1) % unsolvable_every == 0
        name = f'random_{i:02d}'
        while True:
            data = _scene_data(name, rng, unsolvable)
            scenario = scenario_from_dict(data, default_name=name)
            try:
                task = task_from_problem(name, 'random', scenario.problem,
                                         ga_overrides=dict(scenario.ga_overrides),
                                         unsolvable_by_construction=unsolvable,
                                         description=data)
            except ValueError:
                continue  # an end in collision (with trajga's margin): draw again
            if unsolvable or is_solvable(task):
                break
            rejected += 1
        tasks.append(task)
    return tasks, rejected
