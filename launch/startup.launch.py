"""The start-up sequence of a rig: off bottom at 1 m, rotate up, auto-driller to 100 kN, a harder
layer.

`ros2 launch drillstring_ros startup.launch.py mcap_path:=startup.mcap`: the sim on
config/startup_config.yaml (block on the drill line, bit 1 m off bottom, noisy sensors, a harder
layer 0.3 m below the bottom), the driller turning the string up to 5.2 rad/s
(config/startup_schedule.yaml) and the autodriller (WOB 100 kN) lowering the block, tagging the
bottom and holding the WOB from the rig's sensors only. Every argument of sim.launch.py is
accepted too; `setpoint:=` and `max_rop:=` go to the autodriller.
"""

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

PACKAGE = 'drillstring_ros'
SHARE = get_package_share_directory(PACKAGE)
CONFIG = f'{SHARE}/config/startup_config.yaml'


def generate_launch_description() -> LaunchDescription:
    """The sim on the start-up configuration, the driller and the autodriller, on sim time."""
    sim = IncludeLaunchDescription(
        PythonLaunchDescriptionSource(f'{SHARE}/launch/sim.launch.py'),
        launch_arguments={'config_file': CONFIG}.items(),
    )
    namespace = LaunchConfiguration('namespace')
    driller = Node(
        package=PACKAGE,
        executable='driller',
        name='driller',
        namespace=namespace,
        parameters=[{'use_sim_time': True, 'schedule': f'{SHARE}/config/startup_schedule.yaml'}],
        output='screen',
    )
    autodriller = Node(
        package=PACKAGE,
        executable='autodriller',
        name='autodriller',
        namespace=namespace,
        parameters=[
            {
                'use_sim_time': True,
                'config': CONFIG,
                'mode': 'wob',
                'setpoint': ParameterValue(LaunchConfiguration('setpoint'), value_type=float),
                'max_rop': ParameterValue(LaunchConfiguration('max_rop'), value_type=float),
                'tare_time': 12.0,  # s: tared once the string turns at speed
            }
        ],
        output='screen',
    )
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                'namespace', default_value='', description='namespace of the rig'
            ),
            DeclareLaunchArgument('setpoint', default_value='100000.0', description='WOB, N'),
            DeclareLaunchArgument('max_rop', default_value='0.01', description='ROP cap, m/s'),
            sim,
            driller,
            autodriller,
        ]
    )
