"""Session-wide test settings."""

import os

from hypothesis import settings

# Property tests draw the same examples on every run and every machine: a failure in CI is
# reproducible locally, and a green run is not luck. HYPOTHESIS_PROFILE=explore searches afresh.
settings.register_profile("default", derandomize=True, deadline=None)
settings.register_profile("explore", derandomize=False, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))
