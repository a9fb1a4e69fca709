"""MuJoCo's C functions called from numba give the bits the Python bindings give."""

import mujoco
import numpy as np
import pytest

from fuzzy_sm import compiled

pytestmark = pytest.mark.skipif(not compiled.available(), reason=str(compiled.UNAVAILABLE))

_XML = """<mujoco><option timestep="0.002"/><worldbody><body><joint name="j" type="hinge" damping="0.1"/>
<geom type="capsule" size=".05" fromto="0 0 0 0 0 .5"/></body></worldbody></mujoco>"""


def _stepper():
    from fuzzy_sm.fuzzy.kernels import njit

    mj_step, mj_forward = compiled.mj_step, compiled.mj_forward

    @njit
    def steps(model_ptr, data_ptr, n, warnings):
        for _ in range(n):
            mj_step(model_ptr, data_ptr)
        mj_forward(model_ptr, data_ptr)
        return warnings.sum()

    return steps


def test_compiled_mj_step_is_the_python_call_bit_for_bit():
    model = mujoco.MjModel.from_xml_string(_XML)
    ours, theirs = mujoco.MjData(model), mujoco.MjData(model)
    for data in (ours, theirs):
        data.qpos[0], data.qvel[0] = 0.3, -1.2
    warnings = _stepper()(model._address, ours._address, 500, ours.warning.number)
    for _ in range(500):
        mujoco.mj_step(model, theirs)
    mujoco.mj_forward(model, theirs)
    assert warnings == 0
    assert ours.time == theirs.time
    np.testing.assert_array_equal(ours.qpos, theirs.qpos)
    np.testing.assert_array_equal(ours.qvel, theirs.qvel)
    np.testing.assert_array_equal(ours.qacc, theirs.qacc)


def test_compiled_part_has_exactly_the_protocol_fields():
    part = compiled.CompiledPart(function=len, args=(1.0,))
    assert part._fields == ("function", "args")
