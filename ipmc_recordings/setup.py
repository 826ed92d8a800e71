from setuptools import find_packages, setup

package_name = 'ipmc_recordings'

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
    description='Recorded IPMC experiments: bags, the recording type, CSV import and export, '
                'index, replay.',
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'bag_recover = ipmc_recordings.cli.bag_recover:main',
        'import_csv = ipmc_recordings.cli.import_csv:main',
        'export_csv = ipmc_recordings.cli.export_csv:main',
        'replay = ipmc_recordings.replay_node:main',
    ]},
)
