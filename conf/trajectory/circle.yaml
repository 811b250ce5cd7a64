# A circle in the middle of the arm's reachable annulus (set center / radii to place it yourself).
name: circle
center: null
radii: null
size: 0.5
aspect: 1.0
rotation: 0.0
period: 10.0
phase: 0.0
