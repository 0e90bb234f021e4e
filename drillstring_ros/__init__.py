"""drillstring_ros: real-time stochastic nonlinear drill-string simulator (Ritto, Soize & Sampaio).

The physics core (configuration, finite elements, modal basis, nonlinear dynamics, random germ)
is pure numpy/scipy and imports neither rclpy, rerun nor mcap.
"""

from drillstring_ros.config import Config, ConfigError, load_config
from drillstring_ros.dynamics.bit.germ import sample_germ
from drillstring_ros.model.assembly import build_model
from drillstring_ros.model.modal import modal_analysis
from drillstring_ros.version import __version__

__all__ = [
    'Config',
    'ConfigError',
    'Sample',
    'Simulator',
    'SolverError',
    'build_model',
    'load_config',
    'modal_analysis',
    'sample_germ',
    '__version__',
]


def __getattr__(name: str):
    # The simulator pulls in numba: import it on first use only.
    if name in ('Simulator', 'SolverError', 'Sample'):
        from drillstring_ros.dynamics import simulator

        return getattr(simulator, name)
    raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
