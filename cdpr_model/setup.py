from glob import glob

from setuptools import find_packages, setup

package_name = 'cdpr_model'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/robots', glob(package_name + '/robots/*.yaml')),
    ],
    package_data={package_name: ['robots/*.yaml']},
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='CDPR control maintainers',
    maintainer_email='maintainers@cdpr-control.org',
    description=('Plain-Python CDPR mechanics library (no ROS): robot files, kinematics, dynamics, tension '
                 'distribution, elastic cables, control and plant steps, supervision, motions, metrics.'),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'cdpr-robot-info = cdpr_model.cli.robot_info:main',
        ],
    },
)
