"""Signals of time and state: safe expressions, references, random signals, disturbances as body wrenches, parameter schedules."""
