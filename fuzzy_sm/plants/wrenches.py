"""Generalized forces realised as Cartesian body wrenches in ``data.xfrc_applied``.

The papers add their disturbances to accelerations or joint torques. MuJoCo is
disturbed here the way the real world would do it: by forces and torques on
bodies, written into ``xfrc_applied`` (``[Fx, Fy, Fz, Tx, Ty, Tz]`` per body, world
frame, force acting at the body's centre of mass). For a chain of hinges and
slides this is exact (docs/models/cartpole.md §5; docs/models/two_link_arm.md §5 and
docs/models/double_pendulum.md §5 for the others):

* each degree of freedom j gets a *generator* on the body it moves: a pure torque
  along the joint axis for a hinge, a force along the axis at the centre of mass
  for a slide;
* a unit generator j produces the generalized force ``G[:, j] = J_j^T w_j``
  (``J_j`` the body's Jacobian), which is non-zero only on j and the joints above
  it, with ``G[j, j] = 1``: G is unit triangular in tree order, always invertible;
* the amplitudes ``a = G^-1 tau`` realise any ``tau`` exactly, and the wrenches are
  linear in tau: ``xfrc = W tau`` with ``W = E G^-1``, where ``E`` places each
  generator's axis in its body's row.

For planar chains (the cart-pole, the double pendulum on a cart, the planar arm)
``W`` does not depend on the configuration; that is checked on random
configurations when the map is built, and then ``W`` is a constant matrix. For
other chains ``W`` is rebuilt from the current kinematics at every use.
"""

from __future__ import annotations

import mujoco
import numpy as np

from .._arrays import matvec

_CONSTANCY_SAMPLES = 16
_CONSTANCY_TOLERANCE = 1e-12


class WrenchMap:
    """Linear map from a generalized force ``tau`` (``(..., nv)``) to ``xfrc_applied`` (``(..., nbody, 6)``)."""

    def __init__(self, model: mujoco.MjModel, seed: int = 0):
        self.model = model
        types = model.jnt_type[model.dof_jntid]
        allowed = (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE)
        if not np.all(np.isin(types, allowed)):
            raise ValueError("body-wrench disturbances need a chain of hinge and slide joints only")
        self.is_hinge = types == mujoco.mjtJoint.mjJNT_HINGE
        self.bodies = model.dof_bodyid.copy()
        self._scratch = mujoco.MjData(model)
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))

        rng = np.random.default_rng(seed)
        reference = self._matrix_at(model.qpos0)
        self.constant = True
        for _ in range(_CONSTANCY_SAMPLES):
            qpos = model.qpos0 + rng.uniform(-np.pi, np.pi, model.nq)
            if not np.allclose(self._matrix_at(qpos), reference, rtol=0, atol=_CONSTANCY_TOLERANCE):
                self.constant = False
                break
        self.matrix = reference if self.constant else None

    def _matrix_at(self, qpos: np.ndarray) -> np.ndarray:
        data = self._scratch
        data.qpos[:] = qpos
        mujoco.mj_kinematics(self.model, data)
        mujoco.mj_comPos(self.model, data)
        return self.matrix_from(data)

    def matrix_from(self, data) -> np.ndarray:
        """``W`` (``(..., nbody*6, nv)``) from the kinematics held in ``data``.

        ``data`` is an ``MjData`` after ``mj_kinematics`` + ``mj_comPos``, or a batch's
        kinematics view (``xaxis`` ``(nsim, njnt, 3)`` and ``jac_body_com(body)`` giving
        ``(nsim, 3, nv)`` Jacobians). Products are sums over the last axis (``matvec``), so
        that a simulation of a batch gets the bits it gets alone.
        """
        model, nv = self.model, self.model.nv
        batch = data.xaxis.shape[:-2]
        generalized = np.zeros(batch + (nv, nv))
        placement = np.zeros(batch + (model.nbody * 6, nv))
        for j in range(nv):
            body = self.bodies[j]
            axis = data.xaxis[..., model.dof_jntid[j], :]
            if isinstance(data, mujoco.MjData):
                mujoco.mj_jacBodyCom(model, data, self._jacp, self._jacr, body)
                jacp, jacr = self._jacp, self._jacr
            else:
                jacp, jacr = data.jac_body_com(body)
            jacobian = jacr if self.is_hinge[j] else jacp
            generalized[..., :, j] = matvec(np.swapaxes(jacobian, -1, -2), axis)
            rows = slice(body * 6 + 3, body * 6 + 6) if self.is_hinge[j] else slice(body * 6, body * 6 + 3)
            placement[..., rows, j] = axis
        inverse = np.linalg.inv(generalized)
        return (placement[..., :, :, None] * inverse[..., None, :, :]).sum(axis=-2)

    def wrenches(self, tau: np.ndarray, data: mujoco.MjData | None = None) -> np.ndarray:
        """Body wrenches realising ``tau``, shape ``(..., nbody, 6)``.

        A configuration-dependent map needs ``data`` with current kinematics.
        """
        if self.constant:
            matrix = self.matrix
        else:
            if data is None:
                raise ValueError("this model's wrench map depends on the configuration: pass data")
            matrix = self.matrix_from(data)
        flat = matvec(matrix, tau)  # the matrix may carry a batch axis too
        return flat.reshape(flat.shape[:-1] + (self.model.nbody, 6))
