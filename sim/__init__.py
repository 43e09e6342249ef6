"""The pybullet side of the testbed: scene from a world, tank bodies, LIDAR, clock.

This is the only package that imports :mod:`pybullet`.
"""
