"""The paper's controller (Section 3) and baselines (Section 4.1): paths, guidance, observers, laws, allocation."""
