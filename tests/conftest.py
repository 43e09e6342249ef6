"""Suite-wide test settings.

Hypothesis runs derandomised (its examples follow from each test's source), so a failure in
CI is the same failure on every machine and every rerun, and no test depends on wall time
(no deadline).
"""

from hypothesis import settings

settings.register_profile("reproducible", derandomize=True, deadline=None)
settings.load_profile("reproducible")
