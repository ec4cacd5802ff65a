"""The reference generator: a motion's rigid feed-forward and q_ref of every reference model, goal by goal.

May import :mod:`cdpr_model.mechanics`, :mod:`cdpr_model.control` and :mod:`cdpr_model.simulation`.
"""
