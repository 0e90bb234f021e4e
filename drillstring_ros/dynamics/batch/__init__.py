"""Many realizations of the random law stepped together: the batch of simulator rows, its
compiled step and its records."""
