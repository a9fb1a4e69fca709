"""Where a planar chain on a cart stands upright, and which way its angles lean: docs/models/families.md §5.

All vectors are in the plane of motion (``(..., 2)`` on the basis ``(e_a, e_b)`` of
:mod:`fuzzy_sm.plants.families.chain`, ``e_a`` along the slide).
"""

from __future__ import annotations

import numpy as np

from ..base import ModelStructureError

#: Below this (relative) a gravity component, or a link's first moment, counts as zero.
_NEGLIGIBLE = 1e-9


def up_direction(gravity: np.ndarray) -> np.ndarray:
    """The unit vector against gravity in the plane ``(2,)``; refuses a chain with no gravity in its plane."""
    magnitude = float(np.linalg.norm(gravity))
    if magnitude < _NEGLIGIBLE:
        raise ModelStructureError("gravity has no component in the plane of motion, so the pendulum has no upright; "
                                  "the cart-pendulum family needs gravity in the plane of the slide and the hinges")
    return -gravity / magnitude


def upright_angles(masses: np.ndarray, com_offsets: np.ndarray, hinge_offsets: np.ndarray,
                   gravity: np.ndarray) -> np.ndarray:
    """Each link's rotation from ``qpos0`` at the upright equilibrium, ``(n,)`` in ``(-pi, pi]``.

    Upright means: for every hinge k, the centre of mass of the links from k on stands
    straight above hinge k. Their first moment about hinge k is
    ``R(phi_k) a_k + (first moment of the links from k+1 on about hinge k+1)`` with
    ``a_k = m_k c_k + (m_{k+1} + ... + m_n) h_k`` (``c_k`` hinge k -> link k's centre,
    ``h_k`` hinge k -> hinge k+1, at ``qpos0``). Going from the last link down, the
    second term already points up, so ``phi_k`` turns ``a_k`` to point up.

    ``masses`` ``(n,)``, ``com_offsets`` ``(n, 2)``, ``hinge_offsets`` ``(n-1, 2)``, ``gravity`` ``(2,)``.
    """
    up = up_direction(gravity)
    n = len(masses)
    distal = np.concatenate((np.cumsum(masses[::-1])[::-1][1:], [0.0]))  # m_{k+1} + ... + m_n
    moments = masses[:, None] * com_offsets
    moments[:-1] += distal[:-1, None] * hinge_offsets
    lengths = np.concatenate((np.linalg.norm(com_offsets, axis=-1), np.linalg.norm(hinge_offsets, axis=-1)))
    scale = float(masses.sum() * lengths.max()) or 1.0  # the largest first moment the chain could have
    angles = np.empty(n)
    for k in range(n):
        a = moments[k]
        if np.linalg.norm(a) < _NEGLIGIBLE * scale:
            raise ModelStructureError(f"the links from hinge {k + 1} on have their centre of mass on that hinge, so "
                                      "they have no upright; the cart-pendulum family needs it off the hinge")
        angles[k] = np.arctan2(a[0] * up[1] - a[1] * up[0], a @ up)
    return angles


def lean_sign(gravity: np.ndarray) -> float:
    """+1 if a positive rotation tilts the upright chain toward the slide's +direction, -1 if toward -.

    Rotating ``up`` by +90 deg gives ``(-up_b, up_a)``; its slide component is ``-up_b``.
    """
    up = up_direction(gravity)
    if abs(up[1]) < _NEGLIGIBLE:
        raise ModelStructureError("the slide runs along gravity, so leaning has no side; the cart-pendulum family "
                                  "needs a slide across gravity")
    return float(np.sign(-up[1]))
