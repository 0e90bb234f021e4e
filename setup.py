"""ament_python package drillstring_ros: works with `pip install` and with colcon."""

from glob import glob

from setuptools import Extension, find_packages, setup

PACKAGE = 'drillstring_ros'

setup(
    name=PACKAGE,
    version='0.1.0',
    description='Real-time stochastic nonlinear drill-string simulator as a ROS 2 node',
    license='Apache-2.0',
    maintainer='drillstring dev',
    maintainer_email='dev@drillstring.local',
    python_requires='>=3.10',
    packages=find_packages(include=[PACKAGE, f'{PACKAGE}.*']),
    package_data={
        PACKAGE: [
            'defaults.yaml',
            'params/*.yaml',
            'runtime/*.xml',
            'dynamics/forces/*.c',
            'dynamics/forces/*.h',
        ]
    },
    # The C loops of the step (a plain shared library, loaded by dynamics/forces/native.py; no
    # Python header): need a C compiler, as drillstring_msgs.
    ext_modules=[
        Extension(
            f'{PACKAGE}.dynamics.forces._native',
            [
                f'{PACKAGE}/dynamics/forces/element_kernel.c',
                f'{PACKAGE}/dynamics/forces/rows_product.c',
            ],
            depends=[f'{PACKAGE}/dynamics/forces/native.h'],
            extra_compile_args=['-O3', '-Wno-psabi'],
            libraries=['m'],
        )
    ],
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml', 'layouts/foxglove_layout.json']),
        (f'share/{PACKAGE}/config', sorted(glob(f'{PACKAGE}/params/*.yaml'))),
        (f'share/{PACKAGE}/launch', sorted(glob('launch/*.launch.py'))),
        (
            f'lib/{PACKAGE}',
            ['scripts/sim', 'scripts/driller', 'scripts/softtorque', 'scripts/autodriller'],
        ),
    ],
    zip_safe=False,
    entry_points={
        'console_scripts': [
            'drillstring = drillstring_ros.cli:main',
            'drillstring-sim = drillstring_ros.ros.node:main',
            'drillstring-driller = drillstring_ros.ros.driller:main',
            'drillstring-softtorque = drillstring_ros.ros.softtorque:main',
            'drillstring-autodriller = drillstring_ros.ros.autodriller:main',
        ],
    },
)
