"""The paper's experiment: scenarios, reference models, runs with faults, metrics.

May import every other layer.
"""
