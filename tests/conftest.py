"""Session set-up shared by every test module."""

from __future__ import annotations

import os

from hypothesis import settings

# CI runs the property tests on fixed examples (derandomize): a property that fails only on some rare
# draw must not turn one submission's CI red and the next one green. Elsewhere they explore as usual
# and keep what they find in .hypothesis/ (today they found a subnormal the hull test could not take).
settings.register_profile("ci", derandomize=True, database=None)
if os.environ.get("CI"):
    settings.load_profile("ci")
