"""
What ``trajga request`` is asked: target, start and obstacles, from a scenario and the options.

No ROS here. The options win over the scenario: ``--obstacle`` (repeatable) replaces its
obstacles, ``--no-obstacles`` clears them, ``--start`` replaces its start, ``--from-current``
starts from the arm's state, ``--target`` replaces its target. The options of the
``plan_trajectory`` action (:data:`ACTION_OPTIONS`) need ``--plan-only`` or ``--execute``, and
so do those of a serial chain (``--joints``, ``--pose``, ``--scene``, ``--cloud``:
:mod:`trajga_ros.ros.client.chain_inputs`), which replace the planar target and start.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np
from trajga_ros.io.scenario import load_scenario
from trajga_ros.ros.client import chain_inputs

#: The options that only the action has, by their attribute names.
ACTION_OPTIONS = {'ignore_obstacles_topic': '--ignore-obstacles-topic', 'preset': '--preset',
                  'max_planning_time': '--max-planning-time'}


def request_inputs(args: argparse.Namespace) -> dict[str, Any]:
    """
    Gather obstacles, start and target from a scenario and the options (options win).

    :return: ``obstacles``, ``start``, ``target`` (planar, m; None when not given) and
        ``chain`` (a :class:`~trajga_ros.ros.client.chain_inputs.ChainRequest`, or None).
    :raises ValueError: for a bad scenario, a missing target, an option of the action given
        without ``--plan-only`` or ``--execute``, or a planar option mixed with a chain goal.
    """
    action = getattr(args, 'plan_only', False) or getattr(args, 'execute', False)
    chain_flags = chain_inputs.given(args)
    chain = None
    if chain_flags:
        if not action:
            raise ValueError(f'{" ".join(chain_flags)} needs --plan-only or --execute (the '
                             f'plan_trajectory action)')
        chain = chain_inputs.chain_request(args)
        if args.scenario is not None and getattr(args, 'scene', None):
            raise ValueError('give --scenario (a two-link case) or --scene (a chain), not both')
        if chain.has_goal:
            planar = [flag for flag, value in (('--target', args.target),
                                               ('--start', args.start),
                                               ('--scenario', args.scenario)) if value]
            if planar:
                raise ValueError(f'{" ".join(planar)} cannot go with a chain goal (--joints, '
                                 f'--pose or a --scene target): a chain starts from the '
                                 f"arm's current state")
    if getattr(args, 'replan', False) and not getattr(args, 'execute', False):
        raise ValueError('--replan needs --execute (replanning happens while the arm moves)')
    for name, flag in ACTION_OPTIONS.items():
        if getattr(args, name, None) and not action:
            raise ValueError(f'{flag} needs --plan-only or --execute (the plan_trajectory '
                             f'action)')
    inputs: dict[str, Any] = {'obstacles': None, 'start': None, 'target': None,
                              'chain': chain}
    if args.scenario is not None:
        problem = load_scenario(args.scenario).problem
        inputs.update(obstacles=problem.scene.obstacles, start=problem.start,
                      target=problem.target)
    if args.obstacle:
        inputs['obstacles'] = np.array(args.obstacle, dtype=float)
    if args.no_obstacles:
        inputs['obstacles'] = np.zeros((0, 2))
    if args.start is not None:
        inputs['start'] = np.array(args.start, dtype=float)
    if args.from_current:
        inputs['start'] = None
    if args.target is not None:
        inputs['target'] = np.array(args.target, dtype=float)
    if inputs['target'] is None and not args.latest and not (chain and chain.has_goal):
        raise ValueError('give a --target (or a --scenario), --joints, --pose or a --scene, '
                         'or use --latest')
    return inputs
