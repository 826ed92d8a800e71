from setuptools import find_packages, setup

package_name = 'ipmc_common'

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
    maintainer='IPMC toolkit maintainers',
    maintainer_email='maintainers@ipmc-toolkit.org',
    description='What every IPMC node and tool shares: errors, parameter files, settings '
                'tables, node runner, QoS and message builders, the process pool for fits '
                'and progress lines.',
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'config_files = ipmc_common.cli.config_files:main',
        'graph_diagram = ipmc_common.cli.graph_diagram:main',
    ]},
)
