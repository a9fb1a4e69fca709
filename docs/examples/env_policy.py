"""The bundled cart-pole as a dm_env environment, driven by two policies.

    python docs/examples/env_policy.py [SECONDS]

Paper 001's HFSMC regulates the cart-pole (``cartpole_hfsmc``, cut to SECONDS, default
5): first the scenario's own controller as the policy (the episode retraces the run
of ``fuzzy-sm run``, docs/envs.md), then a policy of one's own that puts the same
controller behind an actuator giving at most 20 N. Prints, for each, how the episode
ended, its number of steps, its return (minus the ISE of the pole angle and the cart
position) and the largest force applied.
"""

import sys

import numpy as np

import fuzzy_sm
import fuzzy_sm.envs

seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 5.0
scenario = fuzzy_sm.load("cartpole_hfsmc").replace({"simulation.duration": seconds})
env = fuzzy_sm.envs.load(scenario)
hfsmc = env.controller.as_policy()  # keeps the HFSMC's adaptive parameters; restarts them each episode


def weak_actuator(time_step):
    """The HFSMC's force, clipped to +-20 N: the controller adapts to a plant that cannot follow it."""
    return np.clip(hfsmc(time_step), -20.0, 20.0)


for label, policy in (("hfsmc", hfsmc), ("hfsmc, |u| <= 20 N", weak_actuator)):
    time_step, total, steps, largest = env.reset(), 0.0, 0, 0.0
    while not time_step.last():
        action = policy(time_step)
        largest = max(largest, float(np.abs(action).max()))
        time_step = env.step(action)
        total += time_step.reward
        steps += 1
    print(f"{label}: {env.task.status} after {steps} steps, return {total:.6g}, max |u| = {largest:.4g} N"
          + (f" ({env.task.message})" if env.task.message else ""))
