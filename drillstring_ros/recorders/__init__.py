"""Recorders of the sample stream, each a sink of one stream: MCAP (``mcap/``: writer, chunk
indexes, the sink and the source that reads a recording back) and rerun (``rerun/``); shared
here: the threaded sink, the guard against write failures, output files and sink opening."""
