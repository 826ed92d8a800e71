"""IPMC simulation: the scalable electromechanical model and the tools built on it."""
