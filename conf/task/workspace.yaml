# @package _global_
# A metric over the reachable workspace. objective: the summary column the job reports
# (min, max, mean, median, gci, area, dexterous_fraction, dexterous_area).
task:
  name: workspace
objective: gci
