"""Diagnosis of model mismatch (pure): where the model and recordings of a strip disagree
(residual_tests), which physics the model left out (augmentations, each with the residual
signature it predicts), and whether adding it improves held-out data (diagnose)."""
