from setuptools import find_packages, setup

package_name = 'cdpr_controller'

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
    description='CDPR PID torque loop (Eq. 6-8 of the paper) at the feedback rate with delay.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'pid_controller = cdpr_controller.pid_controller_node:main',
        ],
    },
)
