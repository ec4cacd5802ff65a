"""The robot and its physics: robot files, kinematics, Eq. (1)-(13), tension distribution, motions.

Imports no other layer of cdpr_model.
"""
