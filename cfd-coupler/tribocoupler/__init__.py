"""tribocoupler: the CFD-DEM coupling of the project, as a library.

  scene      the scene file of a coupled run (TOML): load, check, overrides
  foamcase   the OpenFOAM dictionaries that follow from a scene
  preflight  the numbers that decide which effects a scene needs, with verdicts
  wire       the message layout (cfd-coupler/wire/wire.toml)
  grid, physics, drag, checklog, transport, daemon   the coupler daemon
  argtypes   the strict numbers of the command lines (the project's one argparse type of numbers)
"""
