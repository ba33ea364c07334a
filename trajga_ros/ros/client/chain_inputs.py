"""
What ``trajga request`` is asked for a serial chain: a joint or pose goal, a scene, a cloud.

No ROS here: the options are checked and read into :class:`ChainRequest`, which
:mod:`trajga_ros.ros.client.scene_messages` turns into messages.

- ``--joints q1 ... qn`` (rad, m for prismatic joints): a joint-space goal (``goal_joints``);
  its names are ``--joint-names`` when given, else the scene's planned joints, else (decided
  later, by the client) the arm's ``joint_states`` names when they are as many;
- ``--pose x y z [qx qy qz qw]`` (m; a quaternion, normalised): a pose goal of the planner's
  ``tip_link``; three numbers mean ``position_only``;
- ``--scene FILE``: a chain scenario (:mod:`trajga_ros.io.chain_scenario`): its obstacles are
  published as collision objects (points go into the goal), and its target is the goal when
  neither ``--joints`` nor ``--pose`` is given; its ``base_link`` is the frame unless
  ``--frame-id`` says otherwise;
- ``--cloud FILE.npy``: an ``(n, 3)`` array of points (m), published as a point cloud; NaN
  points are kept (the planner drops them, as a depth camera's), infinite ones are refused.

Every problem is a :class:`ValueError` whose message names the option (exit status 2).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from trajga_ros.io.chain_scenario import ChainScenario, load_any_scenario
from trajga_ros.robot.obstacles import Obstacles

FloatArray = NDArray[np.float64]

#: The chain options, by their attribute names: each needs the plan_trajectory action.
CHAIN_OPTIONS = {'joints': '--joints', 'joint_names': '--joint-names', 'pose': '--pose',
                 'scene': '--scene', 'cloud': '--cloud'}


@dataclass(frozen=True)
class ChainRequest:
    """
    A chain goal and the scene sent with it. Positions in m, joint values in rad (or m).

    :param joints: the joint-space goal ``(n,)``, or None.
    :param joint_names: the goal's joint names, or None to be read from ``joint_states``.
    :param position: the pose goal's position ``(3,)``, or None.
    :param orientation: its unit quaternion ``(qx, qy, qz, qw)``, or None (position only).
    :param obstacles: the scene's obstacles (solids become collision objects), or None.
    :param scene_name: the scene's name (the collision objects' id prefix), '' without one.
    :param cloud: points ``(n, 3)`` to publish as a point cloud, or None.
    :param frame_id: the frame of the poses, objects and cloud sent.
    """

    joints: FloatArray | None = None
    joint_names: tuple[str, ...] | None = None
    position: FloatArray | None = None
    orientation: FloatArray | None = None
    obstacles: Obstacles | None = None
    scene_name: str = ''
    cloud: FloatArray | None = None
    frame_id: str = 'base_link'

    @property
    def has_goal(self) -> bool:
        """True when a joint or pose goal was given (else the two-link target is needed)."""
        return self.joints is not None or self.position is not None

    @property
    def position_only(self) -> bool:
        """True for a pose goal without an orientation."""
        return self.position is not None and self.orientation is None


def given(args: argparse.Namespace) -> list[str]:
    """Return the chain options given on the command line (their flags)."""
    return [flag for name, flag in CHAIN_OPTIONS.items() if getattr(args, name, None)]


def chain_request(args: argparse.Namespace) -> ChainRequest:
    """
    Read and check the chain options of ``trajga request``.

    :raises ValueError: naming the option, for any bad or contradictory value.
    """
    joints = _finite(args.joints, '--joints') if args.joints else None
    names = tuple(args.joint_names) if args.joint_names else None
    if names is not None:
        if joints is None:
            raise ValueError('--joint-names needs --joints (the values of those joints)')
        if len(set(names)) != len(names) or not all(name.strip() for name in names):
            raise ValueError(f'--joint-names must be distinct non-empty names, got '
                             f'{list(names)}')
        if len(names) != len(joints):
            raise ValueError(f'--joint-names gives {len(names)} names for the {len(joints)} '
                             f'values of --joints')
    position = orientation = None
    if args.pose:
        if joints is not None:
            raise ValueError('give --joints or --pose, not both')
        position, orientation = pose_values(args.pose)
    scene = _scene(args.scene) if args.scene else None
    if scene is not None and joints is None and position is None:
        if scene.target_joints is not None:
            joints = np.array(scene.target_joints, dtype=float)
        else:
            position = np.array(scene.target_pose.position, dtype=float)
            if scene.target_pose.orientation is not None:
                orientation = np.array(scene.target_pose.orientation, dtype=float)
    if scene is not None and joints is not None and names is None \
            and scene.robot.joints is not None and len(scene.robot.joints) == len(joints):
        names = tuple(scene.robot.joints)
    frame = args.frame_id or (scene.robot.base_link if scene is not None else 'base_link')
    return ChainRequest(joints, names, position, orientation,
                        scene.obstacles if scene is not None else None,
                        scene.name if scene is not None else '',
                        load_cloud(args.cloud) if args.cloud else None, frame.lstrip('/'))


def pose_values(values: list[float]) -> tuple[FloatArray, FloatArray | None]:
    """
    Read ``x y z [qx qy qz qw]``: the position (m) and the normalised quaternion (or None).

    :raises ValueError: for another count, a non-finite number or a zero quaternion.
    """
    if len(values) not in (3, 7):
        raise ValueError(f'--pose takes x y z (m), or x y z qx qy qz qw, got {len(values)} '
                         f'numbers')
    numbers = _finite(values, '--pose')
    if len(numbers) == 3:
        return numbers, None
    quaternion = numbers[3:]
    norm = float(np.linalg.norm(quaternion))
    if norm < 1e-9:
        raise ValueError(f'--pose: the quaternion qx qy qz qw must not be zero, got '
                         f'{quaternion.tolist()}')
    return numbers[:3], quaternion / norm


def load_cloud(path: str | Path) -> FloatArray:
    """
    Load an ``(n, 3)`` array of points (m) from a ``.npy`` file (no pickles).

    :raises ValueError: when the file cannot be read, is not ``(n, 3)`` numbers, or holds an
        infinite value.
    """
    try:
        data = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise ValueError(f'--cloud {path}: cannot read it as a .npy array ({exc})') from None
    if not isinstance(data, np.ndarray) or data.ndim != 2 or data.shape[1] != 3 \
            or not (np.issubdtype(data.dtype, np.floating)
                    or np.issubdtype(data.dtype, np.integer)):
        shape = getattr(data, 'shape', '?')
        dtype = getattr(data, 'dtype', '?')
        raise ValueError(f'--cloud {path}: must hold an (n, 3) array of numbers (x, y, z in m), '
                         f'got shape {shape} of {dtype}')
    points = data.astype(float)
    if np.isinf(points).any():
        row = int(np.argmax(np.isinf(points).any(axis=1)))
        raise ValueError(f'--cloud {path}: point {row} is infinite ({points[row].tolist()}); '
                         f'NaN marks a missing point')
    return points


def _finite(values: Any, flag: str) -> FloatArray:
    numbers = np.array(values, dtype=float)
    bad = [float(v) for v in numbers if not math.isfinite(v)]
    if bad:
        raise ValueError(f'{flag} must be finite numbers, got {bad}')
    return numbers


def _scene(path: str) -> ChainScenario:
    scenario = load_any_scenario(path)  # ScenarioError is a ValueError naming the key
    if not isinstance(scenario, ChainScenario):
        raise ValueError(f'--scene {path} is a two-link scenario (no robot: key): use '
                         f'--scenario for it')
    return scenario
