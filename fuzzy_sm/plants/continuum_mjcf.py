"""The MJCF of paper 004's planar continuum robot, generated with ``dm_control.mjcf``.

``python -m fuzzy_sm.plants.continuum_mjcf`` writes ``models/continuum3.xml``
(atomically); the file is checked in so that the MJCF is readable and usable
without Python, and a test regenerates it and compares. This module is the only
source of that file. See docs/models/continuum3.md ("MJCF realisation").

The robot is a planar chain P-R-P-R-...: module ``j`` is a slide ``s_j`` (its
length) along the direction the previous modules point to, then a hinge
``theta_j`` (its bending) at the module's tip. Each module is two bodies at the
same origin: ``module{j}`` holds the slide (and a negligible mass MuJoCo needs),
``module{j}_tip`` the hinge, the point mass ``m_j`` and the rotational inertia
``I_j``, which turns with ``theta_1 + ... + theta_j``. Two bodies, because the
actuators' force acts along the slide's direction (the slide body's frame) and
their couple on the bent module (the tip body). The two spring-damper sides of each module, of
lengths ``s_j +- (d/2) theta_j``, are fixed tendons with their own stiffness,
damping and rest length: that realises the potential and Rayleigh function of
the docs page exactly, cross terms included.

The model has no actuators: the two actuator forces of each module push at the
module's tip along the module's axis, ``d/2`` to either side, which is a body
wrench whose direction depends on the configuration. The plant
(:class:`fuzzy_sm.plants.continuum.Continuum3`) writes it into ``xfrc_applied``.

Everything drawn is visual only (massless, non-colliding geoms; spatial tendons
with no stiffness or damping): each module is a segment whose two sides stretch
and a cross-section plate at its tip that turns with the bending.
"""

from __future__ import annotations

import argparse
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

#: The parameters of docs/models/continuum3.md (paper 004 prints none; these are chosen).
MASSES = (0.6, 0.4, 0.2)  # kg, the point mass at each module's tip
INERTIAS = (0.02, 0.015, 0.01)  # kg m^2, turning with theta_1 + ... + theta_j
STIFFNESS = ((400.0, 380.0), (300.0, 280.0), (200.0, 190.0))  # N/m, sides 1 and 2 of each module
DAMPING = ((6.0, 5.0), (4.0, 3.5), (3.0, 2.5))  # N s/m
REST_LENGTH = (0.3, 0.3, 0.3)  # m, both sides of a module
WIDTH = 1.0  # d: the sides sit d/2 to either side of the module's axis (paper 004 prints d = 1)
GRAVITY = 9.81  # m/s^2
#: MuJoCo needs a positive mass and inertia on every moving body: the slide body, a
#: link between the slide and the hinge, gets this much (its effect on the mass
#: matrix is of this order, far below the 1e-10 of the cross-checks).
LINK_MASS = 1e-14
#: Half the drawn width of a module [m] (visual only: the physical lever is d/2).
DRAWN_HALF_WIDTH = 0.035


@dataclass(frozen=True)
class ContinuumParameters:
    """Per-module parameters, each a sequence of one entry per module."""

    masses: tuple = MASSES
    inertias: tuple = INERTIAS
    stiffness: tuple = STIFFNESS
    damping: tuple = DAMPING
    rest_length: tuple = REST_LENGTH
    width: float = WIDTH
    gravity: float = GRAVITY
    colors: tuple = field(default=((0.15, 0.45, 0.8), (0.9, 0.55, 0.1), (0.3, 0.7, 0.35)))

    @property
    def modules(self) -> int:
        return len(self.masses)


def default_path() -> Path:
    return Path(__file__).resolve().parents[2] / "models" / "continuum3.xml"


#: Every drawn geom is massless and collides with nothing; sites are invisible anchors.
_DRAWN = {"contype": 0, "conaffinity": 0, "mass": 0}
_ANCHOR = {"size": (0.005,), "rgba": (0, 0, 0, 0)}


def _visuals(root) -> None:
    root.visual.headlight.set_attributes(ambient=(0.35, 0.35, 0.35), diffuse=(0.6, 0.6, 0.6),
                                         specular=(0.1, 0.1, 0.1))
    root.visual.set_attributes()
    getattr(root.visual, "global").set_attributes(offwidth=1280, offheight=720)
    root.asset.add("texture", name="skybox", type="skybox", builtin="gradient", rgb1=(0.55, 0.7, 0.85),
                   rgb2=(0.1, 0.15, 0.25), width=512, height=512)
    root.asset.add("texture", name="grid", type="2d", builtin="checker", rgb1=(0.22, 0.25, 0.29),
                   rgb2=(0.28, 0.31, 0.35), width=512, height=512, mark="edge", markrgb=(0.4, 0.43, 0.47))
    root.asset.add("material", name="grid", texture="grid", texrepeat=(1, 1), texuniform=True)
    root.asset.add("material", name="base", rgba=(0.45, 0.47, 0.5, 1))
    world = root.worldbody
    world.add("light", name="key", pos=(0, -3, 2), dir=(0, 0.6, -0.8), diffuse=(0.6, 0.6, 0.6), castshadow=False)
    world.add("geom", name="floor", type="plane", pos=(0, 0.5, -1.6), size=(4, 3, 0.05), material="grid", **_DRAWN)
    world.add("geom", name="mount", type="box", pos=(0, 0, 0.03), size=(0.12, 0.05, 0.03), material="base", **_DRAWN)
    world.add("camera", name="side", pos=(0, -1.9, -0.55), xyaxes=(1, 0, 0, 0, 0, 1), mode="fixed", fovy=45)


def _module(parent, j: int, p: ContinuumParameters, base_sites):
    """Module ``j`` (1-based) under ``parent``; returns its tip body and the two tip sites."""
    rgba = (*p.colors[(j - 1) % len(p.colors)], 1.0)
    body = parent.add("body", name=f"module{j}", pos=(0, 0, 0))
    body.add("joint", name=f"s{j}", type="slide", axis=(0, 0, -1), pos=(0, 0, 0))
    body.add("inertial", pos=(0, 0, 0), mass=LINK_MASS, diaginertia=(LINK_MASS,) * 3)
    tip = body.add("body", name=f"module{j}_tip", pos=(0, 0, 0))
    tip.add("joint", name=f"th{j}", type="hinge", axis=(0, 1, 0), pos=(0, 0, 0))
    tip.add("inertial", pos=(0, 0, 0), mass=p.masses[j - 1], diaginertia=(p.inertias[j - 1],) * 3)
    tip.add("geom", name=f"plate{j}", type="box", size=(DRAWN_HALF_WIDTH * 1.4, 0.03, 0.006), rgba=rgba,
            **_DRAWN)
    tip.add("geom", name=f"mass{j}", type="sphere", size=(0.018,), rgba=(0.85, 0.85, 0.9, 1), **_DRAWN)
    h = DRAWN_HALF_WIDTH
    tip_sites = (tip.add("site", name=f"side1_tip{j}", pos=(-h, 0, 0), **_ANCHOR), tip.add("site", name=f"side2_tip{j}", pos=(h, 0, 0), **_ANCHOR),
                 tip.add("site", name=f"axis_tip{j}", pos=(0, 0, 0), **_ANCHOR))
    root = body.root
    for k, name in enumerate(("side1", "side2", "axis")):
        tendon = root.tendon.add("spatial", name=f"{name}_{j}", width=0.012 if k < 2 else 0.004,
                                 rgba=rgba if k < 2 else (0.9, 0.9, 0.95, 0.8))
        tendon.add("site", site=base_sites[k])
        tendon.add("site", site=tip_sites[k])
    for side, sign in ((1, 1.0), (2, -1.0)):
        spring = root.tendon.add("fixed", name=f"spring{side}_{j}", stiffness=p.stiffness[j - 1][side - 1],
                                 damping=p.damping[j - 1][side - 1],
                                 springlength=(p.rest_length[j - 1], p.rest_length[j - 1]))
        spring.add("joint", joint=f"s{j}", coef=1.0)
        spring.add("joint", joint=f"th{j}", coef=sign * p.width / 2)
    return tip, tip_sites


def build(parameters: ContinuumParameters | None = None):
    """The ``dm_control.mjcf`` root of a continuum robot with ``parameters.modules`` modules."""
    from dm_control import mjcf  # only here: importing fuzzy_sm must not import dm_control

    p = parameters or ContinuumParameters()
    root = mjcf.RootElement(model=f"continuum{p.modules}")
    root.compiler.set_attributes(angle="radian", inertiafromgeom=False, autolimits=True)
    root.option.set_attributes(timestep=1e-4, integrator="RK4", gravity=(0, 0, -p.gravity))
    root.option.flag.contact = "disable"
    _visuals(root)
    h = DRAWN_HALF_WIDTH
    world = root.worldbody
    base_sites = (world.add("site", name="side1_base", pos=(-h, 0, 0), **_ANCHOR), world.add("site", name="side2_base", pos=(h, 0, 0), **_ANCHOR),
                  world.add("site", name="axis_base", pos=(0, 0, 0), **_ANCHOR))
    parent = world
    for j in range(1, p.modules + 1):
        parent, base_sites = _module(parent, j, p, base_sites)
    return root


_HEADER = """<!--
  Paper 004's planar continuum robot ({modules} modules), generated by
  `python -m fuzzy_sm.plants.continuum_mjcf` with dm_control.mjcf: do not edit by
  hand (tests/test_continuum_physics.py regenerates it and compares).
  Module j: body module{{j}} (slide s{{j}} along -z of its frame, the point mass),
  body module{{j}}_tip (hinge th{{j}} about +y, the rotational inertia). The fixed
  tendons spring1_j, spring2_j are the module's two sides s_j +- (d/2) th_j. The
  actuator forces are body wrenches written into xfrc_applied by the plant
  (fuzzy_sm/plants/continuum.py); the spatial tendons and geoms are drawing only.
  See docs/models/continuum3.md.
-->
"""


def to_xml(parameters: ContinuumParameters | None = None) -> str:
    """The generated MJCF text, with a header saying where it comes from."""
    p = parameters or ContinuumParameters()
    text = build(p).to_xml_string(pretty_print=True, precision=12)
    # dm_control writes an empty top-level default class "/" and names it on every element:
    # without defaults in use, both are noise, and the file reads like a hand-written one.
    text = re.sub(r"\s*<default>\s*<default class=\"/\"/>\s*</default>", "", text).replace(' class="/"', "")
    return _HEADER.format(modules=p.modules) + text


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m fuzzy_sm.plants.continuum_mjcf",
                                     description="Write the continuum robot's MJCF (default: models/continuum3.xml).")
    parser.add_argument("--out", type=Path, default=None, help="where to write it")
    args = parser.parse_args(argv)
    from ..files import write_text

    out = args.out or default_path()
    try:
        write_text(out, to_xml())
    except OSError as err:
        print(f"error: {out}: {err.strerror or err}", file=sys.stderr)
        return 1
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
