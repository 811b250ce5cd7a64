# Back and forth along a segment (cosine speed profile: at rest at both ends).
# start / end null: through the annulus' middle along y, half-length size * half-width.
name: line
start: null
end: null
center: null
size: 0.5
period: 10.0
phase: 0.0
