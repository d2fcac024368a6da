"""Procedural Front3D-Insertion-style benchmark generator (rooms, furniture, layouts, RGB-D cases)."""
__version__ = "1.0"
