"""sim.launch.py plus the softtorque controller on the top-drive command topic, on sim time.

`ros2 launch drillstring_ros sim_with_controller.launch.py controller:=false` starts the sim only;
every argument of sim.launch.py is accepted too. The controller reads the sim's config_file, so
both nodes share one drive model (`top_drive.model: pi` needs the string torque T_m - J dw/dt).
"""

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription
from launch.conditions import IfCondition
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = 'drillstring_ros'
SHARE = get_package_share_directory(PACKAGE)


def generate_launch_description() -> LaunchDescription:
    """The sim launch description and the controller node, unless controller:=false."""
    sim = IncludeLaunchDescription(PythonLaunchDescriptionSource(f'{SHARE}/launch/sim.launch.py'))
    controller = Node(
        package=PACKAGE,
        executable='softtorque',
        name='softtorque',
        namespace=LaunchConfiguration('namespace'),
        condition=IfCondition(LaunchConfiguration('controller')),
        # the sim's /clock (right at any pace) and the sim's configuration file
        parameters=[{'use_sim_time': True, 'config': LaunchConfiguration('config_file')}],
        output='screen',
        emulate_tty=True,
    )
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                'controller', default_value='true', description='start the softtorque controller'
            ),
            DeclareLaunchArgument(
                'namespace', default_value='', description='namespace of the rig'
            ),
            sim,
            controller,
        ]
    )
