"""Arms: the paper's three (:mod:`loopkin.arms.paper`), example-robot-data serial arms (:mod:`loopkin.arms.erd`) and
your own URDF (:mod:`loopkin.arms.urdf`), each one :class:`loopkin.robots.ArmSpec` entry."""
