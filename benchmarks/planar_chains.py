"""
Our own families of planar chains (links along x, joints about z, point obstacles) for tests.

Each scene is solvable or unsolvable *by construction*:

- :func:`solvable_scene`: a witness path (start, a via configuration, target; straight in
  joint space between them) is drawn first; obstacles are then drawn only where they keep
  ``clearance + margin`` from every link at every configuration of the witness (dense samples
  whose spacing moves no point of the arm more than ``margin / 2``, Schwarzer et al. 2005's
  bound ``sum_i |dq_i| R_i``), and some are put on the straight start-target line's sweep so
  that the straight motion is blocked when it can be.
- :func:`unsolvable_scene`: joint 1 has limits inside (-pi, pi), so going from the start's
  ``theta_1`` to the target's it passes every angle between them; a point on link 1's line at
  half its length at such an angle touches link 1 whenever ``theta_1`` equals that angle, so
  every path collides (intermediate value theorem). Start and target are kept free.

Links that are not adjacent keep ``clearance + margin`` from each other along the witness too
(the planner keeps the clearance between links; the checker asks only that they not touch), and
the unsolvable scenes' ends keep ``clearance + 0.01`` m.

Each link is a cylinder of radius ``LINK_RADIUS`` from its joint to the next (as the shared
``planar_chains`` examples); the URDF is written by :func:`chain_urdf`.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from pathlib import Path

import numpy as np
import yaml

#: Radius (m) of each link's cylinder.
LINK_RADIUS = 0.005


@dataclass(frozen=True)
class ChainScene:
    """
    One generated planar-chain scene.

    :param name: its name.
    :param lengths: link lengths (m).
    :param limits: ``(n, 2)`` joint limits (rad).
    :param start: start joints (rad).
    :param target: target joints (rad).
    :param points: ``(p, 2)`` point obstacles (m).
    :param clearance: clearance (m).
    :param solvable: True when a free path exists by construction, False when none exists.
    :param witness: a free joint path (``(m, n)``, rad) when solvable, else None.
    """

    name: str
    lengths: tuple[float, ...]
    limits: np.ndarray
    start: np.ndarray
    target: np.ndarray
    points: np.ndarray
    clearance: float
    solvable: bool
    witness: np.ndarray | None

    def scenario(self, urdf: str) -> dict:
        """Return the scenario file's data (docs/cli.md, "Serial arms"), ``urdf`` as given."""
        joints = [f'joint{i + 1}' for i in range(len(self.lengths))]
        return {'name': self.name,
                'robot': {'urdf': urdf, 'base_link': 'base_link', 'tip_link': 'tool0',
                          'joints': joints},
                'start': {'joints': [float(v) for v in self.start]},
                'target': {'joints': [float(v) for v in self.target]},
                'obstacles': {'points': [[float(x), float(y)] for x, y in self.points]},
                'clearance': float(self.clearance), 'interior_points': 3}

    def write(self, folder: str | Path) -> Path:
        """Write ``robots/<name>.urdf`` and ``<name>.yaml`` into ``folder``; return the YAML."""
        folder = Path(folder)
        (folder / 'robots').mkdir(parents=True, exist_ok=True)
        (folder / 'robots' / f'{self.name}.urdf').write_text(
            chain_urdf(self.name, self.lengths, self.limits))
        path = folder / f'{self.name}.yaml'
        path.write_text(yaml.safe_dump(self.scenario(f'robots/{self.name}.urdf'),
                                       sort_keys=False))
        return path


def chain_urdf(name: str, lengths: tuple[float, ...], limits: np.ndarray) -> str:
    """Write a planar chain's URDF: joints about z, link i a cylinder along x, ``L_i`` long."""
    parts = [f'<robot name="{name}">', '  <link name="base_link"/>']
    parent = 'base_link'
    offset = 0.0
    for i, (length, (low, high)) in enumerate(zip(lengths, limits), start=1):
        parts += [
            f'  <joint name="joint{i}" type="revolute">',
            f'    <parent link="{parent}"/><child link="link{i}"/>',
            f'    <origin xyz="{offset:.9g} 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>',
            f'    <limit lower="{low:.9g}" upper="{high:.9g}" velocity="1.0" effort="10"/>',
            '  </joint>',
            f'  <link name="link{i}"><collision>',
            f'    <origin xyz="{length / 2:.9g} 0 0" rpy="0 {math.pi / 2:.17g} 0"/>',
            f'    <geometry><cylinder radius="{LINK_RADIUS}" length="{length:.9g}"/>'
            '</geometry>',
            '  </collision></link>']
        parent, offset = f'link{i}', length
    parts += ['  <joint name="tip_joint" type="fixed">',
              f'    <parent link="{parent}"/><child link="tool0"/>',
              f'    <origin xyz="{offset:.9g} 0 0" rpy="0 0 0"/>', '  </joint>',
              '  <link name="tool0"/>', '</robot>', '']
    return '\n'.join(parts)


def joint_positions(q: np.ndarray, lengths: tuple[float, ...]) -> np.ndarray:
    """Positions (m) of the joints and the tip, ``(..., n + 1, 2)``: planar forward kinematics."""
    angles = np.cumsum(np.asarray(q, float), axis=-1)
    steps = np.stack([np.cos(angles), np.sin(angles)], axis=-1) * np.asarray(lengths)[:, None]
    zero = np.zeros(steps.shape[:-2] + (1, 2))
    return np.concatenate([zero, np.cumsum(steps, axis=-2)], axis=-2)


def point_link_distance(q: np.ndarray, lengths: tuple[float, ...],
                        points: np.ndarray) -> np.ndarray:
    """
    Lower bound (m) of the distance of each point from each configuration's links.

    :return: ``(m, p)``: least over the links of the point-segment distance minus the radius.
    """
    joints = joint_positions(np.atleast_2d(q), lengths)
    a, b = joints[:, :-1, None, :], joints[:, 1:, None, :]
    p = np.asarray(points, float).reshape(1, 1, -1, 2)
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, axis=-1) / np.sum(ab * ab, axis=-1), 0.0, 1.0)
    gap = np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)
    return gap.min(axis=1) - LINK_RADIUS


def self_distance(q: np.ndarray, lengths: tuple[float, ...]) -> np.ndarray:
    """
    Lower bound (m) of the least distance between links that are not adjacent, ``(m,)``.

    Two segments in the plane that do not cross are closest at an end of one of them; minus
    both radii (inf for fewer than three links).
    """
    joints = joint_positions(np.atleast_2d(q), lengths)
    best = np.full(len(joints), np.inf)
    n = len(lengths)
    for i in range(n):
        for j in range(i + 2, n):
            a, b, c, d = joints[:, i], joints[:, i + 1], joints[:, j], joints[:, j + 1]
            gaps = [_point_segment(p, u, v) for p, u, v in
                    ((a, c, d), (b, c, d), (c, a, b), (d, a, b))]
            gap = np.where(_cross(a, b, c, d), 0.0, np.min(gaps, axis=0))
            best = np.minimum(best, gap - 2 * LINK_RADIUS)
    return best


def _point_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, axis=-1) / np.sum(ab * ab, axis=-1), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=-1)


def _cross(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    def side(p, q, r):
        return np.sign((q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1])
                       - (q[:, 1] - p[:, 1]) * (r[:, 0] - p[:, 0]))
    return (side(a, b, c) * side(a, b, d) <= 0) & (side(c, d, a) * side(c, d, b) <= 0)


def densify(path: np.ndarray, lengths: tuple[float, ...], motion: float) -> np.ndarray:
    """Sample a joint polyline so that no point of the arm moves more than ``motion`` (m)."""
    reach = np.cumsum(np.asarray(lengths)[::-1])[::-1]  # R_i: joint i to the tip, at most
    pieces = [path[:1]]
    for qa, qb in zip(path[:-1], path[1:]):
        count = max(1, math.ceil(float(np.abs(qb - qa) @ reach) / motion))
        pieces.append(qa + np.linspace(0, 1, count + 1)[1:, None] * (qb - qa))
    return np.concatenate(pieces)


def _random_configuration(rng: np.random.Generator, limits: np.ndarray) -> np.ndarray:
    return rng.uniform(limits[:, 0], limits[:, 1])


def _chain(rng: np.random.Generator, links: int) -> tuple[tuple[float, ...], np.ndarray]:
    lengths = tuple(float(v) for v in rng.uniform(0.3, 0.7, links))
    limits = np.array([[-3.0, 3.0]] + [[-2.6, 2.6]] * (links - 1))
    return lengths, limits


def solvable_scene(seed: int, links: int = 3, obstacles: int = 8, clearance: float = 0.02,
                   margin: float = 0.01) -> ChainScene:
    """Draw a scene with a free witness path by construction (see the module docstring)."""
    rng = np.random.default_rng(seed)
    lengths, limits = _chain(rng, links)
    count = 200
    for _ in range(200):  # a witness free of itself, whose straight line a point can block
        start = _random_configuration(rng, limits)
        target = np.clip(start + rng.uniform(-1.5, 1.5, links), limits[:, 0], limits[:, 1])
        via = np.clip(0.5 * (start + target) + rng.uniform(-1.5, 1.5, links), limits[:, 0],
                      limits[:, 1])
        witness = np.stack([start, via, target])
        dense = densify(witness, lengths, margin / 2)
        if self_distance(dense, lengths).min() <= clearance + margin:
            continue
        s = rng.uniform(0.3, 0.7, count)[:, None]
        on_line = joint_positions(start + s * (target - start), lengths)
        k, rows = rng.integers(links, size=count), np.arange(count)
        blocking = on_line[rows, k] + rng.uniform(0.2, 0.8, (count, 1)) * (
            on_line[rows, k + 1] - on_line[rows, k])
        free = point_link_distance(dense, lengths, blocking).min(axis=0) > clearance + margin
        if free.any():
            break
    else:
        raise RuntimeError(f'no witness drawn for seed {seed}')
    reach = sum(lengths)
    radius = reach * np.sqrt(rng.uniform(0.05, 1.0, count))
    angle = rng.uniform(-math.pi, math.pi, count)
    anywhere = radius[:, None] * np.column_stack([np.cos(angle), np.sin(angle)])
    points = list(blocking[free][:max(1, obstacles // 2)])
    free = point_link_distance(dense, lengths, anywhere).min(axis=0) > clearance + margin
    points += list(anywhere[free][:obstacles - len(points)])
    return ChainScene(f'own_planar{links}_free_{seed:03d}', lengths, limits, start, target,
                      np.array(points).reshape(-1, 2), clearance, True, witness)


def unsolvable_scene(seed: int, links: int = 3, clearance: float = 0.02) -> ChainScene:
    """Draw a scene where every path collides, by construction (see the module docstring)."""
    rng = np.random.default_rng(seed)
    lengths, limits = _chain(rng, links)
    for _ in range(1000):
        start, target = (_random_configuration(rng, limits) for _ in range(2))
        low, high = sorted((start[0], target[0]))
        if high - low < 0.4:
            continue
        angle = rng.uniform(low + 0.1, high - 0.1)
        point = 0.5 * lengths[0] * np.array([[math.cos(angle), math.sin(angle)]])
        ends = np.stack([start, target])
        if (point_link_distance(ends, lengths, point).min() > clearance + 0.01
                and self_distance(ends, lengths).min() > clearance + 0.01):
            return ChainScene(f'own_planar{links}_blocked_{seed:03d}', lengths, limits, start,
                              target, point, clearance, False, None)
    raise RuntimeError(f'no unsolvable scene drawn for seed {seed}')
