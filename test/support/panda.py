"""
The shipped Panda for ROS tests: its URDF as a topic carries it, its SRDF, planner parameters.

A URDF on ``robot_description`` has no directory, so its mesh names are made absolute
(``file://``); the covering cache holds the shipped Panda's coverings (``make kernels``), so a
planner builds its model in a fraction of a second (a cold fit of its meshes takes ~100 s).
"""

from __future__ import annotations

import re

from trajga_ros.io.paths import config_path

PANDA = config_path('robots', 'panda')
#: The planned joints, in chain order.
JOINTS = [f'panda_joint{i}' for i in range(1, 8)]
#: The ready pose (rad).
READY = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
#: Seconds the Panda's model may take to be ready (the covering cache: below 1 s; a cold fit of
#: its meshes ~100 s).
MODEL_WAIT = 300.0
#: A Panda planner's parameters in the tests.
PANDA_PARAMETERS = {'frame_id': 'panda_link0', 'tip_link': 'panda_hand', 'clearance': 0.005,
                    'max_joint_state_age': 0.0, 'max_planning_time': 5.0, 'seed': 3}


def panda_urdf() -> str:
    """Return the shipped Panda's URDF with every mesh name absolute (``file://``)."""
    text = (PANDA / 'panda.urdf').read_text(encoding='utf-8')
    return re.sub(r'filename="(?!/|file://|package://)([^"]+)"',
                  lambda m: f'filename="file://{(PANDA / m.group(1)).resolve()}"', text)


def panda_srdf() -> str:
    """Return the shipped Panda's SRDF (its disabled self-collision pairs)."""
    return (PANDA / 'panda.srdf').read_text(encoding='utf-8')
