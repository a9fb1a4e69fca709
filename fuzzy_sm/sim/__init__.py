"""The MuJoCo closed loop, disturbances as body wrenches, references, safe expressions."""
