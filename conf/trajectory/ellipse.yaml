# An ellipse in the middle of the arm's reachable annulus, ry = aspect * rx.
name: ellipse
center: null
radii: null
size: 0.5
aspect: 0.6
rotation: 0.0
period: 10.0
phase: 0.0
