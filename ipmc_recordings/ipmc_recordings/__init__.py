"""Recorded experiments (pure, but for the replay node): `bags` (MCAP bags: write, read,
recover), and the tools that read them."""
