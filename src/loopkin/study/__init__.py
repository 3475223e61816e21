"""The tracking study: how loop size affects tracking on arms with elastic joints (the paper's open question, §5).

``model``: the flexible-joint model (Spong 1987) and its default drive data; ``simulate``: the feedforward + PD
controller and the fixed-step RK4 simulation on Pinocchio's dynamics; ``measures``: distances to the planned path;
``sweep``: one evaluation per (arm, radius, speed, stiffness) and the Dask sweep over many (dask imported lazily);
``figures``: heatmaps, error-vs-radius plot and summary (matplotlib imported lazily).
"""
