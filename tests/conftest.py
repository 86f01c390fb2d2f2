"""Test configuration: hypothesis runs derandomised so that CI is reproducible, run to run."""
from hypothesis import settings

settings.register_profile("coopsoar", derandomize=True, print_blob=True)
settings.load_profile("coopsoar")
