"""The off-line planners of the manual's Chapters 11 and 12 (docs/planning.md): Cartesian
polynomials for the unicycle (Problem 11.13), PRM for a planar manipulator (12.7), RRT for a
unicycle with motion primitives (12.8), the wavefront navigation function on a grid (12.13).

  workspace.py  the workspace file (scenario style: words through configparser, numbers through
                `host_sim values`, the one grammar of the scenario readers)
  geometry.py   obstacles and the collision tests (segments, circles, polygons), numpy
  spaces.py     the configuration spaces' distances: the torus (Problem 12.2's d_3) and
                R^2 x SO(2); the unicycle's exact arc
  planfile.py   the plan file (the bounded list of waypoints or primitives the bench plays)
  prm.py, rrt.py, parking.py, wavefront.py   the planners
  plot.py       the figures (S11.1, S12.3, S12.4, S12.7)
  command.py    what the plan-* subcommands share: options, progress line, plan and plot output
"""
