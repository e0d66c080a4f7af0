"""Control: the paper's laws (``paper``), 6-DOF flight beyond the paper (``six_dof``), the noise-robust
variant, fin fault detection, the policy and the registry of policies by name."""
