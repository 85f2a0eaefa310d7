"""The arm and its world as models: MDH kinematics (Table 2), rated limits, catch IK, model files, the controller's plant."""
