"""rerun recordings: the recorder sink, its columns, blueprint layout, viewer spawn and the
guarded import of rerun."""
