"""Behaviour-primitive library (paper §4.3.1): offline optimal control per start bin with CasADi
(IPOPT solves, CVODES verifies), shipped as planning/primitives/data/<vehicle>.npz.

Import ``planning.primitives.library`` alone to use a library (numpy only, no casadi); ``build`` and the
model/solver modules need casadi.
"""
