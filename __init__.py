"""cablelink: frequencies, time simulation and calibration of a single-link flexible manipulator
stiffened by two cables (Tang et al., Mechanism and Machine Theory 162, 2021).

``cablelink.solver`` is the numerics (numpy, scipy; it imports nothing of the front ends);
``cablelink.server`` holds the front ends (REST API, 3D scene, command line). The conventions
(names, units, formats) are ``docs/conventions.md``.
"""
__version__ = "0.1.0"
