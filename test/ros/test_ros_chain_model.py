"""
The planner node's serial arm model: built off the executor, refused, kept, rebuilt (issue 19).

A bad URDF or a missing mesh keeps the Panda; requests are refused while the model is built; an
SRDF after the URDF, or a change of ``planning_joints``, rebuilds it; a two-link URDF takes over.
"""

from __future__ import annotations

import threading
from typing import Any

import pytest
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from support.panda_node import (
    arm_state,
    check_plan,
    GOAL,
    joint_goal,
    JOINTS,
    MODEL_WAIT,
    PANDA_PARAMETERS,
    panda_srdf,
    panda_urdf,
    READY,
    start_panda,
)
from support.ros_graph import LATCHED, RosGraph
from support.urdfs import other_arm_urdf
from support.waiting import WAIT, wait_for
from trajga_interfaces.srv import ComputeTrajectory


@pytest.fixture
def panda(ros_graph: RosGraph) -> tuple[Any, Any, Any]:
    """Start a planner given the Panda (with its SRDF), a client, and its publishers."""
    return start_panda(ros_graph)


def test_a_bad_urdf_keeps_the_panda_and_a_two_link_urdf_takes_over(panda: Any) -> None:
    planner, client, (description, _) = panda
    arm, refused = planner.chain_arm, planner._chain.refused
    client.publish(description, String(data='<robot name="nothing"/>'))
    broken = panda_urdf().replace('name="panda_hand"', 'name="no_hand"')
    client.publish(description, String(data=broken))
    assert wait_for(lambda: planner._chain.refused == refused + 2)
    assert planner.chain_arm is arm
    check_plan(client.compute(joint_goal(ComputeTrajectory.Request, GOAL), timeout=60.0), READY)
    # A planar two-link URDF (with the frames of this node) brings back today's planner.
    two_link = other_arm_urdf(1.0, 1.0).replace('"base_link"', '"panda_link0"') \
        .replace('"tool0"', '"panda_hand"')
    client.publish(description, String(data=two_link))
    assert wait_for(lambda: planner.chain_arm is None, timeout=WAIT)
    assert planner.settings.geometry_source.startswith('robot_description: ')
    assert planner.arm_summary.startswith('two-link arm')


def test_a_missing_mesh_is_refused_after_the_build_and_the_arm_stays(panda: Any) -> None:
    planner, client, (description, _) = panda
    arm, refused = planner.chain_arm, planner._chain.refused
    missing = panda_urdf().replace('link0.obj', 'no_such_mesh.obj')
    client.publish(description, String(data=missing))
    assert wait_for(lambda: planner._chain.refused == refused + 1, timeout=MODEL_WAIT)
    assert planner.chain_arm is arm
    assert 'building' not in planner.arm_summary


def test_a_request_is_refused_while_the_model_is_built(ros_graph: RosGraph,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    """The covering fit of a new mesh set takes minutes: requests are refused meanwhile."""
    from trajga_ros.ros.planner import chain_loader

    release = threading.Event()
    real = chain_loader.build_arm

    def slow(*args: Any, **kwargs: Any) -> Any:
        assert release.wait(MODEL_WAIT)
        return real(*args, **kwargs)
    monkeypatch.setattr(chain_loader, 'build_arm', slow)
    planner = ros_graph.planner(**PANDA_PARAMETERS)
    client = ros_graph.client()
    description = client.create_publisher(String, 'robot_description', LATCHED)
    client.publish(description, String(data=panda_urdf()))
    assert wait_for(lambda: 'building' in planner.arm_summary)
    states = client.create_publisher(JointState, 'joint_states', 10)
    client.publish(states, arm_state(client, READY))
    response = client.compute(joint_goal(ComputeTrajectory.Request, GOAL))
    assert response.outcome.name == 'INVALID_INPUT'
    assert 'is still being built' in response.outcome.reason
    release.set()
    assert wait_for(lambda: planner.chain_arm is not None, timeout=MODEL_WAIT)
    check_plan(client.compute(joint_goal(ComputeTrajectory.Request, GOAL), timeout=60.0), READY)


def test_an_srdf_after_the_urdf_rebuilds_the_model(ros_graph: RosGraph) -> None:
    planner = ros_graph.planner(**PANDA_PARAMETERS)
    client = ros_graph.client()
    description = client.create_publisher(String, 'robot_description', LATCHED)
    client.publish(description, String(data=panda_urdf()))
    assert wait_for(lambda: planner.chain_arm is not None, timeout=MODEL_WAIT)
    bare = planner.chain_arm
    assert not bare.source.srdf_given and not bare.source.disabled
    semantic = client.create_publisher(String, 'robot_description_semantic', LATCHED)
    client.publish(semantic, String(data='not xml'))  # refused, nothing rebuilt
    assert wait_for(lambda: planner._chain.refused == 1)
    client.publish(semantic, String(data=panda_srdf()))
    assert wait_for(lambda: planner.chain_arm is not None and planner.chain_arm is not bare,
                    timeout=MODEL_WAIT)
    assert planner.chain_arm.source.srdf_given and planner.chain_arm.source.disabled
    assert planner._chain.built == 2
    # Fewer pairs are checked with the SRDF's disabled pairs.
    assert len(planner.chain_arm.robot.spheres.pairs) < len(bare.robot.spheres.pairs)


def test_a_planning_joints_change_rebuilds_the_serial_arm(panda: Any) -> None:
    planner, client, _ = panda
    built = planner._chain.built
    assert planner.set_parameters([Parameter('planning_joints', value=JOINTS[:6])])[0].successful
    assert wait_for(lambda: planner._chain.built == built + 1, timeout=MODEL_WAIT)
    assert planner.chain_arm.joint_names == tuple(JOINTS[:6])
    refused = planner._chain.refused
    assert planner.set_parameters([Parameter('planning_joints', value=['nope'])])[0].successful
    assert wait_for(lambda: planner._chain.refused == refused + 1)
    assert planner.chain_arm.joint_names == tuple(JOINTS[:6])  # kept
