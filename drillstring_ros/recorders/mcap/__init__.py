"""MCAP recordings: the chunk writer and its indexes, the recorder sink and the source that
reads a recording back as a stream of samples."""
