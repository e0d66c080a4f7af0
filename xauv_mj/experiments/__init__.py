"""Experiments: episode logs and runs, video, figures and the paper's reproduction."""
