"""The learned goal sampler (Paxton et al.): network, training, evaluation. Imports torch."""
