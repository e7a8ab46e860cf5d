"""graspfind: fast analytic parallel-jaw grasps from one depth image.

The C++ core is the extension module ``graspfind_cpp``; this package holds the pure-Python
parts: the pybullet UR5 scenes (``graspfind.sim``), drawing, evaluation and benchmarks.
"""

__version__ = "0.1.0"
