"""Required joint velocities: the variant's reference law, one law per module.

The links and actuators read ``dq_r_<joint>`` and ``ddq_r_<joint>`` from the reference subsystem,
so a different law changes only its own module, never a link's kernels: ``joint_space.py``
(VDC_NOTES section 3), ``cartesian_tcp.py`` (P-I eqs. 27-30), ``cartesian_pose.py`` (6-DOF pose);
``tcp.py`` holds the geometry the TCP laws share. The backlash inverse is ``kinds/backlash.py``.
"""
