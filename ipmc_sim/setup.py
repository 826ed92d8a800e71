from setuptools import find_packages, setup

package_name = 'ipmc_sim'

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
    description='Scalable gray-box electromechanical IPMC model and simulation tools.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'simulate = ipmc_sim.cli.simulate:main',
            'model_figures = ipmc_sim.cli.model_figures:main',
            'plant_sim = ipmc_sim.nodes.plant_node:main',
            'device_emulator = ipmc_sim.device_emulator:main',
        ],
    },
)
