from glob import glob

from setuptools import find_packages, setup

package_name = 'cdpr_bringup_scripts'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='CDPR control maintainers',
    maintainer_email='maintainers@cdpr-control.org',
    description='Bring-up, experiment, recording, replay and analysis tools for the CDPR node set.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'cdpr-experiment = cdpr_bringup_scripts.experiment_cli:main',
            'cdpr-demo = cdpr_bringup_scripts.experiment_cli:demo',
            'cdpr-launch = cdpr_bringup_scripts.launcher:main',
            'recorder = cdpr_bringup_scripts.recorder:main',
            'composed = cdpr_bringup_scripts.composed:main',
            'replay = cdpr_bringup_scripts.replay:main',
            'cdpr-analyze = cdpr_bringup_scripts.analyze_cli:main',
            'cdpr-bag-repair = cdpr_bringup_scripts.bag_repair_cli:main',
            'cdpr-urdf = cdpr_bringup_scripts.urdf_cli:main',
            'cdpr-identify = cdpr_bringup_scripts.identify_cli:main',
        ],
    },
)
