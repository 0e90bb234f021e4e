"""Analysis of the sample stream: stick-slip metrics over a window and the run summary.
Imports ``config``, ``stream`` and ``model`` only."""
