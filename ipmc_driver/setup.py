from setuptools import find_packages, setup

package_name = 'ipmc_driver'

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
    description='Lifecycle driver node for a real IPMC rig (voltage driver and laser sensor).',
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'driver = ipmc_driver.driver_node:main',
        'driver_lifecycle = ipmc_driver.driver_lifecycle:main',
    ]},
)
