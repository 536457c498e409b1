"""Simulations: the kinematic arm, the JACO arm in MuJoCo, the liquid model, rendering.

Each simulated robot implements :class:`phast.robots.Simulation`.
"""
