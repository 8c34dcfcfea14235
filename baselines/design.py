"""Gain design as plain functions (python-control style): arrays in, gains out.

Numpydoc docstrings; bad arguments raise ValueError naming the problem.
The controllers in :mod:`baselines.arm` and :mod:`baselines.pendulum` run these gains.
"""
from __future__ import annotations

import numpy as np

# ===================================================================== manipulator
# (Han & Hong: eqs. 17, 18, 24, 30)

# ======================================================================== pendulum
# (Nam & Yi: eqs. 8, 10, 11; Ackermann via python-control)
