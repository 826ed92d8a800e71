"""An independent benchmark of `diagnose`: our own strip physics, effects, sessions and a
scorer. Imports nothing from ipmc_identification (test/test_independent_generator.py checks
it); see README.md in this folder."""
