"""The simulator, free of Gymnasium and of any drawing library: roadway geometry (``geometry``),
scenarios and their files (``scenario``, ``scenario_io``, ``dxf``), the family generator
(``generator``), the articulated loader (``vehicle``) in a pymunk world (``world``, ``chipmunk``,
``contact``), and the lidar, a function of (geometry, pose, rng) (``lidar``)."""
