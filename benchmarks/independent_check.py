"""
An independent collision checker for tests, written without the planner's code.

It densifies a joint path linearly, computes the exact distance from every link segment to every
point obstacle at every dense sample, and also looks for a link sweeping over a point between
two dense samples (the point changes side of the link's line while its projection stays on the
link).
"""

import numpy as np


def link_segments(q, link_lengths):
    """Return the (start, end) points of both links, each of shape (n, 2, 2)."""
    l1, l2 = link_lengths
    elbow = np.stack([l1 * np.cos(q[:, 0]), l1 * np.sin(q[:, 0])], axis=1)
    tip = elbow + np.stack([l2 * np.cos(q[:, 0] + q[:, 1]),
                            l2 * np.sin(q[:, 0] + q[:, 1])], axis=1)
    base = np.zeros_like(elbow)
    return np.stack([base, elbow], axis=1), np.stack([elbow, tip], axis=1)


def point_segment_distance(a, b, p):
    """Distance from points p (m, 2) to segments a-b (n, 2): shape (n, m)."""
    ab = b - a
    ap = p[None, :, :] - a[:, None, :]
    t = np.clip(np.einsum('nmk,nk->nm', ap, ab) / np.einsum('nk,nk->n', ab, ab)[:, None], 0, 1)
    closest = a[:, None, :] + t[..., None] * ab[:, None, :]
    return np.linalg.norm(p[None, :, :] - closest, axis=-1)


def densify(q_path, max_step):
    """Insert samples so that no joint moves more than max_step (rad) between two of them."""
    q_path = np.asarray(q_path, dtype=float)
    pieces = [q_path[:1]]
    for a, b in zip(q_path[:-1], q_path[1:]):
        count = max(1, int(np.ceil(np.max(np.abs(b - a)) / max_step)))
        fractions = np.linspace(0.0, 1.0, count + 1)[1:, None]
        pieces.append(a + fractions * (b - a))
    return np.concatenate(pieces)


def path_violations(q_path, link_lengths, obstacles, clearance, max_step=np.radians(0.05)):
    """
    Count the dense samples that violate the clearance and the sweeps over a point.

    :return: (number of dense samples closer than the clearance, number of crossings).
    """
    obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 2)
    if len(obstacles) == 0:
        return 0, 0
    dense = densify(q_path, max_step)
    too_close = 0
    crossings = 0
    for segment in link_segments(dense, link_lengths):
        a, b = segment[:, 0], segment[:, 1]
        distance = point_segment_distance(a, b, obstacles)
        too_close += int(np.sum(np.any(distance < clearance - 1e-9, axis=1)))
        direction = b - a
        relative = obstacles[None, :, :] - a[:, None, :]
        side = direction[:, None, 0] * relative[..., 1] - direction[:, None, 1] * relative[..., 0]
        along = np.einsum('nmk,nk->nm', relative, direction) / np.einsum(
            'nk,nk->n', direction, direction)[:, None]
        on_link = (along > 0.0) & (along < 1.0)
        flips = (np.sign(side[:-1]) != np.sign(side[1:])) & on_link[:-1] & on_link[1:]
        crossings += int(np.sum(flips))
    return too_close, crossings
