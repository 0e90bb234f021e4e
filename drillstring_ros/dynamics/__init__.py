"""Stepping the reduced model. The face of the package is ``simulator`` (the ``Simulator``)
and ``evolve`` (the time loop of control periods); behind it, by concept: ``bit/`` (the
bit-rock law, its random germ and the bit solve), ``forces/`` (the nonlinear forces, their C
element loop and the modal projections), ``step/`` (the named state and the compiled Newmark
step), ``batch/`` (many realizations stepped together) and ``rig/`` (top drive, drawworks).
Imports ``config``, ``stream``, ``model`` and ``analysis``; never rclpy, rerun or mcap."""
