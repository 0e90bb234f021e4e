"""drillstring_ros: real-time stochastic nonlinear drill-string simulator (Ritto, Soize & Sampaio).

The physics core (configuration, finite elements, modal basis, nonlinear dynamics, random germ)
is pure numpy/scipy and imports neither rclpy, rerun nor mcap.
"""

from drillstring_ros.config import Config, ConfigError, load_config
from drillstring_ros.fem import build_model
from drillstring_ros.modal import modal_analysis

__version__ = '0.1.0'

__all__ = [
    'Config',
    'ConfigError',
    'build_model',
    'load_config',
    'modal_analysis',
    '__version__',
]
