from setuptools import find_packages, setup

package_name = 'cdpr_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='CDPR control maintainers',
    maintainer_email='maintainers@cdpr-control.org',
    description='Elastic CDPR plant simulator: actuators, elastic cables and end-effector; owns /clock.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'elastic_plant = cdpr_sim.elastic_plant_node:main',
        ],
    },
)
