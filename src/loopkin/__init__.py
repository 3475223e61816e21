"""loopkin: loop-corner trajectory planning mapped to joint space with Pinocchio."""

from loopkin.errors import (
    BranchLost,
    DegenerateCorner,
    InvalidInput,
    JointLimitExceeded,
    LoopkinError,
    OutputExists,
    SingularConfiguration,
    TooManySamples,
    UnknownArm,
    UnknownBranch,
    UnknownFrame,
    UnreachablePoint,
)
from loopkin.geometry import CornerGeometry, corner_geometry
from loopkin.timing import ConstantSpeedLaw, Poly7Law
from loopkin.trajectory import SEGMENTS, CartesianSamples, LoopTiming, LoopTrajectory, plan_loop

__version__ = "0.1.0"

__all__ = [
    "SEGMENTS",
    "BranchLost",
    "CartesianSamples",
    "ConstantSpeedLaw",
    "CornerGeometry",
    "DegenerateCorner",
    "InvalidInput",
    "JointLimitExceeded",
    "LoopTiming",
    "LoopTrajectory",
    "LoopkinError",
    "OutputExists",
    "Poly7Law",
    "SingularConfiguration",
    "TooManySamples",
    "UnknownArm",
    "UnknownBranch",
    "UnknownFrame",
    "UnreachablePoint",
    "__version__",
    "corner_geometry",
    "plan_loop",
]
