"""Control: trajectories, guidance, observers, dynamics laws, fin allocation, controllers, the policy."""
