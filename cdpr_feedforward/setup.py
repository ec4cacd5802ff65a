from setuptools import find_packages, setup

package_name = 'cdpr_feedforward'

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
    description=('CDPR feed-forward nodes: desired trajectory publisher and the model-based feed-forward '
                 '(tension distribution, elastic pre-compensation).'),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'trajectory_publisher = cdpr_feedforward.trajectory_publisher:main',
            'feedforward = cdpr_feedforward.feedforward_node:main',
        ],
    },
)
