"""The controller's side: feed-forward and PID law (Sec. 3), rejoin, the plant and controller supervisors.

May import :mod:`cdpr_model.mechanics`.
"""
