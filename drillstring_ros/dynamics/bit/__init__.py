"""The bit: the Tucker-Wang bit-rock law (mean and random), its random germ (appendix A of
the paper) and the solve of the bit's contact state (drilling, stalled, off bottom)."""
