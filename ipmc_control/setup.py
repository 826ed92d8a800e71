from setuptools import find_packages, setup

package_name = 'ipmc_control'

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
    description='PID, gain-scheduled control and Iterative Feedback Tuning for IPMC actuators.',
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'controller = ipmc_control.controller_node:main',
        'recorder = ipmc_control.recorder_node:main',
        'experiment_runner = ipmc_control.experiment_runner_node:main',
        'ift_supervisor = ipmc_control.ift_supervisor_node:main',
        'stepper_sequencer = ipmc_control.stepper_sequencer_node:main',
        'run_experiment = ipmc_control.cli.run_experiment:main',
        'wait_for_graph = ipmc_control.cli.wait_for_graph:main',
        'tune = ipmc_control.cli.tune:main',
        'sweep = ipmc_control.cli.sweep:main',
        'compare = ipmc_control.cli.compare:main',
        'rig_study = ipmc_control.cli.rig_study:main',
        'chapter_case = ipmc_control.cli.chapter_case:main',
        'check_config = ipmc_control.cli.check_config:main',
        'index = ipmc_control.cli.index:main',
        'analyze = ipmc_control.cli.analyze:main',
        'stepper_design = ipmc_control.cli.stepper_design:main',
        'run_stepper = ipmc_control.cli.run_stepper:main',
    ]},
)
