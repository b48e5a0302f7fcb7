"""morphval: MuJoCo validation of the morphing of equations of motion and control laws."""
import os

# Headless rendering: set before dm_control or mujoco.viewer load GL (EGL works on
# machines without a display; osmesa where EGL is absent).
os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"
