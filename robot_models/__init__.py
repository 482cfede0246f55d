"""Physical models of the TR400 direct-training system (numpy/scipy only).

- :mod:`robot_models.tr400`       constants and analytic kinematics (Appendix A1, A2)
- :mod:`robot_models.urdf`        URDF of the arm generated from those constants
"""
