"""The three sources of truth against one another: the symbolic derivation, the
MuJoCo cross-check, the morph's vector field, the errata and the literature's models."""
