"""The typed interface from a test's side: goals and requests built, a goal followed."""

from __future__ import annotations

from collections.abc import Callable
import threading
import time
from typing import Any

from geometry_msgs.msg import Point
from trajga_interfaces.action import PlanTrajectory
from trajga_ros.ros.messages import conversions

from support.waiting import WAIT, wait_for


def typed_request(cls: Any, goal: Any, start: Any = None, frame_id: str = 'base_link',
                  obstacles: Any = (), **fields: Any) -> Any:
    """
    Build a PlanTrajectory goal or a ComputeTrajectory request.

    :param goal: the end-effector target (x, y) (m).
    :param start: the end-effector start (x, y) (m); None starts from the arm's state.
    :param obstacles: point obstacles (x, y) (m) of the request itself.
    :param fields: other fields (``execute``, ``preset``, ``max_planning_time``...).
    """
    msg = cls()
    msg.goal = conversions.pose_stamped(goal, frame_id)
    if start is None:
        msg.use_current_state = True
    else:
        msg.start = conversions.pose_stamped(start, frame_id)
    msg.obstacles = [Point(x=float(x), y=float(y)) for x, y in obstacles]
    for name, value in fields.items():
        setattr(msg, name, value)
    return msg


class GoalRecord:
    """One goal sent by a TestClient: its handle, its feedback (in order) and its result."""

    def __init__(self, client: Any, goal: PlanTrajectory.Goal) -> None:
        self.client = client
        self.lock = threading.Lock()
        self.feedback: list[tuple[float, Any]] = []
        future = client.plan_action.send_goal_async(goal, feedback_callback=self._on_feedback)
        assert wait_for(future.done), 'the goal was not answered'
        self.handle = future.result()
        assert self.handle.accepted, 'the goal was rejected'
        self.result_future = self.handle.get_result_async()

    def _on_feedback(self, msg: Any) -> None:
        with self.lock:
            self.feedback.append((time.monotonic(), msg.feedback))

    def feedbacks(self, state: str | None = None) -> list[Any]:
        """Return the feedback received so far (of one ``state``, or all)."""
        with self.lock:
            return [f for _, f in self.feedback if state is None or f.state == state]

    def wait_feedback(self, predicate: Callable[[Any], bool], timeout: float = 30.0) -> Any:
        """Wait for a feedback message that satisfies ``predicate``; return it."""
        found = wait_for(lambda: next((f for f in self.feedbacks() if predicate(f)), None),
                         timeout)
        assert found is not None, f'no such feedback in {self.feedbacks()}'
        return found

    def cancel(self, timeout: float = WAIT) -> Any:
        """Ask to cancel the goal; return the cancel response."""
        future = self.handle.cancel_goal_async()
        assert wait_for(future.done, timeout), 'no answer to the cancel request'
        return future.result()

    def result(self, timeout: float = 60.0) -> tuple[int, PlanTrajectory.Result]:
        """Wait for the result; return the goal's final status and the result."""
        assert wait_for(self.result_future.done, timeout), 'no result'
        response = self.result_future.result()
        return response.status, response.result

    @property
    def done(self) -> bool:
        return self.result_future.done()


def ready_client(ros_graph: Any, obstacles: Any) -> Any:
    """
    Return the graph's test client once it hears the fake arm, with ``obstacles`` published.

    :param ros_graph: the ``ros_graph`` fixture, with a planner and a fake arm already made.
    :param obstacles: point obstacles ``[(x, y), ...]`` (m) for the ``obstacles`` topic.
    """
    client = ros_graph.client()
    assert wait_for(client.latest_state), 'no joint_states from the fake arm'
    client.set_obstacles(list(obstacles))
    return client
