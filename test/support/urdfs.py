"""URDFs of the ROS tests: the shipped paper's arm, and that file with other lengths or names."""

from __future__ import annotations

from trajga_ros.io.paths import config_path


def shipped_urdf() -> str:
    """Return ``config/two_link_arm.urdf``: the paper's arm, L = 1, 1 m, joint1 and joint2."""
    return config_path('two_link_arm.urdf').read_text(encoding='utf-8')


def other_arm_urdf(l1: float, l2: float, names: tuple[str, str] = ('joint1', 'joint2')) -> str:
    """
    Return the shipped URDF with links of ``l1``, ``l2`` (m) and joints named ``names``.

    Only the two origins that carry the lengths and the joint names change: the rest (limits
    0..pi rad, 1 rad/s, axes +z) stays the paper's.
    """
    text = shipped_urdf()
    for old, new in (('<origin xyz="1.0 0 0.05"', f'<origin xyz="{l1!r} 0 0.05"'),
                     ('<origin xyz="1.0 0 0"', f'<origin xyz="{l2!r} 0 0"'),
                     ('name="joint1"', f'name="{names[0]}"'),
                     ('name="joint2"', f'name="{names[1]}"')):
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    return text
