"""cdi_rl: reward machines, worlds and learning for Curiosity-Driven Imagination."""
