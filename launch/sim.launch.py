"""The drillstring_sim node with its parameters file and the recording arguments.

`ros2 launch drillstring_ros sim.launch.py mcap_path:=run.mcap rerun:=save rrd_path:=run.rrd`
Launch arguments given here win over the same parameters in params_file; config_file is the
simulator's configuration file (the controller of sim_with_controller.launch.py reads it too).
"""

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

PACKAGE = 'drillstring_ros'
SHARE = get_package_share_directory(PACKAGE)

# Launch argument -> (default, type of the node parameter of the same name, description).
NODE_ARGUMENTS = {
    'config_file': ('', str, "simulator configuration file, '' = the package defaults"),
    'mcap_path': ('', str, "MCAP file the node records, '' = none"),
    'rerun': ('off', str, 'rerun recording: off | save | spawn | connect'),
    'rrd_path': ('', str, "rerun file for rerun:=save, '' = none"),
    'real_time_factor': ('1.0', float, '1 = wall-clock pace, 0 = as fast as possible'),
    'duration': ('0.0', float, 's of simulated time, 0 = until shut down'),
}


def generate_launch_description() -> LaunchDescription:
    """The launch arguments and the sim node."""
    arguments = [
        DeclareLaunchArgument(
            'params_file',
            default_value=f'{SHARE}/config/sim.yaml',
            description='parameters file of the drillstring_sim node',
        ),
        DeclareLaunchArgument('namespace', default_value='', description='namespace of the rig'),
    ]
    overrides = {}
    for name, (default, value_type, description) in NODE_ARGUMENTS.items():
        arguments.append(
            DeclareLaunchArgument(name, default_value=default, description=description)
        )
        overrides[name] = ParameterValue(LaunchConfiguration(name), value_type=value_type)
    sim = Node(
        package=PACKAGE,
        executable='sim',
        name='drillstring_sim',
        namespace=LaunchConfiguration('namespace'),
        parameters=[LaunchConfiguration('params_file'), overrides],
        output='screen',
        emulate_tty=True,
    )
    return LaunchDescription([*arguments, sim])
