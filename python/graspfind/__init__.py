"""graspfind: fast analytic parallel-jaw grasps from one depth image.

The C++ core is the extension module ``graspfind_cpp`` (``import graspfind_cpp as gf``); this
package re-exports its main names (``from graspfind import find_grasp, Camera, Config``) and
holds the pure-Python parts: the pybullet UR5 scenes (``graspfind.sim``), drawing, grasp formats
(``graspfind.formats``), evaluation and benchmarks.
"""

from graspfind_cpp import (
    GRASP_ARRAY_COLUMNS,
    Camera,
    Candidate,
    Config,
    Grasp,
    ObjectTest,
    __version__,
    find_grasp,
    find_grasp_batch,
    grasps_to_array,
)

__all__ = [
    "GRASP_ARRAY_COLUMNS",
    "Camera",
    "Candidate",
    "Config",
    "Grasp",
    "ObjectTest",
    "__version__",
    "find_grasp",
    "find_grasp_batch",
    "grasps_to_array",
]
