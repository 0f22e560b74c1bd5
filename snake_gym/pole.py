"""The pole: a vertical cylinder standing on the ground at the origin, whose diameter follows a profile along
its height.

A :class:`PoleProfile` is piecewise linear in height: changing stretches become frustum (truncated cone)
meshes, convex, so MuJoCo's convex-mesh collision is exact for them; constant stretches become capsules (the
default) or cylinders.  Heights ``z`` are metres above the ground, diameters metres.

Why capsules: the side of a capsule is exactly a cylinder, and MuJoCo collides a capsule with the robot's
capsule links analytically (segment to segment), where a cylinder goes through its general convex collider,
about five times slower (method.md section 5, measured on this project's machine).  A capsule's rounded cap
must not change the pole, so each end of a constant stretch is either

* the pole's foot (the cap is under the ground, where no link can reach it without having fallen), or
* open into a neighbour at least as wide for one radius (a widening frustum or a wider stretch), which swallows
  the cap, or
* neither (the top of the pole, or a narrowing above or below): there a cylinder one radius long ends the
  stretch, and the capsule's side stops where that cylinder starts, so the cap lies inside it.

The union of the pieces is the same solid as one cylinder; ``probes/physics_settings.py`` and
``tests/test_pole.py`` show the surfaces and the climbs agree.  ``primitive="cylinder"`` builds the old one.

A :class:`PipeProfile` is the same profile read as a pipe's *inner* diameter: the robot climbs inside it,
pressing outward.  MuJoCo collides only convex shapes, and a pipe's bore is not one, so its wall is built of
:data:`PIPE_STAVES` staves round the axis, each convex: a box on a constant stretch (MuJoCo collides a box with
a capsule analytically) and a convex mesh (a wedge of a frustum's shell) on a change.  Each stave's inner face
touches the nominal bore at its middle, so the built bore is a regular polygon circumscribing the circle, never
inside it; with 24 staves the corners lie 0.86 % of the radius further out (1.1 mm on a 26 cm pipe), and two
neighbouring faces meet at 165 degrees, far too open to catch a 5 cm module.  The staves cost time: a link near
the wall overlaps several, and MuJoCo runs a capsule-box test for each (``scripts/benchmark.py`` measures the
step against the pole's, ``probes/physics_settings.py --pipe-staves-only`` the climb and the cost against the
number of staves).  Rays cast from the axis find the nominal radius (``tests/test_pipe.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Height (m) of the conical shoulder of a step change, as on a pipe reducer.
DEFAULT_SHOULDER_M = 0.02
DEFAULT_POLE_HEIGHT_M = 2.5
_MESH_SIDES = 48
#: Shapes a constant stretch of pole can be built from (see the module docstring).
POLE_PRIMITIVES = ("capsule", "cylinder")
#: How many staves make a pipe's wall, and how thick it is (m).
PIPE_STAVES = 24
PIPE_WALL_M = 0.01
#: The wall's colour: translucent, so that a camera outside sees the robot inside (looks only: no physics).
PIPE_RGBA = "0.55 0.7 0.8 0.3"


@dataclass(frozen=True)
class PoleProfile:
    """Pole diameter against height: ``diameter_m[i]`` at ``height_m[i]``, linear in between.

    Use the constructors :meth:`constant`, :meth:`step` and :meth:`taper`.
    """

    height_m: tuple[float, ...]
    diameter_m: tuple[float, ...]

    #: Whether the robot climbs inside (a pipe, pressing outward) rather than round the outside.
    inside = False
    #: What the profile is called in messages.
    noun = "pole"
    #: The sign of an amplitude offset that presses the robot against the surface: round a pole a larger
    #: amplitude tightens the coil (+1); inside a pipe a smaller one opens it against the wall (-1).
    press_sign = 1
    #: The sign of the phase rate that climbs, with the robot placed head down (:mod:`snake_gym.placement`): round
    #: a pole the modules roll on their inner side (+1); inside a pipe on their outer side, so the same roll
    #: screws the other way (-1; ``tests/test_pipe.py`` measures both).
    climb_sign = 1

    def __post_init__(self):
        z, d = np.asarray(self.height_m, dtype=float), np.asarray(self.diameter_m, dtype=float)
        if z.ndim != 1 or z.shape != d.shape or z.size < 2:
            raise ValueError("height_m and diameter_m must be equal-length sequences of at least 2 numbers")
        if not (np.all(np.isfinite(z)) and np.all(np.isfinite(d))):
            raise ValueError("pole heights and diameters must be finite")
        if z[0] != 0.0 or np.any(np.diff(z) <= 0):
            raise ValueError(f"pole heights must start at 0 and strictly increase, got {z.tolist()}")
        if np.any(d <= 0):
            raise ValueError(f"pole diameters must be positive, got {d.tolist()}")

    @classmethod
    def constant(cls, diameter_m: float, height_m: float = DEFAULT_POLE_HEIGHT_M) -> "PoleProfile":
        """A profile of one diameter ``diameter_m`` (m) from the ground to ``height_m`` (m)."""
        return cls((0.0, float(height_m)), (float(diameter_m), float(diameter_m)))

    @classmethod
    def step(cls, diameter_below_m: float, diameter_above_m: float, step_height_m: float,
             shoulder_m: float = DEFAULT_SHOULDER_M, height_m: float = DEFAULT_POLE_HEIGHT_M) -> "PoleProfile":
        """A step from one diameter to another at ``step_height_m`` (narrowing or widening), over a conical
        shoulder ``shoulder_m`` tall."""
        if not 0 < step_height_m < step_height_m + shoulder_m < height_m:
            raise ValueError(f"the step ({step_height_m} m, shoulder {shoulder_m} m) must lie inside the pole "
                             f"(0-{height_m} m)")
        return cls.taper(diameter_below_m, diameter_above_m, step_height_m, step_height_m + shoulder_m, height_m)

    @classmethod
    def taper(cls, diameter_below_m: float, diameter_above_m: float, start_m: float, end_m: float,
              height_m: float = DEFAULT_POLE_HEIGHT_M) -> "PoleProfile":
        """A gradual, linear change of diameter between ``start_m`` and ``end_m``."""
        if not 0 < start_m < end_m < height_m:
            raise ValueError(f"the taper ({start_m}-{end_m} m) must lie inside the pole (0-{height_m} m)")
        z = (0.0, start_m, end_m, height_m)
        return cls(z, (diameter_below_m, diameter_below_m, diameter_above_m, diameter_above_m))

    @property
    def top_m(self) -> float:
        """Height of the top of the pole (m): the last of ``height_m``."""
        return float(self.height_m[-1])

    def diameter_at(self, z_m):
        """Diameter (m) at height(s) ``z_m``; the end values beyond the pole."""
        return np.interp(z_m, self.height_m, self.diameter_m)

    def _covers(self, z_from: float, z_to: float, diameter: float) -> bool:
        """True if the pole is at least ``diameter`` wide everywhere between two heights inside it."""
        lo, hi = min(z_from, z_to), max(z_from, z_to)
        if lo < 0 or hi > self.top_m:
            return False
        knots = [z for z in self.height_m if lo <= z <= hi]
        return bool(np.all(self.diameter_at(np.array([lo, hi, *knots])) >= diameter))

    def mjcf(self, primitive: str = "capsule") -> tuple[str, str]:
        """``(assets, geoms)``: MJCF ``<asset>`` meshes and ``<worldbody>`` geoms of the pole.

        ``primitive`` builds the constant stretches from capsules (with cylinder end pieces where a cap would
        show; the module docstring) or from plain cylinders.  Geom ``pole_i`` is stretch ``i``'s main piece,
        ``pole_i_top`` / ``pole_i_bottom`` its end pieces; every pole geom's name starts with ``pole_``."""
        if primitive not in POLE_PRIMITIVES:
            raise ValueError(f"primitive must be one of {POLE_PRIMITIVES}, got {primitive!r}")
        assets, geoms = [], []
        angles = np.linspace(0.0, 2 * np.pi, _MESH_SIDES, endpoint=False)
        ring = np.column_stack([np.cos(angles), np.sin(angles)])
        # The polygon circumscribes the circle at its flat sides' midpoints no closer than the radius.
        scale = 1.0 / np.cos(np.pi / _MESH_SIDES)

        def cylinder(name: str, r: float, z0: float, z1: float) -> str:
            return (f'<geom name="{name}" class="pole" type="cylinder" size="{r:.6g} {(z1 - z0) / 2:.6g}" '
                    f'pos="0 0 {(z0 + z1) / 2:.6g}"/>')

        for i, (z0, z1, d0, d1) in enumerate(zip(self.height_m[:-1], self.height_m[1:],
                                                 self.diameter_m[:-1], self.diameter_m[1:])):
            if d0 == d1:
                r = d0 / 2
                # An end needs a cylinder piece unless it is the foot or a neighbour as wide swallows the cap.
                cap_bottom = 0.0 if z0 == 0.0 or self._covers(z0 - r, z0, d0) else r
                cap_top = 0.0 if self._covers(z1, z1 + r, d0) else r
                if primitive == "cylinder" or z1 - z0 <= cap_bottom + cap_top:
                    geoms.append(cylinder(f"pole_{i}", r, z0, z1))
                    continue
                lo, hi = z0 + cap_bottom, z1 - cap_top
                geoms.append(f'<geom name="pole_{i}" class="pole" type="capsule" size="{r:.6g} '
                             f'{(hi - lo) / 2:.6g}" pos="0 0 {(lo + hi) / 2:.6g}"/>')
                if cap_bottom:
                    geoms.append(cylinder(f"pole_{i}_bottom", r, z0, lo))
                if cap_top:
                    geoms.append(cylinder(f"pole_{i}_top", r, hi, z1))
                continue
            verts = np.vstack([np.column_stack([ring * d0 / 2 * scale, np.full(_MESH_SIDES, z0)]),
                               np.column_stack([ring * d1 / 2 * scale, np.full(_MESH_SIDES, z1)])])
            assets.append(f'<mesh name="pole_mesh_{i}" vertex="{" ".join(f"{v:.6g}" for v in verts.ravel())}"/>')
            geoms.append(f'<geom name="pole_{i}" class="pole" type="mesh" mesh="pole_mesh_{i}"/>')
        return "\n".join(assets), "\n".join(geoms)


@dataclass(frozen=True)
class PipeProfile(PoleProfile):
    """A vertical pipe whose *inner* diameter follows a profile (the constructors are :class:`PoleProfile`'s),
    climbed from the inside; its wall (:data:`PIPE_WALL_M` thick) is built of convex staves (module docstring).

    The robot's geometry bounds the bores it can span: :func:`snake_gym.kinematics.helix_for_pipe` raises with
    the reachable range, and :data:`snake_gym.kinematics.PIPE_DIAMETER_RANGE_M` states it for the default
    robot.
    """

    #: How many staves the wall is built of (at least 8); :data:`PIPE_STAVES` unless a study asks otherwise.
    staves: int = PIPE_STAVES

    inside = True
    noun = "pipe"
    press_sign = -1
    climb_sign = -1

    def __post_init__(self):
        super().__post_init__()
        if isinstance(self.staves, bool) or not isinstance(self.staves, int) or self.staves < 8:
            raise ValueError(f"a pipe's wall needs an integer number of staves of at least 8, got {self.staves!r}")

    def mjcf(self, primitive: str = "capsule") -> tuple[str, str]:
        """``(assets, geoms)`` of the pipe's wall: geom ``pole_i_k`` is stretch ``i``'s stave ``k`` (every wall
        geom's name starts with ``pole_``, as a pole's, so contacts with it count as the pole's).  ``primitive``
        is accepted for the interface's sake and checked; a wall is built of staves whatever it says."""
        if primitive not in POLE_PRIMITIVES:
            raise ValueError(f"primitive must be one of {POLE_PRIMITIVES}, got {primitive!r}")
        assets, geoms = [], []
        half = np.pi / self.staves
        for i, (z0, z1, d0, d1) in enumerate(zip(self.height_m[:-1], self.height_m[1:],
                                                 self.diameter_m[:-1], self.diameter_m[1:])):
            for k in range(self.staves):
                a = 2 * half * k
                if d0 == d1:
                    r = d0 / 2
                    # A box whose inner face is tangent to the bore at azimuth a; its half-width reaches the
                    # polygon's corners, where the neighbouring staves' faces meet.
                    c, s_ = np.cos(a), np.sin(a)
                    centre = (r + PIPE_WALL_M / 2) * np.array([c, s_])
                    geoms.append(
                        f'<geom name="pole_{i}_{k}" class="pole" type="box" size="{PIPE_WALL_M / 2:.6g} '
                        f'{r * np.tan(half):.6g} {(z1 - z0) / 2:.6g}" rgba="{PIPE_RGBA}" pos="{centre[0]:.9g} {centre[1]:.9g} '
                        f'{(z0 + z1) / 2:.9g}" quat="{np.cos(a / 2):.12g} 0 0 {np.sin(a / 2):.12g}"/>')
                    continue
                # A wedge of the frustum's shell: the inner face's corners on the polygon at both ends, the outer
                # ones a wall's thickness further out.  Eight vertices, convex.
                verts = []
                for z, r in ((z0, d0 / 2), (z1, d1 / 2)):
                    corner = r / np.cos(half)
                    for rr in (corner, corner + PIPE_WALL_M / np.cos(half)):
                        for b in (a - half, a + half):
                            verts.append((rr * np.cos(b), rr * np.sin(b), z))
                assets.append(f'<mesh name="pole_mesh_{i}_{k}" vertex="'
                              f'{" ".join(f"{v:.6g}" for v in np.ravel(verts))}"/>')
                geoms.append(f'<geom name="pole_{i}_{k}" class="pole" type="mesh" mesh="pole_mesh_{i}_{k}" '
                             f'rgba="{PIPE_RGBA}"/>')
        return "\n".join(assets), "\n".join(geoms)
