"""
Randomised families of scenes unlike the paper's, as scenario data (``trajga_ros.io.scenario``).

Each family stresses one thing the planner once got wrong (issue 12); every scene is plain data,
drawn from a seeded generator, so equal seeds give equal scenes. The ground truth is not assumed
here: :mod:`benchmarks.families` computes it (the grid optimum, whether a path with more
clearance exists, the proof) — except for the scenes marked ``unsolvable``, which are
unsolvable **by construction**: a wall of points, spaced closer than twice the clearance, along
a ray from the base across every way joint 1 can turn from the start to the target (link 1 lies
along that ray when ``theta1`` passes its angle, which it must: joint 1's range spans less than a
turn), or the paper's ``paper_near_start_strict``.

Families (:data:`FAMILIES`): ``unequal_links``, ``elbow_up``, ``wide_joint1`` (joint 1 over more
than a turn), ``ends_on_limits`` (``theta1`` on a limit, the stretched or the folded arm),
``wall_gap`` (a pocket round the target whose one way in is a gap 2c + 8 mm to 2c + 5 cm wide),
``large_clearance`` (the paper's four obstacles, 0.1-0.25 m clearance), ``few_steps`` (1, 2 or
5), ``many_steps`` (100, 200), ``k_0_to_8``, ``obstacles_200`` (half of them clear of the arc
about the base from the start to the target, so that a way exists; half anywhere), ``tiny_arm``
(x 0.01), ``large_arm`` (x 20), ``near_reach`` (both ends within a few degrees of the stretched
arm), ``tiny_move`` (a target 1e-7 of the reach away), ``mu_ends`` (0 or 1), ``unsolvable``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Any, Callable

import numpy as np

PI = math.pi
PAPER_LIMITS = [[0.0, PI], [0.0, PI]]
WIDE_LIMITS = [[-PI / 2, PI], [0.0, PI]]
FOUR_OBSTACLES = [[-1.2, 1.1], [-0.6, 1.5], [0.4, 1.5], [1.2, 1.2]]


@dataclass(frozen=True)
class FamilyScene:
    """
    One generated scene.

    :ivar name: ``<family>_<index>``.
    :ivar family: the family's name.
    :ivar data: the scenario as plain data.
    :ivar unsolvable: True when no collision-free path exists by construction.
    """

    name: str
    family: str
    data: dict[str, Any] = field(repr=False)
    unsolvable: bool = False


def forward(lengths: list[float], q: np.ndarray) -> list[float]:
    """End-effector position (m) of a two-link arm at ``q`` (rad)."""
    l1, l2 = lengths
    return [l1 * math.cos(q[0]) + l2 * math.cos(q[0] + q[1]),
            l1 * math.sin(q[0]) + l2 * math.sin(q[0] + q[1])]


def _ends(rng: np.random.Generator, limits: list[list[float]], apart: float = 0.7,
          margin: float = math.radians(5.0)) -> np.ndarray:
    """Start and target joint angles (rad) inside the limits, ``apart`` rad apart on joint 1."""
    while True:
        q = np.array([[rng.uniform(lo + margin, hi - margin) for lo, hi in limits]
                      for _ in range(2)])
        if abs(q[0, 0] - q[1, 0]) >= apart:
            return q


def _near_motion(rng: np.random.Generator, lengths: list[float], q: np.ndarray, count: int,
                 spread: float) -> list[list[float]]:
    """Obstacles scattered around the end-effector trace of the straight joint motion."""
    reach = sum(lengths)
    points = []
    while len(points) < count:
        s = rng.uniform(0.15, 0.85)
        x, y = np.array(forward(lengths, q[0] + s * (q[1] - q[0]))) + rng.normal(0, spread, 2)
        if 0.1 * reach < math.hypot(x, y) < 0.98 * reach:
            points.append([round(float(x), 5), round(float(y), 5)])
    return points


def _scene(lengths: list[float], limits: list[list[float]], q: np.ndarray,
           obstacles: list[list[float]], clearance: float, **extra: Any) -> dict[str, Any]:
    arm = {'link_lengths': [float(v) for v in lengths], 'joint_limits': limits}
    if 'elbow' in extra:
        arm['elbow'] = extra.pop('elbow')
    return {'arm': arm, 'start': forward(lengths, q[0]), 'target': forward(lengths, q[1]),
            'obstacles': obstacles, 'clearance': float(clearance), **extra}


def _basic(rng: np.random.Generator, lengths: list[float] | None = None,
           limits: list[list[float]] | None = None, **extra: Any) -> dict[str, Any]:
    """Draw a random scene: obstacles around the straight joint motion, a random clearance."""
    lengths = lengths or [1.0, 1.0]
    limits = limits or (WIDE_LIMITS if rng.random() < 0.3 else PAPER_LIMITS)
    q = _ends(rng, limits)
    count = int(rng.integers(1, 7))
    scale = sum(lengths) / 2.0
    extra.setdefault('interior_points', int(rng.integers(2, 4)))
    return _scene(lengths, limits, q, _near_motion(rng, lengths, q, count, 0.2 * scale),
                  scale * float(rng.choice([0.0, 0.02, 0.05])), **extra)


def _scaled(data: dict[str, Any], factor: float) -> dict[str, Any]:
    """Scale a scene: every length multiplied by ``factor``."""
    data = dict(data)
    data['arm'] = {**data['arm'], 'link_lengths': [v * factor for v in
                                                   data['arm']['link_lengths']]}
    for key in ('start', 'target'):
        data[key] = [v * factor for v in data[key]]
    data['obstacles'] = [[v * factor for v in point] for point in data['obstacles']]
    data['clearance'] = data['clearance'] * factor
    return data


def _wall(rng: np.random.Generator, gap: float) -> dict[str, Any]:
    """
    Wall the target in a pocket of points spaced 1.5 c, whose one way in is a gap.

    The wall is an arc at radius ``rho`` (between link 1's reach and the target's) closed by
    two radial walls out to beyond the reach; the gap, ``2 c + gap`` wide, is centred where
    link 2 crosses the arc at the target. Link 2 always crosses radius ``rho`` (its elbow is
    inside it, its tip outside), so it must thread the gap to reach the target.
    """
    clearance = float(rng.choice([0.02, 0.04]))
    while True:
        q = _ends(rng, WIDE_LIMITS, apart=1.0)
        q[1, 1] = rng.uniform(math.radians(15.0), math.radians(70.0))
        target = np.array(forward([1.0, 1.0], q[1]))
        if np.linalg.norm(target) > 1.5:
            break
    rho = rng.uniform(1.15, np.linalg.norm(target) - 0.15)
    elbow = np.array([math.cos(q[1, 0]), math.sin(q[1, 0])])
    direction = (target - elbow) / np.linalg.norm(target - elbow)
    # Where link 2 crosses the circle of radius rho: elbow + t direction, |.| = rho.
    b = elbow @ direction
    crossing = elbow + (-b + math.sqrt(b * b - 1.0 + rho * rho)) * direction
    centre = math.atan2(crossing[1], crossing[0])
    spacing = 1.5 * clearance
    # The gap is measured across link 2, which crosses the arc obliquely.
    across = abs(float(direction @ crossing)) / rho
    half_gap = (clearance + gap / 2) / max(across, 0.3) / rho
    angles = centre + np.arange(-0.7, 0.7, spacing / rho)
    angles = np.concatenate([angles[np.abs(angles - centre) > half_gap],
                             [centre - half_gap, centre + half_gap]])
    points = [rho * np.stack([np.cos(angles), np.sin(angles)], axis=1)]
    for side in (angles.min(), angles.max()):
        radii = np.arange(rho, 2.0 + clearance, spacing)
        points.append(radii[:, None] * np.array([math.cos(side), math.sin(side)]))
    return _scene([1.0, 1.0], WIDE_LIMITS, q, np.round(np.concatenate(points), 6).tolist(),
                  clearance, interior_points=3)


def _ray_wall(rng: np.random.Generator) -> dict[str, Any]:
    """Unsolvable by construction: a ray of points link 1 must sweep (the module docstring)."""
    q = _ends(rng, PAPER_LIMITS)
    alpha = q[0, 0] + rng.uniform(0.3, 0.7) * (q[1, 0] - q[0, 0])
    clearance = float(rng.choice([0.0, 0.02]))
    radii = np.arange(0.3, 2.0, max(1.5 * clearance, 0.05))
    wall = np.stack([radii * math.cos(alpha), radii * math.sin(alpha)], axis=1)
    return _scene([1.0, 1.0], PAPER_LIMITS, q, np.round(wall, 6).tolist(), clearance,
                  interior_points=int(rng.integers(2, 4)))


def _around_arc(rng: np.random.Generator, count: int, clearance: float) -> dict[str, Any]:
    """``count`` obstacles kept clear of the arc about the base from the start to the target."""
    from trajga_ros.robot.two_link.collision import link_distances
    from trajga_ros.robot.two_link.kinematics import TwoLinkArm

    arm = TwoLinkArm(np.array([1.0, 1.0]), np.array(PAPER_LIMITS))
    q = _ends(rng, PAPER_LIMITS)
    ends = [np.array(forward([1.0, 1.0], end)) for end in q]
    t = np.linspace(0.0, 1.0, 400)[:, None]
    psi = np.arctan2(*ends[0][::-1]) * (1 - t) + np.arctan2(*ends[1][::-1]) * t
    rho = np.linalg.norm(ends[0]) * (1 - t) + np.linalg.norm(ends[1]) * t
    path = arm.inverse(np.concatenate([rho * np.cos(psi), rho * np.sin(psi)], axis=1))
    points = []
    while len(points) < count:
        radius, angle = rng.uniform(0.2, 1.98), rng.uniform(-0.3, PI + 0.3)
        point = np.array([[radius * math.cos(angle), radius * math.sin(angle)]])
        if link_distances(path, arm.link_lengths, point).min() > clearance + 0.03:
            points.append(np.round(point[0], 5).tolist())
    return _scene([1.0, 1.0], PAPER_LIMITS, q, points, clearance,
                  interior_points=int(rng.integers(2, 4)))


def _family(name: str, rng: np.random.Generator, i: int) -> tuple[dict[str, Any], bool]:
    """Draw scene ``i`` of a family: ``(data, unsolvable by construction)``."""
    if name == 'unequal_links':
        lengths = [1.0, 1.0]
        while abs(lengths[0] - lengths[1]) < 0.25:
            lengths = rng.uniform(0.4, 1.4, 2).round(3).tolist()
        return _basic(rng, lengths), False
    if name == 'elbow_up':
        limits = [[0.0, PI], [-PI, 0.0]] if i % 2 else [[-PI / 2, PI], [-PI, 0.0]]
        return _basic(rng, limits=limits, elbow='up'), False
    if name == 'wide_joint1':
        span = [[-math.radians(200), math.radians(200)], [0.0, PI]] if i % 2 else \
            [[-1.5 * PI, 1.5 * PI], [0.0, PI]]
        return _basic(rng, limits=span), False
    if name == 'ends_on_limits':
        lengths = [1.0, 0.6] if i % 3 == 2 else [1.0, 1.0]
        q = _ends(rng, PAPER_LIMITS)
        if i % 3 == 0:               # joint 1 on a limit, at the start or at the target
            q[i % 2, 0] = [0.0, PI][(i // 2) % 2]
        elif i % 3 == 1:             # the stretched arm on joint 1's lower limit (0, 0)
            q[0] = [0.0, 0.0]
        else:                        # the folded arm at the target (unequal links)
            q[1, 1] = PI
        scale = sum(lengths) / 2.0
        return _scene(lengths, PAPER_LIMITS, q,
                      _near_motion(rng, lengths, q, int(rng.integers(0, 4)), 0.25 * scale),
                      0.0, interior_points=int(rng.integers(2, 4))), False
    if name == 'wall_gap':
        return _wall(rng, [0.008, 0.012, 0.03, 0.05][i % 4]), False
    if name == 'large_clearance':
        q = _ends(rng, WIDE_LIMITS) if i % 2 else None
        data = _scene([1.0, 1.0], WIDE_LIMITS if q is not None else PAPER_LIMITS,
                      q if q is not None else np.zeros((2, 2)), FOUR_OBSTACLES,
                      [0.1, 0.15, 0.2, 0.25][i % 4], interior_points=3)
        if q is None:
            data['start'], data['target'] = [1.7, 0.8], [-1.8, 0.2]
        return data, False
    if name == 'few_steps':
        return _basic(rng, steps=[1, 2, 5][i % 3]), False
    if name == 'many_steps':
        return _basic(rng, steps=[100, 200][i % 2]), False
    if name == 'k_0_to_8':
        return _basic(rng, interior_points=i % 9), False
    if name == 'obstacles_200':
        if i % 2 == 0:               # a way is known: the arc about the base is kept clear
            return _around_arc(rng, 200, 0.005 * (i % 4 == 0)), False
        q = _ends(rng, PAPER_LIMITS)
        return _scene([1.0, 1.0], PAPER_LIMITS, q, _near_motion(rng, [1.0, 1.0], q, 200, 0.5),
                      0.005, interior_points=int(rng.integers(2, 4))), False
    if name == 'tiny_arm':
        return _scaled(_basic(rng), 0.01), False
    if name == 'large_arm':
        return _scaled(_basic(rng), 20.0), False
    if name == 'near_reach':
        q = _ends(rng, PAPER_LIMITS)
        q[:, 1] = rng.uniform(0.0, math.radians(4.0), 2)
        far = _near_motion(rng, [1.0, 1.0], q, 3, 0.4)
        return _scene([1.0, 1.0], PAPER_LIMITS, q, [p for p in far if math.hypot(*p) < 1.8],
                      0.0, interior_points=int(rng.integers(2, 4))), False
    if name == 'tiny_move':
        data = _basic(rng)
        angle = rng.uniform(0, 2 * PI)
        data['target'] = [data['start'][0] + 1e-7 * math.cos(angle),
                          data['start'][1] + 1e-7 * math.sin(angle)]
        return data, False
    if name == 'mu_ends':
        return _basic(rng, mu=float(i % 2)), False
    if name == 'unsolvable':
        return _ray_wall(rng), True
    raise ValueError(f'unknown family {name!r}')


#: Every family, in the report's order.
FAMILIES = ('unequal_links', 'elbow_up', 'wide_joint1', 'ends_on_limits', 'wall_gap',
            'large_clearance', 'few_steps', 'many_steps', 'k_0_to_8', 'obstacles_200',
            'tiny_arm', 'large_arm', 'near_reach', 'tiny_move', 'mu_ends', 'unsolvable')


def family_scenes(count: int, seed: int = 12, families: tuple[str, ...] = FAMILIES,
                  accept: Callable[[dict[str, Any]], bool] | None = None) -> list[FamilyScene]:
    """
    Draw ``count`` scenes of each family.

    :param count: scenes per family.
    :param seed: seed of the generator (one stream per family: adding a family changes
        no other).
    :param accept: tells whether a drawn scene can be used (e.g. both ends reachable and
        clear of the obstacles with the planner's margins); rejected ones are drawn again.
    :return: the scenes, family by family.
    """
    scenes = []
    for number, family in enumerate(FAMILIES):
        if family not in families:
            continue
        rng = np.random.default_rng([seed, number])
        for i in range(count):
            for _ in range(1000):
                data, unsolvable = _family(family, rng, i)
                data = {'name': f'{family}_{i}', **data}
                if accept is None or accept(data):
                    break
            else:
                raise RuntimeError(f'{family}_{i}: no usable scene in 1000 draws')
            scenes.append(FamilyScene(f'{family}_{i}', family, data, unsolvable))
    return scenes
