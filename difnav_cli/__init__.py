"""difnav: mobile-robot navigation by fusing controller outputs (DIF + fuzzy covariances)."""

__version__ = "0.1.0"
