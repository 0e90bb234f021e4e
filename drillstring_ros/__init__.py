"""drillstring_ros: real-time stochastic nonlinear drill-string simulator (Ritto, Soize & Sampaio).

The physics core (configuration, finite elements, modal basis, nonlinear dynamics, random germ)
is pure numpy/scipy and imports neither rclpy, rerun nor mcap.
"""

from drillstring_ros.config import Config, ConfigError, load_config
from drillstring_ros.germ import sample_germ

__version__ = '0.1.0'

__all__ = ['Config', 'ConfigError', '__version__', 'load_config', 'sample_germ']
