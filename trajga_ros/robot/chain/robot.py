"""
A serial chain read from a URDF, behind the robot seam (:class:`trajga_ros.robot.Robot`).

:meth:`ChainRobot.from_urdf` reads the URDF (+ SRDF), cuts the chain ``base_link -> tip_link``
(:mod:`.model`), covers every link's collision geometry with spheres (:mod:`.covering`) and
answers the planner's questions: forward kinematics, clearance (a lower bound of the distance
from collision, self-collision included) and the continuous certificate of joint-space
segments (:mod:`.certificate`), compiled (:mod:`trajga_ros.fast.chain_kernels`) when the
kernels are available, else the numpy reference.

**Two coverings.** The fine covering (:attr:`ChainRobot.spheres`, bounds of 1.5-9 mm, some
thousand spheres) is what the robot is; a coarse one (up to a few hundred spheres per link,
bounds up to a centimetre or two) is a fast first test. Both hold the geometry, so each one's
distances are lower bounds of the true ones, and so is the larger of the two.
:meth:`ChainRobot.clearance` computes the coarse clearance and, where it is below
:attr:`ChainRobot.fine_band` (m), the fine one, and returns the larger: below the band
every value is at least the fine model's.
:meth:`ChainRobot.certify` certifies with the coarse model and certifies again with the fine
one the segments the coarse model leaves, those it certifies at the clearance less the band (a
segment the fine model can certify nearly always is one of them): a segment either model
proves keeps the clearance throughout does.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.robot.chain import cache, certificate, collision, distance, kinematics, model, urdf
from trajga_ros.robot.obstacles import Obstacles
from trajga_ros.robot.protocol import InverseResult, PoseGoal

FloatArray = NDArray[np.float64]


class ChainRobot:
    """
    A serial chain of revolute and prismatic joints with a sphere-covered collision model.

    :param chain: the kinematic model (:func:`trajga_ros.robot.chain.model.build`).
    :param spheres: its covering (:func:`trajga_ros.robot.chain.collision.build`).
    :param compiled: use the compiled kernels (None: when they are available).
    :param coarse: a coarser covering of the same links, the first test (module docstring);
        None: the one covering only.
    """

    def __init__(self, chain: model.ChainModel, spheres: collision.SphereModel,
                 compiled: bool | None = None,
                 coarse: collision.SphereModel | None = None) -> None:
        self.model = chain
        self.spheres = spheres
        self.coarse = coarse
        #: Below this coarse clearance (m) the fine one is computed: twice the largest coarse
        #: bound (two links) and a millimetre, so that the fine model decides every
        #: clearance below what the coarse one may hide.
        self.fine_band = (2.0 * float(np.max(coarse.bounds, initial=0.0)) + 0.001
                          if coarse is not None else np.inf)
        if compiled is None:
            from trajga_ros import fast
            compiled = fast.available()
        self._kernels = self._coarse_kernels = None
        if compiled:
            from trajga_ros.robot.chain import compiled as packing
            self._kernels = packing.Packed(chain, spheres)
            if coarse is not None:
                self._coarse_kernels = packing.Packed(chain, coarse)
        self._bound: dict[int, tuple[Obstacles, object]] = {}

    @classmethod
    def from_urdf(cls, source: str, base_link: str, tip_link: str,
                  joints: list[str] | tuple[str, ...] | None = None,
                  fixed_joints: dict[str, float] | None = None, srdf: str | None = None,
                  max_spheres: int = cache.MAX_SPHERES,
                  compiled: bool | None = None) -> ChainRobot:
        """
        Read a robot from a URDF file path or XML string (and an optional SRDF).

        :param joints: planned joints (default: every movable joint on the chain).
        :param fixed_joints: values (rad or m) other movable joints are held at (default 0).
        :param max_spheres: spheres allowed per collision element.
        :raises trajga_ros.robot.chain.urdf.URDFError: (a ValueError) with the reason.
        """
        description = urdf.read_urdf(source)
        chain = model.build(description, base_link, tip_link, joints, fixed_joints,
                            urdf.read_srdf_disabled(srdf))
        covers = [cache.cover_link(part, max_spheres) for part in chain.links]
        coarse = [cache.cover_link(part, cache.COARSE_MAX_SPHERES, target=cache.COARSE_TARGET)
                  for part in chain.links]
        return cls(chain, collision.build(chain, covers), compiled,
                   collision.build(chain, coarse))

    @property
    def name(self) -> str:
        """The URDF's robot name."""
        return self.model.name

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The planned joints in chain order."""
        return self.model.joint_names

    @property
    def dof(self) -> int:
        """Number of planned joints."""
        return self.model.dof

    @property
    def joint_limits(self) -> FloatArray:
        """``(n, 2)`` (rad or m); continuous joints ``[-2 pi, 2 pi]``."""
        return self.model.limits.copy()

    @property
    def max_velocity(self) -> FloatArray:
        """``(n,)`` (rad/s or m/s) from the URDF's ``<limit velocity>`` (inf where absent)."""
        return self.model.velocity.copy()

    @property
    def link_names(self) -> tuple[str, ...]:
        """Links with collision geometry (the ``link`` index of :meth:`covering`)."""
        return self.spheres.link_names

    def within_limits(self, q: ArrayLike) -> NDArray[np.bool_]:
        """Whether each configuration ``(..., n)`` lies inside the joint limits."""
        q = np.asarray(q, dtype=float)
        return np.all((q >= self.model.limits[:, 0]) & (q <= self.model.limits[:, 1]), axis=-1)

    def tip_position(self, q: ArrayLike) -> FloatArray:
        """Positions ``(..., 3)`` (m) of ``tip_link`` in the planning frame."""
        return self.tip_pose(q)[0]

    def tip_pose(self, q: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Position ``(..., 3)`` (m) and quaternion ``(..., 4)`` (x, y, z, w) of ``tip_link``."""
        return kinematics.tip_pose(self.model, q)

    def joint_frames(self, q: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """
        World axes ``(..., n, 3)`` (unit) and origins ``(..., n, 3)`` (m) of the planned joints.

        For the geometric Jacobian at ``q``: column ``i`` is ``(a_i x (p - o_i), a_i)`` for a
        revolute joint and ``(a_i, 0)`` for a prismatic one, ``p`` the tip position.
        """
        return kinematics.joint_frames(self.model, q)

    def inverse(self, goal: PoseGoal, seeds: ArrayLike | None = None) -> InverseResult:
        """Numerical inverse kinematics (:func:`trajga_ros.robot.chain.inverse.solve`)."""
        from trajga_ros.robot.chain import inverse
        return inverse.solve(self, goal, seeds=seeds)

    def covering(self, q: ArrayLike, coarse: bool = False
                 ) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
        """
        Return the covering spheres at configurations ``(..., n)``, for plots and markers.

        :param coarse: the coarse covering (the first test; fewer spheres) when there is one.
        :return: world centres ``(..., S, 3)`` (m), radii ``(S,)`` (m), and each sphere's
            index into :attr:`link_names` ``(S,)``.
        """
        spheres = self.coarse if coarse and self.coarse is not None else self.spheres
        return (collision.centers(self.model, spheres, q), spheres.radii.copy(),
                spheres.link.copy())

    def covering_bounds(self) -> dict[str, float]:
        """How far (m) each link's covering may reach beyond its geometry (an upper bound)."""
        return dict(zip(self.link_names, self.spheres.bounds.tolist()))

    def bind(self, obstacles: Obstacles) -> object:
        """
        Pack the obstacles for the kernels, cached by identity (the last few sets).

        Repeated calls with the same :class:`Obstacles` object cost a dictionary look-up.
        """
        key = id(obstacles)
        hit = self._bound.get(key)
        if hit is not None and hit[0] is obstacles:
            return hit[1]
        packed = self._kernels.bind(obstacles) if self._kernels is not None else obstacles
        if len(self._bound) >= 8:
            self._bound.pop(next(iter(self._bound)))
        self._bound[key] = (obstacles, packed)
        return packed

    def distances(self, q: ArrayLike, obstacles: Obstacles) -> FloatArray:
        """Return the checked distances ``(..., S + P)`` (m) (:mod:`.collision`)."""
        q = np.asarray(q, dtype=float)
        if self._kernels is not None:
            return self._kernels.distances(q, self.bind(obstacles))
        return collision.distances(self.model, self.spheres, q, obstacles)

    def clearance(self, q: ArrayLike, obstacles: Obstacles,
                  clearance_cutoff: float = np.inf) -> FloatArray:
        """
        Bound (m, from below) each configuration's distance from collision, ``(...)``.

        The least distance from a covering sphere to an obstacle or to a sphere of a link it
        may collide with; negative on overlap. With a coarse covering, the larger of its
        value and the fine one's, the fine one computed where the coarse is below
        :attr:`fine_band` (module docstring).

        :param clearance_cutoff: compiled only: where a link's bounding sphere is this far
            (m) from an obstacle or another link, its distance stands (a lower bound, faster).
        """
        q = np.asarray(q, dtype=float)
        if self.coarse is None:
            return self._clearance(q, obstacles, clearance_cutoff, False)
        flat = q.reshape(-1, self.dof)
        out = np.asarray(self._clearance(flat, obstacles, clearance_cutoff, True), dtype=float)
        near = np.flatnonzero(out < self.fine_band)
        if len(near):  # beyond the band the fine values need not be exact (the cutoff)
            out[near] = np.maximum(out[near], self._clearance(
                flat[near], obstacles, min(clearance_cutoff, self.fine_band), False))
        return out.reshape(q.shape[:-1])

    def _clearance(self, q: FloatArray, obstacles: Obstacles, cutoff: float,
                   coarse: bool) -> FloatArray:
        """One covering's clearance (m) of configurations ``(..., n)``."""
        kernels = self._coarse_kernels if coarse else self._kernels
        spheres = self.coarse if coarse else self.spheres
        if kernels is not None:
            return kernels.clearance(q, self.bind(obstacles), cutoff)
        values = collision.distances(self.model, spheres, q, obstacles)
        return np.min(values, axis=-1) if values.shape[-1] else np.full(q.shape[:-1], np.inf)

    def certify(self, q_path: ArrayLike, obstacles: Obstacles, clearance: float,
                max_depth: int = certificate.MAX_DEPTH, span: bool = False) -> NDArray[np.bool_]:
        """
        Certify each straight segment of ``(..., steps + 1, n)``.

        With a coarse covering, the segments it refuses are certified again with the fine one
        (module docstring).

        :param span: the compiled kernels may stop at the first refused segment from each end
            of a path (those between are then False, not certified); for callers that need
            only whether a path is whole, or how far from its ends it is certified. With a
            coarse covering those two refused segments of a path are certified again with the
            fine one and, when it takes both, the untested segments between them in turn (a
            path is whole in span mode exactly when it is whole without).
        :return: ``(..., steps)``: True where proven to keep ``clearance`` (m) throughout.
        """
        q_path = np.asarray(q_path, dtype=float)
        if self.coarse is None:
            return self._certify(q_path, obstacles, clearance, max_depth, False, span=span)
        out = np.asarray(self._certify(q_path, obstacles, clearance, max_depth, True,
                                       span=span))
        refused = ~out
        if span and refused.any():
            refused = certificate.span_ends(refused)
        out = self._refine(q_path, out, refused, obstacles, clearance, max_depth)
        return self._span_middles(q_path, out, refused, obstacles, clearance, max_depth) \
            if span and refused.any() else out

    def _refine(self, q_path: FloatArray, out: NDArray[np.bool_], refused: NDArray[np.bool_],
                obstacles: Obstacles, clearance: float, max_depth: int) -> NDArray[np.bool_]:
        """Certify again with the fine covering the segments the coarse one refused."""
        left = np.argwhere(refused)
        if not len(left):
            return out
        index = tuple(left.T)
        ends = np.stack([q_path[index[:-1] + (index[-1],)],
                         q_path[index[:-1] + (index[-1] + 1,)]], axis=1)
        # Only where the coarse model certifies the clearance less its band can the fine
        # one certify the clearance (the coarse distances are at most the band below the
        # true ones); the others stay refused, which is never unsafe.
        hopeful = self._certify(ends, obstacles, clearance - self.fine_band, max_depth,
                                True)[:, 0]
        out = out.copy()
        if hopeful.any():
            chosen = tuple(axis[hopeful] for axis in index)
            out[chosen] = self._certify(ends[hopeful], obstacles, clearance, max_depth,
                                        False, clearance + self.fine_band)[:, 0]
        return out

    def _span_middles(self, q_path: FloatArray, out: NDArray[np.bool_],
                      tested: NDArray[np.bool_], obstacles: Obstacles, clearance: float,
                      max_depth: int) -> NDArray[np.bool_]:
        """
        Span mode: certify the untested middle of a path whose refused ends the fine one took.

        The coarse span certificate stopped at a path's first and last refused segments; when
        the fine covering certified both, the segments between were never tested: they are
        certified in turn (span mode again, so this ends within the path's length).
        """
        shape = out.shape
        flat_out = out.reshape(-1, shape[-1]).copy()
        flat_tested = tested.reshape(-1, shape[-1])
        flat_q = q_path.reshape(-1, q_path.shape[-2], q_path.shape[-1])
        for row in np.flatnonzero(flat_tested.any(axis=1)):
            hits = np.flatnonzero(flat_tested[row])
            first, last = int(hits[0]), int(hits[-1])
            if last - first < 2 or not (flat_out[row, first] and flat_out[row, last]):
                continue
            flat_out[row, first + 1:last] = self.certify(
                flat_q[row, first + 1:last + 1], obstacles, clearance, max_depth, span=True)
        return flat_out.reshape(shape)

    def _certify(self, q_path: FloatArray, obstacles: Obstacles, clearance: float,
                 max_depth: int, coarse: bool, cutoff: float | None = None,
                 span: bool = False) -> NDArray[np.bool_]:
        """
        One covering's certificate of each segment of ``(..., steps + 1, n)``.

        :param cutoff: compiled only: the distance (m) from which bounding spheres stand for
            their spheres (:meth:`trajga_ros.robot.chain.compiled.Packed.certify`; default
            there).
        :param span: compiled only: as :meth:`certify`'s (the numpy reference tests every
            segment, which certifies at least as much).
        """
        kernels = self._coarse_kernels if coarse else self._kernels
        if kernels is not None:
            return kernels.certify(q_path, self.bind(obstacles), float(clearance),
                                   int(max_depth), cutoff, span=span)
        return certificate.certify(self.model, self.coarse if coarse else self.spheres,
                                   q_path, obstacles, float(clearance), max_depth)

    def colliding_pairs(self, q: ArrayLike, obstacles: Obstacles,
                        clearance: float = 0.0) -> list[str]:
        """
        Names of what is closer than ``clearance`` (m) at one configuration ``(n,)``.

        ``'panda_hand - box 2'`` for a link and an obstacle, ``'panda_link2 - panda_link5'``
        for a self pair, nearest first.
        """
        q = np.asarray(q, dtype=float).reshape(self.dof)
        world = collision.centers(self.model, self.spheres, q)
        found: dict[str, float] = {}
        if obstacles.count:
            table = distance.per_obstacle(world, self.spheres.radii, obstacles)
            names = distance.obstacle_names(obstacles)
            for k, o in zip(*np.nonzero(table < clearance)):
                label = f'{self.link_names[self.spheres.link[k]]} - {names[o]}'
                found[label] = min(found.get(label, np.inf), float(table[k, o]))
        values = collision.distances(self.model, self.spheres, q, obstacles)
        for p, (first, second) in enumerate(self.spheres.pairs):
            value = float(values[len(self.spheres.radii) + p])
            if value < clearance:
                found[f'{self.link_names[first]} - {self.link_names[second]}'] = value
        return sorted(found, key=found.get)
