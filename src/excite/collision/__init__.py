"""Collisions: the robot's collision geometry in its surroundings (floor, boxes, spheres,
cylinders), signed distances on convex hulls with their gradients for the design, and
the dense check of a motion on the URDF's own collision meshes."""

from .obstacles import Box, Cylinder, Environment, Sphere

__all__ = ["Box", "Cylinder", "Environment", "Sphere"]
