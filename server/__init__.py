"""cablelink's front ends: command line, REST API, viser scene. Imports the solver, never the reverse."""
