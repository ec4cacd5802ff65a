"""The simulated elastic plant and the compiled fault-free closed loop.

May import :mod:`cdpr_model.mechanics` and :mod:`cdpr_model.control`.
"""
