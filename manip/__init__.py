"""manip: Jacobians of planar manipulators."""
