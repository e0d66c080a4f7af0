"""Flight on the 6-DOF plant beyond the paper: the heading and roll hold, and the fault-tolerant modes
(trim references, inverted flight, roll steering, the pitch-tied LQG, speed bursts)."""
