"""ARIA map files and their conversion to simulation worlds."""
