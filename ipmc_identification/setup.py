from setuptools import find_packages, setup

package_name = 'ipmc_identification'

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
    description='Calibration of the IPMC model to recordings and the mismatch diagnosis, '
                'with their CLIs.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'calibrate = ipmc_identification.cli.calibrate:main',
            'diagnose = ipmc_identification.cli.diagnose:main',
        ],
    },
)
