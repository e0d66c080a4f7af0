"""xauv_mj: an X-rudder AUV on MuJoCo with the controller of Xia et al. (2020)."""

__version__ = "0.1.0"
