"""Robot models shared by domains (kinematics, limits, hardware constants); each module is one robot."""
