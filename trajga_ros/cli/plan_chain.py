"""
``trajga plan CHAIN.yaml``: plan a serial chain from a URDF offline (docs/cli.md, "Serial arms").

:func:`plan_chain` is what ``trajga plan`` runs for a scenario with a ``robot:`` key: it loads
the robot (:class:`trajga_ros.robot.chain.robot.ChainRobot`), builds a
:class:`~trajga_ros.planning.joint_space.JointSpaceProblem`, plans with
:func:`trajga_ros.planning.joint_space.plan` and prints the result
(:mod:`trajga_ros.io.chain_serialize`). Exit statuses as for the two-link arm: 0 feasible,
1 no feasible path (TIMED_OUT, NO_VALID_PATH, an unreachable goal), 2 bad input (a URDF that is
refused says why; a start in collision names the pair), 3 internal error.

``--preset default`` (the default) means the chain planner's own settings
(:data:`~trajga_ros.planning.joint_space.JOINT_SPACE_CONFIG`, a 1 s budget); another preset's
name takes that preset. The scenario's ``ga:`` overrides apply on top, then ``--seed`` and
``--max-planning-time``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import sys
from typing import Any, Callable

import numpy as np
from trajga_ros.cli.common import error, unplannable
from trajga_ros.ga import GAConfig, PRESETS
from trajga_ros.io.chain_scenario import ChainScenario
from trajga_ros.io.chain_serialize import chain_plan_json, chain_plan_report
from trajga_ros.io.exit_codes import exit_code
from trajga_ros.io.serialize import cost_text, outcome_line
from trajga_ros.planning import PlanResult, task_space_chain
from trajga_ros.planning.joint_space import JOINT_SPACE_CONFIG, JointSpaceProblem, plan
from trajga_ros.robot.chain.robot import ChainRobot
from trajga_ros.viz.chain_plot import plot_chain_plan

#: ``trajga plan --form``: the planner of a chain scenario (docs/arms.md, "which form wins").
FORMS = ('joint_space', 'task_space', 'both')


def chain_config(scenario: ChainScenario, preset: str, form: str = 'joint_space',
                 **overrides: Any) -> GAConfig:
    """
    Combine a chain's GA settings: the base of ``preset``, the scenario's, then ``overrides``.

    :param form: one of :data:`FORMS`; the ``default`` preset's base is that form's own
        settings (the joint-space form's for ``both``).
    :raises ScenarioError: when the scenario's overrides do not combine with the base.
    """
    own = task_space_chain.TASK_SPACE_CONFIG if form == 'task_space' else JOINT_SPACE_CONFIG
    base = own if preset == 'default' else PRESETS[preset]
    return scenario.ga_config(base, **overrides)


def load_robot(scenario: ChainScenario) -> ChainRobot:
    """
    Load the scenario's robot from its URDF (and SRDF).

    :raises ValueError: when the URDF is refused (the reason says why).
    """
    spec = scenario.robot
    return ChainRobot.from_urdf(str(spec.urdf), base_link=spec.base_link,
                                tip_link=spec.tip_link, joints=spec.joints,
                                fixed_joints=dict(spec.fixed_joints),
                                srdf=None if spec.srdf is None else str(spec.srdf))


def chain_problem(scenario: ChainScenario, robot: ChainRobot) -> JointSpaceProblem:
    """
    Build the planning request of a chain scenario.

    :raises ValueError: for a field the request refuses (named).
    """
    goal = scenario.target_joints if scenario.target_joints is not None \
        else scenario.target_pose
    return JointSpaceProblem(
        robot=robot, obstacles=scenario.obstacles, start=scenario.start, goal=goal,
        clearance=scenario.clearance, weights=scenario.weights,
        interior_points=scenario.interior_points, max_velocity=scenario.max_velocity,
        max_acceleration=scenario.max_acceleration)


def plan_chain(args: argparse.Namespace, scenario: ChainScenario,
               progress_bar: Callable[[int, Any], Any] | None = None) -> int:
    """
    Plan a chain scenario and print the result (``trajga plan`` for a ``robot:`` scenario).

    :param args: ``seed``, ``preset``, ``json``, ``plot``, ``max_planning_time`` (None or s),
        ``form`` (:data:`FORMS`: the joint-space GA, the paper's task-space form for planar
        chains, or both with the lower ``T`` kept).
    :param scenario: the scenario.
    :param progress_bar: a factory ``(generations, stream)`` of an ``on_generation`` callback
        with ``close()``, drawn on a terminal's stderr unless ``--json``.
    :return: the exit status.
    """
    overrides: dict[str, Any] = {}
    if args.seed is not None:
        overrides['seed'] = args.seed
    if getattr(args, 'max_planning_time', None) is not None:
        overrides['max_planning_time'] = args.max_planning_time
    form = getattr(args, 'form', None) or 'joint_space'
    try:
        config = chain_config(scenario, args.preset, form, **overrides)
        robot = load_robot(scenario)
        problem = chain_problem(scenario, robot)
    except ValueError as exc:  # ScenarioError, URDFError and the request's field errors
        return error(f'{scenario.source}: {exc}')
    progress = progress_bar(config.generations, sys.stderr) \
        if progress_bar is not None and not args.json and sys.stderr.isatty() else None
    result = plan_form(problem, config, form, progress)
    if progress is not None:
        progress.close()
    failed = unplannable(str(scenario.source), result)
    if failed is not None:
        return failed
    if getattr(args, 'plot', None) is not None:
        try:
            plot_chain_plan(scenario, robot, result, args.plot)
        except (OSError, ValueError) as exc:
            return error(f'cannot write the plot {args.plot}: {exc}')
    print_chain_result(result, scenario, robot, args.preset, args.json)
    return exit_code(result.outcome)


def plan_form(problem: JointSpaceProblem, config: GAConfig, form: str,
              progress: Callable[..., None] | None = None) -> PlanResult:
    """
    Plan ``problem`` with one of :data:`FORMS` (``both``: each form with the whole budget).

    :raises ValueError: for an unknown form.
    """
    if form == 'joint_space':
        return plan(problem, config, on_generation=progress)
    if form == 'task_space':
        return task_space_chain.plan(problem, config, on_generation=progress)
    if form == 'both':
        seed = config.seed if config.seed is not None else int(
            np.random.SeedSequence().generate_state(1)[0])
        return task_space_chain.plan_both(problem, config.max_planning_time, seed,
                                          joint_config=config).best
    raise ValueError(f'unknown form {form!r}; expected one of {", ".join(FORMS)}')


def plot_chain(args: argparse.Namespace, scenario: ChainScenario) -> int:
    """
    Plan a chain scenario and write its figure into ``args.output_dir`` (``trajga plot``).

    The figure (:func:`trajga_ros.viz.chain_plot.plot_chain_plan`) is ``<name>_plan.png``:
    the scene in 3-D with the tip's path and the covering at a few poses, the joint curves.

    :return: the exit status (as ``trajga plan``).
    """
    overrides = {} if args.seed is None else {'seed': args.seed}
    form = getattr(args, 'form', None) or 'joint_space'
    try:
        config = chain_config(scenario, args.preset, form, **overrides)
        robot = load_robot(scenario)
        problem = chain_problem(scenario, robot)
        folder = Path(args.output_dir)
        folder.mkdir(parents=True, exist_ok=True)
    except (OSError, ValueError) as exc:
        return error(f'{scenario.source}: {exc}')
    result = plan(problem, config)
    failed = unplannable(str(scenario.source), result)
    if failed is not None:
        return failed
    try:
        written = plot_chain_plan(scenario, robot, result, folder / f'{scenario.name}_plan.png')
    except (OSError, ValueError) as exc:
        return error(f'cannot write the figure to {folder}: {exc}')
    print(f'{outcome_line(result, scenario=scenario.name, preset=args.preset)}, '
          f'{cost_text(result)}')
    print(f'  wrote {written}')
    return exit_code(result.outcome)


def print_chain_result(result: PlanResult, scenario: ChainScenario, robot: ChainRobot,
                       preset: str, as_json: bool) -> None:
    """Print a chain's plan: one JSON object, or a few lines for people."""
    if as_json:
        data = chain_plan_json(result, scenario=scenario.name, preset=preset,
                               joint_names=robot.joint_names, robot=robot.name,
                               base_link=scenario.robot.base_link,
                               tip_link=scenario.robot.tip_link,
                               weights=chain_weights(scenario, robot.dof))
        print(json.dumps(data, allow_nan=False))
    else:
        print(chain_plan_report(result, scenario=scenario.name, preset=preset,
                                joint_names=robot.joint_names))


def chain_weights(scenario: ChainScenario, dof: int) -> list[float]:
    """List the weights of ``T`` (all 1 unless the scenario gives them)."""
    return [1.0] * dof if scenario.weights is None else [float(w) for w in scenario.weights]
