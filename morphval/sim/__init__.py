"""Rollouts: MuJoCo's reduced plant, the two engines, batches and rolling contact."""
