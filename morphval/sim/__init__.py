"""Rollouts: MuJoCo's reduced plant, the two engines, batches and rolling contact."""

#: MuJoCo's integrators by name (here, not in ``simulate``, so that the command line
#: offers them without loading MuJoCo)
INTEGRATORS = ("RK4", "Euler", "implicit", "implicitfast")
