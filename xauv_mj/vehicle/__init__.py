"""Vehicle dynamics: parameters, frames, the MJCF model and its hydrodynamics, the paper's own ODE."""
