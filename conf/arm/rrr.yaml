# The redundant 3-link arm with equal links (2-D position task, one degree of redundancy).
name: rrr
joints: RRR
lengths: [1.0, 1.0, 1.0]
limits: null
angle_convention: relative
